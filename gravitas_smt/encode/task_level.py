"""The task-level form of a GTN: its hierarchy as a finite automaton over task executions.

One symbolic step of the task-level encodings (:mod:`.task_smt`, :mod:`.task_maxsat`) is one
execution of a task's own transition (the events of the GTN semantics,
:mod:`gravitas_smt.gtn.semantics`); the bookkeeping of the CSP# template (tau, ``;``, ``Skip``)
never appears. Which task may execute next is a matter of the hierarchy alone, and since the
hierarchy is a DAG its valid executions form a regular language: a *configuration* is the
stack of tasks whose runs are in progress, each frame ``(task, k)`` with ``k`` the sub-tasks an
ordered task has completed (0 for an unordered one). From a configuration, entering sub-tasks
costs no step; a frame is *ready* to fire its own transition when it is primitive, ordered with
every sub-task done, or unordered (zero or more sub-task runs, then the transition). Firing pops
the frame and advances an ordered parent. :class:`TaskAutomaton` holds the configurations that
follow a firing (plus the initial one) and the edges ``config --task--> config``.

A plan is an *attempt* of the root (any prefix of a run), so every configuration may end one.

>>> from gravitas_smt.gtn.build import make_gtn
>>> from gravitas_smt.gtn.model import Task
>>> g = make_gtn([Task("a"), Task("b"), Task("m", subtasks=("a", "b")),
...               Task("main", subtasks=("m", "a"), ordered=True)], "main")
>>> aut = task_automaton(g, merge_trivial=False)
>>> sorted({e.task for e in aut.edges if e.src == aut.initial})
['a', 'b', 'm']
>>> len(aut.configs)
5

These tasks test and change nothing, so folded into the steps that do (the default) no
step is left: every plan reaches the initial state's data.

>>> len(task_automaton(g).edges)
0
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from ..errors import EncodingError
from ..gtn.model import GTN

#: most configurations the automaton may have (deep hierarchies with many paths)
CONFIG_LIMIT = 20_000

Frame = tuple[str, int]
Config = tuple[Frame, ...]


@dataclass(frozen=True, slots=True)
class TaskEdge:
    """Executing ``task``'s own transition takes configuration ``src`` to ``dst``.

    ``before`` are *trivial* transitions (guard true, no effect: a compound task's own
    transition, usually) fired first on the way: they change no data, so they take no step
    of their own; the plan lists them in order before ``task``.
    """

    src: int
    task: str
    dst: int
    before: tuple[str, ...] = ()

    @property
    def tasks(self) -> tuple[str, ...]:
        return (*self.before, self.task)


@dataclass(frozen=True)
class TaskAutomaton:
    """The configurations (index 0 the initial one) and task edges of a GTN's hierarchy."""

    configs: tuple[Config, ...]
    edges: tuple[TaskEdge, ...]
    initial: int = 0

    def successors(self, config: int) -> list[TaskEdge]:
        return [e for e in self.edges if e.src == config]

    def plan(self, chosen) -> tuple[str, ...]:
        """The task names of a plan from its steps' chosen edge flags (one sequence of flags per
        step): the first chosen edge of each step, up to the first step that chooses none."""
        out: list[str] = []
        for flags in chosen:
            k = next((k for k, on in enumerate(flags) if on), None)
            if k is None:
                break
            out.extend(self.edges[k].tasks)
        return tuple(out)



def _trivial(t) -> bool:
    from ..lang.ast import TRUE

    return t.guard == TRUE and not t.effect.stmts


