"""Window dominance: the enumeration, its soundness against unpruned search and the oracle, and a liar caught."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import window_dominance as wd
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.encode.window_dominance import Step, forbidden_literals, task_dominance, window_dominance
from gravitas_smt.gtn import Conversion, Resource, make_gtn, make_task
from gravitas_smt.lang.ast import Assign, Block, Const, Name
from gravitas_smt.lang.build import ge
from gravitas_smt.lang.decl import VarDecl
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle

LINEAR = Conversion("linear", (1.0,))


def optimum(prob, window: bool) -> int | None:
    best, proven, _ = TaskSMT(prob, window=window).solve()
    assert proven
    return None if best is None else best[1]


def spend(c: int, last: int | None = None) -> Block:
    out = [Assign(Name("e"), "-=", Const(c)), Assign(Name("Lambda"), "-=", Const(c))]
    if last is not None:
        out.append(Assign(Name("last"), "=", Const(last)))
    return Block(tuple(out))


VARS = [VarDecl("e", (9,)), VarDecl("Lambda", (0,)), VarDecl("last", (0,), lo=0, hi=9)]


# ------------------------------------------------------------------ the enumeration
def test_the_dearer_order_is_forbidden_and_the_cheaper_kept():
    steps = [Step(0, 0, ge(Name("e"), Const(1)), spend(1, 1), "a"),
             Step(0, 0, ge(Name("e"), Const(1)), spend(1, 2), "b")]
    d = window_dominance(steps, VARS, {}, {}, Const(True), "Lambda", ["e"], sizes=(2,))
    assert d.sound
    # (a, b) and (b, a) end with different "last": neither replaces the other
    assert d.forbidden == ()
    steps[1] = Step(0, 0, ge(Name("e"), Const(1)), spend(1), "b")  # b writes no discrete cell
    d = window_dominance(steps, VARS, {}, {}, Const(True), "Lambda", ["e"], sizes=(2,))
    # both orders end equal: the lexicographically larger edge sequence goes
    assert [(f.steps, f.by) for f in d.forbidden] == [((1, 0), (0, 1))]


def test_the_cube_names_the_discrete_values_where_the_swap_pays():
    # a costs 3 unless last == 1, then 1: doing b (which sets last = 1) first is better
    a = Block((Assign(Name("e"), "-=", Name("ca")), Assign(Name("Lambda"), "-=", Name("ca")),
               Assign(Name("last"), "=", Const(2))))
    from gravitas_smt.lang.ast import Binary, Cond, Op
    ca = Cond(Binary(Op.EQ, Name("last"), Const(1)), Const(1), Const(3))
    from gravitas_smt.lang.ast import Local
    a = Block((Local("ca", ca), *a.stmts))
    steps = [Step(0, 0, Const(True), a, "a"),
             Step(0, 0, Const(True), spend(1, 1), "b"),
             Step(0, 0, Const(True), spend(1, 2), "c")]
    d = window_dominance(steps, VARS, {}, {}, Const(True), "Lambda", ["e"], sizes=(3,))
    hits = {(f.steps, f.cube) for f in d.forbidden}
    # (a, b, c) -> (b, a, c): same end, cheaper unless a already costs 1 (last == 1)
    ab = [cube for s, cube in hits if s == (0, 1, 2)]
    assert ab and all(dict(cube).get(("last", 0)) != 1 for cube in ab)
    assert d.stats["windows"] > 0


def test_no_pruning_when_a_guard_is_not_monotone_in_a_resource():
    from gravitas_smt.lang.build import lt

    steps = [Step(0, 0, lt(Name("e"), Const(5)), spend(1), "a"), Step(0, 0, Const(True), spend(2), "b")]
    d = window_dominance(steps, VARS, {}, {}, Const(True), "Lambda", ["e"])
    assert not d.sound and d.forbidden == () and "not monotone" in d.reason


def test_a_guard_that_faults_gives_no_summary():
    from gravitas_smt.lang.ast import Index

    steps = [Step(0, 0, ge(Index(Name("tbl"), Name("last")), Const(0)), spend(1, 2), "a")]
    an = wd._Analysis(steps, VARS, {"tbl": (1, 2, 3)}, {}, Const(True), "Lambda", ["e"])
    assert an.transfer(0, {("last", 0): 5}) == "?"  # tbl[5] is out of bounds
    assert an.transfer(0, {("last", 0): 1}).r_after[("e", 0)] == (1, -1)


def test_no_pruning_when_the_goal_is_not_monotone():
    from gravitas_smt.lang.build import lt

    steps = [Step(0, 0, Const(True), spend(1), "a")]
    d = window_dominance(steps, VARS, {}, {}, lt(Name("e"), Const(3)), "Lambda", ["e"])
    assert not d.sound and "goal" in d.reason


def test_a_window_budget_keeps_a_subset():
    prob = task_problem(family.pipeline(3, 0))
    full, part = task_dominance(prob), task_dominance(prob, max_windows=20)
    assert part.stats["windows"] == 20 and part.stats.get("stopped")
    assert set(part.forbidden) <= set(full.forbidden) and len(part.forbidden) < len(full.forbidden)


def test_grouping_keeps_every_cube():
    prob = task_problem(family.pipeline(3, 0))
    d = task_dominance(prob)
    back = set()
    for chain, fixed, cell, values in wd.grouped(d):
        for v in values if cell is not None else [None]:
            back.add((chain, tuple(sorted((*fixed, *([(cell, v)] if cell is not None else []))))))
    assert back == {(f.steps, f.cube) for f in d.forbidden}


def test_forbidden_literals_slide_over_the_horizon():
    f = wd.Forbidden((3, 4), ((("pos", 0), 2),), (4, 3))
    lits = list(forbidden_literals(wd.Dominance(True, "", (f,)), 4))
    assert lits == [([(j, 3), (j + 1, 4)], [(j, ("pos", 0), 2)]) for j in range(3)]


# ------------------------------------------------------------------ soundness
def prefix_gtn(budget: int):
    """a needs 2 and spends 2, b needs 10 and spends 1: only (b, a) fits a budget of 10."""
    tasks = [make_task("a", "done_a == 0", "done_a = 1;", consumes={"e": 2}, reward=5),
             make_task("b", "done_b == 0 && e >= 10", "done_b = 1;", consumes={"e": 1}, reward=5),
             make_task("main", subtasks=["a", "b"])]
    return make_gtn(tasks, "main", [VarDecl("done_a", (0,), lo=0, hi=1), VarDecl("done_b", (0,), lo=0, hi=1)],
                    resources=[Resource("e", budget, LINEAR)])


def test_a_dominance_that_ignores_feasibility_is_caught(monkeypatch):
    prob = task_problem(prefix_gtn(10))
    assert optimum(prob, True) == optimum(prob, False) == 7  # both, in the order (b, a)
    real = wd._Analysis.dominates

    def liar(self, a, w, start, strict_lex):  # forgets that a must be enabled wherever w is
        a.need = {}
        return real(self, a, w, start, strict_lex)

    monkeypatch.setattr(wd._Analysis, "dominates", liar)
    assert task_dominance(prob).forbidden  # the liar forbids (b, a) for (a, b) ...
    assert optimum(prob, True) != optimum(prob, False)  # ... and the agreement check sees it


def test_the_correct_analysis_keeps_the_only_feasible_order():
    prob = task_problem(prefix_gtn(10))
    d = task_dominance(prob)
    assert d.sound
    names = [[prob.automaton.edges[i].task for i in f.steps] for f in d.forbidden]
    assert ["b", "a"] not in names


@pytest.mark.parametrize(("n", "seed"), [(2, 0), pytest.param(3, 1, marks=pytest.mark.slow)])
def test_pruned_and_unpruned_agree_with_the_oracle_on_pipelines(n, seed):
    prob = task_problem(family.pipeline(n, seed))
    d = task_dominance(prob)
    assert d.sound and d.forbidden
    assert optimum(prob, True) == optimum(prob, False) == oracle(family.instance(n, seed))[0]


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pruned_search_agrees_with_the_oracle_on_four_segments(seed):
    prob = task_problem(family.pipeline(4, seed))
    assert optimum(prob, True) == oracle(family.instance(4, seed))[0]


# ------------------------------------------------------------------ random small GTNs
@st.composite
def tours(draw):
    """Visit points 1..m once each from a current point, travel costs from a table; one refill."""
    m = draw(st.integers(2, 3))
    cost = [[draw(st.integers(0, 4)) for _ in range(m + 1)] for _ in range(m + 1)]
    tcost = [[draw(st.integers(1, 4)) for _ in range(m + 1)] for _ in range(m + 1)]
    reward = [draw(st.integers(0, 9)) for _ in range(m + 1)]
    e0, t0 = draw(st.integers(2, 10)), draw(st.integers(3, 12))
    tasks = [make_task(f"visit({k})", f"seen[{k}] == 0", f"seen[{k}] = 1; at = {k};",
                       consumes={"e": f"ce[at][{k}]", "t": f"ct[at][{k}]"}, reward=reward[k])
             for k in range(1, m + 1)]
    if draw(st.booleans()):
        tasks.append(make_task("refill", "filled == 0", f"filled = 1; at = 0; e = {e0};", consumes={"t": 2}))
    tasks.append(make_task("main", subtasks=[t.name for t in tasks]))
    variables = [VarDecl("at", (0,), lo=0, hi=m), VarDecl("seen", (0,) * (m + 1), shape=(m + 1,), lo=0, hi=1),
                 VarDecl("filled", (0,), lo=0, hi=1)]
    return make_gtn(tasks, "main", variables, consts={"ce": tuple(map(tuple, cost)), "ct": tuple(map(tuple, tcost))},
                    resources=[Resource("e", e0, LINEAR), Resource("t", t0, Conversion.paper(1.0, 1.2))])


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tours())
def test_pruned_and_unpruned_agree_on_random_tours(g):
    prob = task_problem(g)
    assert task_dominance(prob).sound
    assert optimum(prob, True) == optimum(prob, False)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tours())
def test_pruned_and_unpruned_agree_on_many_random_tours(g):
    prob = task_problem(g)
    assert optimum(prob, True) == optimum(prob, False)


# ------------------------------------------------------------------ the option
def test_plan_gtn_takes_window_as_a_checked_option():
    from gravitas_smt.errors import UnknownOptionError
    from gravitas_smt.gtn_plan import plan_gtn

    g = family.pipeline(2, 0)
    with pytest.raises(UnknownOptionError):
        plan_gtn(g, "smt", windw=False)
    # the task-level loop's option: the certificate (tried first) would answer without it
    on, off = plan_gtn(g, "smt", certificate=False), plan_gtn(g, "smt", window=False, certificate=False)
    assert on.lambda_ == off.lambda_ == oracle(family.instance(2, 0))[0]
    assert "window-dominance exclusions" in on.stats.search
    assert "window" not in off.stats.search


def test_an_expired_deadline_stops_the_enumeration_and_keeps_the_optimum():
    """Time up before the first window: nothing is forbidden, the stop is said, and the plan stands."""
    from examples.gtn.pipeline import pipeline
    from gravitas_smt.deadline import Deadline
    from gravitas_smt.encode.task_level import task_problem
    from gravitas_smt.encode.window_dominance import task_dominance

    prob = task_problem(pipeline(2, 0))
    full = task_dominance(prob)
    cut = task_dominance(prob, deadline=Deadline(0.0))
    assert full.sound and full.forbidden and cut.sound
    assert cut.forbidden == () and cut.stats["stopped"]
