"""The certificate's bound cases by groups of edges (encode/cert_groups.py): exactly the edges the edge-by-edge
check leaves open are sent to it, the verdict is the edge-by-edge one, and a group keyed too coarsely is caught."""

from __future__ import annotations

import pytest
import z3
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import cert_cases, unroll
from gravitas_smt.encode.cert_edges import EdgeSteps
from gravitas_smt.encode.cert_groups import GroupCases
from gravitas_smt.encode.certificate import _knapsack, prove, search
from gravitas_smt.encode.potential import GainsBound, by_location, gains_bound
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.errors import GravitasError
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.lang.ast import Name
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.ts.resources import analyse
from gravitas_smt.ts.system import Location, TransitionSystem
from tests._twins import slow_twin

from .test_bmc import goals
from .test_certificate import tasks
from .test_unroll import ENV, LAYOUT, edges

_X = Name("x")


def _proposal(es, goal, sense, shift: int):
    """A random system's certificate proposal: the search's R and ``opt + shift`` (None where there is none)."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    gb = gains_bound(ts, _X, goal, sense)
    if not isinstance(gb, GainsBound):
        return None
    res = analyse(ts, goal, _X, sense).resources
    knap = _knapsack(ts, gb, goal, _X)
    succ: dict = {}
    try:
        found = search(ts, gb, goal, _X, None, res, knap, succ)
    except GravitasError:
        return None
    if isinstance(found, str):
        return None
    opt, _, inside, _, _ = found
    return ts, goal, gb, res, knap, succ, opt + shift, inside


def _open_edges(cases: GroupCases, edges) -> list[int]:
    """The reference: edge by edge, a fresh solver per edge, ``Base ∧ P ∧ T ∧ edge = i ∧ Base' ∧ ¬P'`` sat."""
    u = cases.u
    out = []
    for i in edges:
        s = z3.SolverFor("QF_LIA")
        s.add(*cases.b0, cases.p0, *u.trans(0), u.takes(0, i), *cases.b1, z3.Not(cases.p1))
        r = s.check()
        assert r != z3.unknown
        if r == z3.sat:
            out.append(i)
    return out


def _cases(es, table, limit, excluded, sign, shared: bool, per_edge, lie: bool = False) -> GroupCases:
    """GroupCases over a random system's one-step unrolling with the ranges as the base and a bound of the
    certificate's shape, ``P = excluded(loc) ∨ sign·x + table[loc] <= limit`` (``shared``: shared frames, where
    only a frame fixes an edge's target; ``lie``: the unrolling's effects claim every edge lowers sign·x by 1)."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(unroll, "SHARED_FRAMES", 0 if shared else 10**9)
        u = Unrolling(ts, stutter=False, prefix=f"@g{int(shared)}:")
        u.trans(0)
    if lie:
        x0 = u.var("x", 0)
        told = [{**d, "x": [x0 - sign]} for d in u.effects(0)]
        u.effects = lambda k: told

    def p(j: int) -> z3.BoolRef:
        loc = u.loc(j)
        return z3.Or(*(loc == x for x in excluded), sign * u.var("x", j) + by_location(loc, dict(enumerate(table)))
                     <= limit)

    return GroupCases(u, EdgeSteps.of(u), u.ranges(0), p(0), u.ranges(1), p(1), None, per_edge)


_bounds = (st.lists(st.integers(-3, 3), min_size=3, max_size=3), st.integers(-2, 4),
           st.sets(st.integers(0, 2), max_size=1), st.sampled_from([1, -1]), st.booleans())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(tasks, edges), min_size=1, max_size=6), *_bounds)
def test_groups_send_exactly_the_edges_the_edge_by_edge_check_leaves_open(es, table, limit, excluded, sign,
                                                                          shared):
    """Random systems (once-flagged tasks with a budget, and the unrolling tests' edges) and bounds whose table
    differs by location: the edges a group query cannot close, and only they, go to the edge-by-edge path (each
    then counted closed, so that its group is asked again)."""
    sent: list = []
    cases = _cases(es, table, limit, excluded, sign, shared, sent.append)
    assert cases.run(range(len(es))) is None
    assert sorted(sent) == _open_edges(cases, range(len(es)))


test_groups_send_exactly_the_edges_the_edge_by_edge_check_leaves_open_many = slow_twin(
    test_groups_send_exactly_the_edges_the_edge_by_edge_check_leaves_open, max_examples=300)


@settings(max_examples=15, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=5), goals, st.sampled_from(["max", "min"]), st.integers(-1, 1))
def test_grouped_and_edge_by_edge_proofs_agree(es, goal, sense, shift):
    """The whole proof with every system grouped and without groups: the same verdict, and a proven value is
    never beaten by the explicit engine's optimum."""
    proposal = _proposal(es, goal, sense, shift)
    assume(proposal is not None)
    ts, goal, gb, res, knap, succ, opt, inside = proposal
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cert_cases, "GROUP_EDGES", 0)
        grouped = prove(ts, gb, goal, _X, opt, inside, res, None, knap, succ)
        mp.setattr(cert_cases, "GROUPED", False)
        alone = prove(ts, gb, goal, _X, opt, inside, res, None, knap, succ)
    assert grouped[0] == alone[0], (grouped[1].get("failed"), alone[1].get("failed"))
    assert "edge_groups" in grouped[1] or "step_bound_seconds" not in grouped[1]
    if grouped[0]:
        want = reaches_optimum(ts, lambda v: evaluate(goal, ENV, v), lambda v: evaluate(_X, ENV, v), sense)
        assert want.value is not None and gb.sign * want.value <= opt


@settings(max_examples=25, deadline=None)
@given(st.lists(st.one_of(tasks, edges), min_size=1, max_size=6), *_bounds)
def test_effects_the_step_does_not_say_are_not_trusted(es, table, limit, excluded, sign, shared):
    """The unrolling's effects replaced by a lie (every edge lowers ``sign·x`` by 1, which would close the bound's
    case of every edge whose table does not grow): the groups are checked against the step's own
    equations, so the lie only costs queries over the relation, never an edge closed that is open."""
    sent: list = []
    cases = _cases(es, table, limit, excluded, sign, shared, sent.append, lie=True)
    assert cases.run(range(len(es))) is None
    assert sorted(sent) == _open_edges(cases, range(len(es)))
