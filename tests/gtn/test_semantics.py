"""The direct valid-execution semantics on hand-worked GTNs."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import ModelError
from gravitas_smt.gtn import Task, executions, make_gtn, optimum, reachable
from gravitas_smt.lang.ast import Assign, Block, Const, Name
from gravitas_smt.lang.build import add, conj, eq, lt, mod
from gravitas_smt.lang.decl import VarDecl

X = VarDecl("x", (0,), lo=0, hi=2)
Y = VarDecl("y", (0,), lo=0, hi=2)


def inc(v: str, bound: int = 1, **kw) -> Task:
    return Task(
        kw.pop("name", f"inc_{v}"),
        lt(Name(v), bound),
        Block((Assign(Name(v), "+=", Const(1)),)),
        **kw,
    )


def test_unordered_any_order_zero_or_more():
    g = make_gtn([inc("x"), inc("y"), Task("main", subtasks=("inc_x", "inc_y"))], "main", [X, Y])
    assert executions(g, 3) == {
        ("main",),
        ("inc_x", "main"),
        ("inc_y", "main"),
        ("inc_x", "inc_y", "main"),
        ("inc_y", "inc_x", "main"),
    }
    assert executions(g, 2, complete=False) == {
        (),
        ("inc_x",),
        ("inc_y",),
        ("main",),
        ("inc_x", "inc_y"),
        ("inc_y", "inc_x"),
        ("inc_x", "main"),
        ("inc_y", "main"),
    }


def test_sub_task_repeats_while_enabled():
    g = make_gtn([inc("x", 2), Task("main", subtasks=("inc_x",))], "main", [X])
    assert executions(g, 5) == {("main",), ("inc_x", "main"), ("inc_x", "inc_x", "main")}


def test_ordered_runs_each_once_in_order():
    g = make_gtn(
        [inc("x"), inc("y"), Task("main", subtasks=("inc_y", "inc_x"), ordered=True)],
        "main",
        [X, Y],
    )
    assert executions(g, 5) == {("inc_y", "inc_x", "main")}
    assert executions(g, 5, complete=False) == {
        (),
        ("inc_y",),
        ("inc_y", "inc_x"),
        ("inc_y", "inc_x", "main"),
    }
    assert executions(g, 2) == set()


def test_ordered_stops_where_a_sub_task_cannot_run():
    g = make_gtn([inc("x"), Task("main", subtasks=("inc_x", "inc_x"), ordered=True)], "main", [X])
    assert executions(g, 5) == set()  # the second inc_x is disabled
    assert executions(g, 5, complete=False) == {(), ("inc_x",)}


def test_nested_tasks_and_the_parent_guard():
    mid = Task("mid", eq(Name("x"), 1), subtasks=("inc_x",))
    main = Task("main", eq(Name("y"), 0), subtasks=("mid", "inc_y"))
    g = make_gtn([inc("x"), inc("y"), mid, main], "main", [X, Y])
    runs = executions(g, 4)
    assert ("inc_x", "mid", "main") in runs
    assert ("inc_x", "mid", "mid", "main") in runs  # mid again with zero sub-tasks
    assert ("mid", "main") not in runs  # mid needs x == 1
    assert not any("inc_y" in r for r in runs)  # main needs y == 0 at its end
    assert ("inc_y", "inc_x") in executions(g, 2, complete=False)  # attempts may stop anywhere


def test_default_labels_in_traces():
    go = Task("goto(1)", effect=Block((Assign(Name("x"), "=", Const(1)),)))
    g = make_gtn([go, Task("main", eq(Name("x"), 1), subtasks=("goto(1)",))], "main", [X])
    assert ("goto.1", "main") in executions(g, 2)


def test_optimum_with_rewards_and_a_goal():
    a = inc("x", reward=5, name="a")
    b = inc("y", reward=3, name="b")
    c = Task(
        "c",
        conj(eq(Name("x"), 1), eq(Name("y"), 0)),
        Block((Assign(Name("x"), "=", Const(2)),)),
        reward=10,
    )
    main = Task("main", subtasks=("a", "b", "c"))
    g = make_gtn(
        [a, b, c, main], "main", [X, Y], goals={"got_y": eq(Name("y"), 1)}, critical=["got_y"]
    )
    best = optimum(g)
    # c needs y == 0, so with y == 1 required: a (5) + b (3) + c before b (10) = 18
    assert best.value == 18
    assert sorted(best.trace) == ["a", "b", "c"] and best.trace.index("c") < best.trace.index("b")
    assert (
        optimum(
            make_gtn(
                [a, main.__class__("main", subtasks=("a",))], "main", [X], goal=eq(Name("x"), 2)
            )
        )
        is None
    )


def test_reachable_is_a_finite_fixpoint_over_infinite_runs():
    step = Task("step", effect=Block((Assign(Name("x"), "=", mod(add(Name("x"), 1), 3)),)))
    g = make_gtn([step, Task("main", subtasks=("step",))], "main", [X])
    states = reachable(g)
    assert sorted(v[0] for v in states) == [0, 1, 2]
    # every witness leads to its state: x == (number of steps) % 3
    for v, tr in states.items():
        assert v[0] == tr.count("step") % 3


def test_range_violation_reports_the_trace():
    bad = Task("bad", effect=Block((Assign(Name("x"), "=", Const(7)),)))
    g = make_gtn([bad, Task("main", subtasks=("bad",))], "main", [X])
    with pytest.raises(ModelError, match="outside its range") as info:
        reachable(g)
    assert info.value.trace == ("bad",)


def test_state_limit():
    step = Task("step", effect=Block((Assign(Name("x"), "=", mod(add(Name("x"), 1), 3)),)))
    g = make_gtn([step, Task("main", subtasks=("step",))], "main", [X])
    with pytest.raises(ModelError, match="too large"):
        reachable(g, max_states=1)


def test_range_violation_deep_inside_reports_the_whole_trace():
    ok = inc("y", 2, name="ok")
    bad = Task("bad", eq(Name("y"), 2), Block((Assign(Name("x"), "=", Const(7)),)))
    mid = Task("mid", subtasks=("bad",))
    g = make_gtn([ok, bad, mid, Task("main", subtasks=("ok", "mid"))], "main", [X, Y])
    with pytest.raises(ModelError, match="outside its range") as info:
        reachable(g)
    assert info.value.trace == ("ok", "ok", "bad")
    with pytest.raises(ModelError) as info:
        executions(g, 4)
    assert info.value.trace == ("ok", "ok", "bad")
