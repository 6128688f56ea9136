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
``highspy``, which keeps its basis between solves: a cut round and a node's re-solve
(:meth:`LPBound.node`, a label's path fixed) start from the last basis (a node's from the basis of the
node LP above it), and a node's dual simplex stops once its bound is below what the caller needs (the
bound is recomputed from its duals all the same): ~0.5-1 ms at Level 1 with 20 areas
(``docs/decisions/2026-12-17-labels-warm-lp.md``, ``2026-12-17-labels-l1-20.md``). Cuts are separated by maximum flow
on the support graph over areas.
"""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING

import highspy
import numpy as np
from scipy.sparse import csr_array, vstack

from ..deadline import NEVER, Deadline
from ..errors import InternalError
from ..mission.tables import START

if TYPE_CHECKING:
    from .labels import LabelSearch

_EPS = 1e-4  # a cut is added when it is violated by more than this
#: node LPs (:meth:`LPBound.node`) start from the basis of the node LP they were asked from (``start``), and stop
#: at the objective bound the caller needs
NODE_BASES = True
NODE_CUTOFF = True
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
        if bits != [1 << k for k in range(len(bits))]:
            raise InternalError("the label search's area bits are not 1 << k")  # left_of indexes by them
        self.area_bits = np.array(bits, dtype=np.int64)
        self.dst_bit = self.area_bits[self.dst_node[:nm] - 1]  # per move the bit of its area
        self._ways_cache: dict = {}
        self._ways_unique: dict = {}  # per search of :meth:`_ways`: one move a (target, source) pair of areas
        self._pairs_at = None
        self._g, self._g_done = None, -1  # the graph of :meth:`_graph` the last :meth:`_tails` used, its set
        self._ends = None  # the endings' points' rows and columns (:meth:`_tails`)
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
        self.free_index = {b: k for k, b in enumerate(self.free_bits)}
        self.area_fix: dict[int, float] = {}  # solver row -> its value, for the area rows :meth:`fix_area` fixed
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
        self._h: highspy.Highs | None = None  # the solver holding this LP (:meth:`_model`)
        self._sent = 0  # cut rows passed to it
        self._base_of = None  # the equalities :attr:`_rhs` was built with (:meth:`_base`)
        self._at, self._at_of = None, None  # the rows transposed (:meth:`reduced`) and what they were built of
        self._cm = (None, 0)  # :meth:`_cut_matrix` and how many cut rows it holds
        self.nodes = 0  # node LPs solved (:meth:`node`)
        self.basis = None  # the solver's basis of this view (:meth:`node`), kept for its descendants' node LPs
        self._last = None  # the basis the solver holds now, when it is one of :attr:`basis`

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
        if not pairs:
            return
        ab = np.array(sorted(pairs)).repeat(2, axis=0)  # the rows y_a - in({a, b}) and y_b - in({a, b}) in turn
        inside = np.zeros((len(ab), nn), dtype=bool)
        inside[np.arange(len(ab))[:, None], ab] = True
        self._cuts(inside, ab[np.arange(len(ab)), np.arange(len(ab)) % 2])

    def _cuts(self, inside: np.ndarray, ks: np.ndarray) -> None:
        """Add ``y_k - in(S) <= 0`` for each row of ``inside`` (``[cut, node]``: a boolean mask over nodes, the start
        not in it) and its area ``k`` in ``ks``, in one numpy pass."""
        nm = self.nmoves
        dst, src = self.dst_node[:nm], self.src_node[:nm]
        rows = np.zeros((len(ks), self.nv))
        rows[:, :nm] = (dst[None, :] == ks[:, None]) - (inside[:, dst] & ~inside[:, src]).astype(float)
        self.cut_rows.extend(rows)
        self.cuts += len(ks)

    def _cut_matrix(self) -> csr_array:
        """:attr:`cut_rows` as one sparse matrix ``[cut, column]``, extended by the rows added since the last call
        (the list stacked and made sparse anew with the other rows at every solve cost 1-3 ms at Level 1 and 8-18
        ms at Level 2)."""
        cm, n = self._cm
        if n != len(self.cut_rows):
            new = csr_array(np.array(self.cut_rows[n:]).reshape(-1, self.nv))
            cm = new if cm is None or n == 0 else vstack([cm, new]).tocsr()
            self._cm = (cm, len(self.cut_rows))
        return cm

    def _separate(self, x: np.ndarray) -> int:
        """Add the violated subtour cuts of ``x`` found by maximum flow from the start to each area."""
        nm, nn = self.nmoves, len(self.anode) + 1
        xm = x[:nm]
        on = xm > 1e-9
        cap = np.zeros((nn, nn))
        np.add.at(cap, (self.src_node[:nm][on], self.dst_node[:nm][on]), xm[on])
        y = cap.sum(axis=0)
        rows = cap.tolist()
        near = _near(rows)
        sets, ks, seen = [], [], set()
        for k in sorted(np.flatnonzero(y[1:] > _EPS) + 1, key=lambda k: -y[k]):
            value, reach = _max_flow(rows, 0, int(k), y[k], near)
            if value >= y[k] - _EPS:
                continue
            inside = np.ones(nn, dtype=bool)
            inside[list(reach)] = False
            key = inside.tobytes()
            if key in seen:
                continue
            seen.add(key)
            for k2 in np.flatnonzero(inside & (y > value + _EPS)):  # the same set cuts off every such area
                sets.append(inside)
                ks.append(int(k2))
        if ks:
            self._cuts(np.array(sets), np.array(ks))  # the rows in the order found, in one numpy pass
        return len(ks)

    def _model(self) -> highspy.Highs:
        """The HiGHS instance of this LP (built on first use: the flow and critical rows as equalities, the
        budget, area and cut rows as ``<=``, every column in [0, 1]), with the cuts added since passed on."""
        if self._h is None:
            a = vstack([self.a_eq, self.base_ub]).tocsc()
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = self.nv, a.shape[0]
            lp.col_cost_ = -self.c  # HiGHS minimises
            lp.col_lower_, lp.col_upper_ = np.zeros(self.nv), np.ones(self.nv)
            lp.row_lower_ = np.r_[self.b_eq, np.full(self.base_ub.shape[0], -np.inf)]
            lp.row_upper_ = np.r_[self.b_eq, self.base_b]
            lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
            lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = a.indptr, a.indices, a.data
            h = highspy.Highs()
            h.setOptionValue("output_flag", False)
            h.setOptionValue("presolve", "off")  # re-solves are warm: presolve would drop the basis
            # one thread, no scaling: a warm re-solve of ~10 iterations costs half (the decision record)
            h.setOptionValue("threads", 1)
            h.setOptionValue("simplex_scale_strategy", 0)
            h.passModel(lp)
            self._h, self._sent = h, 0
        new = self.cut_rows[self._sent:]
        if new:
            rows = csr_array(np.array(new))
            self._h.addRows(len(new), np.full(len(new), -np.inf), np.zeros(len(new)), rows.nnz,
                            rows.indptr[:-1].astype(np.int32), rows.indices.astype(np.int32), rows.data)
            self._sent = len(self.cut_rows)
        return self._h

    def _base(self):
        """The right-hand sides of the rows before the cuts (the equalities, the budget, the areas; the cuts' are
        0); built once per set of equalities (:meth:`fixing` adds one)."""
        if self._base_of is not self.a_eq:
            self._rhs = np.r_[self.b_eq, self.base_b]
            self._base_of = self.a_eq
        return self._rhs

    def reduced(self, u: np.ndarray) -> np.ndarray:
        """``c - uA`` for the row duals ``u`` (as the solver's rows: the equalities, the budget, the areas, the
        cuts sent): one product with the rows transposed, stacked again (sparse blocks: ~0.1-0.4 ms) when they
        changed."""
        cm = self._cut_matrix() if self.cut_rows else None
        got = self._at_of
        if got is None or got[0] is not self.a_eq or got[1] != len(u) or got[2] is not cm:
            parts = [self.a_eq, self.base_ub]
            ncut = len(u) - self.a_eq.shape[0] - self.base_ub.shape[0]
            if ncut:
                parts.append(cm if cm.shape[0] == ncut else cm[:ncut])
            self._at, self._at_of = vstack(parts, format="csr").T, (self.a_eq, len(u), cm)
        return self.c - self._at @ u

    def _run(self, cutoff: bool = False) -> highspy.HighsSolution | None:
        """Solve the LP as it stands (warm from the solver's last basis); its solution, ``None`` unless optimal
        (``cutoff``: or stopped at the objective bound, its duals dual feasible)."""
        h = self._model()
        h.run()
        status = h.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal and not (
                cutoff and status == highspy.HighsModelStatus.kObjectiveBound):
            return None
        return h.getSolution()

    def _duals(self, row_dual, fixed=()) -> tuple[float, np.ndarray, np.ndarray]:
        """``(Z, pen, u)`` from the solver's row duals by weak duality, the columns ``fixed`` at 1 (see the
        module docstring): valid whatever the duals are."""
        rhs = self._base()
        neq = self.a_eq.shape[0]
        u = -np.asarray(row_dual)  # HiGHS minimised -c
        if self.area_fix:  # area rows made equalities (:meth:`fix_area`): their right-hand side and sign
            free = np.ones(len(u), dtype=bool)  # the rows whose dual may have either sign: the equalities
            free[neq:] = False
            rhs = rhs.copy()
            for row, value in self.area_fix.items():
                rhs[row], free[row] = value, value == 1.0
            u[~free] = np.maximum(0.0, u[~free])
        else:
            np.maximum(u[neq:], 0.0, out=u[neq:])
        r = self.reduced(u)
        gain = np.maximum(r, 0.0)
        if len(fixed):
            gain[fixed] = r[fixed]
        return float(u[:len(rhs)] @ rhs + gain.sum()), np.maximum(0.0, -r), u  # the cuts' right-hand sides are 0

    def solve(self, rounds: int = 30, deadline: Deadline = NEVER) -> float:
        """Solve the LP, adding violated cuts for up to ``rounds`` rounds; set :attr:`value`, :attr:`pen`,
        :attr:`tail` from the last solution's duals and return ``Z`` (``inf`` when the solver failed)."""
        sol = None
        self.rounds = 0
        for k in range(rounds):
            deadline.check()
            self.rounds += 1
            sol = self._run()
            if sol is None or k == rounds - 1 or self._separate(np.asarray(sol.col_value)) == 0:
                break
            sol = None  # cuts were added: this solution is not the last LP's
        if sol is None:
            self.ok = False
            return self.value
        self.value, self.pen, u = self._duals(sol.row_dual)
        neq, nf = self.a_eq.shape[0], len(self.free_bits)
        self.pi = {b: float(v) for b, v in zip(self.free_bits, u[neq + 1:neq + 1 + nf], strict=True)}
        x = np.asarray(sol.col_value)
        y = np.zeros(len(self.anode) + 1)
        np.add.at(y, self.dst_node[:self.nmoves], x[:self.nmoves])
        self.y = {b: float(y[k]) for b, k in self.anode.items()}  # how often the LP's solution surveys each area
        self._tails()
        self.ok = True
        return self.value

    def drop_slack_cuts(self) -> int:
        """Take the cuts that are slack with a zero dual in the last solution out of the solver (and of
        :attr:`cut_rows`); returns how many. Any subset of valid cuts is a relaxation still, the duals of these
        rows are 0, so :attr:`value` and :attr:`pen` stay; the basis stays optimal. Node LPs (:meth:`node`) on the
        fewer rows cost about half (``docs/decisions/2026-12-17-labels-node-cost.md``)."""
        if self._h is None or not self.ok or not self.cut_rows:
            return 0
        h = self._model()
        sol = h.getSolution()
        first = self.a_eq.shape[0] + self.base_ub.shape[0]
        dual = np.asarray(sol.row_dual)[first:]
        value = np.asarray(sol.row_value)[first:]
        drop = np.flatnonzero((np.abs(dual) < 1e-9) & (value < -1e-6))
        if len(drop) == 0:
            return 0
        h.deleteRows(len(drop), (drop + first).astype(np.int32))
        keep = np.ones(len(self.cut_rows), dtype=bool)
        keep[drop] = False
        cm, n = self._cm
        self._cm = (cm[keep], int(keep.sum())) if cm is not None and n == len(keep) else (None, 0)
        self.cut_rows = [r for r, k in zip(self.cut_rows, keep, strict=True) if k]
        self._sent = len(self.cut_rows)
        return len(drop)

    def restrict(self, s: LabelSearch, deadline: Deadline = NEVER) -> None:
        """Keep only the move columns of ``s`` (a search on a subset of this LP's moves: :meth:`fixed`'s) and the
        endings, in place: the columns leave the solver (``deleteCols``, its basis and cuts kept) and the LP is
        solved again (warm; no iteration when the columns left were nonbasic at 0). Its bounds then hold for the
        plans of ``s``. A node LP on the ~40 % of the columns reduced-cost fixing keeps at Level 1 with 20 areas
        costs ~20 % less in the solver (a re-solve with no iteration 198 -> 66 µs).
        """
        keep = sorted({self.col[(p, n)] for p, row in s.moves.items() for _b, n, *_ in row})
        nm = len(keep)
        idx = np.array(keep + list(range(self.nmoves, self.nv)), dtype=np.int64)
        gone = np.setdiff1d(np.arange(self.nv), idx).astype(np.int32)
        new = np.full(self.nv, -1, dtype=np.int64)
        new[idx] = np.arange(len(idx))
        h = self._model()
        if len(gone):
            h.deleteCols(len(gone), gone)
        self.col = {pn: int(new[j]) for pn, j in self.col.items() if new[j] >= 0}
        self.stop_col = {p: int(new[j]) for p, j in self.stop_col.items()}
        self.rend_col = {p: int(new[j]) for p, j in self.rend_col.items()}
        self.nmoves, self.nv = nm, len(idx)
        self.src_node, self.dst_node = self.src_node[idx], self.dst_node[idx]
        self.src_row, self.dst_row = self.src_row[idx], self.dst_row[idx]
        self.dst_bit = self.area_bits[self.dst_node[:nm] - 1]
        self.c = self.c[idx]
        self.a_eq = self.a_eq[:, idx].tocsr()
        self.base_ub = self.base_ub[:, idx].tocsr()
        self.cut_rows = [r[idx] for r in self.cut_rows]
        self._sent = len(self.cut_rows)
        self._cm, self._at, self._at_of, self._base_of = (None, 0), None, None, None
        self._pairs_at, self._ends, self._g, self._g_done = None, None, None, -1
        self._ways_cache, self._ways_unique = {}, {}
        self.basis = self._last = None
        self.solve(rounds=1, deadline=deadline)

    def keep_basis(self) -> None:
        """Keep the solver's basis (of the last solve) as this LP's: the node LPs asked from it start there."""
        if NODE_BASES and self._h is not None:
            self.basis = self._last = self._h.getBasis()

    def node(self, fixed: list[int], done: int, rounds: int = 1, need: float = -math.inf,
             start: LPBound | None = None) -> LPBound | None:
        """The LP with the columns ``fixed`` (a label's path, surveying the areas ``done``) at 1, re-solved warm
        from the last basis: a view of this LP whose :attr:`value`, :attr:`pen`, :attr:`tail` and :attr:`pi`
        bound the plans that extend the path (its columns' ``r`` in ``Z``: ``Z - Σ pen`` over the further
        columns, the identity of the module docstring with the path's ``x_j = 1``); ``None`` when the solver
        gave no optimal solution. The tails avoid moves into ``done`` (no such plan takes one). Up to ``rounds``
        solves: the cuts a node's solution violates are added (for every plan: they stay) and it is solved again.
        When the view's ``Z`` is below ``need`` (the caller drops the path), its tails and :attr:`pi` are not
        computed (``tail`` is ``None``).

        ``start``: a view this method returned before (with :data:`NODE_BASES`): the solve starts from its basis
        (an ancestor's: a few iterations from there) unless the solver's last one is it. With
        :data:`NODE_CUTOFF` and one round the dual simplex stops once its bound is below ``need`` (its duals are
        dual feasible; the bound is recomputed from them all the same)."""
        h = self._model()
        if start is not None and start.basis is not None and self._last is not start.basis:
            h.setBasis(start.basis)
        idx = np.asarray(fixed, dtype=np.int32)
        h.changeColsBounds(len(idx), idx, np.ones(len(idx)), np.ones(len(idx)))
        cutoff = NODE_CUTOFF and rounds == 1 and need > -math.inf
        if cutoff:
            h.setOptionValue("objective_bound", -need)  # HiGHS minimises -c: stop once min(-cx) > -need
        try:
            for k in range(rounds):
                sol = self._run(cutoff)
                if sol is None or k == rounds - 1 or self._separate(np.asarray(sol.col_value)) == 0:
                    break
        finally:
            h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.ones(len(idx)))
            if cutoff:
                h.setOptionValue("objective_bound", math.inf)
        self.nodes += 1
        self._last = None
        if sol is None:
            return None
        out = copy.copy(self)
        out.value, out.pen, u = self._duals(sol.row_dual, idx)
        out.basis = None
        if out.value < need:
            out.tail = out.tails = None
            return out
        if NODE_BASES:
            out.basis = self._last = h.getBasis()
        neq, nf = self.a_eq.shape[0], len(self.free_bits)
        out.pi = {b: float(v) for b, v in zip(self.free_bits, u[neq + 1:neq + 1 + nf], strict=True)}
        out._tails(done)
        return out

    def area_row(self, b: int) -> int | None:
        """The solver's row of area ``b``'s "at most once" (``None`` for a critical area: its row is an equality)."""
        k = self.free_index.get(b)
        return None if k is None else self.a_eq.shape[0] + 1 + k

    def fix_area(self, b: int, value: int | None) -> None:
        """Area ``b`` (not critical) surveyed exactly ``value`` (0 or 1) times in this LP, in place and warm (its row's
        bounds; ``None``: at most once again). Not solved: :meth:`solve` next; the bounds then hold for the plans
        that survey ``b`` (1) or leave it out (0)."""
        row = self.area_row(b)
        h = self._model()
        if value is None:
            self.area_fix = {r: v for r, v in self.area_fix.items() if r != row}  # views made before keep theirs
            h.changeRowBounds(row, -np.inf, 1.0)
        else:
            self.area_fix = {**self.area_fix, row: float(value)}
            h.changeRowBounds(row, float(value) if value else -np.inf, float(value))
        self.ok = False

    def fixing(self, b: int, value: int) -> LPBound:
        """This LP (its cuts so far too) with area ``b`` surveyed exactly ``value`` (0 or 1) times, not solved: its
        ``Z`` bounds the plans that survey ``b`` (``value`` 1) or leave it out (0)."""
        out = copy.copy(self)
        row = np.r_[(self.dst_node[:self.nmoves] == self.anode[b]).astype(float), np.zeros(self.nv - self.nmoves)]
        out.a_eq = vstack([self.a_eq, csr_array(row[None, :])]).tocsr()
        out.b_eq = np.r_[self.b_eq, float(value)]
        out.cut_rows = list(self.cut_rows)
        out.ok, out.value = False, float("inf")
        out._h = None  # a solver of its own
        if self.area_fix:
            raise ValueError("fixing() copies an LP without fix_area() rows only")
        return out

    def _graph(self, done: int) -> np.ndarray:
        """``[point, point]``: the least penalty of a move between them that enters no area of ``done``."""
        n, nm = len(self.pts), self.nmoves
        if self._pairs_at is None:  # the moves grouped by (point, point), for one reduceat a graph
            key = self.src_row[:nm] * n + self.dst_row[:nm]
            order = np.argsort(key, kind="stable")
            first = np.flatnonzero(np.r_[True, key[order][1:] != key[order][:-1]]) if nm else np.zeros(0, int)
            self._pairs_at = (order, first, key[order][first])
        order, first, cells = self._pairs_at
        pen = self.pen[:nm]
        if done:
            pen = np.where(self.dst_bit & done, np.inf, pen)
        g = np.full(n * n, np.inf)
        if len(order):
            g[cells] = np.minimum.reduceat(pen[order], first)
        return g.reshape(n, n)

    def _tails(self, done: int = 0) -> None:
        """Per point the least penalty of any way to an ending (moves and the ending) that enters no area of
        ``done``, sets and energy ignored otherwise."""
        if self._ends is None:  # the endings' columns and their points' rows
            ends = [(self.prow[p], j) for cols in (self.stop_col, self.rend_col) for p, j in cols.items()]
            self._ends = tuple(np.array([e[k] for e in ends], dtype=np.int64) for k in (0, 1))
        rows, cols = self._ends
        tail = np.full(len(self.pts), np.inf)
        np.minimum.at(tail, rows, self.pen[cols])
        g = self._g = self._graph(done)
        self._g_done = done
        tail = _shortest(g.tolist(), tail.tolist())
        self.tails = np.array(tail)
        self.tail = dict(zip(self.pts, tail, strict=True))

    def _ways(self, s: LabelSearch) -> tuple[np.ndarray, ...]:
        """The moves of ``s`` out of an area's exit as columns with their source and target area indices, and its
        endings out of an area's exit as columns with their source area indices (cached per search)."""
        got = self._ways_cache.get(id(s))
        if got is not None and got[0] is s:
            return got[1]
        index = {b: k for k, b in enumerate(self.area_bits.tolist())}
        owner, bitof = s.prob.owner, s.bit
        cols, src, dst, ecols, esrc = [], [], [], [], []
        for p, row in s.moves.items():
            if owner[p] is None:
                continue
            sb = index[bitof[owner[p]]]
            for b, n, _q, _de, _dl in row:
                cols.append(self.col[(p, n)])
                src.append(sb)
                dst.append(index[b])
            for ends in (self.stop_col, self.rend_col):
                if p in ends:
                    ecols.append(ends[p])
                    esrc.append(sb)
        out = tuple(np.array(v, dtype=np.int64) for v in (cols, src, dst, ecols, esrc))
        self._ways_cache[id(s)] = (s, out)
        self._ways_unique[id(s)] = len(set(zip(dst, src, strict=True))) == len(dst)
        return out

    def left_of(self, s: LabelSearch, done: int = 0):
        """``(left, derive)`` for the child bound of the labels of ``s`` (a search on this LP's tables, or on a
        subset of their moves). ``left(done)`` is ``(total, ms, sources, end, its source)``, where for each area
        ``b`` outside ``done`` (area bit ``1 << k``) ``ms[k]`` is the least a plan pays for ``b``, its least
        penalty of a move in from an area outside ``done`` (``sources[k]``, that area's bit) or its row's dual
        (what leaving it out costs; a critical area must be in; source 0), 0 for the areas of ``done``, and
        ``total`` their sum with the least penalty of an ending from a point of an area outside ``done``;
        ``derive(it, c, done)`` is the same from ``it``, the answer for ``done`` less the area ``c`` (only the
        areas whose way in was from ``c`` are looked at; lists, so that a label's copy is one C-level copy).

        A child of such a label that surveyed ``b`` (at an exit of ``b``, outside ``done``) goes on with
        moves from areas outside ``done``: every area ``a`` it surveys later has one move in, from such an
        area, and every other area outside ``done`` it leaves out (paying ``a``'s dual in the identity of the
        module docstring); its ending is one column more. So its plans pay at least ``total - ms[k]`` more
        than its path: bound ``Z - P - (total - ms[k])``. With ``done`` (a node LP's set): only for the
        labels whose set holds ``done``, whose plans enter no area of it and leave none.
        """
        cols, src, dst, ecols, esrc = self._ways(s)
        bits = self.area_bits
        nb = len(bits)
        pen = self.pen
        way = np.full((nb, nb), np.inf)  # [area, source area]: its least penalty of a move in from there
        end = np.full(nb, np.inf)
        if self._ways_unique.get(id(s)):  # one move a pair of areas (Level 1): no reduction
            way[dst, src] = pen[cols]
            np.minimum.at(end, esrc, pen[ecols])
            if done:
                off = (bits & done) != 0
                way[off, :] = way[:, off] = end[off] = np.inf
        else:
            if done:
                off = (bits & done) != 0
                on = ~(off[src] | off[dst])
                cols, src, dst = cols[on], src[on], dst[on]
                eon = ~off[esrc]
                ecols, esrc = ecols[eon], esrc[eon]
            np.minimum.at(way, (dst, src), pen[cols])
            np.minimum.at(end, esrc, pen[ecols])
        order = np.argsort(way, axis=1, kind="stable")
        values = np.take_along_axis(way, order, axis=1).tolist()  # per area its ways in, least first
        sources = bits[order].tolist()  # ... and their source areas' bits
        blist = bits.tolist()
        out = [math.inf if b & s.critical else self.pi.get(b, 0.0) for b in blist]
        endings = sorted((v, blist[k]) for k, v in enumerate(end.tolist()) if v < math.inf)
        outside = [k for k, b in enumerate(blist) if not done & b]

        ways = [list(zip(vs, bs, strict=True)) for vs, bs in zip(values, sources, strict=True)]

        def first(k: int, done: int) -> tuple[float, int]:
            ob = out[k]
            for v, b in ways[k]:
                if not v < ob:  # sorted: no later way beats leaving the area out
                    break
                if not done & b:
                    return v, b
            return ob, 0

        def ending(done: int) -> tuple[float, int]:
            for way in endings:
                if not done & way[1]:
                    return way
            return math.inf, 0

        def left(done: int) -> tuple[float, list[float], list[int], float, int]:
            ms, srcs = [0.0] * nb, [0] * nb
            for k in outside:
                if not done & blist[k]:
                    ms[k], srcs[k] = first(k, done)
            end = ending(done)
            return sum(ms) + end[0], ms, srcs, *end

        def derive(it: tuple, c: int, done: int) -> tuple[float, list[float], list[int], float, int]:
            total, ms, srcs, end, esrc = it  # the total kept as it changes (no sum a call)
            ms, srcs = ms[:], srcs[:]
            k = c.bit_length() - 1
            total -= ms[k]
            ms[k] = srcs[k] = 0
            if c in srcs:
                k = srcs.index(c)
                while True:
                    v, srcs[k] = first(k, done)
                    total += v - ms[k]
                    ms[k] = v
                    if c not in srcs:
                        break
                    k = srcs.index(c, k + 1)
            if esrc == c:
                e, esrc = ending(done)
                total += e - end
                end = e
            if not total < math.inf:  # an inf part (a critical area or the ending with no way left) came or went
                total = sum(ms) + end
            return total, ms, srcs, end, esrc

        return left, derive

    def fixed(self, incumbent: int, margin: float):
        """``keep(point, option)``: whether a plan with Λ above ``incumbent`` may take that move: the least
        penalty from the start to ``point``, the move's and its end's :attr:`tail` leave ``Z`` above it
        (reduced-cost fixing; the penalties of a plan's columns add up, so dropping the others is exact)."""
        ok = self.open_moves(START, 0, incumbent + 1 - margin)
        keep = {pn for pn, j in self.col.items() if ok[j]}
        self.kept = len(keep)
        return lambda p, n: (p, n) in keep

    def open_moves(self, at: int, done: int, need: float) -> np.ndarray:
        """Per move column: whether a plan that is at point ``at`` having surveyed ``done`` (the path this LP
        fixed, or none from the start) may take it and reach ``Λ >= need``: the least penalty from ``at`` to
        the move's point (entering no area of ``done``), the move's and its end's :attr:`tail` leave ``Z`` at
        least ``need``."""
        n, nm = len(self.pts), self.nmoves
        g = self._g if done == self._g_done else self._graph(done)
        head = [math.inf] * n
        head[self.prow[at]] = 0.0
        head = np.array(_shortest(g.T.tolist(), head))
        pen = self.pen[:nm]
        if done:
            pen = np.where(self.dst_bit & done, np.inf, pen)
        return self.value - (head[self.src_row[:nm]] + pen + self.tails[self.dst_row[:nm]]) >= need


