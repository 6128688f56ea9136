"""The unrolling reaches exactly the states the reference successor function reaches."""

from __future__ import annotations

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt import budget
from gravitas_smt.encode import unroll
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.errors import GravitasError
from gravitas_smt.lang.ast import TRUE, Assign, Binary, Block, Const, If, Index, Name, Op
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin

LAYOUT = Layout(
    [
        VarDecl("x", (0,), lo=0, hi=4),
        VarDecl("y", (1,), lo=-2, hi=3),
        VarDecl("d", (False, False), shape=(2,), is_bool=True),
        VarDecl("c", (2,), lo=0, hi=9),  # never written: a constant
    ]
)
ENV = Env(LAYOUT)

atoms = st.one_of(st.integers(-1, 2).map(Const), st.sampled_from(["x", "y", "c"]).map(Name))
ints = st.one_of(
    atoms,
    st.builds(
        lambda o, a, b: Binary(o, a, b), st.sampled_from([Op.ADD, Op.SUB, Op.MOD]), atoms, atoms
    ),
)
guards = st.one_of(
    st.just(TRUE),
    st.builds(lambda o, a, b: Binary(o, a, b), st.sampled_from([Op.LT, Op.LE, Op.NE]), ints, ints),
    st.builds(lambda i: Index(Name("d"), i), st.integers(0, 1).map(Const)),
)
updates = st.one_of(
    st.builds(
        Assign, st.sampled_from(["x", "y"]).map(Name), st.sampled_from(["=", "+=", "-="]), ints
    ),
    st.builds(
        lambda i, v: Assign(Index(Name("d"), i), "=", v),
        st.one_of(st.integers(0, 1).map(Const), st.just(Name("x"))),
        st.booleans().map(Const),
    ),
    st.builds(
        lambda t, a: If(t, Block((a,))),
        guards,
        st.builds(Assign, st.just(Name("x")), st.just("+="), st.just(Const(1))),
    ),
)
edges = st.builds(
    lambda s, d, g, us, n: Edge(s, d, f"e{n}", guard=g, update=Block(tuple(us))),
    st.integers(0, 2),
    st.integers(0, 2),
    guards,
    st.lists(updates, max_size=2),
    st.integers(0, 99),
)


def _explicit(ts: TransitionSystem, k: int) -> tuple[set, int | None]:
    """States reachable in at most k steps, and the depth of the first state whose expansion raises (or None).

    The search stops at a fault: the states it returns then are only those seen so far.
    """
    frontier = {ts.initial()}
    seen = set(frontier)
    for depth in range(k):
        nxt = set()
        for s in frontier:
            try:
                succ = list(ts.successors(s))
            except GravitasError:
                return seen, depth
            nxt.update(t for _, t in succ)
        frontier = nxt - seen
        seen |= nxt
    return seen, None


def _first_fault(u: Unrolling, k: int) -> int | None:
    """The least ``j < k`` at which ``j`` fault-free steps lead to a step that goes wrong (``fault(j)``), or None."""
    for j in range(k):
        s = z3.Solver()
        s.add(u.init(), *[c for i in range(j) for c in u.trans(i)], *u.trans(j, exclude_faults=False), u.fault(j))
        if s.check() == z3.sat:
            return j
    return None


def _matches_successors(u: Unrolling, k: int) -> None:
    """The unrolling goes wrong first where the reference does, and otherwise reaches exactly its states."""
    want, fault = _explicit(u.system, k)
    assert _first_fault(u, k) == fault
    if fault is None:
        assert _symbolic(u, k) == want


def _symbolic(u: Unrolling, k: int):
    """Every state the unrolling reaches at step k (stutter: within k), each path replayed."""
    ts = u.system
    s = z3.Solver()
    s.add(u.init())
    for j in range(k):
        s.add(*u.trans(j))
    found = set()
    while s.check() == z3.sat:
        d = u.decode(s.model(), k)
        last = d.states[-1]
        found.add(last)
        block = [u.loc(k) != last[0]]
        for name in u.written:
            off = ts.layout[name].offset
            for i, t in enumerate(u.state(k).vals[name]):
                block.append(t != last[1][off + i])
        s.add(z3.Or(block))
        # every decoded path replays on the reference semantics
        state = ts.initial()
        for e, nxt in zip(d.edges, d.states[1:], strict=True):
            assert (ts.edges[e].label, nxt) in list(ts.successors(state))
            state = nxt
    return found


