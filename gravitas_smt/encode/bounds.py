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
  of the location graph strictly decreases (or every one increases), or a
  weighted sum of bounded elements that does (:func:`ranking_bound`).

The ranking questions are asked with the edge left free: one query "does some
inner edge move the measure the wrong way" over the step relation, not one
per edge (a compiled CSP# process can have 60,000 block edges, and a query
over their relation takes seconds); the edges that leave the same cells are
asked about together (:func:`_deltas`), but a component of at most
:data:`FEW_EDGES` inner edges edge by edge (:func:`_deltas_by_edge`: grouping
them costs more than it saves); and steps of the first reachable states, or
where those step nowhere of states drawn in the declared ranges, run by the
interpreter, refute a candidate without any query (:class:`_Witnesses`). The
answers are those of the edge-by-edge questions (tested against them).
"""

from __future__ import annotations

import random

import networkx as nx
import z3

from .. import budget
from ..errors import GravitasError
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

    Each question is one query with the edge left free (:func:`takes_one_of`: "some inner edge moves ``v`` the
    wrong way"), not one per edge: the answers are the same, and a step relation of 60,000 blocks is asked a
    handful of times instead of 60,000.
    """
    from .unroll import Unrolling

    g, sccs, comp = location_components(ts)
    inner = [i for i, e in enumerate(ts.edges) if comp[e.src] == comp[e.dst]]
    if not inner:
        return _dag_bound(g, "the location graph has no cycle")
    u = Unrolling(ts, stutter=False)
    s = _Step(u, timeout_ms)
    any_inner = takes_one_of(u, inner)
    wit = _Witnesses(ts, set(inner), u.written)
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
        at = slice(ts.layout[name].offset, ts.layout[name].offset + d.size)
        for direction in (-1, 1):
            if wit.refutes(lambda b, a, at=at, direction=direction: (sum(a[at]) - sum(b[at])) * direction <= 0):
                continue  # an inner edge that fires moves it the other way: no query needed
            if _holds(s, any_inner, post >= pre if direction < 0 else post <= pre) == z3.unsat:
                # within a component at most (hi - lo) // step inner edges, where step is the least
                # change of the measure by any of its inner edges (>= 1, just proven)
                n = len(sccs)
                steps = {}
                for c in {comp[ts.edges[i].src] for i in inner}:
                    mine = [i for i in inner if comp[ts.edges[i].src] == c]
                    steps[c] = (hi - lo) // _least_change(s, u, mine, pre, post, direction, hi - lo)
                word = "decreases" if direction < 0 else "increases"
                what = f"sum of {name}" if d.shape else name
                return _longest(g, sccs, comp, steps, ts.initial()[0]), (
                    f"ranking: every edge inside a cycle strictly {word} {what} (range {lo}..{hi}); "
                    f"{n} components, at most {max(steps.values())} steps inside one"
                )
    return _linear_ranking_bound(ts, u, s, g, sccs, comp, inner, timeout_ms, wit)


#: whether :func:`_deltas` asks about the edges in groups (False: one by one, the old loop; for the tests)
GROUP_EDGES = True
#: how many states :func:`step_witnesses` expands, and how many edges it runs from them at most
WITNESS_STATES, WITNESS_RUNS, WITNESS_SAMPLES, WITNESS_ROUND = 64, 20_000, 64, 8
#: states are drawn only for at least this many written cells: below, a query over the relation takes about a
#: millisecond (auv_goals, 5 cells: 0.4-0.7 ms) and a round of draws more (1.3 ms); mellic03's grids have 148.
#: Swept on the corpus (docs/decisions/2026-12-18-task-bound-groups-11.md): the same from 0 to 64, 43-52x slower on
#: the grids above 148
DRAW_CELLS = 32
#: a component with at most this many inner edges is asked about edge by edge (:func:`_deltas_by_edge`); swept
#: from 0 to 64 on the corpus, the same within noise
FEW_EDGES = 8


def step_witnesses(ts, inner: set[int], written=()) -> list[tuple[int, tuple, tuple]]:
    """Every witness :class:`_Witnesses` gives: those of the reachable states, then of all its draws."""
    wit = _Witnesses(ts, inner, written)
    while wit.draw():
        pass
    return wit.seen


