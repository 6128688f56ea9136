"""A Lagrangian walk bound for the label search: what a plan can still gain, by a table lookup.

Contract: after :meth:`WalkBound.optimise`, :meth:`WalkBound.upper` is an
upper bound on the Λ of every plan that extends a label (surveyed set,
position, energy used, Λ so far), for any multipliers: admissible whatever
the optimisation did.

Why: the knapsack bound of :mod:`.labels` weighs every area with its cheapest
way in, ignoring the route; on generated missions that leaves gaps of 8-16 %
and the search grows fast. Here the route is exact and "each area at most
once" is relaxed instead. A *walk* is any sequence of decisions from a point
with an ending in which areas may repeat, but not two steps apart (no
``a -> b -> a``: 2-cycle elimination, the relaxation's commonest defect);
``h(p, x, b)`` is the best Λ of a walk from point ``p`` whose first area is
not ``x`` (the area before ``p``'s), using at most ``b`` energy buckets, where
each visit of area ``a`` pays a penalty ``π_a >= 0``. For a label with set
``S`` at ``q``, reached from a point of area ``x`` (``x`` in ``S``), with
energy ``e`` used, every real continuation is such a walk visiting each area
outside ``S`` at most once and none inside it, so

    Λ <= Λ_so_far + h(q, x, ⌊(E - e) / Δ⌋) + Σ_{a ∉ S} π_a

(weak duality: the penalties cost at most what the credit gives back). Energy
is counted in buckets of ``Δ`` energy, each move costing ``⌊de / Δ⌋``: a real
continuation spends ``Σ de <= E - e``, so ``Σ ⌊de / Δ⌋ <= ⌊(E - e) / Δ⌋``,
a relaxation. ``Δ`` is at most the cheapest move, so every move costs at
least one bucket and ``h`` is a finite dynamic program over buckets
(vectorised with numpy, a block of buckets at a time; "first area not ``x``"
needs only the best walk, its first area and the best walk with another first
area, per bucket and point; a move another from the same point into the same
area and exit beats in buckets and gain is left out). The multipliers come
from the knapsack's LP dual, improved by a few subgradient steps on the root
label (Polyak steps towards the incumbent).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..deadline import NEVER, Deadline
from ..mission.tables import START

if TYPE_CHECKING:
    from .labels import LabelSearch

NO = -(1 << 62)


class WalkBound:
    """The walk table of one label search (see the module docstring)."""

    def __init__(self, s: LabelSearch, buckets: int = 200, max_buckets: int = 20000) -> None:
        self.s = s
        pts = sorted(s.moves)
        self.row = {p: k for k, p in enumerate(pts)}
        bits = sorted(s.bit.values())
        self.aidx = {b: k for k, b in enumerate(bits)}
        moves = [(self.row[p], self.row[q], de, dl, self.aidx[b], n) for p in pts for b, n, q, de, dl in s.moves[p]]
        cmin = min((m[2] for m in moves), default=0)
        self.ok = cmin > 0
        self.step = max(1, min(cmin, s.energy // buckets)) if self.ok else 1
        self.nb = s.energy // self.step
        if self.nb > max_buckets:
            self.ok = False
        if not self.ok:
            return
        moves = self._undominated(moves)
        moves.sort(key=lambda m: (m[0], m[4], m[1]))  # by source point, then area
        # the tables below are built from Python lists (a few hundred moves at most): the same arrays as numpy's
        # grouping would give, without a dozen numpy functions' first calls in the process (20-50 µs each)
        step, na = self.step, len(bits)
        self.dst = np.array([m[1] for m in moves])
        self.energies = np.array([m[2] for m in moves])
        cost = [m[2] // step for m in moves]
        self.cost = np.array(cost)
        self.val = np.array([m[3] for m in moves], dtype=float)
        self.area = np.array([m[4] for m in moves])
        self.option = [m[5] for m in moves]
        self.none = na  # the "previous area" of the start
        self.parea = [na] * len(pts)  # the area of each point
        for o in s.prob.options:
            self.parea[self.row[o.exit]] = self.aidx[s.bit[o.area]]
        self.src_area = np.array([self.parea[m[0]] for m in moves])
        # groups: (source, area), the moves in a row; groups of groups: source; [source, area] -> its group, or the
        # row of -inf after the groups (a last column always is)
        gstarts, gsrc, garea, srows, dense = [], [], [], [], []
        for k, m in enumerate(moves):
            if k == 0 or m[0] != moves[k - 1][0] or m[4] != moves[k - 1][4]:
                if not gsrc or m[0] != gsrc[-1]:
                    srows.append(m[0])
                    dense.append([None] * (na + 1))
                dense[-1][m[4]] = len(gstarts)
                gstarts.append(k)
                gsrc.append(m[0])
                garea.append(m[4])
        for row in dense:
            row[:] = [len(gstarts) if g is None else g for g in row]
        self.gstarts, self.garea, self.srows = np.array(gstarts), np.array(garea), np.array(srows)
        self.sstarts = np.array([i for i in range(len(gsrc)) if i == 0 or gsrc[i] != gsrc[i - 1]])
        self.dense = np.array(dense)
        self.single = len(gstarts) == len(moves)  # one move per (source, area) (Level 1): group = move
        self.whole = srows == list(range(len(pts)))  # every point has a move out
        self.by_row: dict[int, list[int]] = {}
        for k, m in enumerate(moves):
            self.by_row.setdefault(m[0], []).append(k)
        self.cmin = min(cost)
        # [bucket, point]: the best ending there (stop: 0, or the rendezvous from its buckets on), -inf for none
        base = np.empty((self.nb + 1, len(pts)))
        for k, p in enumerate(pts):
            stop = 0.0 if s.stop[p] else -math.inf
            base[:, k] = stop
            if s.rend[p]:
                base[s.rend[p][0] // step:, k] = max(stop, float(s.rend[p][1]))
        self.base = base
        self.pi = np.zeros(len(bits))
        self.table: np.ndarray | None = None  # [bucket, row, x], after optimise
        self.pi_bit: dict[int, float] = {}
        self.total = 0.0
        self.root = math.inf
        self._block_key: tuple | None = None
        self._block_list: list[tuple] = []

    def _undominated(self, moves: list[tuple]) -> list[tuple]:
        """Drop a move when another from the same point into the same area and exit costs no more buckets and
        gains no less: the walks are the same with either, the penalty is the area's (at Level 2 about half go).
        With one move per point, area and exit (Level 1) none goes: the moves as given (the caller sorts them)."""
        if len({(m[0], m[4], m[1]) for m in moves}) == len(moves):
            return moves
        best: dict[tuple[int, int, int], list[tuple]] = {}
        for m in sorted(moves, key=lambda m: (m[2] // self.step, -m[3])):
            front = best.setdefault((m[0], m[4], m[1]), [])
            if not any(f[2] // self.step <= m[2] // self.step and f[3] >= m[3] for f in front):
                front.append(m)
        return [m for front in best.values() for m in front]

    def _dp(self, pi: np.ndarray, into: np.ndarray | None = None) -> np.ndarray:
        """``[bucket, row, x]``: the best walk from ``row`` within ``bucket`` buckets whose first area is
        not ``x``, for the penalties ``pi`` (written into the memory of ``into``, a table of :meth:`_dp`'s that
        nothing reads any more, where given).

        Per block of buckets, every move's value is one lookup (its end point, its source's area as the
        ``x`` there, the buckets left: :meth:`_blocks`), the best per ``[bucket, source, area]``; per
        source the best and the next area's value (one partition) and the best's area give every ``x``.
        """
        nr, na = len(self.row), len(self.aidx)
        # and a last cell of -inf: a move that does not fit
        flat = np.empty((self.nb + 1) * nr * (na + 1) + 1) if into is None else into.base
        flat[-1] = -np.inf
        h = flat[:-1].reshape(self.nb + 1, nr, na + 1)
        h[...] = self.base[:, :, None]
        single, gstarts, dense, srows, whole = self.single, self.gstarts, self.dense, self.srows, self.whole
        if single and whole:
            # [bucket, source, area] with the bucket's ending value in the last column (its cell reads the table's
            # entry of the bucket itself, still the ending's: :meth:`_blocks`; every cell without a move reads the
            # -inf cell, 0 added): per row its best cell and the best of the others, the ending in both; the
            # value for x = the row's best area is the second, for every other x and the start's none the first.
            # The same maxima over the same sums as below, so the same table
            v = np.append(self.val - pi[self.area], 0.0)[dense]
            for lo, hi, cells, _, _, off in self._blocks():
                d = flat.take(cells)
                d += v
                d = d.reshape(len(off), na + 1)
                first = d.argmax(axis=1)
                first += off  # flat indices of the rows' best cells
                flat_d = d.ravel()
                top1 = flat_d.take(first)
                flat_d[first] = -np.inf
                second = d.argmax(axis=1)
                second += off
                out = h[lo:hi].reshape(len(off), na + 1)  # every point is a source: the block is a view
                out[...] = top1[:, None]
                out.ravel()[first] = flat_d.take(second)
                out[:, na] = top1
            return h
        v = np.append(self.val - pi[self.area], -np.inf)  # and a last "move" of -inf: none
        gstarts = np.append(gstarts, len(self.cost))
        v = v[dense] if single else v[:, None]
        for lo, hi, cells, bv, at, _ in self._blocks():
            if single:  # cells and v laid out [bucket, source, area] already
                d = flat.take(cells) + v
            else:  # [move, bucket], the best per (source, area), then laid out
                d = np.maximum.reduceat(flat.take(cells) + v, gstarts, axis=0).T[:, dense]
            # per (bucket, source): the best area's value, that area, and the best of the others (the value for
            # x = that area): rows of ``d`` as ``[bucket * source, area]``
            d = d.reshape(len(at), na + 1)
            first = d.argmax(axis=1)
            top1 = np.maximum(d[at, first], bv)
            d[at, first] = -np.inf
            top2 = np.maximum(d[at, d.argmax(axis=1)], bv)
            if whole:  # every point is a source: the block of the table is a view
                out = h[lo:hi].reshape(len(at), na + 1)
                out[...] = top1[:, None]
                out[at, first] = top2
            else:
                out = np.repeat(top1[:, None], na + 1, axis=1)
                out[at, first] = top2
                h[lo:hi, srows] = out.reshape(hi - lo, len(srows), na + 1)
        return h

    def _blocks(self) -> list[tuple]:
        """The DP's blocks of buckets ``lo..hi-1`` (each reads only buckets below ``lo``), with what does
        not depend on the penalties: per bucket each move's flat index into ``[bucket, row, x]`` (its end
        point, its source's area, the buckets left; the last cell, -inf, where it does not fit or there is
        no move), at Level 1 laid out ``[bucket, source, area]`` (where every point has a move out, the last column
        reading the bucket's own ending value), the endings' values, the rows ``[bucket * source]`` and their first
        cells; built again if the costs changed."""
        key = (self.cost, self.cmin)
        if self._block_key is None or self._block_key[0] is not key[0] or self._block_key[1] != key[1]:
            nr, nx, single = len(self.row), len(self.aidx) + 1, self.single
            never = (self.nb + 1) * nr * nx
            if single:
                # [source, area] -> its move's cost and its cell's offset (end point, source's area), laid out as the
                # DP reads them ([bucket, source, area]); the cells without a move cost more than every bucket, so
                # they read the last cell (-inf) as a move that does not fit does
                c = np.append(self.cost, self.nb + 1)[self.dense][None]
                off = (np.append(self.dst, 0) * nx + np.append(self.src_area, 0))[self.dense][None]
            else:  # [move, bucket]
                c, off = self.cost[:, None], (self.dst * nx + self.src_area)[:, None]
            fill = single and self.whole
            if single:  # the cells of every bucket at once, [bucket, source, area] (a block's are a slice of them)
                every = np.arange(self.nb + 1)[:, None, None] - c
                gone = every < 0
                every *= nr * nx
                every += off
                every[gone] = never
                if fill:  # the last column (no area) reads the bucket's own ending value (:meth:`_dp`)
                    every[:, :, -1] = (np.arange(self.nb + 1)[:, None] * nr + np.arange(nr)[None, :]) * nx
            rows = np.arange(self.cmin * len(self.srows))  # a block's rows [bucket * source] (the last's fewer)
            firsts = rows * nx  # and their first cells
            blocks, lo = [], 0
            while lo <= self.nb:
                hi = min(self.nb + 1, lo + self.cmin)
                if single:
                    cells = every[lo:hi]
                else:
                    idx = np.arange(lo, hi)[None, :] - c
                    cells = np.where(idx >= 0, idx * (nr * nx) + off, never)
                    cells = np.concatenate((cells, np.full((1, hi - lo), never)))  # and the row of no move
                k = (hi - lo) * len(self.srows)
                # the endings' values (the DP over the last column reads them in the table itself)
                bv = None if fill else self.base[lo:hi, self.srows].ravel()
                blocks.append((lo, hi, cells, bv, rows[:k], firsts[:k]))
                lo = hi
            self._block_key, self._block_list = key, blocks
        return self._block_list

    def _walk(self, h: np.ndarray, pi: np.ndarray) -> np.ndarray:
        """How often the best walk from the start (whole budget) visits each area."""

        def value(b, r, x):
            return float(h[b, r, x])

        cost, val, area, dst = self.cost.tolist(), self.val.tolist(), self.area.tolist(), self.dst.tolist()
        pis = pi.tolist()
        counts = np.zeros(len(pi))
        b, r, x = self.nb, self.row[START], self.none
        while True:
            cur = value(b, r, x)
            nxt = None
            for k in self.by_row.get(r, ()):
                ck, ak = cost[k], area[k]
                if ck <= b and ak != x and abs(val[k] - pis[ak] + value(b - ck, dst[k], self.parea[r]) - cur) < 1e-6:
                    nxt = k
                    break
            if nxt is None:
                return counts
            counts[area[nxt]] += 1
            b, r, x = b - cost[nxt], dst[nxt], self.parea[r]

    def optimise(self, lower: int | None, iters: int = 20, deadline: Deadline = NEVER, theta: float = 1.0) -> float:
        """Choose the penalties (LP dual of the knapsack, then subgradient steps); return the root bound.

        ``lower``: a Λ some plan reaches (the steps aim at it). :meth:`more` takes further steps.
        """
        s = self.s
        cap = s.energy - s.reserve - sum(w for _, _, w in s.forced)
        ratio = 0.0
        for _, g, w in s.free:
            if w > cap:
                ratio = g / w
                break
            cap -= w
        pi = np.zeros(len(self.aidx))
        for a, g in s.item_gain.items():
            pi[self.aidx[s.bit[a]]] = max(0.0, g - ratio * s.item_weight[a])
        return self._steps_from(pi, lower, iters, deadline, theta)

    def warm(self, other: WalkBound, lower: int | None, iters: int, deadline: Deadline = NEVER,
             theta: float = 1.0) -> float:
        """Like :meth:`optimise`, the steps from ``other``'s best penalties instead (a walk of the same areas: the
        label search's walk optimised again on the moves its last round keeps)."""
        pi = np.array([other.pi_bit.get(b, 0.0) for b in sorted(self.aidx, key=self.aidx.get)])
        return self._steps_from(pi, lower, iters, deadline, theta)

    def _steps_from(self, pi: np.ndarray, lower: int | None, iters: int, deadline: Deadline, theta: float) -> float:
        self._next, self._theta, self._stall, self._best_h, self.settled = pi, theta, 0, None, False
        self.pi, self.root, self.steps = pi, math.inf, 0
        return self.more(lower, iters, deadline)

    def more(self, lower: int | None, iters: int, deadline: Deadline = NEVER) -> float:
        """``iters`` more subgradient steps (fewer once :attr:`settled`: at the target, or no direction left)
        from where :meth:`optimise` or the last call stopped; the table then holds the best penalties seen."""
        pi, theta, stall, best = self._next, self._theta, self._stall, self.root
        target = lower if lower is not None and lower > NO else None
        r0 = self.row[START]
        # a table of this call's that nothing reads any more (a step's that was not the best, or the best one before
        # a better step's): the next step writes into it instead of fresh memory (a table is 0.1-0.3 MB at Level 1)
        spare, ours = None, False
        for _ in range(iters):
            if self.settled:
                break
            deadline.check()
            h, spare = self._dp(pi, spare), None
            self.steps += 1
            root = h[self.nb, r0, self.none] + pi.sum()
            counts = self._walk(h, pi)
            if root < best:
                if ours:
                    spare = self._best_h
                self._best_h, self.pi, best, stall, ours = h, pi, root, 0, True
            else:
                spare = h
                stall += 1
                if stall >= 2:
                    theta, stall = theta / 2, 0
            if target is None or root - target < 1:
                self.settled = True
                break
            g = counts - 1
            g[(pi <= 0) & (g < 0)] = 0
            norm = float((g * g).sum())
            if norm == 0:
                self.settled = True
                break
            pi = np.maximum(0.0, pi + theta * (root - target) / norm * g)
        self._next, self._theta, self._stall = pi, theta, stall
        best_pi = self.pi
        self.table = self._best_h
        self.pi_bit = {b: float(best_pi[k]) for b, k in self.aidx.items()}
        self.total = float(best_pi.sum())
        self.root = best
        return best

    def columns(self) -> list[list[list[float]]]:
        """``[row][x][bucket]``: :attr:`table` plus the penalties' total (and a margin for rounding)."""
        return (self.table.transpose(1, 2, 0) + (self.total + 1e-6)).tolist()

    def upper(self, pi_done: float, q: int, used: int, lam: int, before: int | None = None) -> int:
        """The bound of a label at ``q`` with ``used`` energy and Λ ``lam``; ``pi_done``: Σ π over its set;
        ``before``: the point before ``q`` (None: the start or unknown)."""
        x = float(self.table[(self.s.energy - used) // self.step, self.row[q],
                             self.none if before is None else self.parea[self.row[before]]])
        if x == -math.inf:
            return NO
        return math.floor(lam + x + self.total - pi_done + 1e-6)
