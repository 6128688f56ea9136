"""Indexed fronts for dominance pruning: the maximal resource vectors of one place, found without a scan.

A place's front (:class:`~.dominance.Antichains`) is a plain list while it is small, scanned
pairwise: the bundled models' fronts hold one to three vectors, where nothing is faster. A model
whose states at one place are pairwise incomparable (``n += 1; x += 2`` with ``n``'s polarity -1:
the vectors ``(-k, 2k)``) grows one front to every state, and the scan makes the search quadratic.
From :data:`~.dominance.INDEX_AT` vectors on the front is kept as one of these instead.

Both hold only the *maximal* vectors of the front (an antichain, no two equal). That prunes exactly
what the whole list prunes: a vector dominated by some kept one is dominated by a maximal one (the
kept vectors are finitely many), and a maximal one is kept. Each :meth:`put` takes out the vectors
the new one dominates (returned, so that the optimisation queries retire their states, as the list
did, with their vectors); its precondition, met by the search, is that no kept vector dominates the new one.

- :class:`Staircase`, two resources: the antichain sorted by the first coordinate ascending has the
  second strictly descending, so the one kept vector to look at is the first whose first coordinate
  is no smaller (bisection), and the vectors a new one dominates are one run just before its place.
- :class:`Boxes`, three or more: k-d trees whose every node has the box of the vectors under it. "Is
  some kept vector no smaller than ``x``" enters only the nodes whose largest corner is no smaller,
  "which are no larger" only those whose least corner is no larger: a chain that grows past the
  front in some coordinate is answered at the roots, a front incomparable in every way (random
  points of a plane) at the nodes whose boxes reach the orthant, not at every vector. (Sorted
  columns, scanning the one with the fewest candidates, stayed linear there: decision record
  docs/decisions/2026-12-18-dominance-store-10.md.)

The staircase's ordering is a :class:`Sorted` list cut into blocks of at most ``2 * LOAD`` entries, so
that a vector put at the front of a long one (a chain grows at one end of the order) moves one block,
not the whole front: insertions and removals are O(log n + LOAD + n / LOAD).

With ``seen`` (the reachability queries, which never retire) every vector ever kept is also
remembered, so that a vector equal to a kept one that is no longer maximal (a revisit) is told
apart from a strictly dominated one, as the list's count of dropped states did.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from itertools import islice
from operator import ge, itemgetter, le

#: a block of a :class:`Sorted` list is split in two once it holds more than twice this many entries
LOAD = 512
#: a :class:`Boxes` tree's leaves hold at most this many vectors; its buffer becomes a tree at this many
LEAF, BUFFER = 8, 32


class Sorted:
    """Entries ``(key, item)`` in key order (ties in the order put), kept in blocks.

    >>> s = Sorted()
    >>> for k in (5, 1, 3, 3, 9):
    ...     s.insert(k, f"v{k}")
    >>> s.locate_from(3)[2], list(s.scan_from(*s.locate_from(3)[:2])), s.locate_upto(3)[2]
    (4, ['v3', 'v3', 'v5', 'v9'], 3)
    >>> s.remove(3, "v3"), list(s.rev_upto(4)), len(s)
    (None, ['v3', 'v1'], 4)
    """

    __slots__ = ("maxes", "keys", "items", "n")

    def __init__(self) -> None:
        self.maxes: list = []  # the last key of each block
        self.keys: list[list] = []
        self.items: list[list] = []
        self.n = 0

    def __len__(self) -> int:
        return self.n

    def insert(self, key, item) -> None:
        maxes, keys, items = self.maxes, self.keys, self.items
        self.n += 1
        if not maxes:
            maxes.append(key)
            keys.append([key])
            items.append([item])
            return
        b = min(bisect_right(maxes, key), len(maxes) - 1)
        ks, its = keys[b], items[b]
        p = bisect_right(ks, key)
        ks.insert(p, key)
        its.insert(p, item)
        if len(ks) > 2 * LOAD:
            keys[b:b + 1] = ks[:LOAD], ks[LOAD:]
            items[b:b + 1] = its[:LOAD], its[LOAD:]
            maxes[b:b + 1] = ks[LOAD - 1], ks[-1]
        else:
            maxes[b] = ks[-1]

    def remove(self, key, item) -> None:
        """Take out the entry ``(key, item)`` (there must be one)."""
        maxes, keys, items = self.maxes, self.keys, self.items
        b = bisect_left(maxes, key)
        while True:
            ks = keys[b]
            try:
                at = items[b].index(item, bisect_left(ks, key), bisect_right(ks, key))
                break
            except ValueError:  # ties across blocks: it is in a later one
                b += 1
        del ks[at], items[b][at]
        self.n -= 1
        if ks:
            maxes[b] = ks[-1]
        else:
            del maxes[b], keys[b], items[b]

    def locate_from(self, key) -> tuple[int, int, int]:
        """Where the entries of key no smaller than ``key`` start (block, index) and how many they are."""
        b = bisect_left(self.maxes, key)
        if b == len(self.maxes):
            return b, 0, 0
        ks = self.keys[b]
        p = bisect_left(ks, key)
        return b, p, len(ks) - p + (sum(map(len, self.keys[b + 1:])) if b + 1 < len(self.keys) else 0)

    def scan_from(self, b: int, p: int):
        """The items from (block, index) on."""
        items = self.items
        if b < len(items):
            yield from islice(items[b], p, None)
            for its in islice(items, b + 1, None):
                yield from its

    def locate_upto(self, key) -> tuple[int, int, int]:
        """Where the entries of key no larger than ``key`` end (block, index) and how many they are."""
        b = bisect_right(self.maxes, key)
        p = bisect_right(self.keys[b], key) if b < len(self.maxes) else 0
        return b, p, (sum(map(len, self.keys[:b])) if b else 0) + p

    def rev_upto(self, key):
        """The items of key no larger than ``key``, the last first."""
        b, p, _ = self.locate_upto(key)
        items = self.items
        if b < len(items):
            yield from reversed(items[b][:p])
        for j in range(b - 1, -1, -1):
            yield from reversed(items[j])

    def __iter__(self):
        return self.scan_from(0, 0)


class Staircase:
    """The maximal two-resource vectors of one place: firsts ascending, seconds strictly descending.

    >>> s = Staircase(seen=False)
    >>> s.put((0, 5), 1), s.put((3, 2), 2), s.put((1, 4), 3)
    ([], [], [])
    >>> s.find((2, 2)), s.find((2, 3)), sorted(s.put((3, 4), 4)), s.vectors()
    ((3, 2), None, [((1, 4), 3), ((3, 2), 2)], [(0, 5), (3, 4)])
    """

    __slots__ = ("order", "ids", "seen")

    def __init__(self, seen: bool) -> None:
        self.order = Sorted()  # by the first coordinate
        self.ids: dict[tuple, int] = {}
        self.seen: set | None = set() if seen else None

    def find(self, x: tuple):
        """A kept vector no smaller than ``x`` in both coordinates, or None."""
        order = self.order
        b, p, n = order.locate_from(x[0])
        if n:
            y = order.items[b][p]  # of the firsts no smaller, the least: its second is the largest of them
            if y[1] >= x[1]:
                return y
        return None

    def put(self, x: tuple, i: int) -> list[int]:
        """Keep ``x`` (state ``i``), which no kept vector dominates; the kept ones it dominates, with their ids."""
        below = []
        for y in self.order.rev_upto(x[0]):  # firsts no larger, seconds rising as they go down: a run at the end
            if y[1] > x[1]:
                break
            below.append(y)
        gone = []
        for y in below:
            self.order.remove(y[0], y)
            gone.append((y, self.ids.pop(y)))
        self.order.insert(x[0], x)
        self.ids[x] = i
        if self.seen is not None:
            self.seen.add(x)
        return gone

    def vectors(self) -> list[tuple]:
        """The kept (maximal) vectors, firsts ascending."""
        return list(self.order)


class Boxes:
    """The maximal vectors of one place, three or more resources: k-d trees of boxes, queried by orthant.

    Every kept vector is a key of ``ids``; the vectors themselves sit in a short ``buffer`` (scanned) and in a
    few static trees (:func:`_tree`), each node with the box (least and largest of each coordinate) of the
    vectors under it. "Is some kept vector no smaller than ``x``" skips every node whose largest corner is
    below ``x`` somewhere, "which kept vectors are no larger" every node whose least corner is above it: a
    chain that grows past the front in some coordinate is answered at each tree's root, and a front
    incomparable in every way looks at the nodes whose boxes reach the orthant, not at every vector.

    A vector taken out stays in its tree, dead (not in ``ids``; it is never put again: the vector that
    dominated it, or a better one, stays kept); the trees are rebuilt from the live vectors once the dead
    outnumber them. A full buffer becomes a tree, merged with the smaller trees before it (the logarithmic
    method: O(log n) trees, each vector rebuilt O(log n) times).

    >>> b = Boxes(seen=False)
    >>> [b.put((-k, 2 * k, k), k) for k in range(4)]
    [[], [], [], []]
    >>> b.find((-2, 3, 1)), b.find((-1, 3, 1)), sorted(j for _, j in b.put((0, 6, 3), 9)), b.vectors()
    ((-2, 4, 2), None, [0, 1, 2, 3], [(0, 6, 3)])
    """

    __slots__ = ("ids", "seen", "buffer", "hi", "lo", "trees", "dead")

    def __init__(self, seen: bool) -> None:
        self.ids: dict[tuple, int] = {}
        self.seen: set | None = set() if seen else None
        self.buffer: list[tuple] = []  # the newest vectors, live or dead, scanned
        self.hi = self.lo = None  # the corners of the buffer's box (None: empty)
        self.trees: list[tuple[int, list, list]] = []  # (vectors when built, root, those vectors): sizes fall
        self.dead = 0  # dead vectors in the buffer and the trees

    def find(self, x: tuple):
        """A kept vector no smaller than ``x`` in every coordinate, or None."""
        ids = self.ids
        if self.hi is not None and all(map(ge, self.hi, x)):
            for y in self.buffer:
                if all(map(ge, y, x)) and y in ids:
                    return y
        for _, root, _ in self.trees:
            todo = [root] if all(map(ge, root[0], x)) else None
            while todo:
                _, _, a, b = todo.pop()
                if a is None:
                    for y in b:
                        if all(map(ge, y, x)) and y in ids:
                            return y
                else:
                    if all(map(ge, b[0], x)):
                        todo.append(b)
                    if all(map(ge, a[0], x)):
                        todo.append(a)
        return None

    def put(self, x: tuple, i: int) -> list[int]:
        """Keep ``x`` (state ``i``), which no kept vector dominates; the kept ones it dominates, with their ids."""
        ids = self.ids
        lo = self.lo
        below = []
        if lo is not None and all(map(le, lo, x)):
            below = [y for y in self.buffer if all(map(le, y, x)) and y in ids]
        for _, root, _ in self.trees:
            todo = [root] if all(map(le, root[1], x)) else None
            while todo:
                _, _, a, b = todo.pop()
                if a is None:
                    below += [y for y in b if all(map(le, y, x)) and y in ids]
                else:
                    if all(map(le, b[1], x)):
                        todo.append(b)
                    if all(map(le, a[1], x)):
                        todo.append(a)
        gone = [(y, ids.pop(y)) for y in below]
        self.dead += len(gone)
        ids[x] = i
        if self.seen is not None:
            self.seen.add(x)
        buffer = self.buffer
        buffer.append(x)
        if lo is None:
            self.hi = self.lo = x
        else:
            self.hi, self.lo = tuple(map(max, self.hi, x)), tuple(map(min, lo, x))
        if len(buffer) >= BUFFER:
            if self.dead > len(ids):  # mostly dead: one tree of the live vectors
                live, self.trees, self.dead = list(ids), [], 0
            else:
                live = [y for y in buffer if y in ids]
                self.dead -= len(buffer) - len(live)
                trees = self.trees
                while trees and trees[-1][0] <= len(live):  # the logarithmic method: merge with the smaller trees
                    size, _, vectors = trees.pop()
                    more = [y for y in vectors if y in ids]
                    self.dead -= size - len(more)
                    live += more
            if live:
                self.trees.append((len(live), _tree(live), live))
            buffer.clear()
            self.hi = self.lo = None
        return gone

    def vectors(self) -> list[tuple]:
        """The kept (maximal) vectors, in the order they were kept."""
        return list(self.ids)


def _tree(vectors: list[tuple], depth: int = 0) -> list:
    """A k-d tree of ``vectors`` (at least one): nodes ``[largest, least, left, right]`` (the box's corners),
    leaves ``[largest, least, None, vectors]`` of at most :data:`LEAF` vectors; the node at ``depth`` is cut at
    the median of coordinate ``depth mod d``, and its box is its children's (computed once, bottom up)."""
    if len(vectors) <= LEAF:
        return [tuple(map(max, *vectors)), tuple(map(min, *vectors)), None, vectors] if len(vectors) > 1 else \
            [vectors[0], vectors[0], None, vectors]
    part = sorted(vectors, key=itemgetter(depth % len(vectors[0])))
    m = len(part) // 2
    a, b = _tree(part[:m], depth + 1), _tree(part[m:], depth + 1)
    return [tuple(map(max, a[0], b[0])), tuple(map(min, a[1], b[1])), a, b]


def indexed(front: list, d: int, seen: bool) -> Staircase | Boxes:
    """The index of a plain front (pairs ``(vector, id)`` in the order they were kept).

    Without ``seen`` the list is an antichain already; with it, the vectors are put in their order,
    each not dominated by an earlier one (the search kept only such), and the ones a later vector
    dominates drop out of the index (they stay in ``seen``).
    """
    out = Staircase(seen) if d == 2 else Boxes(seen)
    for x, i in front:
        out.put(x, i)
    return out
