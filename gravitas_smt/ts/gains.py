"""How much an objective can still gain from a concrete state: the analysis behind an admissible bound.

For ``reaches goal with max(v)`` (``min``: the same for ``-v``) over a scalar
integer ``v``, :func:`analyse_gains` finds, once per query, what every run from a
state ``s`` to a goal state can add to ``v`` at most; :meth:`Gains.bound` then
gives, for a concrete ``s``, a value no goal state reachable from ``s`` exceeds.
It is the concrete counterpart of :mod:`gravitas_smt.encode.potential`'s
symbolic potential (once-flags, crossings of the component DAG, budgets as a
knapsack), without Z3, a stage before both engines so that either can use it.

The pieces, each an over-approximation (when in doubt: no bound):

- *projections*: for a few cells (flat positions of small-domain variables) the
  values they take together at each location, by abstract reachability over
  the location graph, every other variable unknown (guard conjuncts over other
  cells assumed to hold, writes from them giving every value). Every largest
  gain and least cost below is taken over these values, with the edge's own
  guard conjuncts over them, so a survey's leg to area ``i`` never counts the
  free "leg" from ``i``'s own corner, where ``i`` is already done.
- each edge's largest gain ``hi`` of ``v`` (its writes must be ``v += e``, ``v -= e``
  with ``e`` over projected cells and constants, or else only move ``v`` the other
  way, from the statements alone: :func:`.effects.gains_nothing`, and then ``hi`` is 0,
  e.g. ``cost = cost + 1; if (...) { cost = cost + 4 }`` under ``min(cost)``);
- *crossings*: an edge between two components of the location graph fires at
  most once on a run, which crosses the component DAG along one path ending in
  a component where the goal may hold (its conjuncts over one cell checked on
  the projection); ``ahead(loc)`` is the heaviest such path (negative crossings
  included: they must be paid), ``least_r(loc)`` the cheapest in a budget ``r``;
  no such path: no goal state is reachable (the bound is None);
- *once-flags*: an edge with ``hi > 0`` inside a component must close a flag,
  a cell ``f`` with ``f == a`` whenever it fires (a guard conjunct, or the
  projection of ``f`` at its source) that it sets to a constant ``b != a``,
  while no edge ever writes ``a`` into ``f``: it fires at most once, and never
  once ``f != a``. Closing ``f`` from a location that is not the source of one
  of its closing edges (its *region*) needs an entry edge into the region
  first, fired while ``f`` is still open, whose gain (negative: a leg) and cost
  must be paid too. Where the entry edges read one projected cell ``x`` (the
  position), they are tabled per value of ``x``, and a state limits ``x`` at
  the entry to its own value or one that an edge still able to fire writes
  (an edge that needs a flag open cannot fire once it is closed): the legs
  still possible, not every leg of the mission;
- *budgets*: scalar integers with a finite lower bound that no edge raises;
  a run spends at most ``r - lo`` of one, at least ``least_r`` of it on
  crossings and, for each flag it closes, the least cost of its closing (and
  entry) edges. Each edge's cost counts in one role only (a crossing, or the
  closing or entry edge of one flag); one with several roles counts as free
  (and its gain as no less than 0) in all but its crossing role.

- *tabled crossings*: a crossing whose gain and costs read one projected cell
  ``x`` (a last leg home from wherever the run left off) is tabled per value of
  ``x``; from a state it fires with ``x`` at the state's own value or one that
  an edge still able to fire writes before it (as for entries), so ``ahead``
  and ``least`` are redone per state over the component DAG with the best gain
  and least costs over those values (a crossing no such value lets fire is not
  crossed).

Then ``bound(s) = v + ahead(loc) + K`` where ``K`` is, for every budget,
Martello and Toth's bound of the 0/1 knapsack of the open flags (values their
net gains, weights their least costs, capacity what is left after the
crossings), the least over the budgets: every run closes a set of flags that
fits every budget, and gains at most the sum of their net gains. The knapsack
curve is cached per location and values of the flags and ``x``. Where the flags are entered through one
position cell, :mod:`.route` tightens it by an assignment relaxation of the entries (each value of the
position read by one charged step only), solved only when the knapsack's bound is above the caller's
``floor``; :meth:`Gains.bound` is the least of both. Soundness needs runs without range faults,
which the caller (:mod:`gravitas_smt.explicit.bound`) checks.
"""

from __future__ import annotations

import itertools
import sys
from bisect import bisect_right
from dataclasses import dataclass
from math import floor as floor_
from operator import add, itemgetter

import networkx as nx

from ..budget import remaining, tick
from ..errors import SemanticError
from ..lang.ast import TRUE, Assign, Block, Const, Expr, Index, Local, Name
from ..lang.build import conjuncts
from ..lang.codegen import compile_expr
from ..lang.interp import c_div, c_mod
from ..lang.subst import free_names, substitute, target_name, written_names
from ..lang.walk import children
from .effects import gains_nothing
from .system import TransitionSystem, location_components

#: a cell whose declared range is wider than this is not projected
MAX_DOMAIN = 512
#: at most this many value tuples per location in one projection
MAX_TUPLES = 20_000
#: whether the assignment relaxation over a position cell (:mod:`.route`) tightens the bound where it applies
ROUTE = True
_TOP = object()


#: the route relaxation's solver (SciPy's optimiser, imported by :mod:`.route` on its first assignment), and the
#: time left under which a route is not built while it is not loaded yet
_ROUTE = "scipy.optimize"
ROUTE_IMPORT_SECONDS = 1.0
#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing (:func:`tick`)
_WHERE = "analysing the gains bound"


