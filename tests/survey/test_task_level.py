"""The survey through the task-level path (mission GTN -> plan_gtn, the survey's providers) agrees
with the survey's own encodings and the exact oracle; the providers' horizon is a real bound."""

from __future__ import annotations

import dataclasses

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt import planning
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import OptionError, UnknownOptionError
from gravitas_smt.mission.build import mission_gtn
from gravitas_smt.mission.spec import Area, Mission
from gravitas_smt.mission.validate import validate
from gravitas_smt.result import Status
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.task_level import survey_constraints, survey_horizon, survey_pruning, task_names
from tests._twins import slow_twin

TINY = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)


def _agree(m: Mission, level: int, engines: tuple) -> None:
    status, value, _ = oracle(m, level)
    own = planning.plan(m, level, engine="smt")
    assert (own.status.value, own.lambda_) == (status, value)
    for spec in engines:
        e, options = (spec, {}) if isinstance(spec, str) else spec
        r = planning.plan(m, level, engine=e, **options)  # replayed on the mission model (or raises)
        assert r.status.value == status, (e, options, m.name, level, r.reason)
        assert r.lambda_ == value, (e, options, m.name, level)
        if r.plan is not None:
            assert validate(m, level, r.plan).ok
            assert r.stats.bound == r.stats.horizon and r.stats.bound_reason


@settings(max_examples=2, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 2))
def test_level1_task_level_smt_agrees_with_the_oracle(seed, n):
    _agree(random_mission(seed, n), 1, ("gtn-smt",))


test_level1_task_level_smt_agrees_with_the_oracle_many = slow_twin(
    test_level1_task_level_smt_agrees_with_the_oracle, max_examples=8
)


@settings(max_examples=1, deadline=None)
@given(st.integers(0, 10_000))
def test_level2_task_level_smt_agrees_with_the_oracle(seed):
    _agree(random_mission(seed, 1), 2, ("gtn-smt",))


test_level2_task_level_smt_agrees_with_the_oracle_many = slow_twin(
    test_level2_task_level_smt_agrees_with_the_oracle, max_examples=4
)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(300, 304))
def test_level1_task_level_smt_with_and_without_providers_agrees(seed):
    m = random_mission(seed, 2 + seed % 2)
    if m.report == "none":
        _agree(m, 1, ("gtn-smt", ("gtn-smt", {"providers": False})))
        return
    # the generic bound finds nothing that bounds surface/dive: only the survey's horizon proves
    _agree(m, 1, ("gtn-smt",))
    with pytest.raises(OptionError, match="no complete bound"):
        planning.plan(m, 1, engine="gtn-smt", providers=False)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(310, 314))
def test_level2_task_level_smt_agrees_on_two_areas(seed):
    # (without the providers the generic horizon makes this minutes per mission)
    _agree(random_mission(seed, 2), 2, ("gtn-smt",))


def test_task_level_maxsat_refuses_the_mission_gtn():
    """The mission GTN declares Λ's range, so the task-level maxsat says it does not apply."""
    from gravitas_smt.encode.task_maxsat import NotApplicable
    from gravitas_smt.gtn_plan import plan_gtn
    from gravitas_smt.mission.build import mission_gtn

    with pytest.raises(NotApplicable, match="Lambda has a declared range"):
        plan_gtn(mission_gtn(random_mission(320, 1), 1), engine="maxsat")


@settings(max_examples=3, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 2), st.sampled_from((1, 2)))
def test_the_survey_horizon_bounds_every_attempt(seed, n, level):
    m = random_mission(seed, min(n, 3 - level))
    d = decision_problem(m, level)
    prob = survey_pruning(d)(task_problem(mission_gtn(m, level), survey_horizon(d)[0]))
    assert prob.complete
    assert TaskSMT(prob).verify_bound() is True, prob.bound_reason


def test_a_survey_horizon_too_small_is_caught():
    # both areas affordable together: the longest attempt is 2 tasks per area, then 2
    m = Mission((0, 0), (100, 0), 5000, (Area("A", (10, 10), 30, 30, 500), Area("B", (60, 10), 30, 30, 500)))
    prob = decision_problem(m, 1)
    h, _ = survey_horizon(prob)
    assert h == 2 * 2 + 2
    tp = survey_pruning(prob)(task_problem(mission_gtn(m, 1), h))
    assert tp.horizon == h and TaskSMT(tp).verify_bound() is True
    assert TaskSMT(dataclasses.replace(tp, horizon=h - 1)).verify_bound() is False


