"""The relaxed-suffix certificate: what it proves early, and what it must not (a later fault)."""

from __future__ import annotations

import pytest

from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.encode.relaxed import RelaxedSuffix
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit.reach import reaches
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, If, Index, Name, Op
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate
from gravitas_smt.result import Verdict
from gravitas_smt.ts.effects import effects, join
from gravitas_smt.ts.system import Edge, Location, TransitionSystem

X, Y = Name("x"), Name("y")


def _system(edges, hi=50):
    lay = Layout([VarDecl("x", (0,), lo=0, hi=hi), VarDecl("y", (0,), lo=0, hi=3)])
    return TransitionSystem(lay, Env(lay), (Location("A"), Location("B")), tuple(edges))


def test_effects_summarise_writes_conservatively():
    names = {"x", "y", "a"}
    assert effects(Block((Assign(X, "+=", Const(1)),)), names) == {"x": "up"}
    assert effects(Block((Assign(X, "=", Binary(Op.SUB, X, Const(2))),)), names) == {"x": "down"}
    assert effects(Block((Assign(X, "+=", Const(0)),)), names) == {}
    assert effects(Block((Assign(X, "=", Y),)), names) == {"x": "any"}
    assert effects(Block((Assign(X, "*=", Const(2)),)), names) == {"x": "any"}
    both = If(Binary(Op.LT, X, Const(3)), Block((Assign(X, "+=", Const(1)),)), Block((Assign(X, "-=", Const(1)),)))
    assert effects(both, names) == {"x": "any"}
    assert effects(Block((Assign(Index(Name("a"), X), "=", Const(7)),)), names) == {"a": ("set", frozenset({7}))}
    assert join(("set", frozenset({1})), ("set", frozenset({2}))) == ("set", frozenset({1, 2}))
    assert join("up", None) == "up" and join("up", "down") == "any"


def test_summaries_follow_the_location_graph():
    # A -> B only: from B nothing is written any more, from A x goes up
    ts = _system([Edge(0, 1, "go", update=Block((Assign(X, "+=", Const(1)),))), Edge(1, 1, "stay")])
    by_loc = {loc: summary for summary, locs in RelaxedSuffix(ts, ("x",)).groups for loc in locs}
    assert by_loc == {0: {"x": "up"}, 1: {}}


def test_an_unwritten_variable_closes_the_search_at_once():
    # x counts up and is reset, round and round: no ranking, a recurrence diameter of 6
    ts = _system([
        Edge(0, 0, "inc", guard=Binary(Op.LT, X, Const(6)), update=Block((Assign(X, "+=", Const(1)),))),
        Edge(0, 0, "reset", update=Block((Assign(X, "=", Const(0)),))),
    ], hi=6)
    goal = Binary(Op.EQ, Y, Const(1))  # y is never written
    r = bmc_reaches(ts, goal)
    assert r.verdict is Verdict.NOT_VALID and r.stats.horizon == 0
    assert r.stats.bound_reason.startswith("relaxed suffix: no run from a state within 0 steps")
    assert reaches(ts, lambda v: evaluate(goal, ts.env, v)).verdict is Verdict.NOT_VALID
    slow = bmc_reaches(ts, goal, relaxed=False)
    assert slow.verdict is Verdict.NOT_VALID and slow.stats.horizon == 7  # the recurrence diameter


def test_a_proven_maximum_needs_no_deeper_search():
    # x rises to 6 (its range's top) and may be reset: the relaxed suffix sees x can never pass 6
    ts = _system([
        Edge(0, 0, "inc", guard=Binary(Op.LT, X, Const(6)), update=Block((Assign(X, "+=", Const(1)),))),
        Edge(0, 0, "reset", update=Block((Assign(X, "=", Const(0)),))),
    ], hi=6)
    r = bmc_reaches(ts, Binary(Op.GE, X, Const(0)), X, "max")
    assert r.verdict is Verdict.VALID and r.value == 6 and r.stats.horizon == 6
    assert "relaxed suffix" in r.stats.bound_reason and "maximum beyond 6" in r.stats.bound_reason


def test_a_fault_beyond_the_horizon_keeps_the_search_going():
    # y is never written, but x overflows its range after 3 steps: the explicit engine meets that error
    ts = _system([Edge(0, 0, "inc", update=Block((Assign(X, "+=", Const(1)),)))], hi=3)
    goal = Binary(Op.EQ, Y, Const(1))
    with pytest.raises(ModelError):
        reaches(ts, lambda v: evaluate(goal, ts.env, v))
    with pytest.raises(ModelError):
        bmc_reaches(ts, goal)
