"""The potential (encode/potential.py): once-flags, budgets, and the optimum it must not change."""

from __future__ import annotations

import z3
from encode.test_unroll import ENV, LAYOUT
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.encode.potential import gains_bound, potential
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.encode.z3expr import as_int
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.lang.ast import TRUE, Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import conj, eq, ge
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.ts.system import Edge, Location, TransitionSystem


def _task(i: int, gain: int) -> Edge:
    """Once (d[i] false -> true), gains ``gain`` of x, spends one y (kept >= 0 by its guard)."""
    flag = Index(Name("d"), Const(i))
    return Edge(0, 0, f"t{i}", guard=conj(eq(flag, False), ge("y", 1), Binary(Op.LE, Name("x"), Const(4 - gain))),
                update=Block((Assign(flag, "=", Const(True)), Assign(Name("x"), "+=", Const(gain)),
                              Assign(Name("y"), "-=", Const(1)))))


TASKS = (_task(0, 1), _task(1, 2), Edge(0, 1, "end"))


def test_once_flags_and_budget_are_found():
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")), TASKS)
    pot = potential(ts, Unrolling(ts), Name("x"), "max")
    assert pot is not None
    assert pot.flagged == {("d", 0, False): 1, ("d", 1, False): 2}
    assert pot.costs["y"] == {("d", 0, False): 1, ("d", 1, False): 1} and pot.budgets["y"] == {}


def test_a_flag_that_is_reset_is_no_once_flag():
    reset = Edge(0, 0, "undo", update=Block((Assign(Index(Name("d"), Const(0)), "=", Const(False)),)))
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")), (*TASKS, reset))
    assert potential(ts, Unrolling(ts), Name("x"), "max") is None


def test_pruning_keeps_the_optimum():
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")), TASKS)
    goal = TRUE
    want = reaches_optimum(ts, lambda v: evaluate(goal, ENV, v), lambda v: evaluate(Name("x"), ENV, v), "max")
    for prune in (True, False):
        got = bmc_reaches(ts, goal, Name("x"), "max", prune=prune)
        assert got.value == want.value == 2 and got.reason is None  # y == 1 pays for one task: the better one


# ---------------------------------------------------------------- the gains bound of the at-once loop


def _optimum(ts, sense):
    return reaches_optimum(ts, lambda v: True, lambda v: evaluate(Name("x"), ENV, v), sense).value


def test_gains_bound_keeps_the_optimum_and_bounds_it():
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")), TASKS)
    gb = gains_bound(ts, Name("x"), TRUE, "max")
    assert not isinstance(gb, str)
    for sense in ("max", "min"):
        want = _optimum(ts, sense)
        on = bmc_reaches(ts, TRUE, Name("x"), sense, certificate=False)
        off = bmc_reaches(ts, TRUE, Name("x"), sense, prune=False)
        cert = bmc_reaches(ts, TRUE, Name("x"), sense)
        assert on.value == off.value == cert.value == want and on.reason is None, sense
        assert on.stats.extra["at_once"] and on.stats.extra["gains_bound"] is True
        assert off.stats.extra["gains_bound"] is False
        root = on.stats.extra["gains_bound_root"]
        assert (root >= want) if sense == "max" else (root <= want)
    # the constraints themselves: the optimal plan satisfies them at every step, a better value breaks them
    u = Unrolling(ts)
    best = _optimum(ts, "max")
    for value, expected in ((best, z3.sat), (gb.root + 1, z3.unsat)):
        s = z3.Solver()
        s.add(u.init(), *[c for k in range(3) for c in u.trans(k)], as_int(u.prop(Name("x"), 3)) == value)
        s.add(*[c for j in range(3) for c in gb.at(u, j, as_int(u.prop(Name("x"), j)), as_int(u.prop(Name("x"), 3)))])
        assert s.check() == expected, value


def test_gains_bound_says_why_not():
    assert "not max or min of a variable" in gains_bound(None, Binary(Op.ADD, Name("x"), Name("y")), TRUE, "max")
    loop = TransitionSystem(LAYOUT, ENV, (Location("A"),), (  # x grows in a cycle with no once-flag
        Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=Block((Assign(Name("x"), "+=", Const(1)),))),))
    assert isinstance(gains_bound(loop, Name("x"), TRUE, "max"), str)
    assert bmc_reaches(loop, TRUE, Name("x"), "max").stats.extra["gains_bound"] is False