class NoBound(Exception):
    """The analysis cannot bound what the objective may still gain; ``reason`` says why."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


@dataclass(frozen=True, slots=True)
class Flag:
    """A once-flag: ``cell == open`` until one of its closing edges fires (their sources: ``region``).

    ``entry_gain`` and ``entry_cost`` (per budget) bound an entry edge into the
    region from anywhere; where the entry edges read one projected cell
    ``x``, ``tables`` give them per value of ``x`` (``{p: (gain, costs)}``,
    only values possible there) and ``groups`` the values later edges may
    write into ``x`` before the entry, keyed by the flags those edges need open.
    """

    cell: int
    open: object
    name: str
    region: frozenset[int]
    gain: int  # largest gain of a closing edge
    cost: tuple[int, ...]  # per budget: least cost of a closing edge
    entry_gain: int  # largest gain of an entry edge
    entry_cost: tuple[int, ...]  # per budget: least cost of an entry edge
    x: int | None = None
    tables: dict | None = None
    groups: tuple = ()


@dataclass(frozen=True, slots=True)
class Budget:
    name: str
    cell: int
    lo: int


class Gains:
    """The analysis of one query: :meth:`bound` on a concrete state."""

    def __init__(self, cell: int, sign: int, flags: tuple[Flag, ...], budgets: tuple[Budget, ...],
                 ahead: list[int | None], least: list[tuple[int, ...]], dag=None) -> None:
        self.cell, self.sign, self.flags, self.budgets = cell, sign, flags, budgets
        self.ahead, self.least = ahead, least
        #: (component of each location, per component from which a tabled crossing is reachable the components
        #: to redo in reverse topological order, goal components, per component its crossings (target component,
        #: gain, costs, (x, table, const, single, multi) or None), the static best gains and least costs)
        self.dag = dag
        self._curves: dict = {}
        xs = sorted({f.x for f in flags if f.x is not None}
                    | ({t[3][0] for row in dag[3].values() for t in row if t[3]} if dag else set()))
        self._xpos = {c: i for i, c in enumerate(xs)}
        keys = [f.cell for f in flags] + xs
        if len(keys) > 1:
            self._key = itemgetter(*keys)
        else:
            self._key = (lambda v, k=keys[0]: (v[k],)) if keys else (lambda v: ())
        self.computed = 0
        self._prep = self._prepare()
        self._parts: dict[tuple, tuple] = {}
        self._xparts: dict[tuple, dict] = {}
        self._tabs = [t[3] for row in dag[3].values() for t in row if t[3] is not None] if dag else []
        n = len(flags)
        #: per flag: (index, region, gain, cost, (value, cost) of an entry from anywhere, position of x in the key)
        self._rowdata = [
            (k, f.region, f.gain, f.cost, (f.gain + f.entry_gain, tuple(map(add, f.cost, f.entry_cost))),
             None if f.x is None else n + self._xpos[f.x], f.tables)
            for k, f in enumerate(flags)
        ]
        self.cells: Cells | None = None
        self.proj: Projections | None = None
        #: the assignment relaxation over the position cell (:mod:`.route`), where it applies
        self.route = None
        #: why there is no route relaxation (None: there is one)
        self.route_reason: str | None = None
        self._routes: dict = {}

    def _prepare(self) -> list:
        """Per flag with tables: the entry's best gain and least costs over the values each group writes,
        the single-flag groups sorted (best first) so that the first open one answers."""
        nb = len(self.budgets)
        out = []
        for f in self.flags:
            if f.x is None:
                out.append(None)
                continue
            tab = f.tables
            const_g, const_c = None, None
            single_g, single_c, multi = [], [[] for _ in range(nb)], []
            for need, vals in f.groups:
                hits = [tab[p] for p in vals if p in tab]  # type: ignore[index, operator]
                if not hits:
                    continue
                gv = max(h[0] for h in hits)
                cv = tuple(min(h[1][j] for h in hits) for j in range(nb))
                if not need:
                    const_g = gv if const_g is None else max(const_g, gv)
                    const_c = cv if const_c is None else tuple(map(min, const_c, cv))
                elif len(need) == 1:
                    (g,) = need
                    single_g.append((gv, g))
                    for j in range(nb):
                        single_c[j].append((cv[j], g))
                else:
                    multi.append((need, gv, cv))
            single_g.sort(key=lambda t: -t[0])
            for row in single_c:
                row.sort()
            out.append((const_g, const_c, single_g, single_c, multi))
        return out

    def _crossings(self, loc: int, key: tuple) -> tuple[int | None, tuple[int, ...]]:
        """``ahead`` and ``least`` at ``loc`` for these flag and x values: a tabled crossing takes its best gain
        and least costs over the values its x may still have when it fires (its own, or one that an edge still
        able to fire writes before it); one that no such value lets fire is not crossed."""
        comp, below, goal_comp, out, static_best, static_cheap = self.dag
        at = comp[loc]
        order = below.get(at)
        if order is None:
            return static_best[at], static_cheap[at] or (0,) * len(self.budgets)
        n, nb = len(self.flags), len(self.budgets)
        is_open, _ = self._open_part(key[:n])
        xpart = self._xparts.get(key[:n])
        if xpart is None:  # per tabled crossing: the best gain and least costs over what open edges write
            xpart = self._xparts[key[:n]] = {}
            for tab in self._tabs:
                _, _, const, single, multi = tab
                hits = [*const, *(row[1:] for row in single if is_open[row[0]]),
                        *(row[1:] for row in multi if all(is_open[k] for k in row[0]))]
                xpart[id(tab)] = (max(h[0] for h in hits), tuple(min(h[1][j] for h in hits) for j in range(nb))) \
                    if hits else None
        xpos = self._xpos
        best: dict = dict(static_best)
        cheap: dict = dict(static_cheap)
        for cc in order:
            b = 0 if cc in goal_comp else None
            ch = (0,) * nb if cc in goal_comp else None
            for d, g, c, tab in out[cc]:
                if best[d] is None:
                    continue
                if tab is not None:
                    e = _join(tab[1].get(key[n + xpos[tab[0]]]), xpart[id(tab)])
                    if e is None:
                        continue
                    g, c = e
                v = g + best[d]
                b = v if b is None or v > b else b
                w = tuple(map(add, c, cheap[d]))
                ch = w if ch is None else tuple(map(min, ch, w))
            best[cc], cheap[cc] = b, ch
        return best[at], cheap[at] or (0,) * nb

    def _open_part(self, fkey: tuple) -> tuple[list[bool], list]:
        """For these flag values: which flags are open, and per tabled flag the best entry gain and least
        costs over the values that edges still able to fire write into its x (None: none), cached."""
        hit = self._parts.get(fkey)
        if hit is not None:
            return hit
        flags, prep = self.flags, self._prep
        n = len(flags)
        is_open = [fkey[k] == flags[k].open for k in range(n)]
        part: list = [None] * n
        for k in range(n):
            if not is_open[k] or prep[k] is None:
                continue
            const_g, const_c, single_g, single_c, multi = prep[k]
            eg, ec = const_g, list(const_c) if const_c is not None else [None] * len(single_c)
            for gv, g in single_g:
                if is_open[g]:
                    eg = gv if eg is None else max(eg, gv)
                    break
            for j, row in enumerate(single_c):
                for cv, g in row:
                    if is_open[g]:
                        ec[j] = cv if ec[j] is None else min(ec[j], cv)
                        break
            for need, gv, cv in multi:
                if all(is_open[g] for g in need):
                    eg = gv if eg is None else max(eg, gv)
                    ec = [c if e is None else min(e, c) for e, c in zip(ec, cv, strict=True)]
            if eg is not None:
                part[k] = (eg, tuple(ec))
        hit = self._parts[fkey] = (is_open, part)
        return hit

    def _items(self, loc: int, key: tuple) -> list[tuple[int, tuple[int, ...]]]:
        """The open flags as knapsack items ``(net gain, least costs)`` at ``loc`` with these flag and x values."""
        n = len(self.flags)
        is_open, part = self._open_part(key[:n])
        rows = []
        for k, region, gain, cost, fixed, xk, tables in self._rowdata:
            if not is_open[k]:
                continue
            if loc in region:
                value = gain
            elif xk is None:
                value, cost = fixed
            else:  # the join of the table's entry and the part (as _join), inlined: the hottest line
                a, b = tables.get(key[xk]), part[k]
                if a is None:
                    if b is None:
                        continue  # no entry into the region is possible any more
                    eg, ec = b
                elif b is None:
                    eg, ec = a
                else:
                    eg = a[0] if a[0] > b[0] else b[0]
                    ec = map(min, a[1], b[1])
                value = gain + eg
                cost = tuple(map(add, cost, ec))
            if value > 0:
                rows.append((value, cost))
        return rows

    def _curve(self, loc: int, key: tuple):
        """Per budget: (prefix weights, prefix values, next ratios) of the greedy fractional knapsack."""
        self.computed += 1
        rows = self._items(loc, key)
        if not self.budgets:
            return sum(v for v, _ in rows)
        out = []
        inf = float("inf")
        for j in range(len(self.budgets)):
            # best ratio first, ties in the rows' order (the index); the ratio is the negated key
            order = sorted([(-(v / c[j]) if c[j] > 0 else -inf, i, v, c[j]) for i, (v, c) in enumerate(rows)])
            ratio = [-k for k, _, _, _ in order]
            ws, vs = [0], [0]
            w_, v_ = 0, 0
            for _, _, v, w in order:
                w_ += w
                v_ += v
                ws.append(w_)
                vs.append(v_)
            ratio.append(0.0)
            ratio.append(0.0)
            out.append((ws, vs, ratio))
        return out

    def bound(self, state, floor: int | None = None) -> int | None:
        """An upper bound on ``sign * v`` over the goal states reachable from ``state``; None: none is.

        With a route relaxation (:mod:`.route`) the least of both, the route one solved only when the
        knapsack's bound is above ``floor`` (a caller that cuts at ``floor`` needs no tighter one there).
        """
        loc, values = state
        if self.ahead[loc] is None:
            return None
        key = self._key(values)
        ck = (loc, key)
        hit = self._curves.get(ck)
        if hit is None:
            ahead, least = self._crossings(loc, key) if self.dag is not None else (self.ahead[loc], self.least[loc])
            hit = self._curves[ck] = (None if ahead is None else self._curve(loc, key), ahead, least)
        curve, ahead, least = hit
        if ahead is None:
            return None
        base = self.sign * values[self.cell] + ahead
        if not self.budgets:
            out = base + curve
            if self.route is None or (floor is not None and out <= floor):
                return out
            return self._route(loc, values, out, None, 0.0)
        best = None
        arg, mu = None, 0.0
        for j, b in enumerate(self.budgets):
            cap = values[b.cell] - b.lo - least[j]
            if cap < 0:
                return None
            ws, vs, ratio = curve[j]
            i = bisect_right(ws, cap) - 1  # items 0..i-1 fit; item i (if any) is the critical one
            left = cap - ws[i]
            if i + 1 >= len(ws):
                got = vs[i]
                crit = 0.0  # every item fits: the budget does not bind
            else:
                # Martello and Toth's bound: without the critical item (a fraction of the next one), or
                # with it (taking back a fraction of the one before); both at least the 0/1 optimum
                without = vs[i] + left * ratio[i + 1]
                w = ws[i + 1] - ws[i]
                with_ = vs[i + 1] - (w - left) * ratio[i - 1] if i > 0 else float("-inf")
                got = max(without, with_)
                crit = ratio[i]
            if best is None or got < best:
                best, arg, mu = got, j, crit
        out = base + int(best)  # type: ignore[arg-type]
        if self.route is None or (floor is not None and out <= floor):
            return out
        return self._route(loc, values, out, arg, mu)

    def _route(self, loc: int, values, out: int, j: int | None, mu: float) -> int:
        """The least of ``out`` and the route relaxation's bound with multiplier ``mu`` on budget ``j``."""
        route = self.route
        mu = round(mu, route.decimals) if j is not None and mu != float("inf") else 0.0  # type: ignore[union-attr]
        rk = (loc, self._key(values), j, mu)  # what the relaxation reads: location, flags, x and the multiplier
        got = self._routes.get(rk, False)
        if got is False:
            got = self._routes[rk] = route.gain(loc, values, j, mu)  # type: ignore[union-attr]
        if got is None:
            return out
        if j is not None:
            b = self.budgets[j]
            got += mu * (values[b.cell] - b.lo)
        tight = self.sign * values[self.cell] + got
        tight = int(floor_(tight + 1e-6 * (1.0 + abs(tight))))  # float sums: round the relaxation up
        return tight if tight < out else out


