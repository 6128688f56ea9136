"""Ranking bounds (encode/bounds.py) are bounds: no run is longer, on random and on GTN-shaped systems."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from encode.test_unroll import ENV, LAYOUT, edges
from gravitas_smt.encode.bounds import ranking_bound
from gravitas_smt.errors import GravitasError
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import eq
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin


def _in_range(values) -> bool:
    for d in LAYOUT.decls:
        off = LAYOUT[d.name].offset
        for v in values[off:off + d.size]:
            if not d.is_bool and ((d.lo is not None and v < d.lo) or (d.hi is not None and v > d.hi)):
                return False
    return True


def _longest_run(ts, limit: int = 60) -> int | None:
    """The most steps any run takes, faulty steps (a write out of range) excluded as the unrolling does.

    None when a run is longer than ``limit`` or a step raises.
    """
    frontier = {ts.initial()}
    for depth in range(limit + 1):
        nxt = set()
        try:
            for s in frontier:
                nxt.update(t for _, t in ts.successors(s) if _in_range(t[1]))
        except GravitasError:
            return None
        if not nxt:
            return depth
        frontier = nxt
    return None


@settings(max_examples=12, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4))
def test_no_run_is_longer_than_the_ranking_bound(es):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    bound = ranking_bound(ts)
    longest = _longest_run(ts)
    if bound is not None and longest is not None:
        assert longest <= bound[0], bound[1]


test_no_run_is_longer_than_the_ranking_bound_many = slow_twin(
    test_no_run_is_longer_than_the_ranking_bound, max_examples=60
)


def _once_and_counted() -> TransitionSystem:
    """Two once-only tasks (flags d[0], d[1]) and one counted by x (0 up to 4) in a loop, then the way out."""
    def once(i):
        flag = Index(Name("d"), Const(i))
        return Edge(0, 0, f"t{i}", guard=eq(flag, False), update=Block((Assign(flag, "=", Const(True)),)))

    inc = Block((Assign(Name("x"), "+=", Const(1)),))
    count = Edge(0, 0, "c", guard=Binary(Op.LT, Name("x"), Const(4)), update=inc)
    return TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B")), (once(0), once(1), count, Edge(0, 1, "end")))


def test_once_flags_and_a_counter_rank_the_tasks_of_a_loop():
    # no single variable moves on every edge of the loop, their weighted sum does; at most 2 + 4 steps in
    # it, then the way out
    ts = _once_and_counted()
    bound = ranking_bound(ts)
    assert bound is not None and "weighted sum" in bound[1]
    assert _longest_run(ts) == bound[0] == 7


def test_a_loop_that_changes_nothing_has_no_ranking_bound():
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), (Edge(0, 0, "tau", tau=True),))
    assert ranking_bound(ts) is None


def _edge_by_edge(ts):
    """``ranking_bound`` asking about every edge on its own and without witnesses (the old loop's questions)."""
    from gravitas_smt.encode import bounds

    saved = bounds.GROUP_EDGES, bounds.WITNESS_STATES, bounds.WITNESS_SAMPLES
    bounds.GROUP_EDGES, bounds.WITNESS_STATES, bounds.WITNESS_SAMPLES = False, 0, 0
    try:
        return ranking_bound(ts)
    finally:
        bounds.GROUP_EDGES, bounds.WITNESS_STATES, bounds.WITNESS_SAMPLES = saved


@settings(max_examples=25, deadline=None)
@given(st.lists(edges, min_size=1, max_size=5), st.booleans())
def test_one_query_per_question_gives_the_edge_by_edge_bound(es, blocks):
    # the edges grouped by their effect and the witnesses' answers change no bound, on block systems too
    from gravitas_smt.ts.blocks import large_blocks

    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    system = large_blocks(ts, {"x"}) if blocks else ts
    try:
        expected = _edge_by_edge(system)
    except GravitasError:
        return
    assert ranking_bound(system) == expected  # these few edges: asked edge by edge (FEW_EDGES), with witnesses
    from gravitas_smt.encode import bounds

    saved = bounds.FEW_EDGES
    bounds.FEW_EDGES = 0  # every component's edges in groups (Unrolling.effects), as a large system's are
    try:
        assert ranking_bound(system) == expected
    finally:
        bounds.FEW_EDGES = saved


test_one_query_per_question_gives_the_edge_by_edge_bound_many = slow_twin(
    test_one_query_per_question_gives_the_edge_by_edge_bound, max_examples=150
)


def test_once_flags_rank_the_same_asked_edge_by_edge():
    ts = _once_and_counted()
    assert ranking_bound(ts) == _edge_by_edge(ts) == (7, ranking_bound(ts)[1])


@settings(max_examples=12, deadline=None)  # the fast tier; 40 in the slow twin below
@given(st.lists(edges, min_size=1, max_size=5), st.booleans())
def test_every_witness_is_a_step_of_the_relation_the_queries_ask(es, blocks):
    # a witness refutes a measure without a query only if the step relation (ranges, faults excluded) has it
    import z3

    from gravitas_smt.encode.bounds import step_witnesses
    from gravitas_smt.encode.unroll import Unrolling
    from gravitas_smt.encode.z3expr import value_term
    from gravitas_smt.ts.blocks import large_blocks

    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    system = large_blocks(ts, {"x"}) if blocks else ts
    u = Unrolling(system, stutter=False)
    try:
        step = [*u.ranges(0), *u.trans(0)]
    except GravitasError:
        return
    from gravitas_smt.encode import bounds

    saved, bounds.DRAW_CELLS = bounds.DRAW_CELLS, 0  # these systems have 3 cells: draw states as a grid would
    try:
        seen = step_witnesses(system, set(range(len(system.edges))), u.written)
    finally:
        bounds.DRAW_CELLS = saved
    for i, before, after in seen:
        s = z3.Solver()
        s.add(*step, u.edge(0) == i, u.loc(0) == system.edges[i].src)
        for k in (0, 1):
            for name in u.written:
                off = LAYOUT[name].offset
                for j, t in enumerate(u.state(k).vals[name]):
                    s.add(t == value_term((before, after)[k][off + j]))
        assert s.check() == z3.sat, (i, before, after)


test_every_witness_is_a_step_of_the_relation_the_queries_ask_many = slow_twin(
    test_every_witness_is_a_step_of_the_relation_the_queries_ask, max_examples=40
)
