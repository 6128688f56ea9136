"""Replay an event trace on a system: one path, no search.

Where a label is nondeterministic (two steps with the same event from one
state) the replay follows every possibility at once, as a set of states.
The result holds the states reached, or the first step that cannot be taken
and why: the events that were enabled instead and, on a compiled
:class:`~gravitas_smt.ts.system.TransitionSystem`, the guards that were false.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass

from ..deadline import NEVER, Deadline
from ..lang.ast import Block, Const
from ..lang.interp import evaluate, execute
from ..lang.show import show
from .system import TAU, State, System, TransitionSystem


@dataclass(frozen=True, slots=True)
class Replay:
    """The outcome of a replay.

    ``states`` are the states after the last step taken (all of them where the
    trace is nondeterministic); ``failed_at`` is the 0-based index of the first
    event that could not be taken (None when the whole trace replayed), with
    ``reason`` and the events ``enabled`` there.
    """

    states: tuple[State, ...]
    steps: int
    failed_at: int | None = None
    reason: str | None = None
    enabled: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.failed_at is None


def _tau_closure(system: System, states: dict[Hashable, State], succ) -> dict[Hashable, State]:
    """``states`` with every state their tau steps reach (``succ(state, label)``: the successors along ``label``)."""
    todo = list(states.values())
    while todo:
        s = todo.pop()
        for t in succ(s, TAU):
            k = system.key(t)
            if k not in states:
                states[k] = t
                todo.append(t)
    return states


def _along(system: System, successors: Callable[[State], Iterable[tuple[str, State]]] | None):
    """``succ(state, label)``: the successors of ``state`` along ``label``. On a compiled system without a caller's
    ``successors``, the edges of that label alone are evaluated (the reference :meth:`TransitionSystem.successors`
    evaluates every edge's guard and update, then a replay keeps one label: most of a replay's time where a GTN's
    choices give many tau steps); otherwise the given successors, filtered."""
    if successors is None and isinstance(system, TransitionSystem):
        env = system.env
        by_label: dict[tuple[int, str], list] = {}

        def along(state: State, label: str):
            loc, values = state
            edges = by_label.get((loc, label))
            if edges is None:  # per edge: its guard (None: the constant true) and update (None: the empty block)
                edges = by_label[(loc, label)] = [
                    (e.dst, None if type(e.guard) is Const and e.guard.value is True else e.guard,
                     None if type(e.update) is Block and not e.update.stmts else e.update)
                    for e in system.outgoing(loc) if e.label == label]  # type: ignore[arg-type]
            for dst, guard, update in edges:
                if guard is None or evaluate(guard, env, values):
                    if update is None:  # a tau step of the template's glue, say: the values stay
                        yield (dst, values)
                        continue
                    new = list(values)
                    execute(update, env, new)
                    yield (dst, tuple(new))

        return along
    succ = successors or system.successors

    def filtered(state: State, label: str):
        return (t for lab, t in succ(state) if lab == label)

    return filtered


def replay(
    system: System,
    events: Sequence[str],
    *,
    implicit_tau: bool = False,
    successors: Callable[[State], Iterable[tuple[str, State]]] | None = None,
    deadline: Deadline = NEVER,
) -> Replay:
    """Follow ``events`` from the initial state.

    With ``implicit_tau`` the trace lists visible events only and tau steps may
    be taken anywhere in between (for plans from engines that do not print them).
    ``deadline`` is checked at every event (:class:`~gravitas_smt.deadline.TimeUp`
    once it has passed): a long run's replay is part of its engine's time limit.

    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
    >>> from .system import Edge, Location
    >>> lay = Layout([VarDecl("x", (0,))])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),),
    ...     (Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(2)), update=inc),))
    >>> replay(ts, ["inc", "inc"]).states
    ((0, (2,)),)
    >>> r = replay(ts, ["inc", "inc", "inc"])
    >>> r.failed_at, r.reason
    (2, "event 'inc' is not enabled: guard (x < 2) is false; enabled: none")
    """
    along = _along(system, successors)
    init = system.initial()
    current: dict[Hashable, State] = {system.key(init): init}
    if implicit_tau:
        current = _tau_closure(system, current, along)
    for k, ev in enumerate(events):
        deadline.check()
        nxt: dict[Hashable, State] = {}
        for s in current.values():
            for t in along(s, ev):
                nxt.setdefault(system.key(t), t)
        if implicit_tau:
            nxt = _tau_closure(system, nxt, along)
        if not nxt:
            succ = successors or system.successors  # the events enabled instead, for the message
            enabled = {label for s in current.values() for label, _ in succ(s)}
            why = f"event {ev!r} is not enabled"
            false = _false_guards(system, current.values(), ev)
            if false:
                why += ": " + "; ".join(f"guard {g} is false" for g in false)
            shown = sorted(e for e in enabled if not (implicit_tau and e == TAU))
            why += f"; enabled: {', '.join(shown) or 'none'}"
            return Replay(tuple(current.values()), k, k, why, tuple(shown))
        current = nxt
    return Replay(tuple(current.values()), len(events))


def _false_guards(system: System, states: Iterable[State], ev: str) -> list[str]:
    if not isinstance(system, TransitionSystem):
        return []
    out = []
    for loc, values in states:
        for e in system.outgoing(loc):  # type: ignore[arg-type]
            if e.label == ev and not evaluate(e.guard, system.env, values):
                text = show(e.guard)
                if text not in out:
                    out.append(text)
    return out