# ------------------------------------------------------------------ cells and projections


class Cells:
    """Flat cells of a system's variables: what an expression reads, what a statement writes."""

    def __init__(self, ts: TransitionSystem) -> None:
        self.ts = ts
        lay = ts.layout
        self.written = {n for e in ts.edges for n in written_names(e.update)}
        self._reads: dict[int, tuple] = {}
        self.decl: dict[int, tuple] = {}
        for d in lay.decls:
            off = lay[d.name].offset
            for k in range(d.size):
                self.decl[off + k] = (d.name, k, d)

    def of_name(self, n: str) -> set[int]:
        """The cells of variable ``n``; none for a name that is no state variable (a block's local)."""
        if n not in self.ts.layout:
            return set()
        slot = self.ts.layout[n]
        return set(range(slot.offset, slot.offset + slot.decl.size))

    def element(self, e: Expr) -> int | None:
        """The one cell a target or element expression denotes, when it is a scalar or ``a[k]`` of a 1-D array."""
        lay = self.ts.layout
        if type(e) is Name and e.name in lay and not lay[e.name].decl.shape:
            return lay[e.name].offset
        if type(e) is Index and type(e.base) is Name and type(e.index) is Const and e.base.name in lay:
            d = lay[e.base.name].decl
            k = e.index.value
            if len(d.shape) == 1 and isinstance(k, int) and 0 <= k < d.size:
                return lay[e.base.name].offset + k
        return None

    def reads(self, e: Expr) -> set[int]:
        """The written cells ``e`` reads (every cell of an array it indexes by a non-constant)."""
        hit = self._reads.get(id(e))
        if hit is not None and hit[0] is e:  # the entry keeps e alive, so its id is not reused
            return set(hit[1])
        out = self._reads_of(e)
        self._reads[id(e)] = (e, frozenset(out))
        return out

    def _reads_of(self, e: Expr) -> set[int]:
        out: set[int] = set()
        lay = self.ts.layout

        todo = [e]
        while todo:  # an explicit stack: expressions may nest deeper than Python's frames
            x = todo.pop()
            if type(x) is Name:
                if x.name in lay and x.name in self.written:
                    out.update(self.of_name(x.name))
                continue
            if type(x) is Index:
                c = self.element(x)
                if c is not None:
                    if self.decl[c][0] in self.written:
                        out.add(c)
                    continue
            todo.extend(children(x))
        return out

    def domain(self, c: int) -> tuple | None:
        _, _, d = self.decl[c]
        if d.is_bool:
            return (False, True)
        if d.lo is None or d.hi is None or d.hi - d.lo > MAX_DOMAIN:
            return None
        return tuple(range(d.lo, d.hi + 1))