class _Witnesses:
    """Steps of inner edges that fire, ``seen``: ``(edge, values before, values after)`` from the first states
    reached (breadth first, at most :data:`WITNESS_STATES` of them and :data:`WITNESS_RUNS` edges run); where those
    give none and the written variables have at least :data:`DRAW_CELLS` cells, :meth:`draw` adds the steps from
    states drawn at the inner edges' sources, with the ``written`` variables drawn in their declared ranges (the
    others are the unrolling's constants; seeded: the same draws every run), :data:`WITNESS_ROUND` at a time, at
    most :data:`WITNESS_SAMPLES`.

    Each is a step of the relation the queries ask about, which is every state within the declared ranges
    (``ranges(0)``), reachable or not: the interpreter checks every write's range, and a step is kept only if no
    guard of a location on its way and no update goes wrong (the faults the unrolling excludes). So a measure
    it moves the wrong way, or a component where it changes no bounded element, needs no query: on a compiled
    process whose step relation has tens of thousands of blocks, a query takes seconds and often gives up; on a
    small grid whose initial state steps nowhere (a guard's index out of range at the border), drawn states
    answer what six queries over the relation took seconds to. A measure no witness refutes gets one more round
    (:meth:`refutes`), so one that holds costs one round of draws, not all of them; the weighted sum, asked last,
    gets the rounds left.
    """

    def __init__(self, ts, inner: set[int], written=()) -> None:
        from ..ts.blocks import BlockSystem, base_system

        self.ts, self.inner, self.written = ts, inner, set(written)
        self.base, self.blocks = base_system(ts), isinstance(ts, BlockSystem)
        self.seen: list[tuple[int, tuple, tuple]] = []
        self.runs = 0
        start = ts.initial()
        decls, layout = self.base.layout.decls, self.base.layout
        if all(d.in_range(v) for d in decls for v in start[1][layout[d.name].offset:layout[d.name].offset + d.size]):
            queue, states = [start], {start}
            while queue and len(states) <= WITNESS_STATES and self.runs < WITNESS_RUNS:
                for nxt in self._steps(*queue.pop(0)):
                    if nxt not in states:
                        states.add(nxt)
                        queue.append(nxt)
        cells = sum(layout[n].decl.size for n in self.written)  # where a query over the relation costs more
        self.left = WITNESS_SAMPLES if not self.seen and inner and cells >= DRAW_CELLS else 0
        self._rng = random.Random(0)
        self._sources = sorted({ts.edges[i].src for i in inner})
        self._start = start[1]

    def _steps(self, loc, values):
        """The steps of the system's edges from ``(loc, values)`` that go right: ``(location, values)`` after each;
        those of inner edges are added to ``seen``."""
        from ..lang.interp import evaluate, execute

        base, ts, env = self.base, self.ts, self.base.env
        try:  # the guards at the state's own location, once: each is a block's first, and their faults exclude all
            first = {j: evaluate(base.edges[j].guard, env, values) for j in base.out[loc]}
        except GravitasError:
            return
        for i in ts.out[loc]:
            self.runs += 1
            vals = values
            try:
                for k, j in enumerate(ts.edges[i].parts if self.blocks else (i,)):
                    e = base.edges[j]
                    if k:
                        for g in base.out[e.src]:  # every guard of the location is evaluated: its fault excludes
                            evaluate(base.edges[g].guard, env, vals)
                    if not (evaluate(e.guard, env, vals) if k else first[j]):
                        break
                    new = list(vals)
                    execute(e.update, env, new)
                    vals = tuple(new)
                else:
                    if i in self.inner:
                        self.seen.append((i, values, vals))
                    yield ts.edges[i].dst, vals
            except GravitasError:
                continue  # a step that goes wrong is excluded from the relation

    def draw(self) -> bool:
        """One more round of drawn states (False: none left to draw); their witnesses go to ``seen``."""
        if self.left <= 0 or self.runs >= WITNESS_RUNS:
            return False
        layout = self.base.layout
        for _ in range(min(WITNESS_ROUND, self.left)):
            self.left -= 1
            values = list(self._start)
            for d in layout.decls:
                if d.name not in self.written or (not d.is_bool and (d.lo is None or d.hi is None)):
                    continue  # a constant of the unrolling, or any value (the initial one) is in range
                o = layout[d.name].offset
                for k in range(d.size):
                    values[o + k] = self._rng.random() < 0.5 if d.is_bool else self._rng.randint(d.lo, d.hi)
            for _ in self._steps(self._rng.choice(self._sources), tuple(values)):
                pass
        return True

    def refutes(self, wrong) -> bool:
        """Whether some witness ``(before, after)`` satisfies ``wrong``; where none does, after one more round."""
        if any(wrong(b, a) for _, b, a in self.seen):
            return True
        done = len(self.seen)
        return self.draw() and any(wrong(b, a) for _, b, a in self.seen[done:])


