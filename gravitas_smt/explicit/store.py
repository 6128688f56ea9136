"""The state store and the one search loop every explicit check runs on.

States are interned to integer ids; for each id the store keeps the full
state (hvars included) packed into one bytes row, the id of the state it was
first reached from and the event that reached it, so a witness is rebuilt by
walking parents, never stored per state. A state's identity is its location
and its visible values (``hvar`` values are kept beside it, left out of the
key). The cells no edge writes (a model's constant tables) are not stored:
every state reached from the initial one has their initial values, put back
on decoding (a pipeline model's 570 cells are 16 in a row). Rows, index,
parents and events live in flat arrays, not in Python objects per state: about
50 bytes a state on the dining philosophers, under 100 on a 64-cell grid world
(figures: docs/decisions/2026-12-16-compact-states.md, -dominance-store-11.md).

:func:`kernel` gives the fastest successor function of a system: for a
compiled :class:`~gravitas_smt.ts.system.TransitionSystem` the guards and
updates of every edge are compiled to closures once
(:mod:`gravitas_smt.lang.codegen`); any other system answers with its own
``successors``.
"""

from __future__ import annotations

import gc
import resource
import struct
import time
from array import array
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace
from heapq import heappop, heappush
from operator import itemgetter

from .. import budget
from ..errors import ModelError
from ..lang.ast import TRUE as _TRUE
from ..lang.codegen import Closures
from ..result import Stats
from ..ts.system import NotExpanded, State, System, TransitionSystem


def kernel(system: System) -> Callable[[State], list[tuple[str, State]]]:
    """The successor function of ``system``, compiled where the system is a TransitionSystem."""
    if not isinstance(system, TransitionSystem):
        return system.successors  # type: ignore[return-value]
    closures = Closures(system.env)
    table: list = [None] * len(system.locations)

    def row(loc: int) -> tuple:
        """The compiled edges of ``loc``, built on its first visit (equal guards share one closure)."""
        out = []
        for e in system.outgoing(loc):
            g = closures.guard((e.guard,) if e.guard != _TRUE else ())
            out.append((e.label, g, closures.update(e.update), e.dst))
        table[loc] = r = tuple(out)
        return r

    def succ(state: State) -> list[tuple[str, State]]:
        loc, values = state
        out = []
        for label, guard, update, dst in table[loc] or row(loc):  # type: ignore[index]
            if guard is None or guard(values):
                out.append((label, (dst, values if update is None else update(values))))
        return out

    return succ


#: the default state budget (about 0.5 GB at the ~100 bytes/state of a 64-cell grid world)
DEFAULT_MAX_STATES = 5_000_000
#: the cycle collector's thresholds while a search runs (generation 0 allocations, then passes of the younger
#: generation per pass of the next): a full pass over a store of many states is rare
GC_YOUNG, GC_MIDDLE, GC_OLD = 100_000, 50, 1000


@dataclass(frozen=True, slots=True)
class Limits:
    """Search limits; a search that hits one ends INCONCLUSIVE, never with a guess.

    ``None`` means no limit.
    """

    max_states: int | None = DEFAULT_MAX_STATES
    timeout: float | None = None

    def within_budget(self) -> Limits:
        """These limits with the open budget's time left (:func:`~gravitas_smt.budget.remaining`) as the
        timeout where that is sooner: a search started inside a run's budget keeps the run's limit (the
        search reads its deadline after every expansion; a caller tells the budget's end from its own
        limit by :func:`~gravitas_smt.budget.tick`, which then raises)."""
        left = budget.remaining()
        if left is None or (self.timeout is not None and self.timeout <= left):
            return self
        return replace(self, timeout=left)