def task_automaton(gtn: GTN, merge_trivial: bool = True) -> TaskAutomaton:
    """The automaton of ``gtn``'s hierarchy (see the module docstring).

    ``merge_trivial``: trivial transitions (guard true, no effect) are folded into the edge of
    the next non-trivial one (:attr:`TaskEdge.before`), so that a step is a task execution
    that changes or tests something; one that would end a plan is left out (it changes no
    data, so the plan without it reaches the same state).
    """
    tasks = gtn.tasks

    def ready(cfg: Config) -> list[Config]:
        out, todo, seen = [], [cfg], set()
        while todo:
            c = todo.pop()
            if c in seen:
                continue
            seen.add(c)
            name, k = c[-1]
            t = tasks[name]
            if not t.subtasks:
                out.append(c)
            elif t.ordered:
                if k < len(t.subtasks):
                    todo.append((*c, (t.subtasks[k], 0)))
                else:
                    out.append(c)
            else:
                out.append(c)
                todo.extend((*c, (s, 0)) for s in t.subtasks)
        return out

    def fire(c: Config) -> Config:
        rest = c[:-1]
        if rest:
            p, k = rest[-1]
            if tasks[p].ordered:
                rest = (*rest[:-1], (p, k + 1))
        return rest

    init: Config = ((gtn.root, 0),)
    index: dict[Config, int] = {init: 0}
    configs: list[Config] = [init]
    edges: set[TaskEdge] = set()
    queue = deque([init])
    while queue:
        c = queue.popleft()
        if not c:
            continue
        for r in ready(c):
            nxt = fire(r)
            if nxt not in index:
                if len(configs) >= CONFIG_LIMIT:
                    raise EncodingError(
                        f"the task hierarchy has more than {CONFIG_LIMIT} configurations"
                    )
                index[nxt] = len(configs)
                configs.append(nxt)
                queue.append(nxt)
            edges.add(TaskEdge(index[c], r[-1][0], index[nxt]))
    order = sorted(edges, key=lambda e: (e.src, e.task, e.dst))
    if merge_trivial:
        order = _merge(order, {n for n, t in tasks.items() if _trivial(t)}, len(configs))
        used = sorted({0} | {e.src for e in order} | {e.dst for e in order})
        renum = {q: i for i, q in enumerate(used)}
        configs = [configs[q] for q in used]
        order = [TaskEdge(renum[e.src], e.task, renum[e.dst], e.before) for e in order]
    return TaskAutomaton(tuple(configs), tuple(order))


def _merge(edges: list[TaskEdge], trivial: set[str], nconf: int) -> list[TaskEdge]:
    """Macro edges: trivial firings, then one non-trivial firing (trivial tails dropped).

    A trivial firing changes no data, so two runs of trivial firings from ``q`` to the same
    configuration are interchangeable: each configuration is reached once, by the shortest run
    (breadth first), which also ends where trivial tasks can repeat (a cycle of them).
    """
    out: set[TaskEdge] = set()
    by_src: dict[int, list[TaskEdge]] = {}
    for e in edges:
        by_src.setdefault(e.src, []).append(e)
    reach = {0} | {e.dst for e in edges if e.task not in trivial}
    for q in sorted(reach):
        todo = deque([(q, ())])
        seen = {q}
        while todo:
            c, pre = todo.popleft()
            for e in by_src.get(c, []):
                if e.task not in trivial:
                    out.add(TaskEdge(q, e.task, e.dst, pre))
                elif e.dst not in seen:
                    seen.add(e.dst)
                    todo.append((e.dst, (*pre, e.task)))
    return sorted(out, key=lambda e: (e.src, e.task, e.dst, e.before))


@dataclass(frozen=True)
class TaskProblem:
    """A resolved GTN with its automaton, bound and the horizon the encodings unroll.

    ``complete`` says that ``horizon`` covers every attempt of the root (proven by
    :func:`~.task_bound.task_bound`'s argument, ``bound_reason``); otherwise the horizon was
    given by the caller and an answer is the best *within* it.
    """

    gtn: GTN
    automaton: TaskAutomaton
    bound: object  # TaskBound
    horizon: int
    complete: bool
    bound_reason: str


def task_problem(gtn: GTN, horizon: int | None = None) -> TaskProblem:
    """``gtn`` resolved, its automaton and bound; ``horizon`` overrides (or replaces) the bound.

    A given ``horizon`` below the proven bound is honoured but the problem is then not
    complete; one at or above it is capped at the bound (no plan is longer) and keeps the proof,
    so an answer within it may be ``optimal`` (``bound_reason`` says it was capped).
    """
    from ..errors import OptionError
    from ..gtn.semantics import resolve
    from .task_bound import task_bound

    g = resolve(gtn)
    aut = task_automaton(g)
    b = task_bound(g)
    if horizon is not None and (isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 0):
        raise OptionError(f"horizon must be a non-negative integer, got {horizon!r}")
    if b.horizon is None:
        if horizon is None:
            raise OptionError(f"{b.reason}; give a horizon to plan within k task executions")
        return TaskProblem(g, aut, b, horizon, False, f"given horizon {horizon} ({b.reason})")
    if horizon is None:
        return TaskProblem(g, aut, b, b.horizon, True, b.reason)
    if horizon >= b.horizon:  # no plan is longer than the bound: unrolling further only costs time
        why = b.reason if horizon == b.horizon else \
            f"given horizon {horizon} capped at the proven bound {b.horizon}: {b.reason}"
        return TaskProblem(g, aut, b, b.horizon, True, why)
    return TaskProblem(g, aut, b, horizon, False, f"given horizon {horizon} below the proven bound {b.horizon}")