def test_the_task_level_plan_has_the_survey_report_shape():
    own = planning.plan(TINY, 1, engine="smt")
    r = planning.plan(TINY, 1, engine="gtn-smt")
    assert r.status is Status.OPTIMAL and r.lambda_ == own.lambda_ == 381
    a, b = own.as_dict(), r.as_dict()
    assert set(a) == set(b) and a["plan"] == b["plan"] and a["trace"] == b["trace"]
    assert b["engine"] == "gtn-smt" and b["stats"]["horizon"] == 4


def test_the_task_level_engines_refuse_an_unknown_option():
    with pytest.raises(UnknownOptionError):
        planning.plan(TINY, 1, engine="gtn-smt", method="optimize")


@pytest.mark.parametrize("level", (1, 2))
def test_every_decision_names_its_transit_and_survey_tasks_in_the_mission_gtn(level):
    m = random_mission(11, 3, tight=False)
    g = mission_gtn(m, level)
    prob = decision_problem(m, level)
    assert prob.options
    for o in prob.options:
        go, sv = task_names(level, o)
        assert g.task(sv).subtasks == (go,) and g.task(sv).ordered
        assert not g.task(go).subtasks


def test_plan_gtn_applies_the_providers_it_is_given():
    # plan_gtn's extension point: a constraint reaches the search, a pruning the problem
    from gravitas_smt.gtn_plan import plan_gtn

    g = mission_gtn(TINY, 1)
    assert plan_gtn(g, engine="smt").lambda_ == 381
    seen = []

    def prune(tp):
        seen.append(tp.horizon)
        return tp

    def no_survey(enc):
        return [z3.Not(enc.fire[j]["survey_0"]) for j in range(enc.H)]

    # (without the greedy incumbent, which is a replayed plan whatever the constraints say, nor the
    # certificate, which proves the optimum of the model itself: providers reach the task-level loop only)
    r = plan_gtn(g, engine="smt", pruning=prune, constraints=no_survey, warm_start=False, certificate=False)
    assert seen and "survey_0" not in r.plan and r.lambda_ < 381  # replayed, as every plan


@settings(max_examples=3, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 3), st.integers(1, 2))
def test_the_survey_incumbent_is_a_plan_of_the_gtn_with_its_value(seed, n, level):
    from gravitas_smt.gtn_plan import replay_gtn
    from gravitas_smt.survey.task_level import survey_incumbent

    m = random_mission(seed, n)
    status, value, _ = oracle(m, level)
    g = mission_gtn(m, level)
    got = survey_incumbent(decision_problem(m, level), g)(None)
    if got is None:
        assert status == "infeasible"
        return
    rp = replay_gtn(g, got[0])
    assert rp.ok and rp.lambda_ == got[1] <= value  # a plan, valued as the GTN values it; never above the optimum


@pytest.mark.parametrize("level,n,seed", [(1, 2, 5), (1, 3, 11), (2, 1, 7)])
def test_the_task_level_loop_from_the_survey_incumbent_agrees_with_the_oracle(level, n, seed):
    from gravitas_smt.survey.task_level import plan_task_level

    m = random_mission(seed, n)
    status, value, _ = oracle(m, level)
    for inc in (True, False):
        r = plan_task_level(m, level, "smt", certificate=False, incumbent=inc)
        assert (r.status.value, r.lambda_) == (status, value), (inc, r.reason)
        assert ("from the front end's plan" in r.stats.search) == (inc and r.lambda_ is not None
                                                                 and "greedy" not in r.stats.search)


@pytest.mark.parametrize("level,n,seed", [(1, 3, 21), (1, 4, 22), (2, 2, 23)])
def test_the_survey_tree_carries_the_task_level_proof(level, n, seed):
    m = random_mission(seed, n)
    status, value, _ = oracle(m, level)
    r = planning.plan(m, level, engine="gtn-smt")
    assert (r.status.value, r.lambda_) == (status, value)
    if status == "optimal":
        from gravitas_smt.deadline import NEVER
        from gravitas_smt.survey.task_level import survey_stage

        stage = survey_stage(decision_problem(m, level), NEVER)
        assert stage.tree is not None and stage.tree.lower == stage.lambda_ == value  # closed, at the optimum
        assert "z3 loop (lia" in r.stats.search and "from the front end's plan" in r.stats.search
        assert "certificate" not in r.stats.search
        # the closed tree's clauses alone (no knapsack bound beside them) refute every better plan with the step
        # structure: the proof is that check's, not the search's
        assert "the step structure and the caller's constraints alone" in r.stats.search