class LimitHit(Exception):
    """Raised inside a search when a limit is reached; ``reason`` says which."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


#: the codes the values of a state are packed with, narrowest first (``o``: any int, see _big_pack)
_MODES = ("b", "h", "i", "q", "o")
#: bounds of the fixed-width modes
_BOUNDS = {"b": 1 << 7, "h": 1 << 15, "i": 1 << 31, "q": 1 << 63}
_EMPTY = -1
#: the bytes of the locations 0..255 (tag 4: a location below 2**16 in two bytes)
_SHORT = tuple(b"\x04" + i.to_bytes(2, "little") for i in range(256))
_GONE = -2  # a retired state's slot in the index: looked past, never matched


def _mode_for(layout) -> str:
    """The narrowest packing that holds every declared range (and initial value) of ``layout``."""
    need = 1
    for d in layout.decls:
        for v in (d.lo, d.hi, *d.init):
            if v is not None:
                need = max(need, -int(v) if v < 0 else int(v) + 1)
    return next(m for m in _MODES[:-1] if need <= _BOUNDS[m]) if need <= _BOUNDS["q"] else "o"


class _Codec:
    """Values to bytes and back in one packing mode; raises ``_Overflow`` when a value does not fit."""

    __slots__ = ("mode", "pack", "unpack", "size", "struct")

    def __init__(self, mode: str, n: int) -> None:
        self.mode = mode
        self.struct = None
        if mode == "o":
            self.size = None
            self.pack = _big_pack
            self.unpack = _big_unpack
        else:
            st = self.struct = struct.Struct(f"<{n}{mode}")
            self.size = st.size
            self.pack = lambda vals, p=st.pack: p(*vals)
            self.unpack = st.unpack


def _big_pack(vals) -> bytes:
    """Any ints: each as its length and its two's-complement bytes, the whole prefixed by its length."""
    parts = []
    for v in vals:
        v = int(v)
        n = (v.bit_length() + 8) // 8
        parts.append(n.to_bytes(4, "little") + v.to_bytes(n, "little", signed=True))
    body = b"".join(parts)
    return len(body).to_bytes(4, "little") + body


def _big_unpack(b: bytes) -> tuple[int, ...]:
    out, i = [], 4
    while i < len(b):
        n = int.from_bytes(b[i:i + 4], "little")
        out.append(int.from_bytes(b[i + 4:i + 4 + n], "little", signed=True))
        i += 4 + n
    return tuple(out)


class _Overflow(Exception):
    """A value does not fit the store's packing mode."""


class _States:
    """The stored states by id, decoded on access (a retired state reads as None)."""

    __slots__ = ("store",)

    def __init__(self, store: Store) -> None:
        self.store = store

    def __len__(self) -> int:
        return len(self.store)

    def __getitem__(self, i: int) -> State | None:
        if i < 0:
            i += len(self.store)
        if not 0 <= i < len(self.store):
            raise IndexError(i)
        return self.store.state(i)

    def __iter__(self):
        get = self.store.state
        return (get(i) for i in range(len(self.store)))


class _Events:
    """The event that reached each state (None for the initial state), by id."""

    __slots__ = ("store",)

    def __init__(self, store: Store) -> None:
        self.store = store

    def __len__(self) -> int:
        return len(self.store)

    def __getitem__(self, i: int):
        return self.store._labels[self.store._event[i]]


