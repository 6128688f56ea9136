"""The ``gravitas`` engine inside the unified-planning framework: kind, answers, plans, goal conflicts."""

from __future__ import annotations

import pytest
import unified_planning.model.metrics as metrics
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.exceptions import UPNoSuitableEngineAvailableException, UPUsageError
from unified_planning.shortcuts import (
    GE,
    BoolType,
    Fluent,
    InstantaneousAction,
    IntType,
    Minus,
    Not,
    Object,
    OneshotPlanner,
    PlanValidator,
    Plus,
    Problem,
    RealType,
    UserType,
    get_environment,
)
from unified_planning.test.examples import get_example_problems

from gravitas_smt.up import register
from gravitas_smt.up.engine import GravitasEngine

get_environment().credits_stream = None
register()

STATES = 200_000
HORIZON = 40


def validate(problem, plan):
    with PlanValidator(problem_kind=problem.kind, plan_kind=plan.kind) as v:
        return v.validate(problem, plan)


def rover(energy: int = 10, bounded: bool = True, cost: bool = True) -> Problem:
    """A rover on a line a - b - c: moving costs energy (a bounded fluent), looking at c is the goal."""
    Loc = UserType("Loc")
    at = Fluent("at", BoolType(), l=Loc)
    seen = Fluent("seen", BoolType(), l=Loc)
    road = Fluent("road", BoolType(), a=Loc, b=Loc)
    dist = Fluent("dist", IntType(), a=Loc, b=Loc)
    battery = Fluent("battery", IntType(0, 10) if bounded else IntType())
    move = InstantaneousAction("move", a=Loc, b=Loc)
    a, b = move.parameters
    move.add_precondition(at(a))
    move.add_precondition(road(a, b))
    move.add_effect(at(a), False)
    move.add_effect(at(b), True)
    move.add_decrease_effect(battery, dist(a, b))
    look = InstantaneousAction("look", l=Loc)
    (x,) = look.parameters
    look.add_precondition(at(x))
    look.add_effect(seen(x), True)
    charge = InstantaneousAction("charge")
    charge.add_increase_effect(battery, 4)
    p = Problem("rover")
    locs = [Object(n, Loc) for n in "abc"]
    p.add_objects(locs)
    for f, d in ((at, False), (seen, False), (road, False), (dist, 0)):
        p.add_fluent(f, default_initial_value=d)
    p.add_fluent(battery, default_initial_value=energy)
    for act in (move, look, charge):
        p.add_action(act)
    la, lb, lc = locs
    for u, v, d in ((la, lb, 3), (lb, lc, 4)):
        p.set_initial_value(road(u, v), True)
        p.set_initial_value(road(v, u), True)
        p.set_initial_value(dist(u, v), d)
        p.set_initial_value(dist(v, u), d)
    p.set_initial_value(at(la), True)
    p.add_goal(seen(lc))
    if cost:
        p.add_quality_metric(metrics.MinimizeActionCosts({move: dist(a, b), look: 1, charge: 5}))
    return p


def test_oneshot_planner_by_name_solves_a_framework_problem():
    p = rover(energy=5)
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(p)
    assert r.status is Status.SOLVED_OPTIMALLY
    # 3 + 4 = 7 energy > 5: one charge (cost 5) is needed; 3 + 4 + 1 + 5 = 13
    assert [a.action.name for a in r.plan.actions].count("charge") == 1
    assert r.metrics["value"] == "13"
    v = validate(p, r.plan)
    assert v.status.name == "VALID"
    assert v.metric_evaluations[p.quality_metrics[0]] == 13
    assert str(r.plan.actions[-1]) == "look(c)"


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_bounds_make_an_action_inapplicable(engine):
    # battery 10 is the bound: a charge from 10 would exceed it, so the first move must come first
    p = rover(energy=10, cost=False)
    p.add_goal(p.fluent("at")(p.object("a")))  # and back: 3 + 4 + 4 + 3 = 14 > 10, one charge inside
    with OneshotPlanner(name="gravitas", params={"engine": engine}) as planner:
        r = planner.solve(p)
    assert r.status is Status.SOLVED_SATISFICING
    names = [a.action.name for a in r.plan.actions]
    assert "charge" in names and names[0] != "charge"
    assert validate(p, r.plan).status.name == "VALID"


def test_a_plan_that_leaves_the_bounds_is_no_plan():
    p = rover(energy=2, cost=False)
    p.clear_actions()
    # without charging the rover cannot leave a: no plan, and the search proves it
    for act in rover().actions:
        if act.name != "charge":
            p.add_action(act)
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(p)
    assert r.status is Status.UNSOLVABLE_PROVEN and r.plan is None


