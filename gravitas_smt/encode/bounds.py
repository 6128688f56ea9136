"""Sound bounds on plan length, each with the argument that gave it.

A bound ``K`` is *complete* when every reachable state (and so every plan's
end state) is reachable within ``K`` steps; with the stutter step of
:mod:`.unroll`, a goal at step ``K`` then covers every plan, so an optimum at
``K`` is optimal over all plans and unsatisfiability at ``K`` proves that no
plan exists. The arguments:

- any transition system: the *recurrence diameter* — if no loop-free path
  (pairwise distinct states) of length ``k + 1`` exists, every reachable
  state is reachable within ``k`` steps (:func:`loop_free_bound`, checked by
  Z3 on the unrolling without stutter);
- any transition system: a *ranking measure* — a bounded variable (or the sum
  of a bounded array) that every edge inside a strongly connected component
  of the location graph strictly decreases (or every one increases), checked
  edge by edge by Z3 (:func:`ranking_bound`).
"""

from __future__ import annotations

import networkx as nx
import z3

from .. import budget
from ..ts.system import TransitionSystem, location_components

#: milliseconds a bound's query may take by default (its unknown proves nothing)
QUERY_MS = 2000


def ranking_bound(ts: TransitionSystem, timeout_ms: int = QUERY_MS) -> tuple[int, str] | None:
    """A bound from a measure that strictly decreases (or increases) inside every cycle.

    The location graph's strongly connected components are visited in a DAG
    order; within a component every edge moves a measure ``v`` with a finite
    declared range ``lo..hi`` by at least one in the same direction, and by at
    least ``step`` (the largest such, found by bisection), so at most
    ``(hi - lo) // step`` steps are spent in one component. A run takes at most
    the longest path of the component DAG from the initial location, each
    component weighted by its steps inside, each edge between them one step.
    Returns None when no candidate works.
    """
    from .unroll import Unrolling

    g, sccs, comp = location_components(ts)
    inner = [i for i, e in enumerate(ts.edges) if comp[e.src] == comp[e.dst]]
    if not inner:
        return _dag_bound(g, "the location graph has no cycle")
    u = Unrolling(ts, stutter=False)
    s = _one_step(u, timeout_ms)
    for name in u.written:
        d = ts.layout[name].decl
        if d.is_bool and d.shape:
            lo, hi = 0, d.size
        elif d.lo is not None and d.hi is not None:
            lo, hi = d.lo * d.size, d.hi * d.size
        else:
            continue
        pre = z3.Sum([z3.If(t, 1, 0) if z3.is_bool(t) else t for t in u.state(0).vals[name]])
        post = z3.Sum([z3.If(t, 1, 0) if z3.is_bool(t) else t for t in u.state(1).vals[name]])
        for direction in (-1, 1):
            ok = True
            for i in inner:
                if _holds(s, u.edge(0) == i, post >= pre if direction < 0 else post <= pre) != z3.unsat:
                    ok = False
                    break
            if ok:
                # within a component at most (hi - lo) // step inner edges, where step is the least
                # change of the measure by any of its inner edges (>= 1, just proven)
                n = len(sccs)
                steps = {}
                for c in {comp[ts.edges[i].src] for i in inner}:
                    mine = [i for i in inner if comp[ts.edges[i].src] == c]
                    steps[c] = (hi - lo) // _least_change(s, u, mine, pre, post, direction, hi - lo)
                cond = nx.condensation(nx.DiGraph(g), sccs)
                longest: dict[int, int] = {}
                for c in reversed(list(nx.topological_sort(cond))):
                    longest[c] = steps.get(c, 0) + max((1 + longest[d] for d in cond.successors(c)), default=0)
                word = "decreases" if direction < 0 else "increases"
                what = f"sum of {name}" if d.shape else name
                return longest[comp[ts.initial()[0]]], (
                    f"ranking: every edge inside a cycle strictly {word} {what} (range {lo}..{hi}); "
                    f"{n} components, at most {max(steps.values())} steps inside one"
                )
    return _linear_ranking_bound(ts, u, s, g, sccs, comp, inner, timeout_ms)


