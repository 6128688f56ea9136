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
