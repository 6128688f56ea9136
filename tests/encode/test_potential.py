"""The potential (encode/potential.py): once-flags, budgets, and the optimum it must not change."""

from __future__ import annotations

import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from encode.test_unroll import ENV, LAYOUT, edges
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.encode.potential import gains_bound, potential
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.encode.z3expr import as_int
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.lang.ast import TRUE, Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import conj, eq, ge
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin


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
    inc = Block((Assign(Name("x"), "+=", Const(1)),))
    loop = TransitionSystem(LAYOUT, ENV, (Location("A"),), (  # x grows in a cycle with no once-flag
        Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=inc),))
    assert isinstance(gains_bound(loop, Name("x"), TRUE, "max"), str)
    assert bmc_reaches(loop, TRUE, Name("x"), "max").stats.extra["gains_bound"] is False


# ---------------------------------------------------------------- grouped questions == edge by edge


def _per_edge(system, objective: str, sense: str):
    """The potential's parts asked edge by edge, each question a fresh solver over the step (the loop before the
    edges were grouped): ``(ahead, flagged, costs, budgets)``, or None where it has none."""
    import networkx as nx

    from gravitas_smt.encode.bounds import location_components

    one = Unrolling(system, stutter=False, prefix="@ref:")
    step = [*one.ranges(0), *one.trans(0)]

    def ask(i, *facts, opt=None):
        s = z3.Optimize() if opt else z3.Solver()
        s.add(*step, *([one.edge(0) == i] if i is not None else []), *facts)
        if opt is None:
            return s.check()
        h = s.maximize(opt[1]) if opt[0] > 0 else s.minimize(opt[1])
        r = s.check()
        v = (s.upper(h) if opt[0] > 0 else s.lower(h)) if r == z3.sat else None
        return r, v.as_long() if v is not None and z3.is_int_value(v) else None

    def largest(i, term):
        r, v = ask(i, opt=(1, term))
        return 0 if r == z3.unsat else v

    def flag_of(i):
        s = z3.Solver()
        s.add(*step, one.edge(0) == i)
        assert s.check() == z3.sat
        m = s.model()
        for name in one.written:
            d = system.layout[name].decl
            if not d.is_bool and (d.lo is None or d.hi is None):
                continue
            for idx in range(d.size):
                x0, x1 = one.var(name, 0, idx), one.var(name, 1, idx)
                a, b = m.eval(x0, model_completion=True), m.eval(x1, model_completion=True)
                if a.eq(b) or ask(i, z3.Or(x0 != a, x1 != b)) != z3.unsat:
                    continue
                if all(ask(j, x0 != a, x1 == a) == z3.unsat for j in range(len(system.edges))):
                    return (name, idx, z3.is_true(a) if z3.is_bool(a) else a.as_long())
        return None

    sign = 1 if sense == "max" else -1
    pre, post = one.var(objective, 0), one.var(objective, 1)
    g, sccs, comp = location_components(system)
    crossing, flagged, guarded = {}, {}, {}
    for i, e in enumerate(system.edges):
        gain = largest(i, sign * (post - pre))
        if gain is None:
            return None
        if gain <= 0:
            continue
        if comp[e.src] != comp[e.dst]:
            crossing[comp[e.src], comp[e.dst]] = max(crossing.get((comp[e.src], comp[e.dst]), 0), gain)
            continue
        flag = flag_of(i)
        if flag is None:
            return None
        flagged[flag] = max(flagged.get(flag, 0), gain)
        guarded.setdefault(flag, []).append(i)
    cond = nx.condensation(nx.DiGraph(g), sccs)
    ahead = {}
    for c in reversed(list(nx.topological_sort(cond))):
        ahead[c] = max((crossing.get((c, d), 0) + ahead[d] for d in cond.successors(c)), default=0)
    def refills_of(name):
        x0, x1 = one.var(name, 0), one.var(name, 1)
        out = {}
        for j in range(len(system.edges)):
            up = largest(j, x1 - x0)
            if ask(j, x1 < x0, x1 < 0) != z3.unsat or up is None:
                return None
            flag = flag_of(j) if up > 0 else ()
            if flag is None:
                return None
            if flag:
                out[flag] = max(out.get(flag, 0), up)
        return out

    scalars = [n for n in one.written if n != objective and not system.layout[n].decl.shape
               and not system.layout[n].decl.is_bool] if flagged else []
    budgets = {n: r for n in scalars if (r := refills_of(n)) is not None}

    def least(i, res):
        r, v = ask(i, opt=(-1, one.var(res, 0) - one.var(res, 1)))
        return max(0, v) if r == z3.sat and v is not None else 0

    costs = {r: {f: min(least(i, r) for i in es) for f, es in guarded.items()} for r in budgets}
    return {loc: ahead[comp[loc]] for loc in range(len(system.locations))}, flagged, costs, budgets


