"""A first incumbent for the label search: best-improvement local search on the decision tables.

Contract: :func:`local_search` returns a plan (option indices into the
problem's options, with its ending) that is valid by the label search's own
tables (every leg a move of :attr:`LabelSearch.moves`, the energy within the
budget, the critical areas in, an ending allowed) and its Λ by the same
arithmetic, or ``None`` when it found none. It proves nothing: the search uses
its Λ only to prune below it, and the plan a search returns is scored again and
replayed like every engine's.

Why: the bound prunes against the incumbent, and the walk bound's penalties are
stepped towards it. The label search's own first plans were measured 1-15 %
below the optimum at Level 1 with 16 and 20 areas; a few passes of insertion,
removal, replacement, relocation, reversal and exchange (one area out, another
in elsewhere; each move's change of energy and Λ in O(1) from the tables and
prefix sums of the legs) come within a fraction of a percent in a few ms, and
often to the optimum, which halves the search where it does
(``docs/decisions/2026-12-17-labels-bound.md``,
``docs/decisions/2026-12-17-labels-fixed-costs.md``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..mission.tables import START

if TYPE_CHECKING:
    from .labels import LabelSearch


_NONE = [-float("inf")]  # no bar: every move is valued


class Moves:
    """The plans of one label search as option sequences, and the plans one move away."""

    def __init__(self, s: LabelSearch) -> None:
        self.s = s
        opts = s.prob.options
        self.leg: dict[int, dict[int, tuple[int, int]]] = {
            p: {n: (de, dl) for _b, n, _q, de, dl in row} for p, row in s.moves.items()}
        self.exit_of = [o.exit for o in opts]
        self.area_of = [s.bit[o.area] for o in opts]
        self.by_area: dict[int, list[int]] = {}
        for n, b in enumerate(self.area_of):
            self.by_area.setdefault(b, []).append(n)
        # the pattern of the same area from its exit to its entry (Level 1: the area itself)
        corners = {(self.area_of[n], o.entry, o.exit): n for n, o in enumerate(opts)}
        self.flip = {n: corners.get((self.area_of[n], o.exit, o.entry)) for n, o in enumerate(opts)}

    def score(self, seq: list[int]) -> tuple[int, int, bool] | None:
        """(Λ, energy used, rendezvous) of ``seq`` with its best ending, ``None`` when it is no plan."""
        s, leg, exit_of, area_of = self.s, self.leg, self.exit_of, self.area_of
        p, used, lam, done = START, 0, 0, 0
        for n in seq:
            m = leg[p].get(n)
            if m is None:
                return None
            used += m[0]
            lam += m[1]
            done |= area_of[n]
            p = exit_of[n]
        if used > s.energy or done & s.critical != s.critical:
            return None
        end = s.ending(p, used)
        if end is None:
            return None
        return lam + end[0], used, end[1]

    def changed(self, seq: list[int]):
        """Every plan one insertion, removal or replacement (another area or pattern) away from the plan
        ``seq``, with its :meth:`score` from the legs around the change alone."""
        for v, op, i, n in self._changed(seq):
            yield _applied(seq, op, i, n), v

    def _changed(self, seq: list[int], bar: list[float] = _NONE):
        """:meth:`changed` as ``(value, op, i, n)`` (:func:`_applied` builds the plan): no list a move; those
        whose Λ is surely below ``bar[0]`` (read as they are valued: the caller may raise it) left out."""
        s, leg, exit_of, area_of = self.s, self.leg, self.exit_of, self.area_of
        energy, critical = s.energy, s.critical
        k = len(seq)
        pts = [START] + [exit_of[n] for n in seq]
        legs = [leg[pts[i]][seq[i]] for i in range(k)]
        e0 = sum(m[0] for m in legs)
        l0 = sum(m[1] for m in legs)
        last = pts[k]
        inside = 0
        for n in seq:
            inside |= area_of[n]
        ending, most = s.ending, s.end_gain  # no ending adds more than ``most``

        def value(de: int, dl: int, end_at: int):
            e = e0 + de
            if e > energy or l0 + dl + most < bar[0]:
                return None
            end = ending(end_at, e)
            return None if end is None else (l0 + dl + end[0], e, end[1])

        def put(i: int, n: int, drop: int):
            """``n`` put at ``i`` (``drop``: in place of ``seq[i]``): its value, or ``None``."""
            m1 = leg[pts[i]].get(n)
            if m1 is None:
                return None
            de, dl = m1
            if drop:
                de, dl = de - legs[i][0], dl - legs[i][1]
            if i + drop < k:
                m2 = leg[exit_of[n]].get(seq[i + drop])
                if m2 is None:
                    return None
                de, dl = de + m2[0] - legs[i + drop][0], dl + m2[1] - legs[i + drop][1]
                return value(de, dl, last)
            return value(de, dl, exit_of[n])

        for b, ns in self.by_area.items():
            if inside & b:
                continue
            for n in ns:
                for i in range(k + 1):
                    v = put(i, n, 0)
                    if v is not None:
                        yield v, _INSERT, i, n
        for i in range(k):
            here = area_of[seq[i]]
            if not here & critical:
                if i + 1 < k:
                    m = leg[pts[i]].get(seq[i + 1])
                    v = None if m is None else value(m[0] - legs[i][0] - legs[i + 1][0],
                                                     m[1] - legs[i][1] - legs[i + 1][1], last)
                else:
                    v = value(-legs[i][0], -legs[i][1], pts[i])
                if v is not None:
                    yield v, _REMOVE, i, -1
            for b, ns in self.by_area.items():
                if b != here and (inside & b or here & critical):
                    continue
                for n in ns:
                    if n != seq[i]:
                        v = put(i, n, 1)
                        if v is not None:
                            yield v, _REPLACE, i, n

    def rearranged(self, seq: list[int]):
        """Every sequence of the same areas one relocation or one reversed segment (2-opt) away, then (with
        :data:`EXCHANGE`) every plan with one area out and one from outside in at another place."""
        k = len(seq)
        for i in range(k):
            rest = seq[:i] + seq[i + 1:]
            for j in range(k):
                if j != i:
                    yield rest[:j] + [seq[i]] + rest[j:]
        for i in range(k - 1):  # a segment reversed, each area by its reversed pattern
            for j in range(i + 2, k + 1):
                rev = [self.flip.get(n) for n in reversed(seq[i:j])]
                if None not in rev:
                    yield seq[:i] + rev + seq[j:]
        if not EXCHANGE:
            return
        inside = 0
        for n in seq:
            inside |= self.area_of[n]
        if inside & self.s.critical != self.s.critical:
            return
        outside = [n for b, ns in self.by_area.items() if not inside & b for n in ns]
        for i in range(k):  # one area out, one from outside in at another place
            if not self.area_of[seq[i]] & self.s.critical:
                for n in outside:
                    for j in range(k):
                        if j != i and self.score(t := _applied(seq, _EXCHANGE, i, (j, n))) is not None:
                            yield t

    def _rearranged(self, seq: list[int], bar: list[float] = _NONE):
        """:meth:`rearranged`, in its order, as ``(score, op, i, j)`` (:func:`_applied` builds the plan), each
        :meth:`score` from prefix sums of the plan's legs and of its reversed legs: O(1) a sequence; ``None`` for
        those whose Λ is surely below ``bar[0]`` (as :meth:`_changed`)."""
        s, leg, exit_of, flip = self.s, self.leg, self.exit_of, self.flip
        k = len(seq)
        done = 0
        for n in seq:
            done |= self.area_of[n]
        if done & s.critical != s.critical:
            return  # the same areas: no rearrangement is a plan
        energy, ending, most = s.energy, s.ending, s.end_gain
        pts = [START] + [exit_of[n] for n in seq]
        legs = [leg[pts[t]].get(seq[t]) for t in range(k)]
        if None in legs:
            return  # not a plan's sequence (the search starts from plans)
        pe, pl = [0], [0]  # prefix sums of the legs into seq[0..t-1]
        for de, dl in legs:
            pe.append(pe[-1] + de)
            pl.append(pl[-1] + dl)
        fl = [flip.get(n) for n in seq]
        # the reversed legs: from the reversed pattern of seq[t + 1] into that of seq[t] (None: no such leg)
        re, rl, rbad = [0], [0], [0]
        for t in range(k - 1):
            m = None if fl[t] is None or fl[t + 1] is None else leg[exit_of[fl[t + 1]]].get(fl[t])
            re.append(re[-1] + (m[0] if m else 0))
            rl.append(rl[-1] + (m[1] if m else 0))
            rbad.append(rbad[-1] + (m is None))
        nflip = [0]
        for f in fl:
            nflip.append(nflip[-1] + (f is None))

        def chain(pieces):
            """The score of the pieces ``(a, b, reversed)`` of ``seq`` in turn, or ``None``."""
            p, de, dl = START, 0, 0
            for a, b, back in pieces:
                if a >= b:
                    continue
                first = fl[b - 1] if back else seq[a]
                m = leg[p].get(first)
                if m is None:
                    return None
                if back:  # internal legs seq[b-1] -> ... -> seq[a], reversed patterns
                    de, dl = de + m[0] + re[b - 1] - re[a], dl + m[1] + rl[b - 1] - rl[a]
                    p = exit_of[fl[a]]
                else:
                    de, dl = de + m[0] + pe[b] - pe[a + 1], dl + m[1] + pl[b] - pl[a + 1]
                    p = exit_of[seq[b - 1]]
                if de > energy:
                    return None
            if dl + most < bar[0]:
                return None
            end = ending(p, de)
            return None if end is None else (dl + end[0], de, end[1])

        def moved(i: int, ns: list[int], every: bool):
            """``seq[i]`` out and each option of ``ns`` in at each other place ``j`` of the rest, ``(value, j, n)``
            (``every``: ``None`` values too), from the legs around the two changes (as :meth:`_changed`'s)."""
            if i + 1 < k:  # the plan without seq[i]
                m = leg[pts[i]].get(seq[i + 1])
                if m is None:
                    if every:
                        for n in ns:
                            for j in range(k):
                                if j != i:
                                    yield None, j, n
                    return
                e0, l0 = pe[k] - legs[i][0] - legs[i + 1][0] + m[0], pl[k] - legs[i][1] - legs[i + 1][1] + m[1]
                last = pts[k]
            else:
                e0, l0, last = pe[k] - legs[i][0], pl[k] - legs[i][1], pts[i]
            for n in ns:
                xn = exit_of[n]
                for j in range(k):
                    if j == i:
                        continue
                    # the rest's j-th option is seq[t], after pts[t] there too (t - 1 is not i: j == i is not here)
                    t = j if j < i else j + 1
                    v = None
                    if t < k:
                        m1 = leg[pts[t]].get(n)
                        m2 = None if m1 is None else leg[xn].get(seq[t])
                        if m2 is not None:
                            lt = legs[t]
                            de, dl, at = m1[0] + m2[0] - lt[0], m1[1] + m2[1] - lt[1], last
                    else:  # at the end
                        m2 = leg[last].get(n)
                        if m2 is not None:
                            de, dl, at = m2[0], m2[1], xn
                    if m2 is not None:
                        e = e0 + de
                        if e <= energy and l0 + dl + most >= bar[0]:
                            end = ending(at, e)
                            if end is not None:
                                v = (l0 + dl + end[0], e, end[1])
                    if v is not None or every:
                        yield v, j, n

        for i in range(k):  # seq[i] moved to place j of the rest
            for v, j, _n in moved(i, [seq[i]], True):
                yield v, _RELOCATE, i, j
        for i in range(k - 1):
            for j in range(i + 2, k + 1):
                if nflip[j] - nflip[i]:
                    continue
                v = None if rbad[j - 1] - rbad[i] else chain(((0, i, False), (i, j, True), (j, k, False)))
                yield v, _REVERSE, i, j
        if not EXCHANGE:
            return
        outside = [n for b, ns in self.by_area.items() if not done & b for n in ns]
        for i in range(k):  # seq[i] out, an area from outside in at another place (in place: a replacement)
            if not self.area_of[seq[i]] & s.critical:
                for v, j, n in moved(i, outside, False):
                    yield v, _EXCHANGE, i, (j, n)

    def critical_first(self) -> list[int] | None:
        """The critical areas, each put where it adds the least energy (``None``: one fits nowhere)."""
        seq: list[int] = []
        for b in sorted(self.by_area):
            if not b & self.s.critical:
                continue
            cands = []
            for n in self.by_area[b]:
                for i in range(len(seq) + 1):
                    t = seq[:i] + [n] + seq[i:]
                    p, used = START, 0
                    for x in t:
                        m = self.leg[p].get(x)
                        if m is None:
                            break
                        used += m[0]
                        p = self.exit_of[x]
                    else:
                        cands.append((used, t))
            if not cands:
                return None
            seq = min(cands)[1]
        return seq


_INSERT, _REMOVE, _REPLACE, _RELOCATE, _REVERSE, _EXCHANGE = range(6)
#: the last neighbourhood: one area of the plan out, one from outside in at another place
EXCHANGE = True


def _applied(seq: list[int], op: int, i: int, n: int, flip: dict | None = None) -> list[int]:
    """The plan ``op`` makes of ``seq``: option ``n`` put at ``i``, ``seq[i]`` removed or replaced by ``n``,
    ``seq[i]`` moved to ``n`` in the rest, ``seq[i:n]`` reversed (by the patterns ``flip``)."""
    if op == _INSERT:
        return seq[:i] + [n] + seq[i:]
    if op == _REMOVE:
        return seq[:i] + seq[i + 1:]
    if op == _REPLACE:
        return seq[:i] + [n] + seq[i + 1:]
    if op == _RELOCATE:
        rest = seq[:i] + seq[i + 1:]
        return rest[:n] + [seq[i]] + rest[n:]
    if op == _EXCHANGE:
        rest = seq[:i] + seq[i + 1:]
        return rest[:n[0]] + [n[1]] + rest[n[0]:]
    return seq[:i] + [flip[m] for m in reversed(seq[i:n])] + seq[n:]


def _better(v, cur) -> bool:
    """More Λ, or the same Λ for less energy (room for the next insertion)."""
    return v is not None and (cur is None or v[0] > cur[0] or (v[0] == cur[0] and v[1] < cur[1]))


def local_search(s: LabelSearch, start: tuple[int, ...] | None = None,
                 max_passes: int = 200) -> tuple[tuple[int, ...], bool, int] | None:
    """The best plan found (options, rendezvous, Λ) from ``start`` (a plan) or from the critical areas
    alone, or ``None``; see the module docstring."""
    mv = Moves(s)
    seq = list(start) if start is not None and mv.score(list(start)) is not None else mv.critical_first()
    if seq is None:
        return None
    cur = mv.score(seq)
    bar = [_NONE[0] if cur is None else cur[0]]  # no move below the best Λ so far is better
    for _ in range(max_passes):
        step = None
        for v, op, i, n in mv._changed(seq, bar):  # the moves valued in O(1) first ...
            if _better(v, cur):
                step, cur, bar[0] = (op, i, n), v, v[0]
        if step is None:  # ... the others only where none of those helps
            for v, op, i, j in mv._rearranged(seq, bar):
                if _better(v, cur):
                    step, cur, bar[0] = (op, i, j), v, v[0]
        if step is None:
            break
        seq = _applied(seq, *step, mv.flip)
    if cur is None:
        return None
    return tuple(seq), cur[2], cur[0]
