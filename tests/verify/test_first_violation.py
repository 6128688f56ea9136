"""The induction counterexample's cut: one pass (``first_hold``) answers as the replay of every prefix did."""

from __future__ import annotations

from dataclasses import replace

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.lang.ast import Assign, Block, Const, Name
from gravitas_smt.lang.build import lt
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from gravitas_smt.verify.induction import InductionResult
from gravitas_smt.verify.lemmas import Lemma
from gravitas_smt.verify.verifier import _first_violation
from tests._twins import slow_twin


def prefix_replays(system, lem: Lemma, ind: InductionResult) -> InductionResult:
    """The cut as it was: replay every prefix, stop at the first whose states include a violation."""
    trace = ind.trace or ()
    for n in range(len(trace) + 1):
        r = replay(system, trace[:n])
        if r.ok and any(not evaluate(lem.prop, system.env, s[1]) for s in r.states):
            return replace(ind, trace=trace[:n])
    return ind


def counter() -> TransitionSystem:
    """``x`` in 0..2000: ``up`` adds 1, ``hop`` adds 1 or 2 (two edges, one event), ``down`` takes 1 off."""
    lay = Layout([VarDecl("x", (0,), lo=0, hi=2000)])
    x = Name("x")

    def add(k):
        return Block((Assign(x, "+=", Const(k)),))

    edges = (
        Edge(0, 0, "up", update=add(1)),
        Edge(0, 0, "hop", update=add(1)),
        Edge(0, 0, "hop", update=add(2)),
        Edge(0, 0, "down", guard=lt(Const(0), x), update=add(-1)),
    )
    return TransitionSystem(lay, Env(lay), (Location("P"),), edges)


SYSTEM = counter()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(["up", "hop", "down"]), max_size=14), st.integers(0, 12))
def test_one_pass_cut_equals_every_prefix_replayed(trace, limit):
    lem = Lemma("low", lt(Name("x"), Const(limit)), "-", "x stays below the limit")
    ind = InductionResult(Verdict.NOT_VALID, len(trace), "test", 0.0, trace=tuple(trace))
    assert _first_violation(SYSTEM, lem, ind) == prefix_replays(SYSTEM, lem, ind)


test_one_pass_cut_equals_every_prefix_replayed_many = slow_twin(
    test_one_pass_cut_equals_every_prefix_replayed, max_examples=400
)


def test_a_trace_that_never_violates_is_returned_whole():
    lem = Lemma("low", lt(Name("x"), Const(99)), "-", "always true here")
    ind = InductionResult(Verdict.NOT_VALID, 3, "test", 0.0, trace=("up", "hop", "up"))
    assert _first_violation(SYSTEM, lem, ind) is ind
