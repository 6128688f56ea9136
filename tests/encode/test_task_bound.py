"""The counter argument of the plan-length bound on ``x = x + d``, ``x = d + x`` and ``x = x - d`` (read on the
parsed tree), each bound checked exhaustively and a bound one too small caught by the solver."""

from __future__ import annotations

from dataclasses import replace

import pytest

from gravitas_smt.encode.task_bound import task_bound
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.gtn.semantics import executions, resolve
from gravitas_smt.lang.decl import VarDecl


def _counter(guard: str, effect: str, init: int, other: str | None = None):
    tasks = [make_task("tick", guard, effect + " Lambda += 1;")]
    if other is not None:
        tasks.append(make_task("other", effect=other))
    tasks.append(make_task("main", subtasks=[t.name for t in tasks]))
    return make_gtn(tasks, "main", [VarDecl("n", (init,)), VarDecl("Lambda", (0,))])


FORMS = [  # guard, effect, x0, executions of tick
    ("n < 5", "n += 1;", 0, 5),
    ("n < 5", "n = n + 1;", 0, 5),
    ("n < 5", "n = 2 + n;", 0, 3),
    ("n <= 5", "n = n + 2;", 0, 3),
    ("n > 0", "n = n - 1;", 4, 4),
    ("n >= 1", "n -= 2;", 5, 3),
    ("0 < n", "n = n - 3;", 7, 3),
]


@pytest.mark.parametrize(("guard", "effect", "x0", "bound"), FORMS)
def test_a_counter_in_any_form_is_bounded_and_the_bound_is_tight(guard, effect, x0, bound):
    g = _counter(guard, effect, x0)
    b = task_bound(resolve(g))
    assert b.executions["tick"] == bound and b.horizon == bound, b.reason
    assert f"tick <= {bound} (counter: n " in b.reason and "by its effect)" in b.reason  # the argument, in words
    traces = executions(g, bound + 3, complete=False)
    assert max(map(len, traces)) < bound + 3  # the enumeration saw every attempt
    longest = max(sum(1 for e in tr if "tick" in e) for tr in traces)
    assert longest == bound  # sound and reached
    prob = task_problem(g)
    assert TaskSMT(prob).verify_bound() is True
    assert TaskSMT(replace(prob, horizon=bound - 1), counts=False).verify_bound() is False  # a wrong bound caught


@pytest.mark.parametrize(("guard", "effect", "other"), [
    ("n < 5", "n = n + 1;", "n = n - 1;"),  # another task winds the counter back
    ("n > 0", "n = n - 1;", "n = n + 1;"),
    ("n < 5", "n = 1 - n;", None),  # not an increment: 1 - n flips between 1 and 0 for ever
    ("n < 5", "n = n + 0;", None),  # adds nothing
])
def test_what_is_not_a_counter_gets_no_bound(guard, effect, other):
    g = _counter(guard, effect, 0, other)
    assert task_bound(resolve(g)).executions["tick"] is None


def _once_group(reset: bool = False, nested: bool = False):
    """Tasks ``a`` and ``b`` each needing ``f == 0`` and setting ``f = 1``; ``reset`` adds ``r`` (once, by its own flag)
    setting ``f = 0`` again; ``nested`` makes ``b`` an ordered task whose first sub-task is ``a``."""
    a = make_task("a", "f == 0", "f = 1; Lambda += 1;")
    b = make_task("b", subtasks=["a"], ordered=True, effect="f = 1; Lambda += 1;") if nested else \
        make_task("b", "f == 0", "f = 1; Lambda += 2;")
    tasks = [a, b]
    if reset:
        tasks.append(make_task("r", "g == 0", "g = 1; f = 0;"))
    tasks.append(make_task("main", subtasks=[t.name for t in tasks]))
    return make_gtn(tasks, "main", [VarDecl("f", (0,), lo=0, hi=1), VarDecl("g", (0,), lo=0, hi=1),
                                    VarDecl("Lambda", (0,), lo=0, hi=10)])