def _one_step(u, timeout_ms: int) -> z3.Solver:
    """One solver over the ranges and the transition relation of step 0, asked under assumptions by every
    query below (a fresh solver per edge and measure re-asserted the relation each time: 11.7 s on a block
    system of 3 variables and a few hundred inner edges, mostly ``Solver.add``)."""
    s = z3.Solver()
    s.set("timeout", timeout_ms)
    s.add(*u.ranges(0), *u.trans(0))
    return s


def _holds(s: z3.Solver, *facts) -> z3.CheckSatResult:
    """``s.check()`` with ``facts`` added in a scope of their own.

    Under a time limit no scope is opened once the time is up (:class:`~gravitas_smt.budget.LimitReached`:
    a push over a large step relation takes seconds), and a query gets at most the time left (Z3 is not
    interrupted otherwise): its ``unknown`` proves nothing, as a query's own timeout. Time left only
    shrinks, so the cap is only ever lowered; it applies below :data:`QUERY_MS`, the callers' default.
    """
    left = budget.remaining()
    if left is not None:
        budget.tick("proving a bound over the step relation", every=1)
        if left * 1000 < QUERY_MS:
            s.set("timeout", max(1, int(left * 1000)))
    s.push()
    try:
        s.add(*facts)
        return s.check()
    finally:
        s.pop()


def _longest(g: nx.MultiDiGraph, sccs: list, comp: dict, steps: dict[int, int], start: int) -> int:
    """The longest run through the component DAG from ``start``'s component: inner steps plus edges between."""
    cond = nx.condensation(nx.DiGraph(g), sccs)
    longest: dict[int, int] = {}
    for c in reversed(list(nx.topological_sort(cond))):
        longest[c] = steps.get(c, 0) + max((1 + longest[d] for d in cond.successors(c)), default=0)
    return longest[comp[start]]


def _linear_ranking_bound(ts, u, s: z3.Solver, g, sccs, comp, inner, timeout_ms: int) -> tuple[int, str] | None:
    """A bound from a weighted sum of bounded variables that every edge inside a cycle strictly decreases.

    Per component: each inner edge changes each element ``v`` of a bounded
    variable by a constant ``delta[e][v]`` (Z3 proves it constant wherever the
    edge fires; elements some edge changes otherwise are left out); integer
    weights ``c`` with ``sum_v c[v] * delta[e][v] <= -1`` for every inner edge
    are found by ``z3.Optimize`` minimising ``sum_v |c[v]| * (hi[v] - lo[v])``,
    the range of the measure ``sum_v c[v] * v``. That range over the least
    decrease of any inner edge bounds the steps inside the component (once-flags,
    counters and resources spent by constant amounts: the GTN template's
    tasks). Returns None when a component has no such measure.
    """
    elems: list[tuple[str, int, int, int]] = []  # (name, index, lo, hi)
    for name in u.written:
        d = ts.layout[name].decl
        if d.is_bool:
            lo, hi = 0, 1
        elif d.lo is not None and d.hi is not None:
            lo, hi = d.lo, d.hi
        else:
            continue
        elems += [(name, j, lo, hi) for j in range(d.size)]
    if not elems:
        return None

    def term(k: int, name: str, j: int):
        t = u.state(k).vals[name][j]
        return z3.If(t, 1, 0) if z3.is_bool(t) else t

    diffs = [term(1, n, j) - term(0, n, j) for n, j, _, _ in elems]
    steps: dict[int, int] = {}
    for c in {comp[ts.edges[i].src] for i in inner}:
        deltas: list[list[int]] = []
        varying: set[int] = set()
        for i in (i for i in inner if comp[ts.edges[i].src] == c):
            s.push()
            try:
                s.add(u.edge(0) == i)
                r = s.check()
                if r == z3.unsat:
                    continue  # the edge never fires
                if r != z3.sat:
                    return None
                m = s.model()
                delta = [m.eval(x, model_completion=True).as_long() for x in diffs]
                while True:  # which elements can change by another amount
                    open_ = [v for v in range(len(elems)) if v not in varying]
                    s.push()
                    try:
                        s.add(z3.Or([diffs[v] != delta[v] for v in open_]) if open_ else z3.BoolVal(False))
                        r = s.check()
                        if r == z3.unsat:
                            break
                        if r != z3.sat:
                            return None
                        m2 = s.model()
                        varying |= {v for v in open_ if m2.eval(diffs[v], model_completion=True).as_long() != delta[v]}
                    finally:
                        s.pop()
            finally:
                s.pop()
            deltas.append(delta)
        if not deltas:
            continue
        use = [v for v in range(len(elems)) if v not in varying and any(dl[v] for dl in deltas)]
        opt = z3.Optimize()
        opt.set("timeout", timeout_ms)
        cs = {v: z3.Int(f"@rank_c{v}") for v in use}
        width = []
        for v in use:
            a = z3.Int(f"@rank_a{v}")
            opt.add(a >= cs[v], a >= -cs[v], cs[v] >= -16, cs[v] <= 16)
            width.append(a * (elems[v][3] - elems[v][2]))
        for dl in deltas:
            opt.add(z3.Sum([cs[v] * dl[v] for v in use] or [z3.IntVal(0)]) <= -1)
        opt.minimize(z3.Sum(width or [z3.IntVal(0)]))
        if opt.check() != z3.sat:
            return None
        m = opt.model()
        w = {v: m.eval(cs[v], model_completion=True).as_long() for v in use}
        span = sum(abs(w[v]) * (elems[v][3] - elems[v][2]) for v in use)
        least = min(-sum(w[v] * dl[v] for v in use) for dl in deltas)
        steps[c] = span // least
    total = _longest(g, sccs, comp, steps, ts.initial()[0])
    return total, (
        f"ranking: a weighted sum of bounded variables (once-flags, counters) strictly decreases "
        f"along every edge inside a cycle; {len(sccs)} components, at most {max(steps.values(), default=0)} "
        "steps inside one"
    )