def takes_one_of(u, edges: list[int]) -> z3.BoolRef:
    """Step 0 takes one of ``edges`` (sorted): ``lo <= edge@0 <= hi`` per run of consecutive indices (the inner
    edges of a compiled process are most of them, in a few runs); with a one-hot choice, one Bool per edge."""
    if u.choice != "int":
        return z3.Or([u.takes(0, i) for i in edges])
    e, last = u.edge(0), len(u.system.edges) - 1
    runs: list[list[int]] = []
    for i in edges:
        if runs and runs[-1][1] == i - 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    parts = []
    for lo, hi in runs:
        if lo == hi:
            parts.append(e == lo)
            continue
        within = ([e >= lo] if lo > 0 else []) + ([e <= hi] if hi < last else [])
        if not within:
            return z3.BoolVal(True)  # every edge (the step's own constraint bounds edge@0)
        parts.append(z3.And(within))
    return parts[0] if len(parts) == 1 else z3.Or(parts)


class _Step:
    """One solver over the ranges and the transition relation of step 0, asked under assumptions by every
    query below (a fresh solver per edge and measure re-asserted the relation each time: 11.7 s on a block
    system of 3 variables and a few hundred inner edges, mostly ``Solver.add``), built on the first query:
    where the witnesses answer every question (:func:`step_witnesses`), the relation is never encoded."""

    def __init__(self, u, timeout_ms: int) -> None:
        self.u, self.timeout_ms, self._solver = u, timeout_ms, None

    @property
    def solver(self) -> z3.Solver:
        if self._solver is None:
            s = z3.Solver()
            s.set("timeout", self.timeout_ms)
            s.add(*self.u.ranges(0), *self.u.trans(0))
            self._solver = s
        return self._solver


def _holds(step: _Step, *facts, model: bool = False) -> z3.CheckSatResult | z3.ModelRef:
    """``s.check()`` with ``facts`` added in a scope of their own.

    Under a time limit no scope is opened once the time is up (:class:`~gravitas_smt.budget.LimitReached`:
    a push over a large step relation takes seconds), and a query gets at most the time left (Z3 is not
    interrupted otherwise): its ``unknown`` proves nothing, as a query's own timeout. The cap applies below
    the step's own timeout (:data:`QUERY_MS` unless the caller gave another).
    With ``model``, a ``sat`` answer is the model instead.
    """
    s = step.solver
    s.set("timeout", budget.query_ms("proving a bound over the step relation", step.timeout_ms))
    s.push()
    try:
        s.add(*facts)
        r = s.check()
        return s.model() if model and r == z3.sat else r
    finally:
        s.pop()


def _longest(g: nx.MultiDiGraph, sccs: list, comp: dict, steps: dict[int, int], start: int) -> int:
    """The longest run through the component DAG from ``start``'s component: inner steps plus edges between."""
    cond = nx.condensation(nx.DiGraph(g), sccs)
    longest: dict[int, int] = {}
    for c in reversed(list(nx.topological_sort(cond))):
        longest[c] = steps.get(c, 0) + max((1 + longest[d] for d in cond.successors(c)), default=0)
    return longest[comp[start]]


def _linear_ranking_bound(ts, u, s: _Step, g, sccs, comp, inner, timeout_ms: int, wit: _Witnesses
                          ) -> tuple[int, str] | None:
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

    offsets = [ts.layout[n].offset + j for n, j, _, _ in elems]

    def no_weights(seen) -> bool:  # witnesses alone leave a component no weights (their edges' changes are theirs)
        return any(not _feasible(elems, [[a[o] - b[o] for o in offsets] for i, b, a in seen
                                         if comp[ts.edges[i].src] == c], set())
                   for c in {comp[ts.edges[i].src] for i, _, _ in seen})

    if no_weights(wit.seen):
        return None
    while wit.draw():  # the rounds left: here they stand in for queries over every inner edge
        if no_weights(wit.seen):
            return None
    pre = u.state(0).vals
    effects = None  # built for the first component with more than FEW_EDGES inner edges
    steps: dict[int, int] = {}
    for c in sorted({comp[ts.edges[i].src] for i in inner}):
        mine = [i for i in inner if comp[ts.edges[i].src] == c]
        if len(mine) <= FEW_EDGES or not GROUP_EDGES:
            found = _deltas_by_edge(s, u, elems, mine)
        else:
            effects = u.effects(0) if effects is None else effects
            found = _deltas(s, u, elems, pre, effects, mine)
        if found is None:
            return None
        deltas, varying = found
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


