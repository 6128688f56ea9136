"""The large-block system keeps what the properties over its observed names can see (ts/blocks.py).

On random transition systems (the strategies of tests/encode/test_unroll.py on
more locations, with tau chains): the block system reaches exactly the
original's states at kept locations, every observed valuation of the original
is one of a kept state, its unrolling reaches what its successors reach, the
smt engine on it agrees with the explicit engine on the original (verdict and
optimum) with witnesses that replay on the original, and a reachable fault is
still found.
"""

from __future__ import annotations

import dataclasses

import pytest
import z3
from encode.test_bmc import assert_agrees_with_explicit, goals
from encode.test_unroll import ENV, LAYOUT, _symbolic, edges
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import unroll
from gravitas_smt.encode.blocks import derive, exhaustive
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.errors import GravitasError
from gravitas_smt.lang.ast import EMPTY_BLOCK, TRUE, Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import neg
from gravitas_smt.ts.blocks import BlockSystem, large_blocks, large_blocks_enabled, read_names
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin

N = 4
LOCS = tuple(Location(f"L{i}") for i in range(N))
OBJ = Binary(Op.ADD, Name("x"), Name("y"))

taus = st.builds(lambda s, d: Edge(s, d, "tau", tau=True), st.integers(0, N - 1), st.integers(0, N - 1))
moved = st.builds(
    lambda e, s, d: dataclasses.replace(e, src=s, dst=d), edges, st.integers(0, N - 1), st.integers(0, N - 1)
)
# small guards and updates, so that chains, dead ends and writes of observed names meet often
_X = Name("x")
simple = st.builds(
    lambda s, d, g, u: Edge(s, d, "e", guard=g, update=u),
    st.integers(0, N - 1),
    st.integers(0, N - 1),
    st.sampled_from([TRUE, Binary(Op.LT, _X, Const(2)), Binary(Op.GE, _X, Const(2)), Index(Name("d"), Const(0)),
                     Binary(Op.LT, Binary(Op.MOD, Const(1), _X), Const(1))]),  # the last divides by zero at x == 0
    st.sampled_from([
        EMPTY_BLOCK,
        Block((Assign(Index(Name("d"), _X), "=", Const(True)),)),  # out of bounds from x == 2 on
        Block((Assign(_X, "+=", Const(1)),)),
        Block((Assign(_X, "-=", Const(1)),)),
        Block((Assign(Index(Name("d"), Const(0)), "=", Const(True)),)),
    ]),
)
systems = st.lists(st.one_of(taus, simple, moved), min_size=1, max_size=8).map(
    lambda es: TransitionSystem(LAYOUT, ENV, LOCS, tuple(es))
)


def _reach(system, limit: int = 5000):
    """Every reachable state (full values) by breadth first search, and the depth of each; GravitasError on a fault."""
    depth = {system.initial(): 0}
    todo = [system.initial()]
    while todo:
        nxt = []
        for s in todo:
            for _, t in system.successors(s):
                if t not in depth:
                    depth[t] = depth[s] + 1
                    nxt.append(t)
        todo = nxt
        assert len(depth) < limit
    return depth


def _observed(states, names):
    offs = [LAYOUT[n].offset for n in sorted(names) if n in {d.name for d in LAYOUT.decls}]
    return {tuple(v[o] for o in offs) for _, v in states}


@settings(max_examples=50, deadline=None)
@given(systems, goals)
# regression (found with every write taken for a bookkeeping one): 2 is entered by a write of x
@example(TransitionSystem(LAYOUT, ENV, LOCS, (Edge(2, 0, "e", update=Block((Assign(Name("x"), "+=", Const(1)),))),
                                             Edge(0, 2, "e", update=Block((Assign(Name("x"), "=", Const(1)),))))),
         Binary(Op.EQ, Name("x"), Const(0)))
