"""The RC2 backend: every encoding option keeps the optimum, the time limit stops it, its bound is sound."""

from __future__ import annotations

import json
from functools import cache

import pytest
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt.cli import main
from gravitas_smt.errors import OptionError
from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.mission.validate import validate
from gravitas_smt.result import Status
from gravitas_smt.survey import maxsat
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.maxsat import MissionMaxSAT, plan_maxsat
from gravitas_smt.survey.smt import plan_smt

#: each technique switched off in turn, other encodings, plain RC2: all must give the same optimum
CONFIGS = [
    ({}, {}),
    ({"pairs": False}, {}),
    ({"degree": False}, {}),
    ({"out_shift": False}, {}),
    ({"pb": "adder", "card": "pairwise"}, {}),
    ({"pairs": False, "degree": False, "out_shift": False}, {"stratified": False}),
    ({}, {"stratified": False, "exhaust": False, "minz": True, "adapt": False}),
    ({}, {"blo": "div", "minz": True}),
    ({}, {"blo": "cluster", "solver": "minisat22"}),
]


def _missions():
    for seed in range(600, 612):
        m = random_mission(seed, 1 + seed % 4, tight=seed % 3 == 0)
        if seed % 2:
            m = m.replace(rendezvous="required")  # the out-shift is used only then
        yield m, 1
        if seed % 4 != 3:
            yield m, 2


#: every technique off at once: RC2 takes several seconds on these missions without them
PLAIN = ({"pairs": False, "degree": False, "out_shift": False}, {"stratified": False})


@cache
def _oracle_answers():
    """Each mission with its oracle answer, computed once for every configuration."""
    return [(m, level, oracle(m, level)[:2]) for m, level in _missions()]


@pytest.mark.parametrize(
    "enc, sol",
    [pytest.param(e, s, id=f"{e}{s}", marks=[pytest.mark.slow] if (e, s) == PLAIN else []) for e, s in CONFIGS],
)
def test_every_option_keeps_the_oracle_optimum(enc, sol):
    for m, level, want in _oracle_answers():
        r = MissionMaxSAT(decision_problem(m, level), **enc).solve(**sol)
        assert (r.status.value, r.lambda_) == want, (m.name, level, enc, sol)
        if r.plan is not None:
            assert validate(m, level, r.plan).ok


def test_generated_missions_agree_with_smt():
    for level, n in ((1, 6), (2, 3), (2, 4)):
        m = generate_mission(n, 1 + n)
        r, s = plan_maxsat(m, level), plan_smt(m, level)
        assert r.status is Status.OPTIMAL and (r.lambda_ == s.lambda_), (level, n)


def _slow_for_plain_rc2():
    """Level 2, 3 areas: the encoding without its implied constraints takes RC2 far more than a second."""
    m = generate_mission(3, 4)
    return m, MissionMaxSAT(decision_problem(m, 2), pairs=False, degree=False, out_shift=False, pb="adder")


def test_timeout_answers_unknown_with_a_sound_bound():
    m, enc = _slow_for_plain_rc2()
    r = enc.solve(0.5, stratified=False)
    assert r.status is Status.UNKNOWN and r.plan is None and r.lambda_ is None
    assert "time limit of 0.5 s" in r.reason and "bound" in r.reason
    bound = r.stats.extra["lambda_upper_bound"]
    assert bound >= plan_smt(m, 2).lambda_  # Λ <= positive - cost lower bound, never below the optimum
    assert str(bound) in r.reason


def test_timeout_on_a_large_mission_through_plan_maxsat():
    m = generate_mission(9, 10)
    r = plan_maxsat(m, 2, timeout=0.5)
    assert r.status in (Status.UNKNOWN, Status.FEASIBLE)
    assert "time limit" in r.reason
    if r.plan is not None:  # a stratification level's model: a real plan, below the bound
        assert evaluate_plan(m, 2, r.plan).ok and r.lambda_ <= r.stats.extra["lambda_upper_bound"]


def test_stratification_incumbent_is_a_real_plan(monkeypatch):
    """Stop RC2 right after its first finished stratification level: its model is reported as feasible."""
    original = maxsat._RC2Stratified.finish_level

    def finish_then_stop(self):
        original(self)
        self.stopped = True

    monkeypatch.setattr(maxsat._RC2Stratified, "finish_level", finish_then_stop)
    for seed in range(620, 640):
        m = random_mission(seed, 3)
        status, best, _ = oracle(m, 1)
        r = MissionMaxSAT(decision_problem(m, 1)).solve(60)
        if r.status is Status.INFEASIBLE:
            assert status == "infeasible"
            continue
        assert r.plan is not None and evaluate_plan(m, 1, r.plan).lambda_ == r.lambda_ <= best
        assert r.stats.extra.get("lambda_upper_bound", best) >= best
        if r.status is Status.OPTIMAL:
            assert r.lambda_ == best
        else:
            assert r.status is Status.FEASIBLE and "not proven" in r.reason


@pytest.mark.slow  # a few seconds: the fast tier keeps its cheaper twins
def test_cli_plan_with_timeout_stops_and_says_unknown(tmp_path, capsys):
    path = tmp_path / "m9.json"
    path.write_text(json.dumps(generate_mission(9, 10).to_dict()))
    rc = main(["plan", str(path), "--level", "2", "--engine", "maxsat", "--timeout", "1"])
    out = capsys.readouterr().out
    assert "engine maxsat:" in out and "time limit of" in out
    if "engine maxsat: unknown" in out:
        assert rc == 1  # the CLI's convention: no plan, exit 1
    else:
        assert "engine maxsat: feasible" in out and rc == 0


@pytest.mark.parametrize(
    "kwargs, where",
    [({"card": "psychic"}, "init"), ({"pb": "nope"}, "init"), ({"solver": "nosuch"}, "solve"),
     ({"solver": "cadical153", "timeout": 1.0}, "solve"), ({"blo": "lexicographic"}, "solve")],
)
def test_bad_options_are_option_errors(kwargs, where):
    prob = decision_problem(random_mission(1, 2), 1)
    with pytest.raises(OptionError):
        if where == "init":
            MissionMaxSAT(prob, **kwargs)
        else:
            timeout = kwargs.pop("timeout", None)
            MissionMaxSAT(prob).solve(timeout, **kwargs)


def test_uninterruptible_oracle_without_timeout_still_solves():
    m = random_mission(5, 2)
    r = MissionMaxSAT(decision_problem(m, 1)).solve(solver="cadical153")
    assert (r.status.value, r.lambda_) == oracle(m, 1)[:2]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(800, 860))
def test_default_encoding_agrees_with_the_oracle_slow(seed):
    m = random_mission(seed, 1 + seed % 4, tight=seed % 3 == 0)
    if seed % 2:
        m = m.replace(rendezvous="required")
    for level in (1, 2):
        want = oracle(m, level)[:2]
        r = plan_maxsat(m, level)
        assert (r.status.value, r.lambda_) == want, (seed, level)


def test_an_empty_hard_clause_is_infeasible_not_a_crash():
    # regression: a critical area no plan can reach and no soft clause made RC2 raise a TypeError
    from mission.random_missions import random_mission

    from gravitas_smt import planning

    m = random_mission(602, 3)
    r = planning.plan(m, 1, engine="maxsat")
    assert r.status.value == "infeasible" and r.plan is None
