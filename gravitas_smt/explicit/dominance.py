"""Dominance pruning: drop a state when a kept one at the same place has no less of every resource.

The resources come from :mod:`gravitas_smt.ts.resources`. States are grouped
by their *place*, the location and the visible non-resource values; each place
keeps its resource vectors (each resource times its polarity, so larger is
better). A new state whose vector is below a kept one's is dropped. A front is
a plain list, scanned, while small (as on every bundled model); from
:data:`INDEX_AT` vectors on an index of its maximal vectors
(:mod:`.fronts`), which prunes the same states, so a place whose states are
pairwise incomparable does not make the search quadratic.

Why the answers do not change. Write ``t ⪰ s`` for two states at one place
with ``t``'s vector no smaller. The analysis proves that this is a simulation:
every edge enabled in ``s`` is enabled in ``t`` (guards are monotone), the
successors along it are again at one place (the non-resource part never reads
a resource) with ``t'`` ⪰ ``s'`` (resources only move by amounts free of
resources), and a range fault of ``s'`` is one of ``t'`` too, or impossible.
The goal is monotone and the objective improves along ⪰, so whatever ``s``
reaches, ``t`` reaches with no worse value, by a run of the same length: a
dropped state never carries a better answer, and (by induction along its run,
each state of which is dropped for a kept one) the pruned search still meets
an optimal goal state. Breadth-first, a kept state was found no later than the
states it drops, so the nearest witness keeps its length. The optimisation
queries (``supersede``) go further, since their witness need only be optimal:
a new state also retires the kept states it dominates (they are not
expanded), and a step that leaves the values alone (an internal choice, a
guard's location change) is followed through rather than stored, for its end
state has the very values its source was tested with (:meth:`Antichains.successors`).
A variable nothing reads is left out of the place: two states that differ
only there have the same futures. So is a variable no edge writes (a model's
constant tables: :func:`fixed_cells`): it holds its initial value in every
reachable state, so leaving it out merges no two places and only saves
hashing it (some 600 cells per state of a pipeline model of 10 segments,
decision record docs/decisions/2026-12-18-dominance-store-11.md).
"""

from __future__ import annotations

from collections.abc import Hashable
from operator import itemgetter

from ..errors import ModelError
from ..lang.ast import TRUE, Expr
from ..lang.codegen import Closures
from ..lang.subst import written_names
from ..ts.resources import Analysis, analyse
from ..ts.system import State, System, TransitionSystem

#: at most this many steps that change the values are followed through without storing a state
MAX_CHAIN = 64
#: at most this many retired states below a new one in the objective alone are paired with it (``Antichains._lost``)
LOST_PAIRS = 8
#: a place's front becomes indexed (:mod:`.fronts`) once it holds this many vectors (below, the list is faster)
INDEX_AT = 8


def fixed_cells(system: TransitionSystem) -> set[int]:
    """The cells of the variables no edge's update writes: every reachable state has their initial values.

    >>> from gravitas_smt.csp import parse_model
    >>> from gravitas_smt.csp.compile import build_system
    >>> m = parse_model("var t[3] = [4, 5, 6]; var x = 0; P() = a{x = x + t[x % 3]} -> P(); #assert P() deadlockfree;")
    >>> sorted(fixed_cells(build_system(m, m.assertions[0].process)))
    [0, 1, 2]
    """
    lay = system.layout
    written = {n for e in system.edges for n in written_names(e.update)}
    return {i for d in lay.decls if d.name not in written
            for i in range(lay[d.name].offset, lay[d.name].offset + d.size)}


