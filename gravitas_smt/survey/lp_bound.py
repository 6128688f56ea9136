"""An LP bound for the label search: the route's linear relaxation with subtour cuts, as reduced costs.

Contract: after :meth:`LPBound.solve`, for every plan of the label search's
tables (its moves, an ending, the budget, each area at most once, the
critical ones in) ``Λ <= Z - Σ pen[j]`` over the columns ``j`` the plan uses
(its moves and its ending), whatever the LP solver returned: ``Z`` and
``pen`` are recomputed here from the solver's row duals ``u`` by weak
duality, ``Z = u·b + Σ_j max(0, r_j)`` with ``r = c - uA`` and ``pen = max(0,
-r)`` (every column of a plan is 0 or 1, the ``≤`` rows' duals are clipped to
``>= 0``). So a label whose path has paid ``P`` and whose position ``q`` needs
at least :attr:`LPBound.tail` ``[q]`` more to any ending is bounded by ``Z - P
- tail[q]``, two subtractions a child.

Why: the walk bound of :mod:`.walk_bound` relaxes "each area once" over walks
with exact energy, and leaves root gaps of 3-4 % at Level 1 with 20 areas;
the arc LP (flow through the points, each area at most once, the energy
budget as one row) with the subtour cuts ``in(S) >= y_k`` (any plan that
surveys ``k`` in ``S`` enters ``S`` from outside) halves them
(``docs/decisions/2026-12-17-labels-l1-20.md``). The LP is HiGHS through
``scipy.optimize.linprog``; cuts are separated by maximum flow
on the support graph over areas.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_array, vstack

from ..deadline import NEVER, Deadline
from ..mission.tables import START

if TYPE_CHECKING:
    from .labels import LabelSearch

_EPS = 1e-4  # a cut is added when it is violated by more than this
PAIRS = 5  # the subtour cuts of each area with its 5 nearest are in the LP from the start


class LPBound:
    """The arc LP of one label search, its cuts and the reduced costs of its last solution."""

    def __init__(self, s: LabelSearch) -> None:
        self.s = s
        pts = sorted(s.moves)
        self.pts = pts
        self.prow = {p: k for k, p in enumerate(pts)}
        bits = sorted(s.bit.values())
        self.anode = {b: k + 1 for k, b in enumerate(bits)}  # node 0 of the separation graph: the start
        owner = s.prob.owner
        src_node, dst_node, src_row, dst_row, energy, gain = [], [], [], [], [], []
        self.col: dict[tuple[int, int], int] = {}  # (point, option) -> column
        for p in pts:
            sn = 0 if owner[p] is None else self.anode[s.bit[owner[p]]]
            for b, n, q, de, dl in s.moves[p]:
                self.col[(p, n)] = len(gain)
                src_node.append(sn)
                dst_node.append(self.anode[b])
                src_row.append(self.prow[p])
                dst_row.append(self.prow[q])
                energy.append(de)
                gain.append(dl)
        nm = len(gain)
        self.nmoves = nm
        self.stop_col: dict[int, int] = {}
        self.rend_col: dict[int, int] = {}
        for p in pts:  # the endings: a column out of p into no point
            for kind, cols in (("stop", self.stop_col), ("rend", self.rend_col)):
                if kind == "stop" and s.stop[p]:
                    de, dl = 0, 0
                elif kind == "rend" and s.rend[p] is not None:
                    de, dl = s.rend[p]
                else:
                    continue
                cols[p] = len(gain)
                src_node.append(-1)
                dst_node.append(-1)
                src_row.append(self.prow[p])
                dst_row.append(-1)
                energy.append(de)
                gain.append(dl)
        nv = len(gain)
        self.nv = nv
        self.src_node, self.dst_node = np.array(src_node), np.array(dst_node)
        self.src_row, self.dst_row = np.array(src_row), np.array(dst_row)
        self.c = np.array(gain, dtype=float)
        j = np.arange(nv)
        # flow: out of a point (moves and endings) less into it (moves) = 1 at the start, else 0
        mv = j[:nm]
        self.a_eq = csr_array((np.r_[np.ones(nv), -np.ones(nm)], (np.r_[self.src_row, self.dst_row[:nm]],
                                                                  np.r_[j, mv])), shape=(len(pts), nv))
        self.b_eq = np.zeros(len(pts))
        self.b_eq[self.prow[START]] = 1.0
        # the budget, and per area: at most once (critical: exactly once, as an equality)
        nb = len(bits)
        area_rows = csr_array((np.ones(nm), (self.dst_node[:nm] - 1, mv)), shape=(nb, nv))
        crit = np.array([bool(b & s.critical) for b in bits], dtype=bool)
        self.a_eq = vstack([self.a_eq, area_rows[crit]]).tocsr()
        self.b_eq = np.r_[self.b_eq, np.ones(int(crit.sum()))]
        self.free_bits = [b for b, c in zip(bits, crit, strict=True) if not c]
        self.base_ub = vstack([csr_array(np.array([energy], dtype=float)), area_rows[~crit]]).tocsr()
        self.base_b = np.r_[float(s.energy), np.ones(int((~crit).sum()))]
        self.cut_rows: list[np.ndarray] = []  # dense over the columns: y_k - in(S) <= 0
        self.cuts = 0
        self._pairs(np.array(energy[:nm]))
        self.value = float("inf")  # Z of the last solution
        self.pen = np.zeros(nv)
        self.tail: dict[int, float] = {}
        self.pi: dict[int, float] = {}  # area bit -> its row's dual (clipped to >= 0)
        self.ok = False

    def _pairs(self, energy: np.ndarray) -> None:
        """The subtour cuts of every area and each of its :data:`PAIRS` nearest (by the least energy of a move
        between them) from the start: most of the LP's first subtours are such pairs."""
        nn, nm = len(self.anode) + 1, self.nmoves
        near = np.full((nn, nn), np.inf)
        np.minimum.at(near, (self.src_node[:nm], self.dst_node[:nm]), energy)
        near = np.minimum(near, near.T)
        np.fill_diagonal(near, np.inf)
        pairs = set()
        for a in range(1, nn):
            for b in np.argsort(near[a, 1:])[:PAIRS] + 1:
                if near[a, b] < np.inf:
                    pairs.add((min(a, int(b)), max(a, int(b))))
        for a, b in sorted(pairs):
            inside = np.zeros(nn, dtype=bool)
            inside[[a, b]] = True
            self._cut(inside, a)
            self._cut(inside, b)

    def _cut(self, inside: np.ndarray, k: int) -> None:
        """Add ``y_k - in(S) <= 0`` for the node set ``inside`` (a boolean mask over nodes, the start not in it)."""
        nm = self.nmoves
        dst, src = self.dst_node[:nm], self.src_node[:nm]
        row = (dst == k).astype(float) - (inside[dst] & ~inside[src]).astype(float)
        self.cut_rows.append(np.r_[row, np.zeros(self.nv - nm)])
        self.cuts += 1

    def _ub(self):
        """The ``<=`` rows (the budget, the areas, the cuts) and their right-hand sides."""
        if not self.cut_rows:
            return self.base_ub, self.base_b
        return (vstack([self.base_ub, csr_array(np.array(self.cut_rows))]).tocsr(),
                np.r_[self.base_b, np.zeros(len(self.cut_rows))])

    def _separate(self, x: np.ndarray) -> int:
        """Add the violated subtour cuts of ``x`` found by maximum flow from the start to each area."""
        nm, nn = self.nmoves, len(self.anode) + 1
        xm = x[:nm]
        on = xm > 1e-9
        cap = np.zeros((nn, nn))
        np.add.at(cap, (self.src_node[:nm][on], self.dst_node[:nm][on]), xm[on])
        y = cap.sum(axis=0)
        rows = cap.tolist()
        added, seen = 0, set()
        for k in sorted(np.flatnonzero(y[1:] > _EPS) + 1, key=lambda k: -y[k]):
            value, reach = _max_flow(rows, 0, int(k), y[k])
            if value >= y[k] - _EPS:
                continue
            inside = np.ones(nn, dtype=bool)
            inside[list(reach)] = False
            key = inside.tobytes()
            if key in seen:
                continue
            seen.add(key)
            for k2 in np.flatnonzero(inside & (y > value + _EPS)):  # the same set cuts off every such area
                self._cut(inside, int(k2))
                added += 1
        return added

    def solve(self, rounds: int = 30, deadline: Deadline = NEVER) -> float:
        """Solve the LP, adding violated cuts for up to ``rounds`` rounds; set :attr:`value`, :attr:`pen`,
        :attr:`tail` from the last solution's duals and return ``Z`` (``inf`` when the solver failed)."""
        res = None
        self.rounds = 0
        for k in range(rounds):
            deadline.check()
            self.rounds += 1
            a_ub, b_ub = self._ub()
            res = linprog(-self.c, A_ub=a_ub, b_ub=b_ub, A_eq=self.a_eq, b_eq=self.b_eq,
                          bounds=(0, None), method="highs-ds", options={"presolve": False})
            if res.status != 0 or k == rounds - 1 or self._separate(res.x) == 0:
                break
            res = None  # cuts were added: this solution is not the last LP's
        if res is None or res.status != 0:
            self.ok = False
            return self.value
        u_ub = np.maximum(0.0, -res.ineqlin.marginals)
        u_eq = -res.eqlin.marginals
        r = self.c - a_ub.T @ u_ub - self.a_eq.T @ u_eq
        self.value = float(u_ub @ b_ub + u_eq @ self.b_eq + np.maximum(r, 0.0).sum())
        self.pen = np.maximum(0.0, -r)
        nf = len(self.free_bits)
        self.pi = {b: float(v) for b, v in zip(self.free_bits, u_ub[1:1 + nf], strict=True)}
        y = np.zeros(len(self.anode) + 1)
        np.add.at(y, self.dst_node[:self.nmoves], res.x[:self.nmoves])
        self.y = {b: float(y[k]) for b, k in self.anode.items()}  # how often the LP's solution surveys each area
        self._tails()
        self.ok = True
        return self.value

    def fixing(self, b: int, value: int) -> LPBound:
        """This LP (its cuts so far too) with area ``b`` surveyed exactly ``value`` (0 or 1) times, not solved: its
        ``Z`` bounds the plans that survey ``b`` (``value`` 1) or leave it out (0)."""
        out = copy.copy(self)
        row = np.r_[(self.dst_node[:self.nmoves] == self.anode[b]).astype(float), np.zeros(self.nv - self.nmoves)]
        out.a_eq = vstack([self.a_eq, csr_array(row[None, :])]).tocsr()
        out.b_eq = np.r_[self.b_eq, float(value)]
        out.cut_rows = list(self.cut_rows)
        out.ok, out.value = False, float("inf")
        return out

    def _tails(self) -> None:
        """Per point the least penalty of any way to an ending (moves and the ending), sets and energy ignored."""
        n = len(self.pts)
        tail = np.full(n, np.inf)
        for cols in (self.stop_col, self.rend_col):
            for p, j in cols.items():
                tail[self.prow[p]] = min(tail[self.prow[p]], self.pen[j])
        nm = self.nmoves
        src, dst, pen = self.src_row[:nm], self.dst_row[:nm], self.pen[:nm]
        for _ in range(n):
            via = np.full(n, np.inf)
            np.minimum.at(via, src, pen + tail[dst])
            new = np.minimum(tail, via)
            if np.array_equal(new, tail):
                break
            tail = new
        self.tail = {p: float(tail[k]) for k, p in enumerate(self.pts)}

    def left_of(self, s: LabelSearch):
        """``(left, derive)`` for the child bound of the labels of ``s`` (a search on this LP's tables, or on a
        subset of their moves). ``left(done)`` is ``(total, per, ...)``, where ``per[b]`` is for each area
        ``b`` outside ``done`` ``(m, source)``: ``m`` the least a plan pays for ``b``, its least penalty of a
        move in from an area outside ``done`` (``source``) or its row's dual (what leaving it out costs; a
        critical area must be in; ``source`` 0), and ``total`` their sum with the least penalty of an
        ending from a point of an area outside ``done``; ``derive(it, c, done)`` is the same from ``it``, the
        answer for ``done`` less the area ``c`` (only the areas whose way in was from ``c`` are looked at).

        A child of such a label that surveyed ``b`` (at an exit of ``b``, outside ``done``) goes on with
        moves from areas outside ``done``: every area ``a`` it surveys later has one move in, from such an
        area, and every other area outside ``done`` it leaves out (paying ``a``'s dual in the identity of the
        module docstring); its ending is one column more. So its plans pay at least ``total - per[b][0]``
        more than its path: bound ``Z - P - (total - per[b][0])``.
        """
        owner, bitof, pen = s.prob.owner, s.bit, self.pen.tolist()
        ways: dict[int, list[tuple[float, int]]] = {b: [] for b in bitof.values()}
        ends: dict[int, float] = {}
        for p, row in s.moves.items():
            if owner[p] is None:
                continue
            sb = bitof[owner[p]]
            for b, n, _q, _de, _dl in row:
                ways[b].append((pen[self.col[(p, n)]], sb))
            for cols in (self.stop_col, self.rend_col):
                if p in cols:
                    ends[sb] = min(ends.get(sb, math.inf), pen[cols[p]])
        out = {b: math.inf if b & s.critical else self.pi.get(b, 0.0) for b in ways}
        # per area its ways in that beat leaving it out, the least per source area, least first
        into = {b: [w for w in first_per_source(sorted(ws)) if w[0] < out[b]] for b, ws in ways.items()}
        endings = sorted((v, b) for b, v in ends.items())

        def first(b: int, done: int) -> tuple[float, int]:
            for way in into[b]:
                if not done & way[1]:
                    return way
            return out[b], 0

        def ending(done: int) -> tuple[float, int]:
            for way in endings:
                if not done & way[1]:
                    return way
            return math.inf, 0

        def left(done: int) -> tuple[float, dict[int, tuple[float, int]], float, int]:
            per = {b: first(b, done) for b in into if not done & b}
            end = ending(done)
            return sum(m for m, _ in per.values()) + end[0], per, *end

        def derive(it: tuple, c: int, done: int) -> tuple[float, dict[int, tuple[float, int]], float, int]:
            _total, per, end, esrc = it
            per = {b: first(b, done) if way[1] == c else way for b, way in per.items() if b != c}
            if esrc == c:
                end, esrc = ending(done)
            return sum(m for m, _ in per.values()) + end, per, end, esrc

        return left, derive

    def fixed(self, incumbent: int, margin: float):
        """``keep(point, option)``: whether a plan with Λ above ``incumbent`` may take that move: the least
        penalty from the start to ``point``, the move's and its end's :attr:`tail` leave ``Z`` above it
        (reduced-cost fixing; the penalties of a plan's columns add up, so dropping the others is exact)."""
        n, nm = len(self.pts), self.nmoves
        src, dst, pen = self.src_row[:nm], self.dst_row[:nm], self.pen[:nm]
        head = np.full(n, np.inf)
        head[self.prow[START]] = 0.0
        for _ in range(n):
            via = np.full(n, np.inf)
            np.minimum.at(via, dst, head[src] + pen)
            new = np.minimum(head, via)
            if np.array_equal(new, head):
                break
            head = new
        tail = np.array([self.tail[p] for p in self.pts])
        ok = self.value - (head[src] + pen + tail[dst]) + margin >= incumbent + 1
        keep = {pn for pn, j in self.col.items() if ok[j]}
        self.kept = len(keep)
        return lambda p, n: (p, n) in keep


