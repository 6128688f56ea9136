"""The valid-execution semantics of a GTN, implemented directly (no CSP#).

This is the definition the CSP# template is tested against. For a task ``e``:

- a *run* of ``e`` from a state is a sequence of runs of its sub-tasks, each
  sub-task any number of times (zero included) in any order, each started from
  the state the previous one left, followed by ``e``'s own transition, which
  fires only where its guard holds; an ``ordered`` task runs its sub-tasks once
  each, in order, then its transition; a primitive task is its transition;
- an *attempt* of ``e`` is any prefix of such a sequence: it may stop anywhere,
  including inside a sub-task, or where nothing can go on (a guard that fails).

Every event of a run is a task's own transition, labelled with
:attr:`Task.label`. The CSP# process of the template has exactly the attempts
as its traces (tau steps aside) and the runs as its terminating traces; the
states it reaches are the states after attempts.

:func:`executions` enumerates traces up to a length; :func:`reachable` and
:func:`optimum` compute the reachable states exactly by a fixpoint over
``(task, entry state)`` summaries, memoised, which terminates whenever the
reachable state space is finite. Resources and Λ are first lowered by
:func:`gravitas_smt.gtn.resources.lower`, and named goals are inlined.

>>> from gravitas_smt.gtn.build import make_gtn, make_task
>>> from gravitas_smt.lang.decl import VarDecl
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.build import lt, eq
>>> inc = make_task("inc", lt(Name("x"), 2), Block((Assign(Name("x"), "+=", Const(1)),)))
>>> g = make_gtn([inc, make_task("main", eq(Name("x"), 2), subtasks=["inc"])], "main",
...              [VarDecl("x", (0,), lo=0, hi=2)], goal=eq(Name("x"), 2))
>>> sorted(executions(g, 3))
[('inc', 'inc', 'main')]
>>> sorted(executions(g, 2, complete=False))
[(), ('inc',), ('inc', 'inc')]
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace
from functools import cache

from ..budget import tick
from ..errors import ModelError
from ..lang.ast import Value
from ..lang.decl import Layout
from ..lang.interp import Env, evaluate, execute
from .model import GTN, Task, derived
from .resources import lower
from .scope import substitute, substitute_stmt

Trace = tuple[str, ...]
Values = tuple[Value, ...]


def resolve(gtn: GTN) -> GTN:
    """``gtn`` with resources lowered and named goals inlined into guards, effects and the goal.

    Computed once per GTN object and kept on it (a GTN is immutable; a build asks for its resolved
    form in several stages: the CSP# text, the model's functions, the goal), and validated once, on
    the form returned (the lowered form in between is not: :func:`~.model.derived`).
    """
    done = gtn.__dict__.get(_RESOLVED)
    if done is not None:
        return done
    g = lower(gtn, check=not gtn.goals)
    if g.goals:
        tasks = {}
        for n, t in g.tasks.items():
            tick("inlining the GTN's named goals", every=16)
            tasks[n] = replace(t, guard=substitute(t.guard, g.goals), effect=substitute_stmt(t.effect, g.goals))
        goals = {n: substitute(e, g.goals) for n, e in g.goals.items()}
        g = derived(g, tasks=tasks, goal=substitute(g.goal, g.goals), goals=goals)
    object.__setattr__(gtn, _RESOLVED, g)
    return g


#: the attribute a GTN keeps its resolved form in (not a field: equality, ``replace`` and ``repr`` leave it out)
_RESOLVED = "_resolved"


def _prefixed(steps: _Steps, tr: Trace, call, *args):
    """``call(*args)``, with ``tr`` (labels) put in front of the trace of a ModelError it raises, as events.

    Summaries are computed per (task, entry state), so a fault deep inside
    knows only the trace from its task's start; each level adds its prefix.
    """
    try:
        return call(*args)
    except ModelError as exc:
        raise exc.retraced((*steps.events(tr), *exc.trace)) from None


class _Steps:
    """A task's own transition on value tuples, over a resolved GTN."""

    def __init__(self, gtn: GTN) -> None:
        self.gtn = gtn
        self.layout = Layout(gtn.variables)
        self.env = Env(self.layout, gtn.consts, gtn.funcs)
        self._events: dict[str, str] | None = None  # label -> CSP# event, made on the first fault

    def events(self, labels: Trace) -> Trace:
        """``labels`` (tasks' :attr:`~.model.Task.label`) as the events of the GTN's CSP# model
        (:class:`~.to_csp.CspNames`: ``go.x`` is ``go_x``, ``u-v #1`` is ``u_v__1``), the plan report's ``trace``
        words; an error path (the names are those of the whole model, made once)."""
        if self._events is None:
            from .to_csp import emit

            names = emit(self.gtn).names
            self._events = {self.gtn.tasks[n].label: e for n, e in names.event.items()}
        return tuple(self._events[x] for x in labels)

    def fire(self, t: Task, v: Values, trace: Trace = ()) -> Values | None:
        """The state after ``t``'s transition from ``v``, or None where its guard fails; a fault's trace is the run
        ``trace`` (labels) and ``t``, as CSP# events (:meth:`events`)."""
        part = "guard"
        try:
            if not evaluate(t.guard, self.env, v):
                return None
            out = list(v)
            part = "effect"
            execute(t.effect, self.env, out)
        except ModelError as exc:  # named by the task: the span is within its guard's or effect's own text
            at = f" {exc.span.line}:{exc.span.column}" if exc.span else ""
            named = type(exc)(f"task {t.name}: {part}{at}: {exc.message}", None, self.events((*trace, t.label)))
            named.part_of = (t.name, part, exc.span, exc.message)  # for a loader that names the file's field
            raise named from None
        return tuple(out)

    def holds(self, cond, v: Values) -> bool:
        return bool(evaluate(cond, self.env, v))

    def value(self, name: str, v: Values) -> Value:
        return v[self.layout[name].offset]


def executions(gtn: GTN, max_len: int, complete: bool = True) -> frozenset[Trace]:
    """The event traces of the root's runs (``complete=False``: attempts) of length ≤ max_len."""
    g = resolve(gtn)
    steps = _Steps(g)

    @cache
    def runs(name: str, v: Values, budget: int) -> frozenset[tuple[Trace, Values]]:
        t = g.tasks[name]
        out = set()
        for tr, u in _before(t, v, budget):
            if len(tr) < budget:
                w = steps.fire(t, u, tr)
                if w is not None:
                    out.add(((*tr, t.label), w))
        return frozenset(out)

    @cache
    def attempts(name: str, v: Values, budget: int) -> frozenset[Trace]:
        t = g.tasks[name]
        out: set[Trace] = set()
        for tr, _ in _before(t, v, budget, out):
            out.add(tr)
        out |= {tr for tr, _ in runs(name, v, budget)}
        return frozenset(out)

    def _before(t: Task, v: Values, budget: int, partial: set | None = None):
        """The (trace, state) pairs where ``t``'s sub-task phase may end.

        Every attempt of a sub-task on the way is added to ``partial``.
        """
        if t.ordered:
            stage = {((), v)}
            for s in t.subtasks:
                nxt = set()
                for tr, u in stage:
                    if partial is not None:
                        partial.add(tr)
                        partial |= {tr + p for p in _prefixed(steps, tr, attempts, s, u, budget - len(tr))}
                    nxt |= {(tr + r, w) for r, w in _prefixed(steps, tr, runs, s, u, budget - len(tr))}
                stage = nxt
            return stage
        seen = {((), v)}
        queue = deque(seen)
        while queue:
            tr, u = queue.popleft()
            for s in t.subtasks:
                if partial is not None:
                    partial |= {tr + p for p in _prefixed(steps, tr, attempts, s, u, budget - len(tr))}
                for r, w in _prefixed(steps, tr, runs, s, u, budget - len(tr)):
                    item = (tr + r, w)
                    if item not in seen:
                        seen.add(item)
                        queue.append(item)
        return seen

    v0 = steps.layout.initial()
    if complete:
        return frozenset(tr for tr, _ in runs(g.root, v0, max_len))
    return attempts(g.root, v0, max_len)


@dataclass(frozen=True, slots=True)
class Optimum:
    """The best reachable goal state: its objective value, a trace reaching it, and the state."""

    value: int
    trace: Trace
    values: Values


def reachable(gtn: GTN, max_states: int | None = None) -> dict[Values, Trace]:
    """Every state reachable by an attempt of the root, each with a trace that reaches it.

    ``max_states`` bounds the number of (task, entry state) summaries computed;
    past it a ModelError says the state space is too large for this reference
    semantics (it is meant for small models and tests).

    >>> from gravitas_smt.gtn.build import make_gtn
    >>> g = make_gtn([Task("a", reward=2), Task("main", subtasks=("a",), ordered=True)], "main")
    >>> sorted(reachable(g).items())
    [((0,), ()), ((2,), ('a',))]
    """
    g = resolve(gtn)
    steps = _Steps(g)
    done: dict[tuple[str, Values], tuple[dict[Values, Trace], dict[Values, Trace]]] = {}

    def summary(name: str, v: Values) -> tuple[dict[Values, Trace], dict[Values, Trace]]:
        """(states after a run -> trace, states visited by attempts -> trace), from ``v``."""
        key = (name, v)
        if key in done:
            return done[key]
        if max_states is not None and len(done) >= max_states:
            raise ModelError(
                f"more than {max_states} task summaries: the GTN is too large to enumerate"
            )
        t = g.tasks[name]
        visited: dict[Values, Trace] = {v: ()}
        if t.ordered:
            stage = {v: ()}
            for s in t.subtasks:
                nxt: dict[Values, Trace] = {}
                for u, tr in stage.items():
                    fin, vis = _prefixed(steps, tr, summary, s, u)
                    for w, r in vis.items():
                        visited.setdefault(w, tr + r)
                    for w, r in fin.items():
                        nxt.setdefault(w, tr + r)
                stage = nxt
        else:
            stage = {v: ()}
            queue = deque([v])
            while queue:
                u = queue.popleft()
                tr = stage[u]
                for s in t.subtasks:
                    fin, vis = _prefixed(steps, tr, summary, s, u)
                    for w, r in vis.items():
                        visited.setdefault(w, tr + r)
                    for w, r in fin.items():
                        if w not in stage:
                            stage[w] = tr + r
                            queue.append(w)
        final: dict[Values, Trace] = {}
        for u, tr in stage.items():
            w = steps.fire(t, u, tr)
            if w is not None:
                final.setdefault(w, (*tr, t.label))
        for w, tr in final.items():
            visited.setdefault(w, tr)
        done[key] = (final, visited)
        return done[key]

    return summary(g.root, steps.layout.initial())[1]


def optimum(gtn: GTN, max_states: int | None = None) -> Optimum | None:
    """``reaches goal with max(objective)`` by the direct semantics; None when no goal is reachable.

    Among states of equal value the one with the shortest (then smallest) trace is reported.

    >>> from gravitas_smt.gtn.build import make_gtn
    >>> from gravitas_smt.lang.ast import Name
    >>> from gravitas_smt.lang.build import ge
    >>> main = Task("main", subtasks=("a", "b"), ordered=True)
    >>> tasks = [Task("a", reward=2), Task("b", reward=-1), main]
    >>> g = make_gtn(tasks, "main", goal=ge(Name("Lambda"), 1))
    >>> optimum(g)
    Optimum(value=2, trace=('a',), values=(2,))
    """
    g = resolve(gtn)
    steps = _Steps(g)
    cands = [
        (-int(steps.value(g.objective, v)), len(tr), tr, v)
        for v, tr in reachable(gtn, max_states).items()
        if steps.holds(g.goal, v)
    ]
    if not cands:
        return None
    val, _, tr, v = min(cands, key=lambda c: c[:3])
    return Optimum(-val, tr, v)