@settings(max_examples=10, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), st.integers(1, 3))
def test_unrolling_matches_successors(es, k):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    _matches_successors(Unrolling(ts), k)


test_unrolling_matches_successors_many = slow_twin(test_unrolling_matches_successors, max_examples=60)


def test_fault_is_visible():
    ts = TransitionSystem(
        LAYOUT,
        ENV,
        (Location("A"),),
        (Edge(0, 0, "up", update=Block((Assign(Name("x"), "+=", Const(3)),))),),
    )
    u = Unrolling(ts)
    s = z3.Solver()
    s.add(u.init(), *u.trans(0), *u.trans(1, exclude_faults=False), u.fault(1))
    assert s.check() == z3.sat  # 0 -> 3 -> 6 leaves {0..4}
    s2 = z3.Solver()
    s2.add(u.init(), *u.trans(0), *u.trans(1), u.fired(1))
    assert s2.check() == z3.unsat


@settings(max_examples=4, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), st.integers(1, 3), st.sampled_from(["int", "onehot"]))
def test_ite_frame_matches_successors(es, k, choice):
    """``frame="ite"`` (each next-step term one If chain over the edges that change it) reaches the same states."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    _matches_successors(Unrolling(ts, frame="ite", choice=choice), k)


test_ite_frame_matches_successors_many = slow_twin(test_ite_frame_matches_successors, max_examples=10)


@settings(max_examples=10, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), st.integers(1, 3), st.sampled_from(["int", "onehot"]))
def test_shared_frames_match_successors(es, k, choice):
    """Edges that end alike sharing one frame (as on a large system: ``SHARED_FRAMES``) reach the same states."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unroll, "SHARED_FRAMES", 0)
        _matches_successors(Unrolling(ts, choice=choice), k)


def test_shared_frames_are_shared():
    """Two edges into one location with the same update get one frame, and the step still says which fired."""
    inc = Block((Assign(Name("x"), "+=", Const(1)),))
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")),
                          (Edge(0, 1, "a", update=inc), Edge(1, 1, "b", update=inc)))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unroll, "SHARED_FRAMES", 0)
        u = Unrolling(ts, stutter=False, build="encode")
        cons = u.trans(0)
    frames = [c for c in cons if z3.is_implies(c) and z3.is_or(c.arg(0))]
    assert len(frames) == 1  # (edge 0 | edge 1) -> loc@1 == 1 & x@1 == x@0 + 1 & ...
    s = z3.Solver()
    s.add(u.init(), *cons, u.edge(0) == 1)
    assert s.check() == z3.unsat  # edge b needs location B


def test_a_loop_over_the_relation_stops_at_the_time_limit():
    """``trans`` and ``edge`` raise LimitReached once the run's time is up, naming the stage; decoding does not."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), (Edge(0, 0, "a"),))
    u = Unrolling(ts)
    s = z3.Solver()
    s.add(u.init(), *u.trans(0))
    assert s.check() == z3.sat
    with budget.limited(0.0):
        with pytest.raises(budget.LimitReached) as exc:
            u.edge(0)
        assert "over the unrolled step relation" in exc.value.reason
        with pytest.raises(budget.LimitReached):
            Unrolling(ts).trans(0)
        assert u.decode(s.model(), 1).trace in ((), ("a",))


def test_a_limit_met_in_the_encoder_names_the_stage_that_asked_for_the_step():
    """The encoder's own tick (``encoding the model as Z3 terms``) met while a step is built is reported as the
    step's encoding for the function that asked (a bound, the potential), as the unrolling's own checks are."""
    one = Block((Assign(Name("x"), "=", Const(1)),))
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), (Edge(0, 0, "a", update=one),))

    def stopped(*_):
        raise budget.LimitReached("timeout of 1.0 s reached while encoding the model as Z3 terms",
                                  "encoding the model as Z3 terms")

    def asks_for_the_step():
        return Unrolling(ts, stutter=False, build="encode").trans(0)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unroll.Z3Encoder, "block", stopped)
        with pytest.raises(budget.LimitReached) as exc:
            asks_for_the_step()
    assert exc.value.where.startswith("encoding the step relation for ")
    assert exc.value.where.endswith("asks_for_the_step")
    assert exc.value.reason == f"timeout of 1.0 s reached while {exc.value.where}"