def test_same_states_at_kept_locations_and_same_observed_valuations(ts, goal):
    bs = large_blocks(ts, read_names(goal) | read_names(OBJ), exhaustive=lambda g: exhaustive(ts, g))
    try:
        want = _reach(ts)
    except GravitasError:
        return  # a fault: see test_faults_are_still_found
    got = _reach(bs)
    kept = {s for s in want if s[0] not in bs.eliminated}
    assert set(got) == kept
    assert _observed(got, bs.observed) == _observed(want, bs.observed)
    # a block step is at least one original step: the block system is never deeper
    assert all(got[s] <= want[s] for s in got)


@settings(max_examples=20, deadline=None)
@given(systems, goals, st.integers(1, 3))
def test_unrolling_of_blocks_matches_their_successors(ts, goal, k):
    bs = derive(ts, [goal, OBJ])
    if not isinstance(bs, BlockSystem):
        return
    try:
        depth = _reach(ts)
    except GravitasError:
        return
    bdepth = _reach(bs)
    assert depth  # the original is fault free, so is every chain of it
    assert _symbolic(Unrolling(bs), k) == {s for s, d in bdepth.items() if d <= k}
    assert _symbolic(Unrolling(bs, frame="ite"), k) == {s for s, d in bdepth.items() if d <= k}
    with pytest.MonkeyPatch.context() as mp:  # the blocks that end alike share a frame, as on a large system
        mp.setattr(unroll, "SHARED_FRAMES", 0)
        assert _symbolic(Unrolling(bs), k) == {s for s, d in bdepth.items() if d <= k}


test_unrolling_of_blocks_matches_their_successors_many = slow_twin(
    test_unrolling_of_blocks_matches_their_successors, max_examples=40
)


@settings(max_examples=15, deadline=None)
@given(systems, goals, st.sampled_from([None, "max", "min"]), st.sampled_from([OBJ, Name("x"), Name("y")]))
def test_smt_on_blocks_agrees_with_explicit_on_the_original(ts, goal, sense, obj):
    # a variable as the objective also exercises the potential (encode/potential.py)
    assert_agrees_with_explicit(ts, goal, obj, sense, blocks=True)


@settings(max_examples=50, deadline=None)
@given(systems, goals)
# a fault inside a block: the write d[x] at the eliminated location 1 goes out of bounds at x == 2
@example(TransitionSystem(LAYOUT, ENV, LOCS, (Edge(0, 0, "inc", update=Block((Assign(Name("x"), "+=", Const(1)),))),
                                             Edge(0, 1, "tau", tau=True),
                                             Edge(1, 0, "w", update=Block((Assign(Index(Name("d"), Name("x")), "=",
                                                                                  Const(True)),))))),
         Binary(Op.EQ, Name("x"), Const(9)))
def test_faults_are_still_found(ts, goal):
    try:
        _reach(ts)
        return
    except GravitasError:
        pass
    # the breadth-first search met a fault: some state whose expansion goes wrong is reachable
    depth = _fault_depth(ts)
    bs = derive(ts, [goal, OBJ], blocks=True)
    u = Unrolling(bs)
    s = z3.Solver()
    s.add(u.init())
    for k in range(depth + 1):  # a path of `depth` original steps is at most `depth` block steps
        s.push()
        s.add(*u.trans(k, exclude_faults=False), u.fault(k))
        if s.check() == z3.sat:
            return
        s.pop()
        s.add(*u.trans(k))
    pytest.fail(f"no fault within {depth} block steps, though the original meets one after {depth} steps")


test_faults_are_still_found_many = slow_twin(test_faults_are_still_found, max_examples=100)


def _fault_depth(ts) -> int:
    depth = {ts.initial(): 0}
    todo = [ts.initial()]
    while todo:
        nxt = []
        for s in todo:
            try:
                succ = list(ts.successors(s))
            except GravitasError:
                return depth[s]
            for _, t in succ:
                if t not in depth:
                    depth[t] = depth[s] + 1
                    nxt.append(t)
        todo = nxt
    raise AssertionError("no fault")


INC = Block((Assign(Name("x"), "+=", Const(1)),))
SET_D = Block((Assign(Name("y"), "=", Const(0)),))


