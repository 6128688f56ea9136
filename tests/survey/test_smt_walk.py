"""The survey smt's walk-bound cuts and its label-search start never lose the oracle's optimum.

The cuts of :meth:`MissionSMT._walk_prefix_cuts` (``prefix -> Λ <= bound``) and the root bound are
implied constraints: on random small missions the oracle's optimum must stay a model of the encoding
with them, and the engine must prove exactly it. A deliberately wrong bound ("nothing more can be
gained after a prefix") is caught by the same check.
"""

from __future__ import annotations

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import varied_missions
from oracle import oracle

from gravitas_smt.deadline import NEVER
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.result import Status
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import LabelSearch
from gravitas_smt.survey.smt import MissionSMT, _label_start, plan_smt
from gravitas_smt.survey.walk_bound import NO, WalkBound
from tests._twins import slow_twin

missions = varied_missions(4)


def _walk(prob, lower=None):
    s = LabelSearch(prob)
    if s.impossible:
        return None
    wb = WalkBound(s)
    if not wb.ok:
        return None
    wb.optimise(lower, iters=10)
    return wb


def _keeps_optimum(m, level: int, wb_of=_walk) -> bool:
    """Whether the oracle's optimum is a model of the encoding with every walk cut (none skipped)."""
    status, value, _ = oracle(m, level)
    prob = decision_problem(m, level)
    wb = wb_of(prob, value)
    enc = MissionSMT(prob, walk=wb, lower=NO, walk_cuts=10**6)
    s = z3.SolverFor("QF_LIA")
    enc.load(s)
    if status == "infeasible":
        return s.check() == z3.unsat
    s.add(enc.lam == value)
    return s.check() == z3.sat


@settings(max_examples=12, deadline=None)  # the fast tier; 40 in the slow twin below
@given(missions, st.sampled_from((1, 2)))
def test_the_walk_cuts_keep_the_optimum(m, level):
    assert _keeps_optimum(m, level), (m.name, level)


test_the_walk_cuts_keep_the_optimum_many = slow_twin(test_the_walk_cuts_keep_the_optimum, max_examples=40)


@settings(max_examples=25, deadline=None)
@given(missions, st.sampled_from((1, 2)))
def test_the_engine_proves_the_oracles_optimum(m, level):
    status, value, _ = oracle(m, level)
    r = plan_smt(m, level, split=False)  # the walk cuts' search (the default's tree: test_smt_split.py)
    assert (r.status.value, r.lambda_) == (status, value)


class _NothingAfterwards(WalkBound):
    """A wrong walk bound: after any prefix, nothing more can be gained (it cuts every longer plan)."""

    def upper(self, pi_done, q, used, lam, before=None):
        return lam if super().upper(pi_done, q, used, lam, before) > NO else NO


def test_a_wrong_prefix_bound_is_caught():
    def wrong(prob, lower):
        s = LabelSearch(prob)
        wb = _NothingAfterwards(s)
        wb.optimise(lower, iters=5)
        wb.root = 10.0**12  # only the prefix cuts are wrong (the root bound says nothing)
        return wb

    lost = 0
    for seed in range(6):
        m = generate_mission(3, 70 + seed)
        assert _keeps_optimum(m, 2)
        lost += not _keeps_optimum(m, 2, wrong)
    assert lost > 0


def test_the_label_start_is_scored_and_only_a_start():
    m = generate_mission(5, 5)
    prob = decision_problem(m, 2)
    best, wb, where, _ = _label_start(prob, NEVER, None, True, 100)
    status, value, _ = oracle(m, 2)
    assert best is not None and best[1] <= value and wb is not None and wb.root >= value - 1e-6
    assert where == "the label search's"
    # a false incumbent value (above the optimum) is caught by the scoring of the answer
    from gravitas_smt.errors import InternalError

    with pytest.raises(InternalError):
        MissionSMT(prob, walk=wb, lower=best[1]).solve("loop", incumbent=(best[0], value + 1))


def test_the_text_encoding_parses_to_the_assertions():
    prob = decision_problem(generate_mission(3, 4), 2)
    enc = MissionSMT(prob, walk=_walk(prob))
    s = z3.Solver()
    assert enc.load(s) == len(enc.assertions) > 0
    r = enc.solve()
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(generate_mission(3, 4), 2)[1]


@pytest.mark.parametrize("variant", ["smt-heur", "smt-root", "smt-noquick", "smt-nosplit", "smt-nolp", "smt-lptree"])
def test_the_benchmark_variants_are_options_of_the_engine_and_prove_the_optimum(variant):
    from gravitas_smt.bench.cell import VARIANTS
    from gravitas_smt.planning import plan

    engine, options = VARIANTS[variant]
    m = generate_mission(4, 9)
    r = plan(m, 2, engine=engine, **options)
    assert (r.status.value, r.lambda_) == oracle(m, 2)[:2]
