"""The paper's report example end to end (examples/goals/report.csp)."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

from gravitas_smt.csp import load_model
from gravitas_smt.goals.manager import consistent, minimal_conflicts, select_goals

REPORT = EXAMPLES / "goals" / "report.csp"
CONFLICT = ["goalCompleteSurvey", "hvContact == 0"]


@pytest.fixture(scope="module")
def model():
    return load_model(REPORT)


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_successful_survey_is_unreachable_without_avoiding_contact(model, engine):
    c = consistent(model, ["successfulSurvey"], process="auvReport", engine=engine)
    assert not c.achievable and c.qualifier == "proven"


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_the_minimal_conflict_is_report_and_no_contact(model, engine):
    r = minimal_conflicts(model, ["successfulSurvey", *CONFLICT, "surfaced == 0"], method="both",
                          engine=engine, process="auvReport", enumerate=True)
    assert not r.achievable
    # successfulSurvey alone is a conflict too (it is the conjunction), so there are two MUSes
    assert {frozenset(m) for m in r.enumerations["minimise"].muses} == {
        frozenset({"successfulSurvey"}), frozenset(CONFLICT)}
    r = minimal_conflicts(model, CONFLICT, method="both", engine=engine, process="auvReport", enumerate=True)
    assert r.conflicts == {"core": frozenset(CONFLICT), "minimise": frozenset(CONFLICT)}
    assert r.agree and r.qualifier == "proven"
    # Algorithm 1 and the core method each: the background, the whole set, then two halves / two deletions
    assert r.calls == {"core": 4, "minimise": 4}
    for e in r.enumerations.values():
        assert e.muses == (frozenset(CONFLICT),)
        assert set(e.msses) == {frozenset({CONFLICT[0]}), frozenset({CONFLICT[1]})}
        assert set(e.mcses) == {frozenset({CONFLICT[0]}), frozenset({CONFLICT[1]})}


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_avoiding_contact_makes_it_reachable_and_moves_away_before_surfacing(model, engine):
    c = consistent(model, ["successfulSurvey"], process="auvReportAvoiding", engine=engine)
    assert c.achievable
    w = c.witness
    assert "moveAway" in w and "surface" in w and w.index("moveAway") < w.index("surface")
    r = minimal_conflicts(model, CONFLICT, process="auvReportAvoiding", engine=engine)
    assert r.achievable and r.conflicts == {"core": None, "minimise": None}


def test_selection_with_rewards_and_a_critical_goal(model):
    # without avoiding contact, reporting (critical) forces dropping "no contact"
    s = select_goals(model, CONFLICT, process="auvReport", rewards={"hvContact == 0": 10, "goalCompleteSurvey": 3},
                     critical=["goalCompleteSurvey"])
    assert s.chosen == ("goalCompleteSurvey",) and s.dropped == ("hvContact == 0",) and s.value == 3
    assert s.plan[-1] in ("satCom", "dive", "terminate") and "surface" in s.plan
    s = select_goals(model, CONFLICT, process="auvReportAvoiding", rewards={"hvContact == 0": 10,
                     "goalCompleteSurvey": 3}, critical=["goalCompleteSurvey"], engine="smt")
    assert s.chosen == tuple(CONFLICT) and s.value == 13 and s.status.value == "optimal"
    assert s.plan.index("moveAway") < s.plan.index("surface")


def test_the_model_s_own_assertions_agree_with_the_goals_manager(model):
    from gravitas_smt.api import check
    from gravitas_smt.result import Verdict

    first, second = (check(model, a) for a in model.assertions)
    assert first.verdict is Verdict.NOT_VALID and second.verdict is Verdict.VALID
    c = consistent(model, ["successfulSurvey"], process="auvReportAvoiding")
    assert c.witness == second.witness == ("moveAway", "surface", "satCom")
