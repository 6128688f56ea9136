"""The guarded transition system: the one intermediate form every engine consumes.

A :class:`TransitionSystem` has finitely many control locations and edges
``src --[guard] label {update}--> dst`` whose guards and updates are
expressions and statements of :mod:`gravitas_smt.lang` over the variables of a
:class:`~gravitas_smt.lang.decl.Layout`. The explicit engine evaluates them;
the Z3 encoder translates them; both therefore answer the same question about
the same object.

Models whose process structure is not finite without the data (process
arguments computed from variables, channel inputs, ``atomic``) are explored
through the :class:`System` protocol directly on process terms; a compiled
``TransitionSystem`` implements the same protocol.

A state is a pair ``(location, values)``: the location is an ``int`` for a
compiled system (or a hashable process term otherwise) and ``values`` is the
flat tuple of every variable's value, hvars included. Two states are the same
state when their locations and *visible* values agree (PAT's ``hvar`` rule);
:meth:`System.key` gives that identity.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Protocol

from ..errors import Span
from ..lang.ast import EMPTY_BLOCK, TRUE, Block, Expr, Value
from ..lang.decl import Layout
from ..lang.interp import Env

#: the printed name of an internal step, as PAT prints it
TAU = "tau"
#: the printed name of successful termination
TERMINATE = "terminate"

State = tuple[Hashable, tuple[Value, ...]]


class NotExpanded(Exception):
    """A system cannot give a state's successors within one of its documented limits.

    Raised by ``successors`` (e.g. when a process term has grown past the term-size
    limit); a search leaves that state unexpanded, and when it ends without an
    answer it answers INCONCLUSIVE, never as if the state had no successors.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


class System(Protocol):
    """What an explicit search needs: an initial state and successors."""

    layout: Layout
    env: Env

    def initial(self) -> State: ...

    def successors(self, state: State) -> Iterable[tuple[str, State]]:
        """Every ``(event label, next state)`` enabled in ``state``; tau steps have label ``TAU``."""
        ...

    def terminated(self, state: State) -> bool:
        """True when the process has terminated successfully (so no move is not a deadlock)."""
        ...

    def key(self, state: State) -> Hashable:
        """The state's identity: location and visible (non-``hvar``) values."""
        ...

    def describe(self, state: State) -> str:
        """The state for a human: process term and variable values."""
        ...


@dataclass(frozen=True, slots=True)
class Location:
    """A control location: ``name`` prints the process term it stands for."""

    name: str
    terminated: bool = False
    origin: Span | None = None


@dataclass(frozen=True, slots=True)
class Edge:
    """``src --[guard] label {update}--> dst``.

    ``tau`` edges are internal steps (their label prints as ``tau`` unless the
    model named them, e.g. ``if`` branches). ``atomic_block`` edges are collapsed
    chains of deterministic steps (large-block encoding); ``labels`` then lists
    every event of the chain in order, and ``label`` is the first of them.
    """

    src: int
    dst: int
    label: str
    guard: Expr = TRUE
    update: Block = EMPTY_BLOCK
    tau: bool = False
    labels: tuple[str, ...] = ()
    origin: Span | None = field(default=None, compare=False)

    @property
    def trace(self) -> tuple[str, ...]:
        return self.labels or (self.label,)


@dataclass(frozen=True)
class TransitionSystem:
    """A finite guarded transition system over the variables of ``layout``.

    ``env`` carries constants and user functions the guards may use. ``out[l]``
    lists the indices of the edges leaving location ``l``, in model order.
    """

    layout: Layout
    env: Env
    locations: tuple[Location, ...]
    edges: tuple[Edge, ...]
    initial_location: int = 0
    initial_values: tuple[Value, ...] | None = None
    name: str = ""
    out: tuple[tuple[int, ...], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        out: list[list[int]] = [[] for _ in self.locations]
        for i, e in enumerate(self.edges):
            out[e.src].append(i)
        object.__setattr__(self, "out", tuple(tuple(x) for x in out))

    def initial(self) -> State:
        values = self.initial_values if self.initial_values is not None else self.layout.initial()
        return (self.initial_location, values)

    def terminated(self, state: State) -> bool:
        return self.locations[state[0]].terminated  # type: ignore[index]

    def key(self, state: State):
        loc, values = state
        vis = self.layout.visible
        return (loc, values if len(vis) == len(values) else tuple(values[i] for i in vis))

    def describe(self, state: State) -> str:
        loc, values = state
        return f"{self.locations[loc].name}  {self.layout.describe(values)}"  # type: ignore[index]

    def outgoing(self, loc: int) -> Iterator[Edge]:
        return (self.edges[i] for i in self.out[loc])

    def successors(self, state: State) -> Iterable[tuple[str, State]]:
        """Reference successor function (the explicit engine uses a compiled, faster one)."""
        from ..lang.interp import evaluate, execute

        loc, values = state
        for e in self.outgoing(loc):  # type: ignore[arg-type]
            if evaluate(e.guard, self.env, values):
                new = list(values)
                execute(e.update, self.env, new)
                yield e.label, (e.dst, tuple(new))


def location_components(ts) -> tuple:
    """The location graph of ``ts`` (an edge per transition, keyed by its index), its strongly
    connected components, and the component of each location."""
    import networkx as nx  # on first use: most checks never build the graph

    g = nx.MultiDiGraph()
    g.add_nodes_from(range(len(ts.locations)))
    for i, e in enumerate(ts.edges):
        g.add_edge(e.src, e.dst, key=i)
    sccs = list(nx.strongly_connected_components(g))
    comp = {v: c for c, scc in enumerate(sccs) for v in scc}
    return g, sccs, comp