def _join(a: tuple | None, b: tuple | None) -> tuple | None:
    """Two optional ``(gain, costs)`` entries as one: the larger gain and the least of each cost."""
    if a is None:
        return b
    if b is None:
        return a
    return (a[0] if a[0] > b[0] else b[0], tuple(map(min, a[1], b[1])))


def stmts(update) -> tuple:
    """The top-level statements of an edge's update, its block-local ``var`` declarations substituted (:func:`_inline`).

    >>> from ..lang.ast import Local, Op, Binary
    >>> s = stmts(Block((Local("t", Binary(Op.ADD, Name("n"), Const(1))), Assign(Name("L"), "+=", Name("t")))))
    >>> [(type(x).__name__, x.value == Binary(Op.ADD, Name("n"), Const(1))) for x in s]
    [('Assign', True)]
    """
    if not isinstance(update, Block):
        return (update,)
    if not any(type(s) is Local for s in update.stmts):
        return update.stmts
    hit = _INLINED.get(id(update))
    if hit is None or hit[0] is not update:  # the entry keeps the block alive, so its id is not reused
        if len(_INLINED) >= MAX_INLINED:
            _INLINED.clear()
        hit = _INLINED[id(update)] = (update, _inline(update.stmts))
    return hit[1]


#: ``id(block) -> (block, its statements inlined)``: one object per block, so that what is cached by the
#: expressions' ids (:meth:`Cells.reads`, :meth:`Projections.fn`) is reused; cleared at :data:`MAX_INLINED`
_INLINED: dict[int, tuple] = {}
MAX_INLINED = 100_000


def _inline(body: tuple) -> tuple:
    """``body`` without its ``var`` locals: each use in a later top-level statement replaced by the local's
    value over the edge's source state, and the writes of a local (``t = e``) folded into it; ``body`` as it
    is (the analysis then finds no bound through it) when that would change a meaning: a local array, one
    without a value, ``t += e``, one read or written inside an ``if``/``while``, or one whose value reads a
    variable written between its declaration and a use."""
    defs: dict[str, Expr | None] = {}  # local -> its value; None once a variable it reads is written
    reads: dict[str, set[str]] = {}
    out = []
    for s in body:
        if type(s) is Local:
            if s.size or s.init is None:
                return body
            value = _use(s.init, defs)
            if value is None:
                return body
            defs[s.name], reads[s.name] = value, free_names(value)
            continue
        if type(s) is Assign and target_name(s.target) in defs:
            if s.op != "=" or type(s.target) is not Name:
                return body
            value = _use(s.value, defs)
            if value is None:
                return body
            defs[s.target.name], reads[s.target.name] = value, free_names(value)
            continue
        if type(s) is Assign:
            value, target = _use(s.value, defs), _use(s.target, defs, target=True)
            if value is None or target is None:
                return body
            s = Assign(target, s.op, value, s.span)
        elif free_names(s) & defs.keys():
            return body
        hit = written_names(s)
        for n in defs:
            if reads[n] & hit:
                defs[n] = None
        out.append(s)
    return tuple(out)


def _use(e: Expr, defs: dict, target: bool = False) -> Expr | None:
    """``e`` with the locals of ``defs`` substituted (in a target: in its indices); None when it reads one whose
    value is lost."""
    if target:
        if type(e) is not Index:
            return e
        base, index = _use(e.base, defs, True), _use(e.index, defs)
        return None if base is None or index is None else Index(base, index, e.span)
    used = free_names(e) & defs.keys()
    if any(defs[n] is None for n in used):
        return None
    return substitute(e, {n: defs[n] for n in used}) if used else e


_OPS = {"+=": lambda a, b: a + b, "-=": lambda a, b: a - b, "*=": lambda a, b: a * b, "/=": c_div, "%=": c_mod}