class Store:
    """States interned to ids, packed into bytes rows, with parent ids and reaching events.

    A state's key is one ``bytes`` row: its visible values packed at a fixed
    width (the narrowest ``struct`` code the declared ranges allow, widened and
    every row re-packed when a value does not fit; past 64 bits, length-prefixed) and
    then its location (an ``int``, a tuple of small ints such as the component
    ids of a parallel composition, or else an id in a location table). The rows
    live in one ``bytearray``; an open-addressing table of ``array('i')`` maps
    them to ids; parents and events are arrays (events interned). hvar
    values are packed in a row of their own beside the key. ``states[i]``
    decodes a state; bool variables come back as bools.

    The cells no edge writes are not stored (their initial values are put back on decoding): the states
    added must be reached from the initial state, as every search's are.

    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, TransitionSystem, Location
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=3), VarDecl("b", (False,), is_bool=True), VarDecl("t", (7, 8),
    ...     shape=(2,))])
    >>> put = Block((Assign(Name("x"), "=", Const(1)), Assign(Name("b"), "=", Const(True))))
    >>> st = Store(TransitionSystem(lay, Env(lay), (Location("A"),), (Edge(0, 0, "a", update=put),)))
    >>> st.add((0, (2, True, 7, 8)), -1, None), st.add((0, (2, True, 7, 8)), 0, "a")
    ((0, True), (0, False))
    >>> st.add((0, (300, True, 7, 8)), 0, "b")
    (1, True)
    >>> st.states[1], st.mode, st.trace(1)
    ((0, (300, True, 7, 8)), 'h', ('b',))
    """

    __slots__ = (
        "system", "parent", "hidden", "mode", "_vis", "_hid", "_bools", "_codec", "_hcodec", "_blob", "_width",
        "_off", "_hblob", "_hoff", "_hash", "_table", "_mask", "_used", "_event", "_labels", "_label_ids",
        "_locs", "_loc_ids", "_dead", "_n", "_fast", "_pick", "_template",
    )

    def __init__(self, system: System) -> None:
        self.system = system
        lay = system.layout
        # the cells no edge writes (a model's constant tables) hold their initial values in every state reached
        # from the initial one: not stored, put back on decoding (:func:`.dominance.fixed_cells`)
        if type(system) is TransitionSystem:
            from .dominance import fixed_cells

            fixed = fixed_cells(system)
        else:
            fixed = set()
        self._vis = tuple(i for i in lay.visible if i not in fixed)
        visible = set(lay.visible)
        self._hid = tuple(i for i in range(lay.width) if i not in visible and i not in fixed)
        self.hidden = len(self._vis) != lay.width
        #: with cells not in the key row (hvars, fixed cells): the visible values stored, and the values to decode on
        vis = self._vis
        self._pick = None if not self.hidden else itemgetter(*vis) if len(vis) > 1 else (
            (lambda v, i=vis[0]: (v[i],)) if vis else (lambda v: ()))
        self._template = list(system.initial()[1]) if fixed else [0] * lay.width
        self._bools = tuple(i for s in lay.slots.values() if s.decl.is_bool
                            for i in range(s.offset, s.offset + s.decl.size))
        self.parent = array("i")
        self._event = array("I")
        self._labels: list = [None]
        self._label_ids: dict = {None: 0}
        self._locs: list = []  # the location table: locations that are neither ints nor tuples of small ints
        self._loc_ids: dict = {}
        self._dead: bytearray | None = None
        self._n = 0
        self._setup(_mode_for(lay))

    def _setup(self, mode: str) -> None:
        self.mode = mode
        self._codec = _Codec(mode, len(self._vis))
        self._hcodec = _Codec(mode, len(self._hid))
        #: the common case's packing, inlined in add and state: no hvar row, a fixed-width code
        self._fast = self._codec.struct if not self._hid else None
        self._blob = bytearray()
        self._width: int | None = 0  # every row this long (0: no row yet); None: rows vary, see _off
        self._off = array("Q", [0])
        self._hblob = bytearray()
        self._hoff = array("Q", [0])
        self._hash = array("I")
        self._table = array("i", [_EMPTY]) * 64
        self._mask = 63
        self._used = 0

    # ------------------------------------------------------------ packing
    def _loc_bytes(self, loc) -> bytes:
        if type(loc) is int:
            if 0 <= loc < 1 << 16:
                return _SHORT[loc] if loc < 256 else b"\x04" + loc.to_bytes(2, "little")
            return b"\x00" + loc.to_bytes(4, "little") if 0 <= loc < 1 << 32 else self._interned(loc)
        if type(loc) is tuple:
            try:
                return b"\x01" + bytes(loc)  # small ints: a byte each
            except (ValueError, TypeError):
                pass
            try:
                return b"\x02" + struct.pack(f"<{len(loc)}I", *loc)
            except struct.error:
                pass
        return self._interned(loc)

    def _interned(self, loc) -> bytes:
        i = self._loc_ids.get(loc)
        if i is None:
            i = self._loc_ids[loc] = len(self._locs)
            self._locs.append(loc)
        return b"\x03" + i.to_bytes(4, "little")

    def _loc_of(self, b: bytes):
        tag = b[0]
        if tag == 0 or tag == 4:
            return int.from_bytes(b[1:], "little")
        if tag == 1:
            return tuple(b[1:])
        if tag == 2:
            return struct.unpack(f"<{(len(b) - 1) // 4}I", b[1:])
        return self._locs[int.from_bytes(b[1:], "little")]

    def key(self, state: State) -> bytes:
        """The packed identity of ``state``: visible values, then the location."""
        loc, values = state
        if self._pick is not None:
            values = self._pick(values)
        try:
            vb = self._codec.pack(values) if values else b""
        except (struct.error, OverflowError, TypeError):
            raise _Overflow from None
        return vb + self._loc_bytes(loc)

    def _split(self, row) -> tuple[bytes, bytes]:
        size = self._codec.size
        if size is None:
            size = 4 + int.from_bytes(row[:4], "little") if self._vis else 0
        return bytes(row[:size]), bytes(row[size:])

    def _row(self, i: int):
        w = self._width
        return self._blob[i * w:(i + 1) * w] if w is not None else self._blob[self._off[i]:self._off[i + 1]]

    def state(self, i: int) -> State | None:
        """State ``i`` decoded (None once retired)."""
        dead = self._dead
        if dead is not None and i < len(dead) and dead[i]:
            return None
        fast, w = self._fast, self._width
        if fast is not None and w is not None and not self._bools:
            at = i * w
            size = fast.size
            tag = self._blob[at + size]
            if tag == 4 or tag == 0:
                loc, vals = int.from_bytes(self._blob[at + size + 1:at + w], "little"), fast.unpack_from(self._blob, at)
                if self._pick is None:
                    return (loc, vals)
                full = self._template.copy()
                for p, v in zip(self._vis, vals, strict=True):
                    full[p] = v
                return (loc, tuple(full))
        vb, lb = self._split(self._row(i))
        vals = self._codec.unpack(vb) if self._vis else ()
        if self.hidden:
            full = self._template.copy()
            for p, v in zip(self._vis, vals, strict=True):
                full[p] = v
            if self._hid:
                hb = self._hblob[self._hoff[i]:self._hoff[i + 1]]
                for p, v in zip(self._hid, self._hcodec.unpack(bytes(hb)), strict=True):
                    full[p] = v
            vals = full
        if self._bools:
            vals = list(vals)
            for p in self._bools:
                vals[p] = bool(vals[p])
        return (self._loc_of(lb), tuple(vals))

    def any_state(self, i: int) -> State:
        """State ``i`` decoded, retired or not (a retired state's row is kept, for its descendants' walks)."""
        dead, self._dead = self._dead, None
        try:
            return self.state(i)  # type: ignore[return-value]
        finally:
            self._dead = dead

    # --------------------------------------------------------------- index
    def add(self, state: State, parent: int, event: str | None) -> tuple[int, bool]:
        """The id of ``state`` and whether it is new."""
        fast = self._fast
        key = None
        if fast is not None:
            loc, values = state
            try:
                lb = _SHORT[loc] if type(loc) is int and 0 <= loc < 256 else self._loc_bytes(loc)
                key = fast.pack(*(values if self._pick is None else self._pick(values))) + lb
                hrow = None
            except (struct.error, OverflowError, TypeError):
                key = None
        if key is None:
            try:
                key, hrow = self._rows(state)
            except _Overflow:
                self._widen(state)
                key, hrow = self._rows(state)
        h = hash(key) & 0xFFFFFFFF
        table, mask, hashes = self._table, self._mask, self._hash
        k = h & mask
        w = self._width
        blob = self._blob
        while True:
            j = table[k]
            if j == _EMPTY:
                break
            if j >= 0 and hashes[j] == h:
                row = blob[j * w:(j + 1) * w] if w is not None else blob[self._off[j]:self._off[j + 1]]
                if row == key:
                    return j, False
            k = (k + 1) & mask
        i = self._n
        table[k] = i
        hashes.append(h)
        if w is not None and w == len(key) and hrow is None:
            blob += key  # the common case of _put, inline
        else:
            self._put(key, hrow)
        self.parent.append(parent)
        e = self._label_ids.get(event)
        if e is None:
            e = self._label_ids[event] = len(self._labels)
            self._labels.append(event)
        self._event.append(e)
        self._n = i + 1
        self._used += 1
        if self._used * 3 > 2 * mask:
            self._rehash(2 * (mask + 1))
        return i, True

    def _rows(self, state: State) -> tuple[bytes, bytes | None]:
        """The key of ``state`` and the row of its hvar values (None without hvars)."""
        key = self.key(state)
        if not self._hid:
            return key, None
        try:
            return key, self._hcodec.pack([state[1][p] for p in self._hid])
        except (struct.error, OverflowError, TypeError):
            raise _Overflow from None

    def _put(self, key: bytes, hrow: bytes | None) -> None:
        w = self._width
        if w is not None and w != len(key):
            if w == 0:
                self._width = len(key)
            else:  # rows of another length: from now on by offsets
                self._off = array("Q", range(0, (self._n + 1) * w, w))
                self._width = None
        self._blob += key
        if self._width is None:
            self._off.append(len(self._blob))
        if hrow is not None:
            self._hblob += hrow
            self._hoff.append(len(self._hblob))

    def _rehash(self, size: int) -> None:
        table = array("i", [_EMPTY]) * size
        mask = size - 1
        hashes, dead = self._hash, self._dead
        for j in range(self._n):
            if dead is not None and j < len(dead) and dead[j]:
                continue
            k = hashes[j] & mask
            while table[k] != _EMPTY:
                k = (k + 1) & mask
            table[k] = j
        self._table, self._mask = table, mask
        self._used = self._n - (dead.count(1) if dead is not None else 0)

    def _widen(self, state: State) -> None:
        """Re-pack every row in the next packing mode wide enough for ``state`` (rare: O(states))."""
        dead, self._dead = self._dead, None  # a retired state's row is kept and re-packed too
        old = [self.state(j) for j in range(self._n)]
        mode = self.mode
        while True:
            mode = _MODES[_MODES.index(mode) + 1]
            self._setup(mode)
            try:
                self._rows(state)
                break
            except _Overflow:
                continue
        self._n = 0
        for st in old:
            key, hrow = self._rows(st)
            self._hash.append(hash(key) & 0xFFFFFFFF)
            self._put(key, hrow)
            self._n += 1
        self._dead = dead
        size = len(self._table)
        while self._n * 3 > 2 * (size - 1):
            size *= 2
        self._rehash(size)

    def retire(self, i: int) -> None:
        """Drop state ``i`` from the index (its parent and event stay, for traces); it reads as None."""
        dead = self._dead
        if dead is None:
            dead = self._dead = bytearray()
        if len(dead) < self._n:
            dead.extend(bytes(self._n - len(dead)))
        if dead[i]:
            return
        mask, table = self._mask, self._table
        k = self._hash[i] & mask
        while table[k] != i:
            k = (k + 1) & mask
        table[k] = _GONE
        dead[i] = 1

    # ------------------------------------------------------------- views
    @property
    def states(self) -> _States:
        """The states by id (decoded on access)."""
        return _States(self)

    @property
    def event(self) -> _Events:
        return _Events(self)

    def trace(self, i: int) -> tuple[str, ...]:
        """The events from the initial state to state ``i``."""
        out: list = []
        parent, event, labels = self.parent, self._event, self._labels
        while parent[i] >= 0:
            e = labels[event[i]]
            if isinstance(e, tuple):  # a chain of steps that leave the values alone (dominance's compression)
                out.extend(reversed(e))
            else:
                out.append(e)
            i = parent[i]
        return tuple(reversed(out))

    def nbytes(self) -> int:
        """The bytes the store holds: rows, index, parents, events and the location and label tables."""
        import sys

        size = sys.getsizeof
        n = sum(size(x) for x in (self._blob, self._off, self._hblob, self._hoff, self._hash, self._table,
                                   self.parent, self._event, self._labels, self._label_ids, self._locs,
                                   self._loc_ids))
        n += sum(size(x) for x in self._locs)
        n += sum(size(x) for x in self._labels if isinstance(x, tuple))
        return n + (size(self._dead) if self._dead is not None else 0)

    def __len__(self) -> int:
        return self._n