def _max_flow(cap: list[list[float]], s: int, t: int, enough: float) -> tuple[float, set[int]]:
    """The maximum flow from ``s`` to ``t`` (capacities ``cap``, dense), stopped once it reaches ``enough``,
    and the nodes reachable from ``s`` in the last residual graph (the source side of a minimum cut)."""
    n = len(cap)
    res = [row[:] for row in cap]
    flow = 0.0
    while True:
        parent = [-1] * n
        parent[s] = s
        queue = [s]
        for u in queue:
            ru = res[u]
            for v in range(n):
                if parent[v] < 0 and ru[v] > 1e-12:
                    parent[v] = u
                    queue.append(v)
            if parent[t] >= 0:
                break
        if parent[t] < 0:
            return flow, set(queue)
        b, v = float("inf"), t
        while v != s:
            u = parent[v]
            b = min(b, res[u][v])
            v = u
        v = t
        while v != s:
            u = parent[v]
            res[u][v] -= b
            res[v][u] += b
            v = u
        flow += b
        if flow >= enough - 1e-9:
            return flow, set()


def first_per_source(ways: list[tuple[float, int]]) -> list[tuple[float, int]]:
    """The first (best) way in of each source area of ``ways`` (sorted best first; a way is (value, its
    source's bit)): whether a way is open depends on its source alone."""
    seen, out = 0, []
    for way in ways:
        if not seen & way[1]:
            seen |= way[1]
            out.append(way)
    return out

