"""The large-block transition system: chains of bookkeeping steps merged into one block edge.

Large-block encoding (Beyer et al., FMCAD 2009) for the symbolic engines: a
location is *eliminated* and every path ``kept --e1--> l1 --e2--> ... --en--> kept``
through eliminated locations becomes one :class:`BlockEdge` that runs ``e1..en``
in sequence (each guard read in the state the earlier updates left, the updates
composed). Location numbering is the original's, so a state of the block
system is a state of the original, and a block's ``trace`` is its original
events: every witness expands back and replays on the original (STYLE 7).
The GTN template's ``tau`` choices, ``if`` steps, ``;`` glue and ``Skip`` so
stop costing unrolled steps.

Which locations go. Let ``O`` be the *observed* names: every variable a
property reads (the goal and objective of ``reaches``, the goals and Λ of the
goals checker, the lemma of k-induction). A location ``l`` that is not
initial, not terminated, has an outgoing edge and no self-loop may be
eliminated as

- *forward* (F): no edge out of ``l`` writes a name of ``O`` and their guards
  are exhaustive (one is ``true``, an ``if`` and its ``else``, or Z3 proves
  their disjunction valid over the declared ranges): every state at ``l`` has a successor with the same
  observed values;
- *backward* (B): no edge into ``l`` writes a name of ``O``: every state at
  ``l`` has the observed values of the state it was entered from;

where every successor of an F location is kept or F, every predecessor of a B
location is kept or B, and the eliminated locations induce an acyclic graph.

Why it is sound. (1) Every path of the original from the initial (kept)
location cuts at its kept locations into block steps, and every block step is
such a piece: the states at kept locations reachable in the block system are
exactly the original's. (2) A state ``s`` at an F location has a successor
through F locations with the same observed values, and the chain ends at a
kept location within ``#eliminated`` steps (acyclic); a state at a B location
has a predecessor through B locations with its observed values, back to a
kept one (the path from the initial location is finite). So every observed
valuation of a reachable state is that of a reachable state at a kept
location: a goal (a condition on ``O``) is reachable, an invariant over ``O``
is violated, and an objective over ``O`` reaches a value, in the block system
exactly when in the original. Deadlock is not preserved (an F location never
deadlocks, a B location may), nor are step counts: the block system serves
``reaches``, goals and invariants only. ``hvar``s need nothing special: the
block system has the original's states and a block composes the original
updates, hidden writes included.

Faults. The encoder (:mod:`gravitas_smt.encode.unroll`) keeps the fault
condition of every merged edge, at the state where the original would meet it:
the guards of every edge of each intermediate location (the explicit engine
evaluates them all when it expands a state) and each part's update, under the
guards before it. Every eliminated location has an outgoing edge and the
eliminated graph is acyclic, so every edge out of a reachable location is a
part of some block: a reachable fault of the original is a reachable fault of
the block system, and conversely.

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
>>> lay = Layout([VarDecl("x", (0,), lo=0, hi=3)])
>>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
>>> ts = TransitionSystem(lay, Env(lay), (Location("P"), Location("Q"), Location("R")),
...     (Edge(0, 1, "a", update=inc), Edge(1, 2, "tau", tau=True), Edge(2, 0, "tau", tau=True)))
>>> bs = large_blocks(ts, {"x"})
>>> [(e.src, e.dst, e.trace) for e in bs.edges]
[(0, 0, ('a', 'tau', 'tau'))]
"""

from __future__ import annotations

import heapq
from collections.abc import Hashable, Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field

import networkx as nx

from .. import budget
from ..lang.ast import TRUE, Expr, Op, Unary
from ..lang.interp import evaluate, execute
from ..lang.subst import names, written_names
from .system import Edge, State, TransitionSystem

#: more block edges than this many times the original's and locations are kept until it fits
BLOWUP = 2
#: ... and more parts (the original edges the blocks run, summed over the blocks: the size of the step relation,
#: one guard and one update per part) than this many times the original's edges
PARTS_BLOWUP = 2
#: ... or than this many block edges (parts), whichever is larger
MIN_CAP = 500

_ENABLED: ContextVar[bool] = ContextVar("gravitas_large_blocks", default=True)


@contextmanager
def large_blocks_enabled(flag: bool) -> Iterator[None]:
    """Within the block, engines that take the large-block system by default use it only if ``flag``.

    For comparisons and benchmarks (``experiments/bench_blocks.py``).

    >>> with large_blocks_enabled(False):
    ...     enabled()
    False
    """
    token = _ENABLED.set(bool(flag))
    try:
        yield
    finally:
        _ENABLED.reset(token)


