"""The planning front door: the registry, and validation that no engine can skip."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import EXAMPLES

from gravitas_smt import planning
from gravitas_smt.errors import InternalError, OptionError
from gravitas_smt.mission import RENDEZVOUS_STEP, load_mission, survey
from gravitas_smt.result import PlanResult, Status

CS = load_mission(EXAMPLES / "missions" / "case-study.json")


@pytest.fixture
def fake_engine():
    """Register a fake engine for one test; ``answer`` is what it will report."""
    box = {}

    def engine(mission, level, *, timeout=None, **options):
        return box["answer"]

    planning.engine_names()
    planning.ENGINES["fake"] = engine
    yield box
    del planning.ENGINES["fake"]


def test_registry_has_explicit():
    assert "explicit" in planning.engine_names()
    assert planning.ENGINES["explicit"] is planning.explicit_engine


def test_explicit_result_is_typed_and_validated():
    r = planning.plan(CS, 1)
    assert isinstance(r, PlanResult) and r.status is Status.OPTIMAL and r.engine == "explicit"
    assert r.plan[-1] == RENDEZVOUS_STEP and r.energy_used == 47783 and r.trace[0] == "go.0"
    assert r.as_dict()["plan"][0] == {"area": "LL"}


def test_a_plan_that_does_not_replay_is_an_internal_error(fake_engine):
    # UR straight after LL crosses the obstacle
    bad = (survey("LL"), survey("UR"), RENDEZVOUS_STEP)
    fake_engine["answer"] = PlanResult(Status.FEASIBLE, "fake", 1, bad, 1, trace=())
    with pytest.raises(InternalError, match="does not replay"):
        planning.plan(CS, 1, engine="fake")


def test_a_wrong_lambda_or_trace_is_an_internal_error(fake_engine):
    good = planning.plan(CS, 1)
    fake_engine["answer"] = replace(good, engine="fake", lambda_=good.lambda_ + 1)
    with pytest.raises(InternalError, match="lambda"):
        planning.plan(CS, 1, engine="fake")
    fake_engine["answer"] = replace(good, engine="fake", trace=good.trace[:2])
    with pytest.raises(InternalError, match="decodes"):
        planning.plan(CS, 1, engine="fake")
    fake_engine["answer"] = replace(good, engine="fake", energy_used=1)
    with pytest.raises(InternalError, match="energy"):
        planning.plan(CS, 1, engine="fake")
    fake_engine["answer"] = replace(good, engine="fake", trace=())  # the trace is then filled in
    assert planning.plan(CS, 1, engine="fake").trace == good.trace


def test_result_constructor_checks_consistency():
    with pytest.raises(ValueError):
        PlanResult(Status.OPTIMAL, "x", 1)
    with pytest.raises(ValueError):
        PlanResult(Status.INFEASIBLE, "x", 1, plan=())


def test_options_are_checked():
    with pytest.raises(OptionError, match="unknown engine"):
        planning.plan(CS, 1, engine="nope")
    with pytest.raises(OptionError, match="level"):
        planning.plan(CS, 3)
    with pytest.raises(OptionError, match="timeout"):
        planning.plan(CS, 1, timeout=0)


@pytest.mark.parametrize("engine", sorted(planning.ENGINES))
def test_an_option_the_engine_does_not_declare_is_an_option_error(engine):
    # regression: smt and maxsat took any keyword and answered optimal; explicit raised a bare TypeError
    tiny = load_mission(EXAMPLES / "missions" / "tiny.json")
    with pytest.raises(OptionError, match="no option 'max_sates'") as caught:
        planning.plan(tiny, 1, engine=engine, max_sates=10)
    assert isinstance(caught.value, ValueError) and caught.value.unknown == ("max_sates",)
    assert "timeout" in caught.value.accepted


def test_registry_is_the_literal_of_the_planning_module():
    from gravitas_smt.survey.labels import plan_labels
    from gravitas_smt.survey.maxsat import plan_maxsat
    from gravitas_smt.survey.smt import plan_smt
    from gravitas_smt.verify.heuristic_engine import heuristic_engine

    literal = {"explicit": planning.explicit_engine, "smt": plan_smt, "maxsat": plan_maxsat,
               "heuristic": heuristic_engine, "gtn-smt": planning.gtn_smt_engine, "labels": plan_labels}
    assert literal == planning.ENGINES


def test_state_limit_gives_unknown_honestly():
    r = planning.plan(CS, 2, max_states=50, dominance=False)
    assert r.status is Status.UNKNOWN and r.plan is None and "50" in r.reason


def test_state_limit_after_a_goal_state_gives_feasible_with_a_valid_plan():
    m = CS.replace(rendezvous="optional")  # the empty plan already reaches the goal
    r = planning.plan(m, 2, max_states=3000, dominance=False, branch_and_bound=False)  # breadth first
    assert r.status is Status.FEASIBLE and "state limit" in r.reason
    full = planning.plan(m, 2)
    assert full.status is Status.OPTIMAL and r.lambda_ <= full.lambda_


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_a_nan_limit_is_refused_and_an_infinite_one_is_none(engine):
    # audit 6 (R2): NaN answered unknown on every engine, and smt raised OverflowError on infinity
    with pytest.raises(OptionError, match="timeout"):
        planning.plan(CS, 1, engine=engine, timeout=float("nan"))
    assert planning.plan(CS, 1, engine=engine, timeout=float("inf")).status is Status.OPTIMAL