def test_chain_of_bookkeeping_steps_becomes_one_block_with_its_events():
    ts = TransitionSystem(
        LAYOUT, ENV, LOCS[:4],
        (Edge(0, 1, "a", guard=Binary(Op.LT, Name("x"), Const(3)), update=INC),
         Edge(1, 2, "tau", tau=True), Edge(2, 3, "log", update=SET_D), Edge(3, 0, "tau", tau=True)),
    )
    bs = large_blocks(ts, {"x"})
    assert [(e.src, e.dst, e.trace) for e in bs.edges] == [(0, 0, ("a", "tau", "log", "tau"))]
    r = bmc_reaches(ts, Binary(Op.EQ, Name("x"), Const(3)))
    # the last block runs to its end: x == 3 holds from its first event on, and at its end
    assert r.witness == ("a", "tau", "log", "tau") * 3 and r.stats.horizon == 3 and replay(ts, r.witness).ok
    with large_blocks_enabled(False):
        assert bmc_reaches(ts, Binary(Op.EQ, Name("x"), Const(3))).stats.horizon == 9


def test_a_location_whose_edges_write_an_observed_name_is_kept():
    ts = TransitionSystem(
        LAYOUT, ENV, LOCS[:3], (Edge(0, 1, "a"), Edge(1, 2, "inc", update=INC), Edge(2, 0, "b", update=INC))
    )
    # 1 is entered by a step that writes nothing (backward), 2 by one that writes x: kept
    assert large_blocks(ts, {"x"}).eliminated == frozenset({1})
    assert large_blocks(ts, {"y"}).eliminated == frozenset({1, 2})


def test_a_dead_end_after_a_write_is_kept():
    # at 1 the guard may fail (a deadlock with x == 1 there); 1 is entered by a write of x
    ts = TransitionSystem(
        LAYOUT, ENV, LOCS[:3],
        (Edge(0, 1, "inc", update=INC), Edge(1, 2, "go", guard=Binary(Op.GE, Name("x"), Const(2)))),
    )
    assert large_blocks(ts, {"x"}).eliminated == frozenset()
    r = bmc_reaches(ts, Binary(Op.EQ, Name("x"), Const(1)))
    assert r.witness == ("inc",)


def test_a_forward_location_never_leads_into_a_backward_one():
    # 1 is forward (its step writes nothing, always enabled) but entered by a write of x; 2 is
    # backward (entered by that tau) but a dead end: eliminating both would lose (2, x == 1)
    ts = TransitionSystem(
        LAYOUT, ENV, LOCS,
        (Edge(0, 1, "inc", update=INC), Edge(1, 2, "tau", tau=True),
         Edge(2, 3, "go", guard=Binary(Op.GE, Name("x"), Const(2)))),
    )
    bs = large_blocks(ts, {"x"})
    assert 2 not in bs.eliminated
    assert _observed(_reach(bs), {"x"}) == _observed(_reach(ts), {"x"}) == {(0,), (1,)}


def test_if_and_else_guards_are_exhaustive():
    test = Binary(Op.LT, Name("x"), Const(2))
    ts = TransitionSystem(
        LAYOUT, ENV, LOCS[:3],
        (Edge(0, 1, "inc", update=INC), Edge(1, 0, "tau", guard=test, tau=True),
         Edge(1, 2, "tau", guard=neg(test), tau=True)),
    )
    assert large_blocks(ts, {"x"}).eliminated == frozenset({1})
    # Z3 proves x < 2 || x >= 2 exhaustive where the guards are not syntactically complementary
    ge = Binary(Op.GE, Name("x"), Const(2))
    assert exhaustive(ts, [test, ge]) and not exhaustive(ts, [test])


test_same_states_at_kept_locations_and_same_observed_valuations_many = slow_twin(
    test_same_states_at_kept_locations_and_same_observed_valuations, max_examples=500
)


test_smt_on_blocks_agrees_with_explicit_on_the_original_many = slow_twin(
    test_smt_on_blocks_agrees_with_explicit_on_the_original, max_examples=120
)