def _shortest(g: list[list[float]], dist: list[float]) -> list[float]:
    """``dist[i] = min(dist[i], min_k g[i][k] + dist[k])`` to its fixed point: the least of ``dist`` at the end
    of a path from ``i`` through the dense graph ``g`` (entries >= 0, ``inf``: no edge), by Dijkstra from the
    ends (each path's sum taken from its end, as a Bellman-Ford over ``g`` would)."""
    n = len(dist)
    left = list(range(n))
    inf = math.inf
    while left:
        k = min(left, key=dist.__getitem__)
        dk = dist[k]
        if dk == inf:
            break
        left.remove(k)
        for i in left:
            v = g[i][k] + dk
            if v < dist[i]:
                dist[i] = v
    return dist


def _max_flow(cap: list[list[float]], s: int, t: int, enough: float,
              near: list[list[int]] | None = None) -> tuple[float, set[int]]:
    """The maximum flow from ``s`` to ``t`` (capacities ``cap``, dense), stopped once it reaches ``enough``,
    and the nodes reachable from ``s`` in the last residual graph (the source side of a minimum cut).
    ``near``: per node, in increasing order, the nodes with a capacity to or from it (:func:`_near`; the only arcs a
    residual graph can have: the search then scans those instead of every node, in the same order)."""
    n = len(cap)
    if near is None:
        near = _near(cap)
    res = [row[:] for row in cap]
    flow = 0.0
    while True:
        parent = [-1] * n
        parent[s] = s
        queue = [s]
        for u in queue:
            ru = res[u]
            for v in near[u]:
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


def _near(cap: list[list[float]]) -> list[list[int]]:
    """Per node the nodes with a positive capacity to or from it, in increasing order (:func:`_max_flow`)."""
    n = len(cap)
    return [[v for v in range(n) if cap[u][v] > 0 or cap[v][u] > 0] for u in range(n)]


def first_per_source(ways: list[tuple[float, int]]) -> list[tuple[float, int]]:
    """The first (best) way in of each source area of ``ways`` (sorted best first; a way is (value, its
    source's bit)): whether a way is open depends on its source alone."""
    seen, out = 0, []
    for way in ways:
        if not seen & way[1]:
            seen |= way[1]
            out.append(way)
    return out