def _deltas(s: _Step, u, elems: list, pre: dict, effects: list, edges: list[int]
            ) -> tuple[list[list[int]], set[int]] | None:
    """The change of every element of ``elems`` by each edge of ``edges`` that fires, and the elements some
    firing edge changes by more than one amount (``varying``), for :func:`_linear_ranking_bound`; None when Z3
    does not answer, or when no weights can work (:func:`_feasible`: the answer would be None anyway).

    Edges are asked in groups, not one by one: the edges that leave the same cells (:meth:`.Unrolling.effects`)
    change each element by the same term of the state before, and a term that is a number at sight (:func:`change_of`)
    is that change wherever they fire. A group's numbers are one vector, and the groups of one vector are asked once
    whether one of them fires. The other groups: a model of one of them firing gives the amounts, and a query
    whether one of its edges changes an element by another amount either proves them or shows that some element
    varies within the group; then the group is halved (down to one edge, where the element varies as the old
    edge-by-edge loop said). The vectors are those of the edges that fire, each once, sorted (the weights
    :func:`_linear_ranking_bound` finds do not depend on the order edges were asked in).
    """
    groups: dict[tuple, list[int]] = {}
    terms: dict[int, list] = {}
    for i in edges:
        vals = effects[i]
        dt = terms.get(id(vals))
        if dt is None:
            dt = terms[id(vals)] = [change_of(vals[n][j], pre[n][j]) for n, j, _, _ in elems]
        groups.setdefault(tuple(t.get_id() for t in dt) if GROUP_EDGES else (i,), []).append(i)
    by_vector: dict[tuple[int, ...], list[int]] = {}
    symbolic: list[list[int]] = []
    for members in groups.values():
        dt = terms[id(effects[members[0]])]
        if GROUP_EDGES and all(z3.is_int_value(t) for t in dt):
            by_vector.setdefault(tuple(t.as_long() for t in dt), []).extend(members)
        else:
            symbolic.append(members)
    deltas: list[list[int]] = []
    varying: set[int] = set()
    for vector, members in by_vector.items():
        r = _holds(s, takes_one_of(u, sorted(members)))
        if r == z3.sat:
            deltas.append(list(vector))
            if not _feasible(elems, deltas, varying):
                return None
        elif r != z3.unsat:
            return None
    todo = [sorted(m) for m in reversed(symbolic)]
    while todo:
        members = todo.pop()
        dt = terms[id(effects[members[0]])]
        fires = takes_one_of(u, members)
        delta = _amounts(s, fires, dt)
        if not isinstance(delta, list):
            if delta == z3.unsat:
                continue  # none of them fires
            return None
        split = False
        while True:  # which elements can change by another amount
            open_ = [v for v in range(len(elems)) if v not in varying and not z3.is_int_value(dt[v])]
            other = _other_amounts(s, fires, dt, delta, open_)
            if other is None:
                return None
            if not other:
                break
            if len(members) > 1:  # by one edge or between two: ask each half
                todo += [members[len(members) // 2:], members[:len(members) // 2]]
                split = True
                break
            varying |= other
        if split:
            continue
        deltas.append(delta)
        if not _feasible(elems, deltas, varying):
            return None
    return [list(d) for d in sorted({tuple(d) for d in deltas})], varying  # each once, in one order


def _deltas_by_edge(s: _Step, u, elems: list, edges: list[int]) -> tuple[list[list[int]], set[int]] | None:
    """:func:`_deltas` asked one edge at a time, over the change ``after - before`` of every element (no
    :meth:`.Unrolling.effects`: its substitution took 1.9-2.5 s on mellic03's 4-block grids, where the old loop
    answered in one query): a model of the edge firing gives its amounts, a query whether it changes an element
    by another amount proves them or marks the element ``varying``. The same answers as the groups'."""
    def term(k: int, name: str, j: int):
        t = u.state(k).vals[name][j]
        return z3.If(t, 1, 0) if z3.is_bool(t) else t

    diffs = [term(1, n, j) - term(0, n, j) for n, j, _, _ in elems]
    deltas: list[list[int]] = []
    varying: set[int] = set()
    for i in edges:
        fires = takes_one_of(u, [i])
        delta = _amounts(s, fires, diffs)
        if not isinstance(delta, list):
            if delta == z3.unsat:
                continue  # the edge never fires
            return None
        while True:  # which elements can change by another amount
            other = _other_amounts(s, fires, diffs, delta, [v for v in range(len(elems)) if v not in varying])
            if other is None:
                return None
            if not other:
                break
            varying |= other
        deltas.append(delta)
        if not _feasible(elems, deltas, varying):
            return None
    return [list(d) for d in sorted({tuple(d) for d in deltas})], varying


def _amounts(s: _Step, fires, terms: list) -> list[int] | z3.CheckSatResult:
    """The amounts of ``terms`` in a model of ``fires`` (Z3's answer where it gives no model)."""
    m = _holds(s, fires, model=True)
    return [m.eval(t, model_completion=True).as_long() for t in terms] if isinstance(m, z3.ModelRef) else m


def _other_amounts(s: _Step, fires, terms: list, delta: list[int], open_: list[int]) -> set[int] | None:
    """The elements of ``open_`` whose term takes another amount than ``delta``'s in a model of ``fires``: empty
    where none can (unsat), None where Z3 does not answer."""
    m = _holds(s, fires, z3.Or([terms[v] != delta[v] for v in open_]) if open_ else z3.BoolVal(False), model=True)
    if m == z3.unsat:
        return set()
    if not isinstance(m, z3.ModelRef):
        return None
    return {v for v in open_ if m.eval(terms[v], model_completion=True).as_long() != delta[v]}


def _feasible(elems: list, deltas: list[list[int]], varying: set[int]) -> bool:
    """Whether weights in ``-16..16`` of the elements not ``varying`` can decrease along every one of ``deltas``:
    more deltas and more varying elements only take candidates away, so False answers the component early."""
    use = [v for v in range(len(elems)) if v not in varying and any(d[v] for d in deltas)]
    rows = {tuple(d[v] for v in use) for d in deltas}  # each change once (witnesses repeat them)
    if not use or not all(any(r) for r in rows):
        return False  # a step that changes none of the weighted elements cannot decrease their sum
    chk = z3.Solver()
    chk.set("timeout", QUERY_MS)
    cs = [z3.Int(f"@rank_c{v}") for v in use]
    chk.add(*(z3.And(c >= -16, c <= 16) for c in cs))
    chk.add(*(z3.Sum([c * x if x not in (1, -1) else c if x == 1 else -c for c, x in zip(cs, r, strict=True) if x])
              <= -1 for r in rows))
    return chk.check() != z3.unsat


def change_of(after, before):
    """``after - before`` as a term, a number where it is one at sight: the same term, two numbers, or ``before``
    plus or minus a number (``z3.simplify`` of every element's change measured 6 ms a term on a 12x12 grid's
    symbolic writes, more than the queries it saves)."""
    if after.eq(before):
        return z3.IntVal(0)
    if z3.is_bool(after):
        if (z3.is_true(after) or z3.is_false(after)) and (z3.is_true(before) or z3.is_false(before)):
            return z3.IntVal(int(z3.is_true(after)) - int(z3.is_true(before)))
        return _as_int(after) - _as_int(before)
    if z3.is_int_value(after) and z3.is_int_value(before):
        return z3.IntVal(after.as_long() - before.as_long())
    if (z3.is_add(after) or z3.is_sub(after)) and after.num_args() == 2:
        a, b = after.arg(0), after.arg(1)
        if a.eq(before) and z3.is_int_value(b):
            return z3.IntVal(b.as_long() if z3.is_add(after) else -b.as_long())
        if b.eq(before) and z3.is_int_value(a) and z3.is_add(after):
            return z3.IntVal(a.as_long())
    return after - before


def _as_int(t):
    return z3.If(t, 1, 0) if z3.is_bool(t) else t


def _least_change(s: _Step, u, edges: list[int], pre, post, direction: int, width: int) -> int:
    """The largest ``step`` (at most ``width``) such that every edge of ``edges`` moves the measure by at least
    ``step``: a bisection, one query per probe ("some edge of ``edges`` moves it by less"), its model's change
    the new upper end (a query that does not answer lowers it as a failed probe)."""
    lo, hi = 1, max(1, width)  # 1 holds (the ranking check); find the largest that does
    some = takes_one_of(u, edges)
    change = pre - post if direction < 0 else post - pre
    while lo < hi:
        mid = (lo + hi + 1) // 2
        r = _holds(s, some, change < mid, model=True)
        if r == z3.unsat:
            lo = mid
        elif isinstance(r, z3.ModelRef):
            hi = max(lo, r.eval(change, model_completion=True).as_long())
        else:
            hi = mid - 1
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
    if timeout_ms or budget.remaining() is not None:  # Z3 is not stopped by the budget's ticks: its time left
        s.set("timeout", budget.query_ms("searching for a loop-free path (the recurrence diameter)",
                                         timeout_ms or 1 << 30))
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