def _most(g, names, depth=6) -> int:
    """The most executions of ``names`` in all over every attempt (exhaustive)."""
    traces = executions(g, depth, complete=False)
    assert max(map(len, traces)) < depth  # the enumeration saw every attempt
    return max(sum(1 for e in tr if e in names) for tr in traces)


@pytest.mark.parametrize(("reset", "nested", "want"), [(False, False, 1), (True, False, 2), (False, True, None)])
def test_the_once_flag_over_a_group_bounds_its_executions_in_all(reset, nested, want):
    from gravitas_smt.encode.task_bound import group_bounds

    g = resolve(_once_group(reset, nested))
    got = group_bounds(g, [{"a", "b"}], task_bound(g).executions)[0]
    most = _most(g, {"a", "b"})
    if want is None:  # a run of b contains one of a: two executions under one flag, no bound from it
        assert got is None and most == 2
    else:
        assert got[0] == want == most, got


def test_a_group_cap_the_once_flag_does_not_give_is_checked_on_the_unrolling():
    # nested: a and b execute twice in one run of b; a claimed cap of 1 is refuted, a cap of 2 proven
    prob = task_problem(_once_group(nested=True))
    wrong = TaskSMT(prob, groups=[(frozenset({"a", "b"}), 1)])
    assert wrong.check_groups() == []
    right = TaskSMT(prob, groups=[(frozenset({"a", "b"}), 2)])
    assert right.check_groups() == [(frozenset({"a", "b"}), 2)]
    assert right.group_reasons[frozenset({"a", "b"})] in ("the step structure and the flags", "the unrolling",
                                                         "fewer live steps than its cap")


@pytest.mark.parametrize(("energy", "time", "want"), [(8, 5, 1), (10, 6, 2), (10, 5, 2), (4, 9, 0), (20, 20, 4)])
def test_each_resource_bounds_the_runs_from_the_plain_sum_not_from_another_resources_bound(energy, time, want):
    # two tasks that both spend energy and time: each resource's joint bound is valid on its own, so the horizon is
    # the least of them; deriving the second from the first's lowered horizon counted the covered tasks twice
    # (energy 8, time 5: 1 - 2 + 1 = 0, and smt and maxsat answered 'optimal, Λ 0' where one task is worth 4)
    from gravitas_smt.gtn.load import gtn_from_dict

    g = gtn_from_dict({"format": "gravitas-gtn/1", "root": "main",
                       "resources": [{"name": "energy", "initial": energy}, {"name": "time", "initial": time}],
                       "tasks": [{"name": "a", "consumes": {"energy": 5, "time": 5}, "reward": 14},
                                 {"name": "b", "consumes": {"energy": 5, "time": 1}, "reward": 10},
                                 {"name": "main", "subtasks": ["a", "b"]}]})
    b = task_bound(resolve(g))
    assert _most(g, {"a", "b"}) == want
    assert b.horizon == want, b.reason  # sound (no run is longer) and, here, tight


def test_the_writes_are_in_source_order_and_those_in_a_branch_or_loop_are_unknown():
    from gravitas_smt.encode.task_bound import _writes
    from gravitas_smt.gtn.build import block

    g = make_gtn([make_task("main")], "main", [VarDecl(v, (0,)) for v in "wxyz"])
    s = block("y = 1; if (x > 0) { y = 2; } else { z = z - 2; } w = w + 1; while (x < 3) { x += 1; } z -= 4;")
    got = [(w.base, w.cell, w.op, None if w.value is None else w.value.value) for w in _writes(g, s)]
    assert got == [("y", ("y", 0), "=", 1), ("y", ("y", 0), "?", 2), ("z", ("z", 0), "?", 2),
                   ("w", ("w", 0), "+=", 1), ("x", ("x", 0), "?", 1), ("z", ("z", 0), "-=", 4)]
