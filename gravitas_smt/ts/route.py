"""A route-aware bound over one position cell: the assignment relaxation of the entries into the flags' regions.

:mod:`.gains` charges each open flag's entry at the best value its position
cell ``x`` may still have (its own, or one an edge still able to fire writes):
the nearest way in, so two flags far from the state and near each other are
both charged the short leg between them, and nobody the long one to get there.
Here every *instance* of ``x`` (its value now, then each value a closing edge
writes) is read by at most one charged step: for every flag a run closes, the
entry edge it fired last before the closing (which writes ``x``, so the instance
it read is gone), and at most one tabled crossing (nothing charged after it).
So a run gives a one-to-one matching of the instances ``now, slot(k) for k
closed`` to the columns ``entry(k) for k closed, end`` (the instance left when
the run stops or crosses): an assignment problem over a square matrix whose
diagonal ``(slot k, entry k)`` says "k not closed" (weight 0). Its best
weight, plus the crossings ahead read at the instance matched to ``end``, is an
upper bound on what the run gains (a cycle cover, subtours allowed: a
relaxation). A budget joins by a Lagrange multiplier ``mu >= 0`` (any is sound):
weights ``gain - mu * cost`` and ``mu`` times what is left of the budget; the
caller passes the critical ratio of its knapsack, the LP's own multiplier.

Where it applies (checked by :func:`route_for`, otherwise no route bound):
every edge that writes ``x`` is a closing edge of a flag (writing a constant),
an entry edge of a flag, or a crossing after which no charged edge can fire;
every entry edge writes ``x``; every edge leaving a region closes its flag (so
what an entry writes is overwritten by the closing and read by nobody
charged); regions are disjoint; no edge is both an entry and a closing; the
tabled crossings read ``x`` and nothing charged can fire after them. Flags whose
entries and closings neither read nor write ``x`` are independent items.
The assignment is solved by SciPy's ``linear_sum_assignment`` (C; a Python
Hungarian method is 100x slower at 17 x 17). Figures:
docs/decisions/2026-12-17-explicit-route-bound.md.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..budget import tick

#: the weight of a pair that cannot be matched (a finite stand-in for minus infinity)
NEG = -1e12
#: multipliers are rounded to this many decimals (any mu >= 0 is sound), so that their tables are shared
MU_DECIMALS = 2


class Route:
    """The assignment relaxation of one query (module docstring); :meth:`gain` on a concrete state."""

    def __init__(self, x: int, values: tuple, rows: list[tuple], free: list[tuple], crossings: dict,
                 order: list, goal_comp: set, comp: dict, nb: int) -> None:
        self.x = x
        self.index = {v: i for i, v in enumerate(values)}
        npos = len(values)
        n = len(rows)
        #: per route flag: (cell, open value); region of each location (route flag index or None)
        self.cells = [(r[0], r[1]) for r in rows]
        self.region_of: dict[int, int] = {}
        for k, r in enumerate(rows):
            for loc in r[2]:
                self.region_of[loc] = k
        self.close_gain = np.array([r[3] for r in rows], dtype=float)
        self.close_cost = np.array([[r[4][j] for r in rows] for j in range(nb)], dtype=float).reshape(nb, n)
        # per value of x and route flag: the gain and costs of closing it after an entry from that value
        ga = np.full((npos, n), NEG)
        ca = np.zeros((nb, npos, n))
        for k, (_, _, _, g, c, _, table) in enumerate(rows):
            for p, (eg, ec) in table.items():
                if p in self.index:
                    ga[self.index[p], k] = g + eg
                    ca[:, self.index[p], k] = [c[j] + ec[j] for j in range(nb)]
        self.ga, self.ca = ga, ca
        self.slots = [tuple(self.index[w] for w in r[5]) for r in rows]
        self.free = free  # (cell, open value, region, value from an entry, costs, gain, costs from inside)
        self.crossings, self.order, self.goal_comp, self.comp = crossings, order, goal_comp, comp
        self.nb = nb
        self._tables: dict = {}
        self.solved = 0
        self.decimals = MU_DECIMALS

    def _at(self, j: int | None, mu: float) -> tuple:
        """The weights for budget ``j`` and multiplier ``mu``: per value of x the entry columns, per route
        flag the same from its slot, the crossings ahead per component and value, from a slot."""
        key = (j, mu)
        hit = self._tables.get(key)
        if hit is not None:
            return hit
        a = self.ga - mu * self.ca[j] if j is not None and mu else self.ga.copy()
        s = np.array([a[list(w)].max(axis=0) for w in self.slots]) if self.slots else np.zeros((0, 0))
        npos = a.shape[0]
        best: dict = {}
        for cc in self.order:  # reverse topological: every component after the ones it crosses to
            vec = np.zeros(npos) if cc in self.goal_comp else np.full(npos, NEG)
            for d, g, c, tab in self.crossings.get(cc, ()):
                if tab is None:
                    w = np.full(npos, g - (mu * c[j] if j is not None else 0.0))
                else:
                    w = np.full(npos, NEG)
                    for p, (tg, tc) in tab.items():
                        if p in self.index:
                            w[self.index[p]] = tg - (mu * tc[j] if j is not None else 0.0)
                vec = np.maximum(vec, np.maximum(w + best[d], NEG))
            best[cc] = vec
        ends = {cc: (vec, np.array([vec[list(w)].max() for w in self.slots])) for cc, vec in best.items()}
        hit = self._tables[key] = (a, s, ends)
        return hit

    def gain(self, loc: int, values, j: int | None, mu: float) -> float | None:
        """An upper bound on what a run from the state still gains, less ``mu`` times what it may still spend
        of budget ``j`` (the caller adds that); None when the relaxation has no matching (the caller keeps its
        own bound). ``mu`` is rounded by the caller (:data:`MU_DECIMALS`), ``j`` None: no budget, ``mu`` 0."""
        a, s, ends = self._at(j, mu)
        cur = self.index.get(values[self.x])
        if cur is None:
            return None
        o = [k for k, (c, v) in enumerate(self.cells) if values[c] == v]
        m = len(o)
        e, eslot = ends[self.comp[loc]]
        mat = np.empty((m + 1, m + 1))
        mat[0, :m] = a[cur, o]
        mat[1:, :m] = s[o][:, o]
        ar = np.arange(m)
        mat[1 + ar, ar] = 0.0
        mat[0, m] = e[cur]
        mat[1:, m] = eslot[o]
        r = self.region_of.get(loc)
        if r is not None and r in o:  # inside a region: its flag closes next, no entry to pay
            col = o.index(r)
            mat[:, col] = NEG
            mat[0, col] = self.close_gain[r] - (mu * self.close_cost[j, r] if j is not None else 0.0)
            mat[1 + col, col] = 0.0
        self.solved += 1
        from scipy.optimize import linear_sum_assignment  # here: SciPy's optimiser costs 0.4-0.8 s to import

        rows, cols = linear_sum_assignment(mat, maximize=True)
        got = float(mat[rows, cols].sum())
        if got < NEG / 2:
            return None
        for c, v, region, value, costs, inner, inner_costs in self.free:
            if values[c] == v:
                w, cs = (inner, inner_costs) if loc in region else (value, costs)
                w -= mu * cs[j] if j is not None else 0.0
                if w > 0:
                    got += w
        return got


def route_for(ts, cells, flags, closing: list[list[int]], entries: list[list[int]], crossing: list[bool],
              tabled: dict, comp: dict, cond, goal_comp: set, his: list[int], cross_cost: list, nb: int,
              stmts, writes) -> Route | str:
    """The route relaxation of a query (module docstring), or why it does not apply. ``flags`` are the
    gains analysis's flags, ``closing``/``entries`` their edges (same order), ``tabled`` its tabled crossings
    (edge -> (x, table, ...)), ``stmts(update)`` an update's statements, ``writes(stmt)`` the cells one writes."""
    from ..lang.ast import Assign, Const

    xs = {f.x for f in flags if f.x is not None}
    if len(xs) != 1:
        return "no once-flag is entered through one position cell"
    (x,) = xs
    if cells.domain(x) is None or any(t[0] != x for t in tabled.values()):
        return "a tabled crossing reads another cell than the entries"
    edges = ts.edges
    writes_x = [any(x in writes(st) for st in stmts(e.update)) for e in edges]
    route_k, free_k = [], []
    for k, f in enumerate(flags):
        involved = f.x == x or any(writes_x[i] for i in closing[k]) or any(writes_x[i] for i in entries[k])
        if not involved:
            if f.x is None:
                free_k.append(k)
                continue
            return f"{f.name}: its entries read the position but neither they nor its closing write it"
        route_k.append(k)
    if not route_k:
        return "no flag's entry reads the position"
    entry_of: dict[int, int] = {}
    closing_of: dict[int, int] = {}
    slots: dict[int, set] = {}
    for k in route_k:
        f = flags[k]
        for i in entries[k]:
            if not writes_x[i] or i in entry_of:
                return f"{f.name}: an entry edge ({edges[i].label}) does not write the position, or enters two regions"
            entry_of[i] = k
        for i in closing[k]:
            if i in closing_of:
                return f"an edge ({edges[i].label}) closes two flags"
            closing_of[i] = k
            last = None
            for st in stmts(edges[i].update):
                if x in writes(st):
                    last = st
            if not (isinstance(last, Assign) and last.op == "=" and type(last.value) is Const
                    and cells.element(last.target) == x):
                return f"{f.name}: a closing edge ({edges[i].label}) does not leave the position at a constant"
            if last.value.value not in cells.domain(x):
                return f"{f.name}: a closing edge ({edges[i].label}) leaves the position outside its range"
            slots.setdefault(k, set()).add(last.value.value)
        for loc in f.region:  # every edge leaving the region closes its flag
            if any(i not in closing[k] for i in ts.out[loc]):
                return f"{f.name}: a way out of its region does not close it"
    if set(entry_of) & set(closing_of):
        return "an edge both closes a flag and enters another's region"
    seen: set[int] = set()
    for k in route_k:
        if seen & flags[k].region:
            return "two flags share a region"
        seen |= flags[k].region
    charged = set(entry_of) | set(closing_of) | set(tabled)
    g = nx.MultiDiGraph()
    g.add_nodes_from(range(len(ts.locations)))
    g.add_edges_from((e.src, e.dst) for e in edges)
    charged_src = {edges[i].src for i in charged}

    def nothing_charged_after(i: int) -> bool:
        tick("analysing the gains bound's route relaxation", every=4)
        return not ((nx.descendants(g, edges[i].dst) | {edges[i].dst}) & charged_src)

    for i in range(len(edges)):
        if writes_x[i] and i not in entry_of and i not in closing_of and not (
                crossing[i] and nothing_charged_after(i)):
            return f"an edge ({edges[i].label}) writes the position and is no entry, closing or last crossing"
    if any(not nothing_charged_after(i) for i in tabled):
        return "an entry or closing may follow a tabled crossing"
    rows = []
    for k in route_k:
        f = flags[k]
        # an untabled entry: the same from every value
        table = dict(f.tables) if f.x == x else {p: (f.entry_gain, f.entry_cost) for p in cells.domain(x)}
        rows.append((f.cell, f.open, f.region, f.gain, f.cost, tuple(sorted(slots[k])), table))
    free = [(flags[k].cell, flags[k].open, flags[k].region, flags[k].gain + flags[k].entry_gain,
             tuple(a + b for a, b in zip(flags[k].cost, flags[k].entry_cost, strict=True)), flags[k].gain,
             flags[k].cost) for k in free_k]
    crossings: dict = {}
    for i, e in enumerate(edges):
        if crossing[i]:
            tab = tabled.get(i)
            crossings.setdefault(comp[e.src], []).append(
                (comp[e.dst], his[i], cross_cost[i], None if tab is None else tab[1]))
    order = list(reversed(list(nx.topological_sort(cond))))
    return Route(x, cells.domain(x), rows, free, crossings, order, goal_comp, comp, nb)
