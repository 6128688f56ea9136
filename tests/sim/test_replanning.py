"""The re-planning policy: the model of the current state, keeping or replacing the plan, the obligations' conflict."""

from __future__ import annotations

from conftest import EXAMPLES

from gravitas_smt.mission import RENDEZVOUS_STEP, load_mission, survey, validate
from gravitas_smt.sim.replanning import choose, mission_now, obligation_conflict

CS = load_mission(EXAMPLES / "missions" / "case-study.json")


def test_mission_now_starts_here_with_what_is_left():
    areas = {a.name: a for a in CS.areas}
    pending = [a.name for a in CS.areas[1:]]
    m, committed = mission_now(CS, areas, pending, [CS.areas[0].name], (1000.4, 2000.6), 12345.9, 130, None)
    assert committed is None and m.start == (1000, 2001) and m.energy == 12345
    assert m.consumption_scale_percent == 130 and [a.name for a in m.areas] == pending


def test_the_current_plan_is_kept_unless_the_planner_finds_better():
    best = choose(CS, 1, "explicit", None, None, False)
    assert best.outcome == "enacted the new plan" and best.chosen == best.result.plan
    # the optimum itself, as the current plan: kept (the planner finds nothing strictly better)
    kept = choose(CS, 1, "explicit", None, best.chosen, False)
    assert kept.outcome == "kept the current plan" and kept.chosen == best.chosen
    # a worse plan that still validates is replaced
    worse = (survey(CS.areas[0].name), RENDEZVOUS_STEP)
    assert validate(CS, 1, worse).ok and validate(CS, 1, worse).lambda_ < best.lambda_
    replaced = choose(CS, 1, "explicit", None, worse, False)
    assert replaced.outcome == "enacted the new plan" and replaced.lambda_ == best.lambda_
    # a plan known to be invalid is not kept even when the planner finds nothing better
    again = choose(CS, 1, "explicit", None, best.chosen, True)
    assert again.outcome == "enacted the new plan"


def test_no_plan_at_all_gives_no_choice():
    starved = CS.replace(energy=1)
    c = choose(starved, 1, "explicit", None, None, False)
    assert c.chosen is None and c.outcome is None and c.result.plan is None


def test_obligation_conflict_names_the_obligations_that_cannot_be_met_together():
    starved = CS.replace(energy=1)
    conflict, qualifier = obligation_conflict(starved, ["rendezvous"], 1)
    assert conflict == ["rendezvous"] and qualifier == "proven"


def test_obligation_conflict_stopped_by_an_open_budget_is_no_answer_not_no_conflict():
    import time

    from gravitas_smt import budget

    starved = CS.replace(energy=1)
    with budget.limited(1e-6):
        time.sleep(0.01)
        conflict, qualifier = obligation_conflict(starved, ["rendezvous"], 1)
    assert conflict is None and qualifier.startswith("the Goals Manager could not answer: ")