def _least_change(s: z3.Solver, u, edges: list[int], pre, post, direction: int, width: int) -> int:
    """The largest ``step`` such that every edge of ``edges`` moves the measure by at least ``step``."""
    lo, hi = 1, max(1, width)  # 1 holds (the ranking check); find the largest that does
    while lo < hi:
        mid = (lo + hi + 1) // 2
        holds = True
        for i in edges:
            if _holds(s, u.edge(0) == i, post > pre - mid if direction < 0 else post < pre + mid) != z3.unsat:
                holds = False
                break
        lo, hi = (mid, hi) if holds else (lo, mid - 1)
    return lo


def _dag_bound(g: nx.MultiDiGraph, why: str) -> tuple[int, str]:
    return nx.dag_longest_path_length(nx.DiGraph(g)), f"{why}: longest location path"


def loop_free_bound(ts: TransitionSystem, k: int, timeout_ms: int | None = None) -> bool | None:
    """True when no loop-free path of length ``k + 1`` exists from the initial state.

    Then every reachable state is reachable within ``k`` steps (recurrence
    diameter). False when such a path exists, None when Z3 gives up.
    """
    from .unroll import Unrolling

    u = Unrolling(ts, stutter=False, prefix="lf_")
    s = z3.Solver()
    if timeout_ms:
        s.set("timeout", timeout_ms)
    s.add(u.init())
    for j in range(k + 1):
        s.add(*u.trans(j))
    keys = [_key(u, j) for j in range(k + 2)]
    for a in range(k + 2):
        for b in range(a + 1, k + 2):
            s.add(z3.Or([x != y for x, y in zip(keys[a], keys[b], strict=True)]))
    r = s.check()
    if r == z3.unsat:
        return True
    if r == z3.sat:
        return False
    return None


def _key(u, j: int) -> list:
    # hvars included: a path that differs only in hidden values is still loop-free in the real
    # semantics, so leaving them out could end the deepening too early
    return [u.loc(j)] + [t for n in u.written for t in u.state(j).vals[n]]