class Antichains:
    """Per place, the resource vectors kept so far (with their state ids): a list, or an index once large."""

    __slots__ = (
        "analysis", "place", "vector", "fronts", "dropped", "retired", "supersede", "chained", "retire", "stop",
        "indexed", "twin", "twins", "lost", "lost_rest",
    )

    def __init__(self, system: TransitionSystem, analysis: Analysis, supersede: bool = False) -> None:
        self.analysis = analysis
        res = analysis.resources
        offsets = {r.offset for r in res}
        lay = system.layout
        for n in analysis.unread:
            slot = lay[n]
            offsets.update(range(slot.offset, slot.offset + slot.decl.size))
        offsets.update(fixed_cells(system))
        rest = [i for i in lay.visible if i not in offsets]
        get = itemgetter(*rest) if len(rest) > 1 else (lambda v, i=rest[0]: (v[i],)) if rest else (lambda v: ())
        self.place = lambda s: (s[0], get(s[1]))
        pos = [r.offset for r in res]
        sign = [r.polarity for r in res]
        if all(p == 1 for p in sign):
            vget = itemgetter(*pos)
            self.vector = (lambda s: vget(s[1])) if len(pos) > 1 else (lambda s, i=pos[0]: (s[1][i],))
        else:
            pairs = tuple(zip(pos, sign, strict=True))
            self.vector = lambda s: tuple(p * s[1][i] for i, p in pairs)
        self.fronts: dict[Hashable, list] = {}
        self.dropped = 0
        self.retired = 0
        #: places whose front grew to :data:`INDEX_AT` vectors and is indexed since
        self.indexed = 0
        #: the objective's place in the vector when a pump of it is looked for (set by the search), and the pairs
        #: ``(retired id, id of the state that retired it)`` whose vectors differ there alone, not yet looked at
        self.twin: int | None = None
        self.twins: list[tuple[int, int]] = []
        #: with ``twin``, the retired states by place and vector without the objective: their objective, and id;
        #: and those vectors alone, looked at first (a place can be hundreds of cells, a model's constant tables,
        #: whose hash a kept state would otherwise pay once more)
        self.lost: dict[tuple, list[tuple[int, int]]] = {}
        self.lost_rest: set[tuple] = set()
        #: called with the id of every kept state a new one dominates (the search forgets its values)
        self.retire = lambda j: None
        #: optimisation: the goal on values, which a chain through single-step locations must not pass
        self.stop = None
        self.supersede = supersede
        self.chained = 0

    def dominated(self, state: State) -> tuple[bool, Hashable, tuple]:
        """Whether a kept state dominates ``state``; only a strictly better one counts as a drop.

        An equal vector at the same place is the same state, or one that
        differs only in variables nothing reads.
        """
        place, x = self.place(state), self.vector(state)
        front = self.fronts.get(place)
        if front:
            if type(front) is not list:  # an indexed front (:mod:`.fronts`): its maximal vectors
                y = front.find(x)
                if y is None:
                    return False, place, x
                if (y != x) if front.seen is None else (x not in front.seen):
                    self.dropped += 1
                return True, place, x
            if len(x) == 2:  # the common case (energy and value), without a generator per comparison
                x0, x1 = x
                for (y0, y1), _ in front:
                    if y0 >= x0 and y1 >= x1:
                        if y0 != x0 or y1 != x1:
                            self.dropped += 1
                        return True, place, x
                return False, place, x
            for y, _ in front:
                if all(a >= b for a, b in zip(y, x, strict=True)):
                    if y != x:
                        self.dropped += 1
                    return True, place, x
        return False, place, x

    def keep(self, place: Hashable, x: tuple, i: int) -> None:
        """Record state ``i`` (vector ``x``, which no kept one dominates) as kept; with ``supersede`` retire the
        kept ones it dominates. A front of :data:`INDEX_AT` vectors becomes indexed."""
        front = self.fronts.get(place)
        if self.lost:
            self._lost(place, x, i)
        if front is None:
            self.fronts[place] = [(x, i)]
            return
        if type(front) is list:
            if len(front) < INDEX_AT:
                if self.supersede:
                    keep, gone = [], []
                    for y, j in front:
                        if x[0] >= y[0] and all(a >= b for a, b in zip(x, y, strict=True)):
                            gone.append((y, j))
                        else:
                            keep.append((y, j))
                    keep.append((x, i))
                    self.fronts[place] = keep
                    if gone:
                        self._retire(place, x, i, gone)
                else:
                    front.append((x, i))
                return
            from .fronts import indexed  # only where a front grows this large: no import cost on small models

            front = self.fronts[place] = indexed(front, len(x), not self.supersede)
            self.indexed += 1
        gone = front.put(x, i)
        if self.supersede and gone:
            self._retire(place, x, i, gone)

    def _retire(self, place: Hashable, x: tuple, i: int, gone: list) -> None:
        """Retire the kept states ``gone`` (vector, id) that state ``i`` (vector ``x``) dominates; with ``twin``, a
        pair that differs in that resource alone is a candidate pump ``(retired, new)`` (:mod:`.unbounded`), and
        every retired state is remembered in ``lost``, for a later one that is better in that resource alone
        (:meth:`_lost`)."""
        for _, j in gone:
            self.retire(j)
        self.retired += len(gone)
        k = self.twin
        if k is not None:
            lost = self.lost
            for y, j in gone:
                rest = y[:k] + y[k + 1:]
                if rest == x[:k] + x[k + 1:]:
                    self.twins.append((j, i))
                lost.setdefault((place, rest), []).append((y[k], j))
                self.lost_rest.add(rest)

    def _lost(self, place: Hashable, x: tuple, i: int) -> None:
        """The pairs ``(retired id, i)`` of state ``i`` (vector ``x``, about to be kept) with the retired states of
        its place whose vectors are below it in the objective alone (the newest :data:`LOST_PAIRS` of them): a pump
        whose start was retired for another state before its cycle closed (:mod:`.unbounded`)."""
        k = self.twin
        rest = x[:k] + x[k + 1:]  # type: ignore[index,operator]
        got = self.lost.get((place, rest)) if rest in self.lost_rest else None
        if got:
            v = x[k]  # type: ignore[index]
            self.twins += [(j, i) for w, j in got[-LOST_PAIRS:] if w < v]

    def successors(self, system: TransitionSystem):
        """The successor function of the pruned search.

        For a reachability query, the engine's own (every state is stored, so
        the breadth-first witness stays a shortest one). For an optimisation
        query, a step that leaves the values alone (an internal choice, a
        guard's location change) is followed through rather than stored: its
        end state has the very values its source was tested with against the
        goal and the objective (both read values only), so only the states
        after it matter. Chains of unguarded such steps are flattened once
        per location; guarded ones are followed as the guard allows. The
        event of a state so reached is the tuple of the chain's labels, which
        :meth:`~.store.Store.trace` unfolds. A location met twice in one
        chain ends it (no loop). With ``stop`` (the goal), a step into a
        location with a single way on, to a state that is no goal state, is
        followed through too (at most ``MAX_CHAIN`` in a row): such a state
        is no answer itself and has no other future; if its one step is
        disabled it is a dead end and goes.
        """
        from .store import kernel

        if not self.supersede:
            return kernel(system)
        closures = Closures(system.env)
        flat: dict[int, tuple] = {}

        def edges(loc: int) -> list:
            return [
                ((e.label,), closures.guard((e.guard,) if e.guard != TRUE else ()), closures.update(e.update), e.dst)
                for e in system.outgoing(loc)
            ]

        def leaves(loc: int) -> tuple:
            out: list = []

            def walk(at: int, prefix: tuple, path: frozenset) -> None:
                for label, g, u, dst in edges(at):
                    lab = prefix + label
                    if g is None and u is None and dst not in path:
                        walk(dst, lab, path | {dst})
                    else:
                        out.append((lab, g, u, dst))

            walk(loc, (), frozenset((loc,)))
            flat[loc] = r = tuple(out)
            return r

        stop = self.stop

        def single(loc: int) -> bool:
            row = flat.get(loc)
            return len(leaves(loc) if row is None else row) == 1

        def chained(state: State) -> list:
            out = []
            todo: list = [((), state[0], state[1], 0)]
            seen = {(state[0], id(state[1]))}
            while todo:
                pre, at, values, depth = todo.pop()
                row = flat.get(at)
                before = pre
                try:
                    for label, g, u, dst in leaves(at) if row is None else row:
                        before = pre + label[:-1]  # a leaf's flattened steps (unguarded, no update) come first
                        if g is None or g(values):
                            lab = pre + label
                            if u is None:
                                if (dst, id(values)) not in seen:
                                    seen.add((dst, id(values)))
                                    self.chained += 1
                                    todo.append((lab, dst, values, depth))
                                    continue
                                nxt = values
                            else:
                                nxt = u(values)
                                if stop is not None and depth < MAX_CHAIN and single(dst) and not stop(nxt):
                                    seen.add((dst, id(nxt)))
                                    self.chained += 1
                                    todo.append((lab, dst, nxt, depth + 1))
                                    continue
                            out.append((lab[0] if len(lab) == 1 else lab, (dst, nxt)))
                except ModelError as exc:  # the trace of a chain's fault includes the chain, and the leaf's steps
                    raise ModelError(exc.message, exc.span, before) from None
            return out

        return chained

    def stats(self) -> dict:
        return {
            "dominance": True,
            "resources": list(self.analysis.names),
            "unread": list(self.analysis.unread),
            "dominated_states": self.dropped,
            "retired_states": self.retired,
            "chained_states": self.chained,
            "indexed_fronts": self.indexed,
        }


def antichains_for(
    system: System,
    goal: Expr | None,
    objective: Expr | None = None,
    sense: str | None = None,
    *,
    enabled: bool = True,
    declared: tuple[str, ...] = (),
) -> tuple[Antichains | None, dict]:
    """The pruning for a reachability (``objective`` None) or optimisation query, and why not when none.

    Returns ``(antichains or None, stats)``; the stats say whether dominance
    is used, over which resources, and otherwise why not. A declared resource
    the analysis refuses raises :class:`~gravitas_smt.ts.resources.ResourceError`.
    """
    if not isinstance(system, TransitionSystem):
        if declared:
            from ..ts.resources import ResourceError

            raise ResourceError("--resource: this process is explored on process terms, where no resource is proven")
        return None, {"dominance": False, "dominance_reason": "explored on process terms"}
    exhaustive = objective is not None
    analysis = analyse(system, goal, objective, sense, exhaustive=exhaustive, declared=declared)
    if not enabled:
        return None, {"dominance": False, "dominance_reason": "turned off (--no-dominance)"}
    if not analysis.resources:
        return None, {"dominance": False, "dominance_reason": "no variable is provably a resource"}
    return Antichains(system, analysis, supersede=exhaustive), {}