class Projections:
    """The values a few cells take together at each location (module docstring), cached per cell tuple."""

    def __init__(self, ts: TransitionSystem, cells: Cells) -> None:
        self.ts, self.cells = ts, cells
        self.env = ts.env
        self.base = list(ts.initial()[1])
        self._cache: dict[tuple, list[set] | None] = {}
        self._compiled: dict[int, object] = {}

    def fn(self, e: Expr):
        f = self._compiled.get(id(e))
        if f is None:
            try:
                f = compile_expr(e, self.env)
            except SemanticError as exc:  # a block-local var :func:`stmts` could not substitute
                raise NoBound(f"{exc.message}: a value the analysis does not follow") from None
            self._compiled[id(e)] = f
        return f

    def transfer(self, edge, track: tuple[int, ...]):
        """``tuple -> list of tuples`` (empty: the edge cannot fire) over ``track``; None when it is the identity."""
        pos = {c: i for i, c in enumerate(track)}
        tracked = set(track)
        tests = []
        if edge.guard != TRUE:
            for part in conjuncts(edge.guard):
                r = self.cells.reads(part)
                if r and r <= tracked:
                    tests.append(self.fn(part))
        steps: list = []
        top: set[int] = set()
        for s in stmts(edge.update):
            if isinstance(s, Assign):
                c = self.cells.element(s.target)
                if c is None:
                    n = target_name(s.target)
                    if n in self.ts.layout:
                        top |= self.cells.of_name(n) & tracked
                    continue
                if c not in tracked:
                    continue
                r = self.cells.reads(s.value)
                if r - tracked or r & top:
                    top.add(c)
                    continue
                top.discard(c)
                steps.append((pos[c], s.op, self.fn(s.value)))
            else:
                for n in written_names(s):
                    top |= self.cells.of_name(n) & tracked
        if not tests and not steps and not top:
            return None
        base = self.base
        domains = [self.cells.domain(c) if c in top else None for c in track]
        if any(c in top and domains[i] is None for i, c in enumerate(track)):
            raise NoBound(f"{self.cells.decl[next(c for c in top if self.cells.domain(c) is None)][0]}: "
                          "written from unknown values over a wide range")

        bounds = []
        for i, c in enumerate(track):
            d = self.cells.decl[c][2]
            if not d.is_bool and (d.lo is not None or d.hi is not None):
                bounds.append((i, (d.lo, d.hi)))

        def go(tup: tuple) -> list[tuple]:
            vals = base[:]
            for c, v in zip(track, tup, strict=True):
                vals[c] = v
            try:
                for t in tests:
                    if not t(vals):
                        return []
                cur = list(tup)
                for i, op, f in steps:
                    v = f(vals)
                    cur[i] = v if op == "=" else _OPS[op](cur[i], v)
                    vals[track[i]] = cur[i]
            except Exception:  # noqa: BLE001 - a step that faults here is no step of a run that goes on
                return []
            for i, (lo, hi) in bounds:
                if (lo is not None and cur[i] < lo) or (hi is not None and cur[i] > hi):
                    return []  # a range fault: the search stops there, no run goes on
            if not top:
                return [tuple(cur)]
            choices = [domains[i] if c in top else (cur[i],) for i, c in enumerate(track)]
            return list(itertools.product(*choices))

        return go

    def computed(self) -> list[tuple[tuple[int, ...], list[set]]]:
        """The projections :meth:`at` has computed so far, ``(track, per-location value tuples)``."""
        return [(track, sets) for track, sets in self._cache.items() if sets is not None]

    def at(self, track: tuple[int, ...]) -> list[set]:
        """Per location, the set of value tuples of ``track`` (reachable over-approximation)."""
        hit = self._cache.get(track)
        if hit is not None:
            return hit
        ts = self.ts
        init_loc, init_vals = ts.initial()
        sets: list[set] = [set() for _ in ts.locations]
        t0 = tuple(init_vals[c] for c in track)
        sets[init_loc].add(t0)
        todo = [(init_loc, t0)]
        fns: dict[int, object] = {}
        memo: dict = {}
        while todo:
            loc, tup = todo.pop()
            for i in ts.out[loc]:
                tick(_WHERE)
                e = ts.edges[i]
                if i not in fns:
                    fns[i] = self.transfer(e, track)
                f = fns[i]
                if f is None:
                    outs: list = [tup]
                else:
                    key = (i, tup)
                    outs = memo.get(key)
                    if outs is None:
                        outs = memo[key] = f(tup)
                dst = sets[e.dst]
                for o in outs:
                    if o not in dst:
                        dst.add(o)
                        if len(dst) > MAX_TUPLES:
                            raise NoBound("a projection has too many values")
                        todo.append((e.dst, o))
        self._cache[track] = sets
        return sets


# ------------------------------------------------------------------ deltas


def writes(s, cells: Cells) -> set[int]:
    """The cells statement ``s`` may write."""
    if isinstance(s, Assign):
        c = cells.element(s.target)
        if c is not None:
            return {c}
        n = target_name(s.target)
        return cells.of_name(n) if n in cells.ts.layout else set()
    out: set[int] = set()
    for n in written_names(s):
        out |= cells.of_name(n)
    return out


def delta(edge, cell: int, cells: Cells):
    """``[(sign, expr)]`` with ``cell' = cell + sum(sign * expr)`` over the edge; None when it is no such update."""
    from .resource_faults import _increment

    out = []
    written: set[int] = set()
    for s in stmts(edge.update):
        if isinstance(s, Assign) and cells.element(s.target) == cell:
            inc = _increment(s)
            if inc is None or inc[0] == 0:
                return None
            r = cells.reads(inc[1])
            if cell in r or r & written:
                return None
            out.append(inc)
            continue
        w = writes(s, cells)
        if cell in w:
            return None
        written |= w
    return out


