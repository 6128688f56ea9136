"""Indexed fronts for dominance pruning: the maximal resource vectors of one place, found in logarithmic time.

A place's front (:class:`~.dominance.Antichains`) is a plain list while it is small, scanned
pairwise: the bundled models' fronts hold one to three vectors, where nothing is faster. A model
whose states at one place are pairwise incomparable (``n += 1; x += 2`` with ``n``'s polarity -1:
the vectors ``(-k, 2k)``) grows one front to every state, and the scan makes the search quadratic.
From :data:`INDEX_AT` vectors on the front is kept as one of these instead.

Both hold only the *maximal* vectors of the front (an antichain, no two equal). That prunes exactly
what the whole list prunes: a vector dominated by some kept one is dominated by a maximal one (the
kept vectors are finitely many), and a maximal one is kept. Each :meth:`put` takes out the vectors
the new one dominates (returned, so that the optimisation queries retire their states, as the list
did); its precondition, met by the search, is that no kept vector dominates the new one.

- :class:`Staircase`, two resources: the antichain sorted by the first coordinate ascending has the
  second strictly descending, so the one kept vector to look at is the first whose first coordinate
  is no smaller (bisection), and the vectors a new one dominates are one run just before its place.
- :class:`Columns`, any number: the antichain sorted once per coordinate. A query bisects each
  column and scans the one with the fewest candidates (those no smaller, or no larger, in that
  coordinate); none there settles it at once. On a chain like the one above some coordinate always
  has none, so each query is O(d log n); in general it is a scan of the fewest candidates, never
  more than the list's.

With ``seen`` (the reachability queries, which never retire) every vector ever kept is also
remembered, so that a vector equal to a kept one that is no longer maximal (a revisit) is told
apart from a strictly dominated one, as the list's count of dropped states did.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from itertools import islice

#: a place's front becomes indexed once it holds this many vectors (below, the plain list is faster)
INDEX_AT = 24


class Staircase:
    """The maximal two-resource vectors of one place: firsts ascending, seconds strictly descending.

    >>> s = Staircase(seen=False)
    >>> s.put((0, 5), 1), s.put((3, 2), 2), s.put((1, 4), 3)
    ([], [], [])
    >>> s.find((2, 2)), s.find((2, 3)), s.put((3, 4), 4), s.vectors()
    ((3, 2), None, [3, 2], [(0, 5), (3, 4)])
    """

    __slots__ = ("a", "b", "ids", "seen")

    def __init__(self, seen: bool) -> None:
        self.a: list = []
        self.b: list = []
        self.ids: list[int] = []
        self.seen: set | None = set() if seen else None

    def find(self, x: tuple):
        """A kept vector no smaller than ``x`` in both coordinates, or None."""
        a = self.a
        p = bisect_left(a, x[0])
        if p < len(a) and self.b[p] >= x[1]:
            return a[p], self.b[p]
        return None

    def put(self, x: tuple, i: int) -> list[int]:
        """Keep ``x`` (state ``i``), which no kept vector dominates; the ids of the kept vectors it dominates."""
        a, b = self.a, self.b
        x0, x1 = x
        q = bisect_right(a, x0)
        s = q
        while s and b[s - 1] <= x1:
            s -= 1
        gone = self.ids[s:q]
        a[s:q] = (x0,)
        b[s:q] = (x1,)
        self.ids[s:q] = (i,)
        if self.seen is not None:
            self.seen.add(x)
        return gone

    def vectors(self) -> list[tuple]:
        """The kept (maximal) vectors, firsts ascending."""
        return list(zip(self.a, self.b, strict=True))


class Columns:
    """The maximal vectors of one place, any number of resources, sorted once per coordinate.

    >>> c = Columns(3, seen=False)
    >>> [c.put((-k, 2 * k, k), k) for k in range(4)]
    [[], [], [], []]
    >>> c.find((-2, 3, 1)), c.find((-1, 3, 1)), sorted(c.put((0, 6, 3), 9)), c.vectors()
    ((-2, 4, 2), None, [0, 1, 2, 3], [(0, 6, 3)])
    """

    __slots__ = ("cols", "ids", "seen")

    def __init__(self, d: int, seen: bool) -> None:
        #: per coordinate k, the pairs ``(y[k], y)`` sorted (the vectors are distinct, so are the pairs)
        self.cols: list[list] = [[] for _ in range(d)]
        self.ids: dict[tuple, int] = {}
        self.seen: set | None = set() if seen else None

    def find(self, x: tuple):
        """A kept vector no smaller than ``x`` in every coordinate, or None."""
        n = len(self.ids)
        fewest = n + 1
        for col, v in zip(self.cols, x, strict=True):
            lo = bisect_left(col, (v,))  # the first pair whose coordinate is no smaller than v
            if n - lo < fewest:
                if lo == n:
                    return None
                fewest, at, scan = n - lo, lo, col
        for _, y in islice(scan, at, None):
            for p, q in zip(y, x, strict=True):
                if p < q:
                    break
            else:
                return y
        return None

    def put(self, x: tuple, i: int) -> list[int]:
        """Keep ``x`` (state ``i``), which no kept vector dominates; the ids of the kept vectors it dominates."""
        cols, ids = self.cols, self.ids
        fewest = len(ids) + 1
        for col, v in zip(cols, x, strict=True):
            hi = bisect_left(col, (v + 1,))  # the pairs before it have a coordinate no larger than v
            if hi < fewest:
                fewest, scan = hi, col
                if not hi:
                    break
        below = [] if not fewest else [y for _, y in scan[:fewest] if all(p <= q for p, q in zip(y, x, strict=True))]
        gone = []
        for y in below:
            gone.append(ids.pop(y))
            for col, v in zip(cols, y, strict=True):
                del col[bisect_left(col, (v, y))]
        for col, v in zip(cols, x, strict=True):
            pair = (v, x)
            col.insert(bisect_left(col, pair), pair)
        ids[x] = i
        if self.seen is not None:
            self.seen.add(x)
        return gone

    def vectors(self) -> list[tuple]:
        """The kept (maximal) vectors."""
        return list(self.ids)


def indexed(front: list, d: int, seen: bool) -> Staircase | Columns:
    """The index of a plain front (pairs ``(vector, id)`` in the order they were kept).

    Without ``seen`` the list is an antichain already; with it, the vectors are put in their order,
    each not dominated by an earlier one (the search kept only such), and the ones a later vector
    dominates drop out of the index (they stay in ``seen``).
    """
    out = Staircase(seen) if d == 2 else Columns(d, seen)
    for x, i in front:
        out.put(x, i)
    return out