def _parts(pot, system):
    if pot is None:
        return None
    ahead = {loc: v for v, locs in pot.ahead.items() for loc in locs}
    return ahead, pot.flagged, pot.costs, pot.budgets


def _once(i: int, src: int, dst: int, gain, spend: int = 1) -> Edge:
    """A once-only task: ``d[i]`` false -> true, ``x += gain``, ``y -= spend``."""
    flag = Index(Name("d"), Const(i))
    return Edge(src, dst, f"t{i}", guard=conj(eq(flag, False), ge("y", spend)),
                update=Block((Assign(flag, "=", Const(True)), Assign(Name("x"), "+=", gain),
                              Assign(Name("y"), "-=", Const(spend)))))


_gain = st.one_of(st.integers(-1, 2).map(Const), st.just(Name("c")), st.just(Binary(Op.SUB, Name("y"), Const(1))))
_tasks = st.builds(_once, st.integers(0, 1), st.integers(0, 2), st.integers(0, 2), _gain, st.integers(0, 2))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.one_of(_tasks, _tasks, edges), min_size=1, max_size=5), st.booleans(),
       st.sampled_from(["x", "y"]), st.sampled_from(["max", "min"]), st.booleans())
def test_grouped_questions_give_the_edge_by_edge_potential(es, blocks, objective, sense, at_sight):
    # grouping the edges by what they change, the witnesses' answers and the answers at sight change nothing
    from gravitas_smt.encode import potential as pot_mod
    from gravitas_smt.errors import GravitasError
    from gravitas_smt.ts.blocks import large_blocks

    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    system = large_blocks(ts, {objective}) if blocks else ts
    u = Unrolling(system)
    if objective not in u.written:
        return
    try:
        expected = _per_edge(system, objective, sense)
    except GravitasError:
        return
    saved = pot_mod.AT_SIGHT
    pot_mod.AT_SIGHT = at_sight
    try:
        got = _parts(potential(system, u, Name(objective), sense), system)
    finally:
        pot_mod.AT_SIGHT = saved
    assert got == expected


test_grouped_questions_give_the_edge_by_edge_potential_many = slow_twin(
    test_grouped_questions_give_the_edge_by_edge_potential, max_examples=150
)


def test_a_group_answers_only_for_the_edges_it_covers():
    # t0 (A -> B) and the blocked edge (A -> C, y >= 9 never holds) change x alike, t1 (C -> D) gains 3 after C:
    # the blocked edge's own answer (it never fires) leaves A the better of 2 and 0 + 3; t0's answer taken for it
    # would give 2 + 3. Inside A, two edges raise x alike; the second needs no flag, so there is no potential.
    x1 = Assign(Name("x"), "+=", Const(2))
    cross = (Edge(0, 1, "t0", update=Block((x1,))),
             Edge(0, 2, "blocked", guard=ge("y", 9), update=Block((x1,))),
             Edge(2, 3, "t1", update=Block((Assign(Name("x"), "+=", Const(3)),))))
    ts = TransitionSystem(LAYOUT, ENV, tuple(Location(n) for n in "ABCD"), cross)
    pot = potential(ts, Unrolling(ts), Name("x"), "max")
    assert pot is not None and _parts(pot, ts)[0] == {0: 3, 1: 0, 2: 3, 3: 0} == _per_edge(ts, "x", "max")[0]
    # the same task twice inside a cycle, once with its flag and once without: the second has no flag
    flag = Index(Name("d"), Const(0))
    task = Block((Assign(flag, "=", Const(True)), Assign(Name("x"), "+=", Const(1))))
    inner = (Edge(0, 0, "once", guard=eq(flag, False), update=task), Edge(0, 0, "again", update=task))
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), inner)
    assert potential(ts, Unrolling(ts), Name("x"), "max") is None is _per_edge(ts, "x", "max")
    # with the flag on both, one flag carries the gain of both
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), (inner[0], Edge(0, 0, "twice", guard=eq(flag, False),
                                                                          update=task)))
    assert potential(ts, Unrolling(ts), Name("x"), "max").flagged == {("d", 0, False): 1}


def test_edges_that_only_move_the_objective_the_other_way_need_no_solver():
    # min(x) where every edge only raises x: no gain anywhere, found from the statements (no step is encoded)
    up = Block((Assign(Name("x"), "+=", Const(1)),))
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), (Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)),
                                                             update=up),))
    u = Unrolling(ts)
    pot = potential(ts, u, Name("x"), "min")
    assert pot is not None and pot.flagged == {} and pot.ahead == {0: [0]}
    assert potential(ts, u, Name("x"), "max") is None  # x rises inside the cycle without a flag
