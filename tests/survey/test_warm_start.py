"""The SMT engine's warm start: any valid incumbent leads to the proven optimum, a false one is caught."""

from __future__ import annotations

import pytest
from oracle import oracle

from gravitas_smt.errors import InternalError
from gravitas_smt.heuristic.nominal import incumbent
from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.mission.plan import RENDEZVOUS_STEP, REPORT_STEP, survey
from gravitas_smt.result import Status
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.smt import METHODS, MissionSMT, plan_smt


def _poor_plan(m, level):
    """A valid plan that is usually far from optimal: nothing or one area, then the report and home."""
    steps = [survey(a.name) for a in m.areas] if level == 1 else [
        survey(a.name, e, o) for a in m.areas for e in range(4) for o in ("EW", "NS")
    ]
    tails = [(), (REPORT_STEP,), (RENDEZVOUS_STEP,), (REPORT_STEP, RENDEZVOUS_STEP)]
    for plan in (head + tail for head in [(), *((st,) for st in steps)] for tail in tails):
        ev = evaluate_plan(m, level, plan)
        if ev.ok:
            return plan, ev.lambda_
    return None


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.slow) if s == 5 else s for s in range(8)])
@pytest.mark.parametrize("method", METHODS)
def test_a_poor_incumbent_still_ends_at_the_optimum(seed, method):
    level = 1 + seed % 2
    m = generate_mission(2 + seed % 3, 40 + seed)
    start = _poor_plan(m, level)
    assert start is not None, "every mission of these seeds has a valid plan of at most one area"
    status, value, _ = oracle(m, level)
    r = MissionSMT(decision_problem(m, level)).solve(method, incumbent=start)
    assert r.status is Status.OPTIMAL and status == "optimal" and r.lambda_ == value
    assert start[1] < value or seed == 6  # the search had to improve on it (seed 6: it is optimal)
    assert evaluate_plan(m, level, r.plan).lambda_ == value


def test_an_incumbent_that_lies_about_its_lambda_is_an_internal_error():
    m = generate_mission(3, 41)
    plan, lam = _poor_plan(m, 1)
    value = oracle(m, 1)[1]
    with pytest.raises(InternalError, match="solver said lambda"):
        MissionSMT(decision_problem(m, 1)).solve("loop", incumbent=(plan, value + 1000))


def test_the_statistics_name_the_incumbent():
    m = generate_mission(4, 7)
    warm = plan_smt(m, 1, split=False)  # the heuristic's start (the default's longer label search replaces it)
    cold = plan_smt(m, 1, warm_start=False)
    assert warm.lambda_ == cold.lambda_ and warm.status is cold.status is Status.OPTIMAL
    found = incumbent(m, 1)
    assert warm.stats.extra["incumbent"] == (None if found is None else found[1])
    assert "heuristic" in warm.stats.search and "incumbent" not in cold.stats.extra


@pytest.mark.parametrize(("n", "seed", "level"), [(6, 3, 1), (4, 8, 2)])
def test_the_cold_path_is_the_loop_alone_on_qf_lia(monkeypatch, n, seed, level):
    """``warm_start=False`` (Table 1's smt-cold): no walk bound, no walk cuts, no plain-solver stage; the
    encoding's assertions are the plain ones (the code before wrote up to 150 000 walk cuts below no
    incumbent and ran 0.5 s of wall-clock plain solver first: docs/decisions/2026-12-17-smt-cold.md)."""
    import z3

    from gravitas_smt.survey import smt

    def no(*args, **kw):
        raise AssertionError("the cold path built a walk bound or the plain-solver stage")

    m = generate_mission(n, seed)
    plain = MissionSMT(decision_problem(m, level)).text.count("(assert ")
    monkeypatch.setattr(smt, "WalkBound", no)
    monkeypatch.setattr(z3, "SimpleSolver", no)
    r = plan_smt(m, level, warm_start=False)
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(m, level)[1]
    assert r.stats.clauses == plain and "walk_root_bound" not in r.stats.extra