def test_effects_read_the_state_before_the_action():
    p = Problem("swap")
    x, y = Fluent("x", IntType(0, 5)), Fluent("y", IntType(0, 5))
    p.add_fluent(x, default_initial_value=1)
    p.add_fluent(y, default_initial_value=2)
    swap = InstantaneousAction("swap")
    swap.add_effect(x, y)
    swap.add_effect(y, x)
    p.add_action(swap)
    p.add_goal(GE(x, 2))
    p.add_goal(GE(2, y))
    p.add_goal(Not(GE(y, 2)))
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(p)
    assert [str(a) for a in r.plan.actions] == ["swap"]
    assert validate(p, r.plan).status.name == "VALID"


def test_real_fluents_are_outside_the_kind():
    p = Problem("real")
    z = Fluent("z", RealType())
    p.add_fluent(z, default_initial_value=0.5)
    inc = InstantaneousAction("inc")
    inc.add_effect(z, Plus(z, 1))
    p.add_action(inc)
    p.add_goal(GE(z, 2))
    assert not GravitasEngine.supports(p.kind)
    # asked by name the framework only warns; the engine then answers UNSUPPORTED_PROBLEM, never a plan
    with pytest.warns(UserWarning, match="cannot establish"), OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(p)
    assert r.status is Status.UNSUPPORTED_PROBLEM and r.plan is None
    with OneshotPlanner(name="gravitas") as planner:
        planner.error_on_failed_checks = True
        with pytest.raises(UPUsageError):
            planner.solve(p)
    kind = p.kind
    env = get_environment()
    saved = env.factory.preference_list
    env.factory.preference_list = ["gravitas"]
    try:
        with pytest.raises(UPNoSuitableEngineAvailableException):
            OneshotPlanner(problem_kind=kind)
    finally:
        env.factory.preference_list = saved


def test_the_framework_picks_it_by_kind():
    env = get_environment()
    saved = env.factory.preference_list
    env.factory.preference_list = ["gravitas"]
    try:
        p = rover(energy=5)
        with OneshotPlanner(problem_kind=p.kind) as planner:
            assert planner.name == "gravitas"
    finally:
        env.factory.preference_list = saved


#: (see test_framework_examples)
SLOW_EXAMPLES = {"robot_locations_connected_without_battery", "travel_with_consumptions", "counter_to_50",
                 "robot_loader_adv"}


def _supported_examples():
    return [(n, e) for n, e in get_example_problems().items() if GravitasEngine.supports(e.problem.kind)]


def test_many_framework_examples_are_in_the_kind():
    assert len(_supported_examples()) >= 25


@pytest.mark.parametrize(
    "name,example",
    [  # the hierarchical blocks worlds take about 2 s each, and the four dearest others (each has a cheaper
        # sibling of its kind here: robot_loader, travel, basic_numeric, a locations_connected): the slow tier runs them
        pytest.param(n, e, marks=[pytest.mark.slow] if n.startswith("hierarchical_blocks_world") or n in SLOW_EXAMPLES
                     else [], id=n)
        for n, e in _supported_examples()
    ],
)
def test_framework_examples(name, example):
    """Each engine's plan validates in the framework; an optimum is never worse than the shipped plan."""
    p = example.problem
    answers = {}
    for engine in ("explicit", "smt"):
        params = {"engine": engine, "max_states": STATES} if engine == "explicit" else {"engine": engine,
                                                                                         "max_horizon": HORIZON}
        with OneshotPlanner(name="gravitas", params=params) as planner:
            r = planner.solve(p)
        answers[engine] = r
        if r.plan is None:
            assert r.status in (Status.UNSOLVABLE_INCOMPLETELY, Status.TIMEOUT, Status.UNSOLVABLE_PROVEN), engine
            continue
        mine = validate(p, r.plan)
        assert mine.status.name == "VALID", (engine, str(r.plan))
        if p.quality_metrics and r.status is Status.SOLVED_OPTIMALLY:
            m = p.quality_metrics[0]
            if example.optimum is not None:
                assert mine.metric_evaluations[m] == example.optimum, engine
            for theirs in map(lambda plan: validate(p, plan), example.valid_plans):
                a, b = mine.metric_evaluations[m], theirs.metric_evaluations[m]
                better = m.is_maximize_expression_on_final_state() or m.is_oversubscription()
                assert (a >= b) if better else (a <= b), engine
    ex, smt = answers["explicit"], answers["smt"]
    if not example.solvable:
        assert ex.status is Status.UNSOLVABLE_PROVEN and smt.plan is None
        return
    assert ex.plan is not None, "every supported example is solvable within the explicit limits"
    if ex.status is Status.SOLVED_OPTIMALLY and smt.status is Status.SOLVED_OPTIMALLY:
        assert ex.metrics["value"] == smt.metrics["value"]
    if not p.quality_metrics and smt.plan is not None:
        assert len(smt.plan.actions) == len(ex.plan.actions)  # both shortest: BFS and deepening


