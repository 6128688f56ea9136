"""The plan-length bound up and down the hierarchy (ordered groups under an unordered root, repetitions, a
compound's own guard) and with resources given back: each argument tight on a small GTN, checked against every
attempt (exhaustive) and by the solver (a horizon one too small refuted); on random GTNs never exceeded."""

from __future__ import annotations

import importlib.util
import random
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode.task_bound import task_bound
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.gtn import Resource, make_gtn, make_task
from gravitas_smt.gtn.load import gtn_from_dict
from gravitas_smt.gtn.semantics import executions, resolve
from gravitas_smt.lang.ast import TRUE
from gravitas_smt.lang.decl import VarDecl
from tests._twins import slow_twin
from tests.gtn.test_roundtrip import gtns

_PATH = Path(__file__).resolve().parents[2] / "experiments" / "task_bound_census.py"
_spec = importlib.util.spec_from_file_location("task_bound_census", _PATH)
census = sys.modules["task_bound_census"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(census)


def _flag(name: str, var: str, effect: str = "") -> object:
    return make_task(name, f"{var} == 0", f"{var} = 1; {effect}")


def _vars(*names: str, extra=()) -> list[VarDecl]:
    return [VarDecl(n, (0,), lo=0, hi=1) for n in names] + [VarDecl("Lambda", (0,)), *extra]


def _most(g) -> tuple[dict[str, int], int]:
    """The most executions of each task, and of steps, over every attempt of the root (exhaustive, to one event
    past the bound's sum: a shortest attempt that exceeds it is among them)."""
    b = task_bound(resolve(g))
    assert census.exceeded(g, b, cap=40) == []  # sound: no attempt beyond any claimed bound
    tasks = resolve(g).tasks
    step = {t.label: t.guard != TRUE or bool(t.effect.stmts) for t in tasks.values()}
    traces = executions(g, sum(b.executions.values()) + 1, complete=False)
    most = {n: max(tr.count(tasks[n].label) for tr in traces) for n in b.executions}
    return most, max(sum(step[e] for e in tr) for tr in traces)


def _tight(g, want: dict[str, int], phrase: str) -> None:
    """``want`` is the bound of those tasks and what every attempt reaches; the horizon is the longest attempt's
    steps, and one step less is refuted by the unrolling (TaskSMT.verify_bound)."""
    b = task_bound(resolve(g))
    assert b.horizon is not None, b.reason
    assert {t: b.executions[t] for t in want} == want, b.reason
    assert phrase in b.reason, b.reason  # the argument, in words
    most, steps = _most(g)
    assert {t: most[t] for t in want} == want  # reached: the bound is the true most
    prob = task_problem(g)
    assert prob.complete and TaskSMT(prob).verify_bound() is True
    if b.horizon == steps:  # tight: a horizon one too small is caught
        assert TaskSMT(replace(prob, horizon=b.horizon - 1), counts=False).verify_bound() is False


def test_an_ordered_group_under_an_unordered_root_is_bounded_by_its_first_sub_task():
    # the fourth audit's R5: grp = t0; t1 (ordered), t0 once-only, t1 unbounded on its own, the root unordered
    t1 = make_task("t1", effect="Lambda += 1;")
    g = make_gtn([_flag("t0", "d0"), t1, make_task("grp", subtasks=["t0", "t1"], ordered=True),
                  make_task("main", subtasks=["grp"])], "main", _vars("d0"))
    _tight(g, {"grp": 1, "t0": 1, "t1": 1}, "grp <= 1 (each run begins with a run of its first sub-task t0")
    assert task_bound(resolve(g)).horizon == 2


def test_a_repetition_is_bounded_by_its_body_over_its_count_and_bounds_its_other_sub_tasks():
    # grp = a; a; b with a a counter (c < 4, c += 1): ⌈4 / 2⌉ runs begin, each complete one executes grp once
    a = make_task("a", "c < 4", "c += 1;")
    b = make_task("b", effect="Lambda += 1;")
    grp = make_task("grp", subtasks=["a", "a", "b"], ordered=True, effect="Lambda += 2;")
    g = make_gtn([a, b, grp, make_task("main", subtasks=["grp"])], "main",
                 [VarDecl("c", (0,), lo=0, hi=9), VarDecl("Lambda", (0,))])
    _tight(g, {"a": 4, "grp": 2, "b": 2}, "a complete run, which starts at most 4 times")
    assert "hierarchy: sub-task of ordered grp" in task_bound(resolve(g)).reason  # b, bounded by its parent


def test_an_ordered_task_executes_at_most_as_often_as_a_later_sub_task():
    # grp = b; a with a once-only and b free: grp executes at most once (each execution completes a run of a),
    # so at most two runs begin (the second stops after b) and b executes twice
    b = make_task("b", effect="Lambda += 1;")
    grp = make_task("grp", subtasks=["b", "a"], ordered=True, effect="Lambda += 5;")
    g = make_gtn([_flag("a", "d"), b, grp, make_task("main", subtasks=["grp"])], "main", _vars("d"))
    _tight(g, {"grp": 1, "a": 1, "b": 2}, "each execution completes 1 run of its sub-task a, which executes at most")


@pytest.mark.parametrize(("guard", "effect", "init", "want", "phrase"), [
    ("f == 0", "f = 1;", 0, 1, "f == 0 needed by its own transition"),
    ("n < 2", "n += 1;", 0, 2, "counter: n < 2 needed"),
])
def test_a_compound_tasks_own_guard_bounds_its_executions(guard, effect, init, want, phrase):
    # u (unordered, under the unordered root) runs x any number of times, its own transition needs the flag or
    # the counter: u's executions are bounded though its starts are not by anything structural
    x = make_task("x", "g < 3", "g += 1; Lambda += 1;")
    u = make_task("u", guard, effect + " Lambda += 2;", subtasks=["x"])
    g = make_gtn([x, u, make_task("main", subtasks=["u"])], "main",
                 [VarDecl(v, (init,), lo=0, hi=9) for v in ("f", "n", "g")] + [VarDecl("Lambda", (0,))])
    _tight(g, {"u": want, "x": 3}, phrase)


def test_a_resource_given_back_by_a_bounded_task_still_bounds_its_spenders():
    # job spends 3 of energy (4 at the start), a once-only recharge gives 3 back: (4 + 3) // 3 jobs
    job = make_task("job", consumes={"energy": 3}, reward=4)
    back = make_task("recharge", "charged == 0", "charged = 1;", produces={"energy": 3})
    g = make_gtn([job, back, make_task("main", subtasks=["job", "recharge"])], "main", _vars("charged"),
                 resources=[Resource("energy", 4)])
    _tight(g, {"job": 2, "recharge": 1}, "job <= 2 (spends at least 3 of energy (starts at 4, given back at most 3 "
           "in all by recharge))")


def test_a_task_that_spends_net_after_giving_back_is_bounded_by_its_net_spend():
    # t needs 3, spends 3 and gives 1 back: 5 -> 3 -> 1, twice (5 // 2)
    t = make_task("t", consumes={"energy": 3}, produces={"energy": 1}, reward=1)
    g = make_gtn([t, make_task("main", subtasks=["t"])], "main", resources=[Resource("energy", 5)])
    _tight(g, {"t": 2}, "spends at least 2 net of energy")


def _engines_agree(g) -> None:
    from gravitas_smt.gtn_plan import plan_gtn

    ex, smt = plan_gtn(g, engine="explicit"), plan_gtn(g, engine="smt")
    assert (ex.status.value, ex.lambda_) == (smt.status.value, smt.lambda_) == ("optimal", ex.lambda_), (ex, smt)


def test_two_spends_under_one_guard_count_with_their_slack():
    # energy >= 3 (twice, the same conjunct), energy -= 3 twice: from 5 it runs once (to -1). Summing the spends
    # against 0 said "t <= 0" and smt answered "optimal, Λ 0" where explicit finds 2; the guard covers 3 of the 6,
    # so the spends in all are at most 5 + 3: (5 + 3) // 6 = 1
    t = make_task("t", "energy >= 3", "energy -= 3;", consumes={"energy": 3}, reward=5)
    g = make_gtn([t, make_task("main", subtasks=["t"])], "main", resources=[Resource("energy", 5)])
    _tight(g, {"t": 1}, "t <= 1 (spends at least 6 of energy (starts at 5, spent down to -3 at most, never restored))")
    _engines_agree(g)


def test_the_guarded_floor_is_the_least_over_the_spenders():
    # t spends 3 twice under energy >= 3 (floor -3), u spends 1 under energy >= 1 (floor 0): the floor is -3 for
    # both, whichever task comes first; from 5: u, u, t (5 -> 3 -> -3), and t at most once
    t = make_task("t", "energy >= 3", "energy -= 3;", consumes={"energy": 3}, reward=5)
    u = make_task("u", consumes={"energy": 1}, reward=1)
    for order in ([t, u], [u, t]):
        g = make_gtn([*order, make_task("main", subtasks=["t", "u"])], "main", resources=[Resource("energy", 5)])
        _tight(g, {"t": 1}, "spent down to -3 at most")


def test_a_declared_lower_bound_floors_unguarded_spends():
    # fuel in 0..9 from 9, t needs fuel > 3 (not read as a spend's guard) and spends 2 twice: 9 -> 5 -> 1, twice,
    # and every write is range-checked, so the spends in all are at most 9 - 0
    t = make_task("t", "fuel > 3", "fuel -= 2; fuel -= 2; Lambda += 1;")
    g = make_gtn([t, make_task("main", subtasks=["t"])], "main",
                 [VarDecl("fuel", (9,), lo=0, hi=9), VarDecl("Lambda", (0,))])
    _tight(g, {"t": 2}, "t <= 2 (spends at least 4 of fuel (starts at 9, never restored))")
    _engines_agree(g)
    # t's guard fuel > 3 is fuel >= 4 (strict, integers): the guarded floor 0 beats the declared -4, 9 // 4 = 2;
    # unguarded, the declared floor alone: 9 -> 5 -> 1 -> -3, (9 + 4) // 4 = 3
    below = make_gtn([t, make_task("main", subtasks=["t"])], "main",
                     [VarDecl("fuel", (9,), lo=-4, hi=9), VarDecl("Lambda", (0,))])
    _tight(below, {"t": 2}, "t <= 2 (spends at least 4 of fuel (starts at 9, never restored))")
    free = make_task("t", effect="fuel -= 2; fuel -= 2; Lambda += 1;")
    below = make_gtn([free, make_task("main", subtasks=["t"])], "main",
                     [VarDecl("fuel", (9,), lo=-4, hi=9), VarDecl("Lambda", (0,))])
    b = task_bound(resolve(below))  # a fourth run faults (-5), so the attempts cannot be enumerated
    assert b.executions["t"] == 3 and "spent down to -4 at most" in b.reason, b.reason


@pytest.mark.parametrize("guard", ["energy > 2", "2 < energy", "energy > L - 1", "L - 1 < energy"])
@pytest.mark.parametrize(("r0", "want"), [(8, 1), (9, 2)])
def test_a_strict_guard_is_the_guard_one_higher(guard, r0, want):
    # energy > 2 is energy >= 3 on integers; 3 spent twice: floor 3 - 6 = -3. From 8: 8 -> 2, once ((8 + 3) // 6;
    # read as energy >= 2, (8 + 4) // 6 = 2 would be loose); from 9: 9 -> 3 -> -3, twice ((9 + 3) // 6; read as
    # energy >= 4, (9 + 2) // 6 = 1 would be wrong). Without the strict guard there is no floor and no bound.
    t = make_task("t", guard, "energy -= 3; energy -= 3; Lambda += 1;")
    g = make_gtn([t, make_task("main", subtasks=["t"])], "main", [VarDecl("energy", (r0,)), VarDecl("Lambda", (0,))],
                 consts={"L": 3})
    _tight(g, {"t": want}, f"t <= {want} (spends at least 6 of energy (starts at {r0}, spent down to -3 at most")
    _engines_agree(g)


def _unordered_first(a_guard: str, a_effect: str):
    # q = u; t1 (ordered) under the unordered root; u unordered over a, its own guard u == 0, its effect u = 1
    t1 = make_task("t1", effect="Lambda += 1;")
    u = make_task("u", "v == 0", "v = 1;", subtasks=["a"])
    a = make_task("a", a_guard, a_effect)
    return make_gtn([a, u, t1, make_task("q", subtasks=["u", "t1"], ordered=True), make_task("main", subtasks=["q"])],
                    "main", [VarDecl(n, (0,), lo=0, hi=9) for n in ("v", "d", "c")] + [VarDecl("Lambda", (0,))])


def test_an_unordered_task_starts_as_often_as_a_condition_of_its_guard_and_every_first_guard_allows():
    # every run of u begins with a or u's own transition, both need v == 0, and u leaves v = 1: u starts once,
    # so q does and t1 executes once (before: u's exec + 1 = 2 starts, t1 <= 2)
    g = _unordered_first("v == 0 && d == 0", "d = 1;")
    _tight(g, {"t1": 1, "u": 1, "a": 1}, "t1 <= 1 (hierarchy: sub-task of ordered q)")
    assert task_bound(resolve(g)).starts["u"] == 1


def test_an_unordered_task_whose_sub_task_may_begin_without_the_condition_starts_again():
    # a needs only c < 2: after u's run (v = 1) a second run of q and of u begins with a, so u starts twice
    g = _unordered_first("c < 2", "c += 1;")
    attempts = executions(g, 6, complete=False)
    assert any("a" in tr[tr.index("u"):] for tr in attempts if "u" in tr)  # an a after u: a second run of u
    b = task_bound(resolve(g))
    assert b.starts["u"] >= 2 and b.executions["u"] == 1, b.starts


def test_the_audits_r5_document_gets_its_bound():
    doc = {"format": "gravitas-gtn/1", "root": "main",
           "variables": [{"name": "done", "init": [0, 0], "lo": 0, "hi": 1}],
           "tasks": [{"name": "t0", "guard": "done[0] == 0", "effect": "done[0] = 1;", "reward": 3},
                     {"name": "t1", "guard": "done[1] == 0", "effect": "done[1] = 1;", "reward": 2},
                     {"name": "grp", "subtasks": ["t0", "t1"], "ordered": True},
                     {"name": "main", "subtasks": ["grp"]}]}
    b = task_bound(resolve(gtn_from_dict(doc)))
    assert b.horizon == 2 and "grp <= 1" in b.reason, b.reason


# ---------------------------------------------------------------- random GTNs
def _never_exceeded(g) -> None:
    b = task_bound(resolve(g))
    assume(b.horizon is not None)
    bad = census.exceeded(g, b, cap=24)
    assume(bad is not None)
    assert bad == [], (b.reason, bad[:3])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(st.sampled_from(census.AUDIT))
def test_the_bound_of_an_audit_gtn_is_never_exceeded_quick(case):
    variant, seed = case
    _never_exceeded(gtn_from_dict(census.doc(random.Random(seed), variant)))


test_the_bound_of_an_audit_gtn_is_never_exceeded = slow_twin(
    test_the_bound_of_an_audit_gtn_is_never_exceeded_quick, max_examples=700,
    name="test_the_bound_of_an_audit_gtn_is_never_exceeded")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(gtns())
def test_the_bound_of_a_random_hierarchy_is_never_exceeded_quick(g):
    # ordered tasks with repeated sub-tasks, unordered ones, nested: the up and down arguments meet here
    _never_exceeded(g)


test_the_bound_of_a_random_hierarchy_is_never_exceeded = slow_twin(
    test_the_bound_of_a_random_hierarchy_is_never_exceeded_quick, max_examples=600,
    name="test_the_bound_of_a_random_hierarchy_is_never_exceeded")


def test_most_of_the_audits_gtns_get_a_complete_bound():
    # 537 of the 700 before the up arguments; the 8 left each have a task that can run for ever
    done = sum(task_bound(resolve(gtn_from_dict(census.doc(random.Random(s), v)))).horizon is not None
               for v, s in census.AUDIT)
    assert done == 692


def test_an_ordered_task_without_sub_tasks_is_a_primitive_to_the_bound():
    from gravitas_smt.gtn.model import Task

    g = make_gtn([Task("a", ordered=True), make_task("main", subtasks=["a"], ordered=True)], "main")
    assert task_bound(resolve(g)).executions == {"main": 1, "a": 1}