class Search:
    """Breadth- or depth-first exploration calling ``visit`` on every expanded state.

    ``visit(id, state, successors)`` (successors as ``(label, state)`` pairs)
    returns True to stop. ``order="best"`` (branch and bound): the successor
    function gives ``(label, state, key)`` triples, the stored state of least key
    is expanded first (the earliest stored on ties), ``key0`` is the initial
    state's and ``popped`` the key of the state being expanded. ``edges`` (when asked
    for) records every transition as ``(src, label, dst)``. Model errors raised
    by a step carry the trace to the state whose step failed.

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout
    >>> from gravitas_smt.lang.interp import Env
    >>> lay = Layout([])
    >>> ts = TransitionSystem(lay, Env(lay), (Location("A"), Location("B")), (Edge(0, 1, "a"), Edge(1, 0, "b")))
    >>> s = Search(ts, edges=True)
    >>> s.run(lambda i, state, nxt: False), len(s.store), s.edges
    (None, 2, [(0, 'a', 1), (1, 'b', 0)])
    """

    def __init__(self, system: System, limits: Limits | None = None, order: str = "bfs", edges: bool = False,
                 dominance=None):
        self.system = system
        #: an :class:`~gravitas_smt.explicit.dominance.Antichains`: drop successors a kept state dominates
        self.dominance = dominance
        if dominance is not None and edges:
            raise ValueError("a pruned search cannot record the whole state graph")
        self.limits = limits or Limits()
        self.order = order
        self.store = Store(system)
        self.succ = kernel(system) if dominance is None else dominance.successors(system)
        self.transitions = 0
        self.edges: list[tuple[int, str, int]] | None = [] if edges else None
        self.seconds = 0.0
        self.cpu_seconds = 0.0
        self.rss0 = _rss()
        #: states left unexpanded because the system could not expand them (``NotExpanded``)
        self.unexpanded = 0
        #: ``order="best"``: the key of the initial state, and of the state being expanded (read by the hooks)
        self.key0 = None
        self.popped = None
        self.heap: list = []

    def run(
        self,
        visit: Callable[[int, State, list], bool],
        before: Callable[[int, State], bool] | None = None,
        expand: Callable[[int], bool] | None = None,
    ) -> int | None:
        """Explore; the id at which ``visit`` (or ``before``, asked ahead of expansion) stopped.

        None when everything reachable (and, with ``expand``, everything it let be expanded) was
        explored; a state for which ``expand`` says False is stored but not expanded.
        """
        store, succ, lim = self.store, self.succ, self.limits
        add = store.add
        t0 = time.perf_counter()
        c0 = time.process_time()
        store.add(self.system.initial(), -1, None)
        best = self.order == "best"
        heap: list = [(self.key0, 0, 0)]
        self.heap = heap
        frontier: deque[int] = deque([0])
        if best:
            tick = 0

            def pop() -> int:
                k, _, j = heappop(heap)
                self.popped = k
                return j
        else:
            pop = frontier.popleft if self.order == "bfs" else frontier.pop
        edges = self.edges
        state_of = store.state
        budget = lim.max_states
        deadline = t0 + lim.timeout if lim.timeout is not None else None
        n = 0
        unexpanded = ""
        dom = self.dominance
        if dom is not None:
            dom.retire = store.retire  # a retired state is never expanded (parent and event stay, for traces)
            s0 = state_of(0)
            dom.keep(dom.place(s0), dom.vector(s0), 0)
        # the store and the caches only grow while exploring: the cycle collector's passes over them find
        # nothing to free, so they run far less often until the search ends (decision record 2026-12-17)
        gc_was = gc.get_threshold()
        gc.set_threshold(max(gc_was[0], GC_YOUNG), max(gc_was[1], GC_MIDDLE), max(gc_was[2], GC_OLD))
        try:
            while heap if best else frontier:
                i = pop()
                state = state_of(i)
                if state is None:
                    continue
                if before is not None and before(i, state):
                    return i
                if expand is not None and not expand(i):
                    continue
                try:
                    nxt = succ(state)
                except ModelError as exc:  # a chain of steps not stored (dominance) brings its own events
                    raise ModelError(exc.message, exc.span, store.trace(i) + exc.trace) from None
                except NotExpanded as exc:
                    self.unexpanded += 1
                    unexpanded = exc.reason
                    continue
                except RecursionError:
                    raise ModelError(
                        "the process term grows without bound (e.g. a tau step inside [] that recurses)",
                        None,
                        store.trace(i),
                    ) from None
                self.transitions += len(nxt)
                if dom is None and not best:
                    for label, s in nxt:
                        j, new = add(s, i, label)
                        if new:
                            frontier.append(j)
                        if edges is not None:
                            edges.append((i, label, j))
                elif best:  # successors come as (label, state, key): smallest key first, the earliest on ties
                    for label, s, k in nxt:
                        if dom is not None:
                            drop, place, x = dom.dominated(s)
                            if drop:
                                continue
                        j, new = add(s, i, label)
                        if new:
                            if dom is not None:
                                dom.keep(place, x, j)
                            tick += 1
                            heappush(heap, (k, tick, j))
                else:
                    for label, s in nxt:
                        drop, place, x = dom.dominated(s)
                        if drop:
                            continue
                        j, new = add(s, i, label)
                        if new:
                            dom.keep(place, x, j)
                            frontier.append(j)
                if visit(i, state, nxt):
                    return i
                n += 1
                if budget is not None and len(store) > budget:
                    raise LimitHit(f"state limit {budget} reached")
                if deadline is not None and time.perf_counter() > deadline:
                    raise LimitHit(f"timeout of {lim.timeout} s reached")
            if self.unexpanded:
                raise LimitHit(f"{unexpanded} ({self.unexpanded} states left unexpanded)")
            return None
        finally:
            gc.set_threshold(*gc_was)
            self.seconds = time.perf_counter() - t0
            self.cpu_seconds = time.process_time() - c0

    def stats(self, search: str | None = None, since: float | None = None, **extra) -> Stats:
        """Figures of the exploration so far: states, transitions, time, peak memory, bytes/state.

        ``since`` (a ``time.perf_counter()`` reading) counts the seconds from
        then, for checks that do more work after the exploration.
        """
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        grown = max(_rss() - self.rss0, 0)
        n = len(self.store)
        more = {"bytes_per_state": round(grown / n) if n else 0, "cpu_seconds": round(self.cpu_seconds, 6),
                "store_bytes_per_state": round(self.store.nbytes() / n) if n else 0, "rss_bytes": _rss()}
        if self.dominance is not None:
            more.update(self.dominance.stats())
        more.update(extra)
        return Stats(
            engine="explicit",
            seconds=self.seconds if since is None else time.perf_counter() - since,
            states=n,
            transitions=self.transitions,
            peak_memory_bytes=peak,
            search=search or self.order,
            extra=more,
        )


def state_graph(system: System, limits: Limits | None, text: str, since: float):
    """The whole reachable state graph (edges kept), for the checks that analyse it afterwards.

    Returns ``(search, None)``, or ``(search, result)`` with an INCONCLUSIVE
    ``result`` for ``text`` when a limit stopped the exploration (its figures
    counted from ``since``, a ``time.perf_counter()`` reading).
    """
    from ..result import CheckResult, Verdict

    search = Search(system, limits, "bfs", edges=True)
    try:
        search.run(lambda i, s, nxt: False)
    except LimitHit as exc:
        return search, CheckResult(text, Verdict.INCONCLUSIVE, search.stats(since=since), reason=exc.reason)
    return search, None


def _rss() -> int:
    """The resident set now (psutil); ``ru_maxrss`` only gives the peak, which never goes down."""
    import psutil

    return psutil.Process().memory_info().rss