def survey(energy: int) -> Problem:
    """Three areas with rewards as oversubscription goals; the rover must end at the base."""
    Place = UserType("Place")
    at = Fluent("at", BoolType(), p=Place)
    done = Fluent("done", BoolType(), p=Place)
    battery = Fluent("battery", IntType(0, 20))
    p = Problem("survey")
    base, *areas = (Object(n, Place) for n in ("base", "a1", "a2", "a3"))
    p.add_objects([base, *areas])
    p.add_fluent(at, default_initial_value=False)
    p.add_fluent(done, default_initial_value=False)
    p.add_fluent(battery, default_initial_value=energy)
    go = InstantaneousAction("go", src=Place, dst=Place)
    s, d = go.parameters
    go.add_precondition(at(s))
    go.add_precondition(Not(at(d)))
    go.add_precondition(GE(battery, 3))
    go.add_effect(at(s), False)
    go.add_effect(at(d), True)
    go.add_effect(battery, Minus(battery, 3))
    look = InstantaneousAction("survey", x=Place)
    (x,) = look.parameters
    look.add_precondition(at(x))
    look.add_effect(done(x), True)
    p.add_action(go)
    p.add_action(look)
    p.set_initial_value(at(base), True)
    p.add_goal(at(base))
    p.add_quality_metric(metrics.Oversubscription({done(a): g for a, g in zip(areas, (3, 5, 7), strict=True)}))
    return p


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_oversubscription_optimum(engine):
    # 9 energy: three moves, so two areas and back: the best pair is a2 + a3 (12)
    p = survey(9)
    with OneshotPlanner(name="gravitas", params={"engine": engine}) as planner:
        r = planner.solve(p)
    assert r.status is Status.SOLVED_OPTIMALLY
    v = validate(p, r.plan)
    assert v.status.name == "VALID" and v.metric_evaluations[p.quality_metrics[0]] == 12
    assert {"survey(a2)", "survey(a3)"} <= {str(a) for a in r.plan.actions}


def test_goal_conflicts():
    # with 6 energy (two moves) any two areas conflict with the way back, and the three areas together;
    # with 9 only all four goals together
    names = lambda sets: sorted(sorted(str(g) for g in s) for s in sets)  # noqa: E731
    c = GravitasEngine().goal_conflicts(survey(6))
    assert not c.achievable and c.qualifier == "proven"
    assert names(c.conflicts) == [["at(base)", "done(a1)", "done(a2)"], ["at(base)", "done(a1)", "done(a3)"],
                                  ["at(base)", "done(a2)", "done(a3)"], ["done(a1)", "done(a2)", "done(a3)"]]
    assert len(c.maximal) == 3 + 3  # one area and back, or two areas without the way back
    by_smt = GravitasEngine(engine="smt").goal_conflicts(survey(6), method="both")
    assert names(by_smt.conflicts) == names(c.conflicts) and by_smt.qualifier == "proven"
    wide = GravitasEngine().goal_conflicts(survey(9), method="both")
    assert names(wide.conflicts) == [["at(base)", "done(a1)", "done(a2)", "done(a3)"]]
    free = GravitasEngine().goal_conflicts(survey(12))
    assert free.achievable and names(free.conflicts) == []


def test_goal_conflicts_stopped_by_an_open_budget_are_an_error_not_a_key_error():
    import time

    from gravitas_smt import budget
    from gravitas_smt.errors import SolverError

    with budget.limited(1e-6), pytest.raises(SolverError, match="goal conflicts were not decided"):
        time.sleep(0.01)
        GravitasEngine().goal_conflicts(survey(6))


def test_unknown_parameter_is_refused():
    from gravitas_smt.errors import OptionError

    with pytest.raises(OptionError):
        GravitasEngine(engine="maxsat")
    with pytest.raises(OptionError):
        GravitasEngine(depth=3)


def test_a_pddl_problem_the_grounder_refuses_is_unsupported_not_an_exception():
    """Audit 2: a PDDL problem read as is (real fluents, undefined numeric values) raised the grounder's
    ``UPUsageError`` out of ``planner.solve``; ``gravitas plan`` answers it only after integer retyping."""
    from pathlib import Path

    from unified_planning.io import PDDLReader

    pddl = Path(__file__).parent / "pddl"
    problem = PDDLReader().parse_problem(str(pddl / "rover-domain.pddl"), str(pddl / "rover-cost.pddl"))
    with pytest.warns(UserWarning, match="cannot establish"), OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(problem)
    assert r.status is Status.UNSUPPORTED_PROBLEM and r.plan is None
    assert any("REAL_FLUENTS" in m.message or "grounder" in m.message for m in r.log_messages)