@pytest.mark.parametrize("level,n,seed", [(1, 3, 21), (2, 2, 24), (2, 2, 25)])
def test_the_tree_clauses_bind_only_plans_above_its_lower(level, n, seed):
    # without an incumbent the loop starts below the tree's lower: its clauses (a closed tree: unsatisfiable
    # with the step structure) must leave every plan at or below it alone, or the loop would answer "no plan"
    from gravitas_smt.deadline import NEVER
    from gravitas_smt.gtn_plan import plan_gtn
    from gravitas_smt.survey.task_level import _both, survey_stage, tree_constraints

    m = random_mission(seed, n)
    status, value, _ = oracle(m, level)
    prob = decision_problem(m, level)
    stage = survey_stage(prob, NEVER)
    assert status == "optimal" and stage.tree is not None
    r = plan_gtn(mission_gtn(m, level), "smt", pruning=survey_pruning(prob), horizon=survey_horizon(prob)[0],
                 constraints=_both(survey_constraints(prob, pairs=False), tree_constraints(prob, stage.tree)),
                 window=False, warm_start=False, certificate=False, solver="lia")
    assert r.status is Status.OPTIMAL and r.lambda_ == value


def _weak_stage(monkeypatch, budget: int = 0) -> list:
    """The survey stage from a weak incumbent (a first label search of 20 labels, no local search) straight into the
    LP tree (a first tree of ``budget`` prefixes), so that its tree starts below the optimum and raises it; returns
    the list the LP tree's restricted searches are recorded in (moves kept, moves of the whole search)."""
    from gravitas_smt.survey import labels, local_search, task_level

    monkeypatch.setattr(labels, "FIRST_LABELS", 20)
    monkeypatch.setattr(local_search, "local_search", lambda *a, **k: None)
    monkeypatch.setitem(task_level.STAGE_FIRST_TREE, 1, budget)
    seen = []
    real = labels.better_only

    def recorded(search, *a, **k):
        got = real(search, *a, **k)
        seen.append((sum(map(len, got[0].moves.values())), sum(map(len, search.moves.values()))))
        return got

    monkeypatch.setattr(labels, "better_only", recorded)
    return seen


def _stage_agrees(seeds, n: int) -> int:
    """gtn-smt and its stage's closed tree against the oracle on generated Level 1 missions; returns how many
    stages had a better plan than their first incumbent to find (the tree raised its lower)."""
    from gravitas_smt.deadline import NEVER
    from gravitas_smt.mission.generate import generate_mission
    from gravitas_smt.survey.task_level import survey_stage

    raised = 0
    for seed in seeds:
        m = generate_mission(n, seed)
        status, value, _ = oracle(m, 1)
        r = planning.plan(m, 1, engine="gtn-smt")
        assert (r.status.value, r.lambda_) == (status, value), seed
        stage = survey_stage(decision_problem(m, 1), NEVER)
        assert stage.tree is not None and stage.tree.lower == stage.lambda_ == value, seed
        raised += bool(stage.tree.raised)
    return raised


def test_the_lp_tree_over_the_better_plans_only_agrees_with_the_oracle(monkeypatch):
    # the stage's LP tree over the moves and areas of the plans above its incumbent (probing, reduced-cost fixing):
    # its clauses, from a weak incumbent it raises, still carry the task-level proof to the optimum
    seen = _weak_stage(monkeypatch)
    assert _stage_agrees(range(860, 872), 7) >= 4
    assert sum(kept < moves for kept, moves in seen) >= 4  # the fixing dropped moves


@pytest.mark.slow
def test_the_lp_tree_over_the_better_plans_only_agrees_on_many_missions(monkeypatch):
    _weak_stage(monkeypatch)
    assert _stage_agrees(range(880, 920), 8) >= 10


def test_a_fixing_that_drops_better_plans_is_caught(monkeypatch):
    # the restricted tree's argument is that only plans at or below the incumbent lose their moves and areas: a
    # fixing and probing for a bound above the optimum (dropping the moves of better plans) makes the same check fail
    from gravitas_smt.survey import labels

    _weak_stage(monkeypatch)
    real = labels.better_only
    monkeypatch.setattr(labels, "better_only", lambda s, lp, inc, *a: real(s, lp, inc + 2000, *a))
    with pytest.raises(AssertionError):
        _stage_agrees(range(860, 872), 7)