class _Range:
    """Largest and least values of an edge's delta of a cell, over the projections at its source."""

    def __init__(self, ts: TransitionSystem, cells: Cells, proj: Projections) -> None:
        self.ts, self.cells, self.proj = ts, cells, proj

    def extremes(self, i: int, cell: int, flag: tuple[int, object] | None = None) -> tuple[int, int] | None:
        """(least, largest) delta of ``cell`` when edge ``i`` fires (with ``flag`` = (cell, value) holding);
        None when unknown, (0, 0) when the edge never fires or never writes it."""
        by = self.by_value(i, cell, flag)
        if by is None:
            return None
        if not by:
            return 0, 0
        return min(r[0] for r in by.values()), max(r[1] for r in by.values())

    def by_value(self, i: int, cell: int, flag=None, x: int | None = None) -> dict | None:
        """``{value of x: (least, largest) delta of cell}`` (one key None without ``x``); None when unknown.

        Only values of ``x`` with which the edge can fire (projection at its
        source, its guard's conjuncts over the tracked cells, ``flag`` open).
        """
        e = self.ts.edges[i]
        d = delta(e, cell, self.cells)
        if d is None:
            return None
        if not d and x is None:
            return {None: (0, 0)}
        reads: set[int] = set()
        for _, y in d:
            reads |= self.cells.reads(y)
        extra = ({flag[0]} if flag else set()) | ({x} if x is not None else set())
        track = tuple(sorted(reads | extra))
        guard_parts = []
        if e.guard != TRUE:
            for part in conjuncts(e.guard):
                r = self.cells.reads(part)
                if r and r <= set(track):
                    guard_parts.append(part)
        fns = [(sg, self.proj.fn(y)) for sg, y in d]
        tests = [self.proj.fn(q) for q in guard_parts]
        if not track:
            try:
                v = sum(sg * f(self.proj.base) for sg, f in fns)
            except Exception:  # noqa: BLE001
                return None
            return {None: (v, v)}
        if any(self.cells.domain(c) is None for c in track):
            return None
        tuples = self.proj.at(track)[e.src]
        out: dict = {}
        vals = self.proj.base[:]
        fi = track.index(flag[0]) if flag else None
        xi = track.index(x) if x is not None else None
        for tup in tuples:
            tick(_WHERE)
            if fi is not None and tup[fi] != flag[1]:
                continue
            for c, v in zip(track, tup, strict=True):
                vals[c] = v
            try:
                if not all(t(vals) for t in tests):
                    continue
                v = sum(sg * f(vals) for sg, f in fns)
            except Exception:  # noqa: BLE001 - faults here: no run goes on through them
                continue
            k = tup[xi] if xi is not None else None
            lo, hi = out.get(k, (v, v))
            out[k] = (min(lo, v), max(hi, v))
        return out


# ------------------------------------------------------------------ the analysis


def objective_cell(ts: TransitionSystem, objective: Expr | None, sense: str | None) -> tuple[int, int]:
    """``(sign, cell)`` of ``max``/``min`` of ``objective`` (sign 1 for max); :class:`NoBound` unless it is of a
    scalar integer variable."""
    if sense not in ("max", "min") or type(objective) is not Name:
        raise NoBound("the objective is not max or min of a variable")
    lay = ts.layout
    if objective.name not in lay or lay[objective.name].decl.shape or lay[objective.name].decl.is_bool:
        raise NoBound(f"{objective.name} is not a scalar integer variable")
    return (1 if sense == "max" else -1), lay[objective.name].offset