def enabled() -> bool:
    """Whether engines derive the large-block system (see :func:`large_blocks_enabled`)."""
    return _ENABLED.get()


@dataclass(frozen=True, slots=True)
class BlockEdge:
    """Original edges ``parts`` (indices) run in sequence, from ``src`` to ``dst``."""

    src: int
    dst: int
    parts: tuple[int, ...]
    trace: tuple[str, ...]

    @property
    def label(self) -> str:
        """The events of the block, joined for a human."""
        return " -> ".join(self.trace)


@dataclass(frozen=True)
class BlockSystem:
    """The large-block system of ``original`` for properties over ``observed`` (module docstring).

    It has the original's layout, environment and locations (the eliminated
    ones have no edges) and implements the :class:`~.system.System` protocol,
    so it can be searched and replayed like any system.
    """

    original: TransitionSystem
    edges: tuple[BlockEdge, ...]
    eliminated: frozenset[int]
    observed: frozenset[str]
    out: tuple[tuple[int, ...], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        out: list[list[int]] = [[] for _ in self.original.locations]
        for i, e in enumerate(self.edges):
            out[e.src].append(i)
        object.__setattr__(self, "out", tuple(tuple(x) for x in out))

    # the original's data, so that engines read either system alike
    @property
    def layout(self):
        return self.original.layout

    @property
    def env(self):
        return self.original.env

    @property
    def locations(self):
        return self.original.locations

    @property
    def name(self) -> str:
        return self.original.name

    def initial(self) -> State:
        return self.original.initial()

    def terminated(self, state: State) -> bool:
        return self.original.terminated(state)

    def key(self, state: State) -> Hashable:
        return self.original.key(state)

    def describe(self, state: State) -> str:
        return self.original.describe(state)

    def covers(self, expr: Expr) -> bool:
        """True when ``expr`` reads only observed names (so the block system may answer it)."""
        return read_names(expr) <= self.observed

    def chain(self, i: int) -> tuple[Edge, ...]:
        """The original edges block ``i`` runs, in order."""
        return tuple(self.original.edges[j] for j in self.edges[i].parts)

    def expand(self, state: State, i: int) -> list[tuple[str, State]]:
        """The original steps ``(event, state)`` of block ``i`` from ``state`` (empty if a guard fails)."""
        env = self.original.env
        out: list[tuple[str, State]] = []
        _, values = state
        for e in self.chain(i):
            if not evaluate(e.guard, env, values):
                return []
            new = list(values)
            execute(e.update, env, new)
            values = tuple(new)
            out.append((e.label, (e.dst, values)))
        return out

    def successors(self, state: State) -> list[tuple[str, State]]:
        """Reference successors: one per block whose chain runs from ``state`` (label: its joined events)."""
        out = []
        for i in self.out[state[0]]:  # type: ignore[index]
            steps = self.expand(state, i)
            if steps:
                out.append((self.edges[i].label, steps[-1][1]))
        return out


def base_system(system) -> TransitionSystem:
    """The original transition system of ``system`` (itself unless it is a :class:`BlockSystem`)."""
    return system.original if isinstance(system, BlockSystem) else system


def chain(system, i: int) -> tuple[Edge, ...]:
    """The original edges edge ``i`` of ``system`` runs (just that edge for a TransitionSystem)."""
    return system.chain(i) if isinstance(system, BlockSystem) else (system.edges[i],)


def read_names(node, out: set[str] | None = None) -> set[str]:
    """Every name that occurs in an expression or statement (a superset of the names it reads)."""
    out = set() if out is None else out
    out.update(names(node))
    return out


def large_blocks(ts: TransitionSystem, observed: Iterable[str], *, exhaustive=None) -> BlockSystem:
    """The large-block system of ``ts`` for properties that read only ``observed`` (module docstring).

    ``exhaustive(guards) -> bool`` decides whether some guard always holds
    (default: :func:`syntactically_exhaustive`; the symbolic engines pass a
    Z3 check, :func:`gravitas_smt.encode.blocks.derive`).
    """
    obs = frozenset(observed)
    n = len(ts.locations)
    ins: list[list[int]] = [[] for _ in range(n)]
    for i, e in enumerate(ts.edges):
        ins[e.dst].append(i)
    writes = [bool(written_names(e.update) & obs) for e in ts.edges]
    check = exhaustive or syntactically_exhaustive

    def candidate(loc: int) -> bool:
        outs = ts.out[loc]
        return (
            loc != ts.initial_location
            and not ts.locations[loc].terminated
            and bool(outs)
            and all(ts.edges[i].dst != loc for i in outs)
        )

    cands = [loc for loc in range(n) if candidate(loc)]
    back = {loc for loc in cands if not any(writes[i] for i in ins[loc])}
    fwd = {
        loc
        for loc in cands
        if not any(writes[i] for i in ts.out[loc]) and check([ts.edges[i].guard for i in ts.out[loc]])
    }
    label = {loc: "F" for loc in fwd} | {loc: "B" for loc in back - fwd}
    changed = True
    while changed:  # an F location's successor must not be B: move the F one to B, or keep the B one
        changed = False
        for e in ts.edges:
            if label.get(e.src) == "F" and label.get(e.dst) == "B":
                if e.src in back:
                    label[e.src] = "B"
                else:
                    del label[e.dst]
                changed = True
    elim = set(label)
    _break_cycles(ts, elim)
    _cap_blowup(ts, elim)
    return BlockSystem(ts, tuple(_blocks(ts, elim)), frozenset(elim), obs)


def _break_cycles(ts: TransitionSystem, elim: set[int]) -> None:
    """Keep one location of every cycle among the eliminated ones, until none is left."""
    while True:
        budget.tick("breaking the cycles of the large-block system", every=1)
        g = nx.DiGraph()
        g.add_nodes_from(elim)
        g.add_edges_from((e.src, e.dst) for e in ts.edges if e.src in elim and e.dst in elim)
        cyclic = [c for c in nx.strongly_connected_components(g) if len(c) > 1]
        if not cyclic:
            return
        for c in cyclic:
            elim.discard(max(c, key=lambda v: (g.degree(v), -v)))


def _paths_from(ts: TransitionSystem, elim: set[int]) -> dict[int, int]:
    """For each eliminated location, how many block tails start there."""
    return _backwards(ts, elim, lambda loc, memo: sum(1 if (d := ts.edges[i].dst) not in elim else memo[d]
                                                      for i in ts.out[loc]))


def _backwards(ts: TransitionSystem, elim: set[int], value) -> dict[int, int]:
    """``value(loc, memo)`` for each eliminated location, once ``memo`` holds it for its eliminated successors
    (depth first, no recursion; the eliminated locations are acyclic)."""
    memo: dict[int, int] = {}
    for root in sorted(elim):
        todo = [root]
        while todo:
            loc = todo[-1]
            if loc in memo:
                todo.pop()
                continue
            ahead = [d for i in ts.out[loc] if (d := ts.edges[i].dst) in elim and d not in memo]
            if ahead:  # acyclic: every location is pushed again only once its successors are counted
                todo.extend(ahead)
                continue
            memo[loc] = value(loc, memo)
            todo.pop()
    return memo


def _topological(ts: TransitionSystem, elim: set[int]) -> list[int]:
    """The eliminated locations in an order where every edge among them goes forward (they are acyclic)."""
    g = nx.DiGraph()
    g.add_nodes_from(sorted(elim))
    g.add_edges_from((e.src, e.dst) for e in ts.edges if e.src in elim and e.dst in elim)
    return list(nx.topological_sort(g))


def _cap_blowup(ts: TransitionSystem, elim: set[int]) -> None:
    """Keep the eliminated locations with the most tails until the blocks number at most the cap, and their
    parts (:func:`_parts`) at most theirs: the step relation's size linear in the original's.

    The greedy keeps one location a round, the one with the most tails (the least index among equals),
    until the blocks (the tails out of kept locations) number at most the cap. Each round updates the
    counts instead of recounting them: keeping ``v`` turns each tail through it into one that ends at
    it, so the tails of an eliminated ancestor ``u`` fall by ``paths(u, v) * (tails(v) - 1)``, pushed
    from ``v`` to its predecessors in reverse topological order, and the blocks fall by the same at every
    edge from a kept location (and gain ``v``'s own ``tails(v)``). An ancestor of the chosen ``v`` has at
    least its tails, so exactly as many: all its tails run through ``v`` and fall to 1, and a location
    takes part in at most one round whose change is not 0: the rounds cost the edges once in all, not
    once each (a heap, lazily updated, finds the most tails: counts only fall).

    The parts cap binds only once the blocks fit (on return_home: 60,009 blocks of 178,657 parts for 30,381
    edges); then the same greedy goes on, a round at a time, until the parts fit too, each round recounting
    the parts over the edges (:func:`_parts`: the rounds after the block cap cost an edge scan each).
    """
    cap = max(BLOWUP * len(ts.edges), MIN_CAP)
    parts_cap = max(PARTS_BLOWUP * len(ts.edges), MIN_CAP)
    if not elim:
        return
    edges = ts.edges
    tails = _paths_from(ts, elim)
    total = sum(
        1 if edges[i].dst not in elim else tails[edges[i].dst]
        for loc in range(len(ts.locations))
        if loc not in elim
        for i in ts.out[loc]
    )
    if total <= cap and _parts_fit(ts, elim, tails, total, parts_cap):
        return
    order = {v: k for k, v in enumerate(_topological(ts, elim))}
    preds: dict[int, list[int]] = {v: [] for v in elim}  # the source of every edge into an eliminated location
    for e in edges:
        if e.dst in preds:
            preds[e.dst].append(e.src)
    heap = [(-tails[v], v) for v in elim]
    heapq.heapify(heap)
    while elim and (total > cap or not _parts_fit(ts, elim, tails, total, parts_cap)):
        budget.tick("capping the large-block system's blocks", every=64)
        neg, v = heapq.heappop(heap)
        if v not in elim or -neg != tails[v]:
            continue  # a count since lowered
        elim.discard(v)
        total += tails[v]  # v's own blocks: its tails, now blocks out of a kept location
        drop = {v: tails[v] - 1}
        todo = [(-order[v], v)] if drop[v] else []
        while todo:  # descendants first: a location's drop is complete when it is popped
            _, w = heapq.heappop(todo)
            d = drop[w]
            for u in preds[w]:
                if u in elim:
                    if u not in drop:
                        drop[u] = 0
                        heapq.heappush(todo, (-order[u], u))
                    drop[u] += d
                else:
                    total -= d
            if w != v:
                tails[w] -= d
                heapq.heappush(heap, (-tails[w], w))


def _parts_fit(ts: TransitionSystem, elim: set[int], tails: dict[int, int], blocks: int, cap: int) -> bool:
    """Whether the ``blocks`` blocks run at most ``cap`` parts: at once when none can run more than
    ``len(elim) + 1`` (a path through the acyclic eliminated locations), else counted (:func:`_parts`)."""
    return blocks * (len(elim) + 1) <= cap or _parts(ts, elim, tails) <= cap


def _parts(ts: TransitionSystem, elim: set[int], tails: dict[int, int]) -> int:
    """The original edges the blocks run, summed over the blocks (``tails``: the tails from each eliminated
    location): an edge from a kept location to a kept one is a block of one part, one into an eliminated ``d``
    starts ``tails[d]`` blocks of ``tails[d] + length[d]`` parts, where ``length[d]`` sums the tails' edges."""
    length = _backwards(ts, elim, lambda loc, memo: sum(1 if (d := ts.edges[i].dst) not in elim else tails[d] + memo[d]
                                                        for i in ts.out[loc]))
    return sum(1 if (d := ts.edges[i].dst) not in elim else tails[d] + length[d]
               for loc in range(len(ts.locations)) if loc not in elim for i in ts.out[loc])


def _blocks(ts: TransitionSystem, elim: set[int]) -> Iterator[BlockEdge]:
    for loc in range(len(ts.locations)):
        if loc in elim:
            continue
        todo: list[tuple[int, ...]] = [(i,) for i in reversed(ts.out[loc])]
        while todo:  # depth first, in model order
            budget.tick("building the large-block system's blocks", every=1024)
            parts = todo.pop()
            dst = ts.edges[parts[-1]].dst
            if dst in elim:
                todo.extend(parts + (i,) for i in reversed(ts.out[dst]))
            else:
                trace = tuple(label for j in parts for label in ts.edges[j].trace)
                yield BlockEdge(loc, dst, parts, trace)


def syntactically_exhaustive(guards: list[Expr]) -> bool:
    """True when one guard is ``true`` or two are ``g`` and ``!g`` (an ``if`` and its ``else``).

    >>> from gravitas_smt.lang.build import le, neg
    >>> syntactically_exhaustive([le("x", 2), neg(le("x", 2))]), syntactically_exhaustive([le("x", 2)])
    (True, False)
    """
    if any(g == TRUE for g in guards):
        return True
    present = set(guards)
    return any(isinstance(g, Unary) and g.op is Op.NOT and g.operand in present for g in guards)