def analyse_gains(ts: TransitionSystem, goal: Expr | None, objective: Expr | None, sense: str | None,
                  with_route: bool = True) -> Gains:
    """The gains analysis of the query (module docstring); raises :class:`NoBound` with the reason. ``with_route``
    false: no route relaxation (:mod:`.route`), for a caller that never asks :meth:`Gains.bound` for it."""
    sign, vcell = objective_cell(ts, objective, sense)
    lay = ts.layout
    cells = Cells(ts)
    proj = Projections(ts, cells)
    rng = _Range(ts, cells, proj)
    n_edges = len(ts.edges)

    def gain(i: int, flag=None) -> int | None:
        """Edge ``i``'s largest gain of ``sign * v`` (with ``flag`` open); None when unknown. Where ``delta`` does
        not follow the writes (an ``if`` that adds to a cost) but they only move ``sign * v`` down or leave it
        (:func:`.effects.gains_nothing`, from the statements alone), 0: an upper bound, which is all the
        analysis takes from an edge's gain."""
        tick(_WHERE, every=16)
        r = rng.extremes(i, vcell, flag)
        if r is None:
            return 0 if gains_nothing((ts.edges[i].update,), objective.name, sign) else None
        lo, hi = r
        return hi if sign > 0 else -lo

    # components of the location graph
    g, sccs, comp = location_components(ts)
    crossing = [comp[e.src] != comp[e.dst] for e in ts.edges]

    his: list[int] = []
    for i in range(n_edges):
        r = gain(i)
        if r is None:
            raise NoBound(f"edge {ts.edges[i].label}: {objective.name} is not moved by v += e / v -= e "
                          "over small-range variables")
        his.append(r)

    # budgets: scalar integers with a lower bound that no edge raises
    budgets: list[Budget] = []
    spends: list[list[int]] = []  # per budget, per edge: least cost
    for d in lay.decls:
        if d.name == objective.name or d.shape or d.is_bool or d.lo is None or d.name not in cells.written:
            continue
        c = lay[d.name].offset
        least = []
        for i in range(n_edges):
            r = rng.extremes(i, c)
            if r is None or r[1] > 0:
                least = None
                break
            least.append(-r[1])
        if least is not None and any(least):
            budgets.append(Budget(d.name, c, d.lo))
            spends.append(least)

    # flags: cells only ever written constants; the open value one no edge writes
    const_writes: dict[int, set] = {}
    unflaggable: set[int] = set()
    for e in ts.edges:
        for s in stmts(e.update):
            if isinstance(s, Assign):
                c = cells.element(s.target)
                if c is not None and type(s.value) is Const and s.op == "=":
                    const_writes.setdefault(c, set()).add(s.value.value)
                    continue
                if c is not None:
                    unflaggable.add(c)
                    continue
                n = target_name(s.target)
                if n in lay:
                    unflaggable |= cells.of_name(n)
            else:
                for n in written_names(s):
                    unflaggable |= cells.of_name(n)

    def firing_values(e, c: int) -> set:
        """The values cell ``c`` may have when edge ``e`` fires: the projection at its source,
        filtered by the guard's conjuncts that read ``c`` alone."""
        here = {t[0] for t in proj.at((c,))[e.src]}
        tests = [proj.fn(q) for q in (conjuncts(e.guard) if e.guard != TRUE else ()) if cells.reads(q) == {c}]
        vals = proj.base[:]
        out = set()
        tick(_WHERE, every=16)
        for v in here:
            vals[c] = v
            try:
                if all(t(vals) for t in tests):
                    out.add(v)
            except Exception:  # noqa: BLE001 - a test that faults on this value: not a firing value
                continue
        return out

    def closes(i: int) -> list[tuple[int, object]]:
        """The flags (cell, open value) edge ``i`` closes."""
        e = ts.edges[i]
        out = []
        for s in stmts(e.update):
            if not (isinstance(s, Assign) and s.op == "=" and type(s.value) is Const):
                continue
            c = cells.element(s.target)
            if c is None or c in unflaggable or cells.domain(c) is None:
                continue
            b = s.value.value
            firing = firing_values(e, c)
            if len(firing) == 1:
                (a,) = firing
                if a != b and a not in const_writes.get(c, ()):
                    out.append((c, a))
        return out

    assigned: dict[tuple[int, object], list[int]] = {}
    for i, e in enumerate(ts.edges):
        tick(_WHERE, every=16)
        if his[i] <= 0 or crossing[i]:
            continue
        fl = closes(i)
        if not fl:
            raise NoBound(f"edge {e.label}: a gain of {his[i]} inside a cycle, and no once-flag it closes")
        assigned.setdefault(fl[0], []).append(i)

    # regions and entry edges of each flag; roles of edges
    regions: dict[tuple, frozenset[int]] = {}
    entries: dict[tuple, list[int]] = {}
    roles = [0] * n_edges
    for i in range(n_edges):
        if crossing[i]:
            roles[i] += 1
    for fl, closing in assigned.items():
        region = frozenset(ts.edges[i].src for i in closing)
        regions[fl] = region
        ent = [i for i, e in enumerate(ts.edges) if e.src not in region and e.dst in region]
        entries[fl] = ent
        for i in closing:
            roles[i] += 1
        for i in ent:
            roles[i] += 1

    def exclusive(i: int) -> bool:
        return roles[i] == 1 and not crossing[i]

    # which flags an edge needs open to fire (its guard, or the projection at its source)
    flag_list = list(assigned)

    needed: dict[int, frozenset[int]] = {}

    def needs(i: int) -> frozenset[int]:
        hit = needed.get(i)
        if hit is None:
            e = ts.edges[i]
            hit = needed[i] = frozenset(k for k, (c, a) in enumerate(flag_list) if firing_values(e, c) <= {a})
        return hit

    loc_reach: dict[int, set[int]] = {}

    def reaches(src: int) -> set[int]:
        hit = loc_reach.get(src)
        if hit is None:
            hit = loc_reach[src] = nx.descendants(g, src) | {src}
        return hit

    def entry_data(fl, ent: list[int]):
        """(x, tables, groups) for the entry edges ``ent`` of flag ``fl`` when they read one projected cell."""
        deltas = [delta(ts.edges[i], vcell, cells) for i in ent]
        deltas += [delta(ts.edges[i], b.cell, cells) for i in ent for b in budgets]
        if any(d is None for d in deltas):
            return None, None, ()
        r: set[int] = set()
        for d in deltas:
            for _, y in d:  # type: ignore[union-attr]
                r |= cells.reads(y)
        if len(r) != 1 or cells.domain(next(iter(r))) is None:
            return None, None, ()
        (x,) = r
        tables: dict = {}
        for i in ent:
            tick(_WHERE, every=16)
            ex = exclusive(i)
            gv = rng.by_value(i, vcell, fl, x)
            cv = [rng.by_value(i, b.cell, fl, x) for b in budgets]
            if gv is None or any(c is None for c in cv):
                return None, None, ()
            for p, (lo, hi) in gv.items():
                gp = (hi if sign > 0 else -lo)
                gp = gp if ex else max(gp, 0)
                costs = tuple(max(0, -cv[j][p][1]) if ex and p in cv[j] else 0 for j in range(len(budgets)))
                old = tables.get(p)
                tables[p] = (gp, costs) if old is None else (max(old[0], gp), tuple(map(min, old[1], costs)))
        return x, tables, write_groups(x, {ts.edges[i].src for i in ent})

    def write_groups(x: int, srcs: set[int]) -> tuple:
        """``((flags needed open, values), ...)``: what the edges that may fire before one from ``srcs``
        write into ``x``, grouped by the flags each needs open."""
        groups: dict[frozenset, set] = {}
        for i, e in enumerate(ts.edges):
            tick(_WHERE)
            w = None
            for st in stmts(e.update):
                if isinstance(st, Assign) and cells.element(st.target) == x:
                    w = {st.value.value} if type(st.value) is Const and st.op == "=" else set(cells.domain(x))
                elif x in writes(st, cells):
                    w = set(cells.domain(x))
            if w is None or not (reaches(e.dst) & srcs):
                continue
            groups.setdefault(needs(i), set()).update(w)
        return tuple((k, frozenset(v)) for k, v in groups.items())

    flags: list[Flag] = []
    for fl, closing in assigned.items():
        c, a = fl
        gains_ = [gain(i, fl) for i in closing]
        top = max(gains_) if all(r is not None for r in gains_) else None
        if top is None:
            raise NoBound("a closing edge's gain is unknown")
        cost = tuple(min(_cost(rng, i, b.cell, fl) if exclusive(i) else 0 for i in closing) for b in budgets)
        ent = entries[fl]
        x, tables, groups = None, None, ()
        if ent:
            eg = []
            for i in ent:
                r = gain(i, fl)
                if r is None:  # with the flag open the analysis does not follow it: no bound
                    raise NoBound("an entry edge's gain is unknown")
                eg.append(r if exclusive(i) else max(r, 0))
            entry_gain = max(eg)
            entry_cost = tuple(min(_cost(rng, i, b.cell, fl) if exclusive(i) else 0 for i in ent) for b in budgets)
            x, tables, groups = entry_data(fl, ent)
        else:
            entry_gain, entry_cost = 0, tuple(0 for _ in budgets)
        name, k, d = cells.decl[c]
        flags.append(Flag(c, a, f"{name}[{k}]" if d.shape else name, regions[fl], top, cost, entry_gain, entry_cost,
                          x, tables, groups))

    # where the goal may hold, and the crossings ahead
    goal_ok = [True] * len(ts.locations)
    if goal is not None and goal != TRUE:
        for part in conjuncts(goal):
            r = cells.reads(part)
            if len(r) != 1 or any(cells.domain(x) is None for x in r):
                continue
            f = proj.fn(part)
            at = proj.at(tuple(r))
            (x,) = r
            vals = proj.base[:]
            for loc, s in enumerate(at):
                tick(_WHERE)
                ok = False
                for t in s:
                    vals[x] = t[0]
                    try:
                        if f(vals):
                            ok = True
                            break
                    except Exception:  # noqa: BLE001
                        continue
                if not ok:
                    goal_ok[loc] = False
    cross_cost = []
    for i in range(n_edges):
        if crossing[i]:
            cross_cost.append(tuple(spends[k][i] for k in range(len(budgets))))
        else:
            cross_cost.append(None)
    cond = nx.condensation(nx.DiGraph(g), sccs)
    out_edges: dict[int, list[int]] = {}
    for i, e in enumerate(ts.edges):
        if crossing[i]:
            out_edges.setdefault(comp[e.src], []).append(i)
    goal_comp = {comp[loc] for loc in range(len(ts.locations)) if goal_ok[loc]}
    best: dict[int, int | None] = {}
    cheap: dict[int, tuple[int, ...] | None] = {}
    nb = len(budgets)
    for cc in reversed(list(nx.topological_sort(cond))):
        b = 0 if cc in goal_comp else None
        ch = tuple(0 for _ in range(nb)) if cc in goal_comp else None
        for i in out_edges.get(cc, ()):
            d = comp[ts.edges[i].dst]
            if best[d] is not None:
                v = his[i] + best[d]
                b = v if b is None or v > b else b
                w = tuple(x + y for x, y in zip(cross_cost[i], cheap[d], strict=True))  # type: ignore[arg-type]
                ch = w if ch is None else tuple(min(x, y) for x, y in zip(ch, w, strict=True))
        best[cc], cheap[cc] = b, ch
    ahead = [best[comp[loc]] for loc in range(len(ts.locations))]
    least = [cheap[comp[loc]] or tuple(0 for _ in range(nb)) for loc in range(len(ts.locations))]
    # crossings whose gain and costs read one projected cell, tabled by its value, and the DAG to redo per state
    dag = None
    tabled: dict[int, tuple] = {}
    for i in range(n_edges):
        if not crossing[i]:
            continue
        tick(_WHERE, every=16)
        e = ts.edges[i]
        deltas = [delta(e, vcell, cells)] + [delta(e, b.cell, cells) for b in budgets]
        if any(d is None for d in deltas):
            continue
        r = set()
        for d in deltas:
            for _, y in d:  # type: ignore[union-attr]
                r |= cells.reads(y)
        if len(r) != 1 or cells.domain(next(iter(r))) is None:
            continue
        (x,) = r
        gv = rng.by_value(i, vcell, None, x)
        cv = [rng.by_value(i, b.cell, None, x) for b in budgets]
        if gv is None or any(c is None for c in cv):
            continue
        table = {p: (hi if sign > 0 else -lo, tuple(max(0, -cv[j].get(p, (0, 0))[1]) for j in range(nb)))
                 for p, (lo, hi) in gv.items()}
        # the values each group writes, folded into the best gain and least costs they allow (as for entries)
        const, single, multi = [], [], []
        for need, ws in write_groups(x, {e.src}):
            hits = [table[p] for p in ws if p in table]
            if not hits:
                continue
            row = (max(h[0] for h in hits), tuple(min(h[1][j] for h in hits) for j in range(nb)))
            if not need:
                const.append(row)
            elif len(need) == 1:
                single.append((next(iter(need)), *row))
            else:
                multi.append((tuple(need), *row))
        tabled[i] = (x, table, tuple(const), tuple(single), tuple(multi))
    if tabled:
        order = list(reversed(list(nx.topological_sort(cond))))
        out = {cc: [(comp[ts.edges[i].dst], his[i], cross_cost[i], tabled.get(i)) for i in out_edges.get(cc, ())]
               for cc in order}
        dyn: set = set()  # the components from which a tabled crossing may be crossed
        for cc in order:
            if any(t[3] is not None or t[0] in dyn for t in out[cc]):
                dyn.add(cc)
        below = {}
        for cc in dyn:
            tick(_WHERE, every=16)
            below[cc] = [d for d in order if d in dyn and (d == cc or nx.has_path(cond, cc, d))]
        dag = (comp, below, goal_comp, out, best, cheap)
    out = Gains(vcell, sign, tuple(flags), tuple(budgets), ahead, least, dag)
    out.cells, out.proj = cells, proj  # for the fault check of the same system (explicit/bound.py)
    tick(_WHERE, every=1)
    left = remaining()
    if ROUTE and with_route and left is not None and left < ROUTE_IMPORT_SECONDS and _ROUTE not in sys.modules:
        # its first import (SciPy's optimiser, 0.3-0.5 s here) would pass the limit unseen: the knapsack's
        # bound alone, which is admissible too
        out.route_reason = f"not loaded: less than {ROUTE_IMPORT_SECONDS:g} s of the time limit left to import it"
    elif ROUTE and with_route:
        from .route import route_for
        route = route_for(ts, cells, out.flags, list(assigned.values()), [entries[fl] for fl in assigned],
                          crossing, tabled, comp, cond, goal_comp, his, cross_cost, nb, stmts,
                          lambda st: writes(st, cells))
        if isinstance(route, str):
            out.route_reason = route
        else:
            out.route = route
    else:
        out.route_reason = "turned off (ts.gains.ROUTE)" if with_route else "not asked for"
    return out


def _cost(rng: _Range, i: int, cell: int, flag) -> int:
    r = rng.extremes(i, cell, flag)
    return 0 if r is None else max(0, -r[1])
