"""Goal Task Networks: the frozen types Task, Resource and GTN, validated on construction.

A GTN task is the paper's ``e = ⟨E_e, g_e, τ_e⟩``: a set of sub-tasks, a guard
and a state transition over integer variables. A *valid execution* of ``e`` is
any sequence of valid executions of its sub-tasks (each zero or more times, in
any order, each started only where it can run) followed by ``e``'s own guarded
transition; a primitive task (no sub-tasks) is its transition alone. An
``ordered`` task runs each sub-task exactly once, in the order given, then its
own transition (the paper's ``main() = initialise(); mission(); rendezvous();``).

Guards and transitions are symbolic (:mod:`gravitas_smt.lang.ast`), never Python
lambdas, so that every engine can read them. Resources and the currency Λ are
declared on the GTN and lowered into guards and effects by
:mod:`gravitas_smt.gtn.resources`.

The hierarchy must be acyclic: a task that is (transitively) its own sub-task
would be unbounded non-tail recursion, which has no finite transition system.

>>> from gravitas_smt.lang.decl import VarDecl
>>> tasks = {"a": Task("a"), "main": Task("main", subtasks=("a",))}
>>> g = GTN(tasks, "main", (VarDecl("Lambda", (0,)),))
>>> g.task("main").primitive, g.task("a").label
(False, 'a')
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields

import networkx as nx

from ..budget import tick
from ..errors import SemanticError, Span
from ..lang.ast import EMPTY_BLOCK, TRUE, Block, Const, Expr, Name, Value
from ..lang.build import conjuncts
from ..lang.decl import VarDecl
from ..lang.subst import written_names
from .currency import Conversion
from .scope import Scope, names_read

_CALL_FORM = re.compile(r"^([A-Za-z_]\w*)\((\s*\d+\s*(?:,\s*\d+\s*)*)?\)$")
_LABEL = re.compile(r"^\S+$")


def default_label(name: str) -> str:
    """The event label a task's own transition gets when it names none.

    ``goto(3)`` gives ``goto.3`` and ``survey(1, 2)`` gives ``survey.1.2`` (PAT's
    indexed events); any other name is used as it is.

    >>> default_label("goto(3)"), default_label("survey(1, 2)"), default_label("mission")
    ('goto.3', 'survey.1.2', 'mission')
    """
    m = _CALL_FORM.match(name)
    if m:
        args = [a.strip() for a in (m.group(2) or "").split(",") if a.strip()]
        return ".".join([m.group(1), *args])
    return name


def _amount(x: Expr | int) -> Expr:
    if isinstance(x, Expr):
        return x
    if isinstance(x, int) and not isinstance(x, bool):
        return Const(x)
    raise SemanticError(f"a resource amount must be an expression or an int, got {x!r}")


@dataclass(frozen=True, slots=True)
class Task:
    """e = <E_e, g_e, τ_e>: sub-tasks, a guard and a transition over integer variables.

    ``consumes`` entries ``(r, amount)`` add ``r >= amount`` to the guard and
    ``Lambda -= λ_r(amount); r -= amount`` to the transition; ``produces``
    entries add ``r += amount``; ``reward`` adds ``Lambda += reward`` (an int,
    or an expression). Amounts are evaluated in the state before the transition.
    """

    name: str
    guard: Expr = TRUE
    effect: Block = EMPTY_BLOCK
    subtasks: tuple[str, ...] = ()
    ordered: bool = False
    event: str | None = None
    consumes: tuple[tuple[str, Expr], ...] = ()
    produces: tuple[tuple[str, Expr], ...] = ()
    reward: int | Expr = 0
    span: Span | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise SemanticError(f"a task needs a non-empty name, got {self.name!r}", self.span)
        if not isinstance(self.guard, Expr):
            raise SemanticError(f"task {self.name}: guard must be an expression", self.span)
        if not isinstance(self.effect, Block):
            raise SemanticError(f"task {self.name}: effect must be a Block", self.span)
        if isinstance(self.subtasks, str):
            raise SemanticError(
                f"task {self.name}: subtasks must be a tuple of names, not a string", self.span
            )
        object.__setattr__(self, "subtasks", tuple(self.subtasks))
        if self.event is not None and (
            not isinstance(self.event, str) or not _LABEL.match(self.event)
        ):
            raise SemanticError(f"task {self.name}: bad event label {self.event!r}", self.span)
        for kind in ("consumes", "produces"):
            pairs = tuple((str(r), _amount(a)) for r, a in getattr(self, kind))
            object.__setattr__(self, kind, pairs)
        if isinstance(self.reward, bool) or not isinstance(self.reward, int | Expr):
            raise SemanticError(
                f"task {self.name}: reward must be an int or an expression", self.span
            )

    @property
    def primitive(self) -> bool:
        """True when the task has no sub-tasks."""
        return not self.subtasks

    @property
    def label(self) -> str:
        """The event label of the task's own transition (``event`` or :func:`default_label`)."""
        return self.event if self.event is not None else default_label(self.name)


@dataclass(frozen=True, slots=True)
class Resource:
    """A consumable resource: a declared integer variable, its launch amount and its λ_r."""

    name: str
    initial: int
    conversion: Conversion = field(default_factory=lambda: Conversion("power", (1.0, 1.0)))

    def __post_init__(self) -> None:
        if isinstance(self.initial, bool) or not isinstance(self.initial, int):
            raise SemanticError(
                f"resource {self.name}: initial amount must be an int, got {self.initial!r}"
            )
        if not isinstance(self.conversion, Conversion):
            raise SemanticError(f"resource {self.name}: conversion must be a Conversion")


@dataclass(frozen=True)
class GTN:
    """A Goal Task Network with its state variables, constants, resources and goal.

    ``variables`` declares every state variable (resources and the objective
    included: :func:`gravitas_smt.gtn.build.make_gtn` adds them). ``consts``
    holds scalar constants and constant tables (nested tuples); ``funcs`` user
    functions callable from expressions. ``goal`` is the goal condition, which
    contains every critical goal (``critical`` names entries of ``goals``).
    The planning query is ``reaches goal with max(objective)``.
    """

    tasks: Mapping[str, Task]
    root: str
    variables: tuple[VarDecl, ...]
    consts: Mapping[str, Value | tuple] = field(default_factory=dict)
    funcs: Mapping[str, Callable] = field(default_factory=dict)
    resources: tuple[Resource, ...] = ()
    goal: Expr = TRUE
    critical: tuple[str, ...] = ()
    goals: Mapping[str, Expr] = field(default_factory=dict)
    objective: str = "Lambda"
    name: str = ""

    def __post_init__(self) -> None:
        tasks = self.tasks
        if not isinstance(tasks, Mapping):
            tasks = {}
            for i, t in enumerate(self.tasks):
                if not isinstance(t, Task):
                    raise SemanticError(f"tasks[{i}] is {type(t).__name__} {t!r}, not a Task")
                if t.name in tasks:
                    raise SemanticError(f"two tasks are named {t.name!r}", t.span)
                tasks[t.name] = t
        object.__setattr__(self, "tasks", dict(tasks))
        for key in ("variables", "resources", "critical"):
            object.__setattr__(self, key, tuple(getattr(self, key)))
        for key in ("consts", "funcs", "goals"):
            object.__setattr__(self, key, dict(getattr(self, key)))
        self.check()

    def check(self) -> None:
        """Raise :class:`SemanticError` unless the GTN is well formed (run on construction)."""
        self._check_tasks()
        self._check_declarations()
        self._check_scope()

    # ------------------------------------------------------------ queries
    def task(self, name: str) -> Task:
        """The task called ``name`` (SemanticError if there is none)."""
        try:
            return self.tasks[name]
        except KeyError:
            raise SemanticError(f"no task named {name!r}") from None

    def resource(self, name: str) -> Resource:
        for r in self.resources:
            if r.name == name:
                return r
        raise SemanticError(f"no resource named {name!r}")

    def decl(self, name: str) -> VarDecl:
        for d in self.variables:
            if d.name == name:
                return d
        raise SemanticError(f"no variable named {name!r}")

    def hierarchy(self) -> nx.DiGraph:
        """The task hierarchy as a directed graph (parent -> sub-task)."""
        g = nx.DiGraph()
        g.add_nodes_from(self.tasks)
        g.add_edges_from((t.name, s) for t in self.tasks.values() for s in t.subtasks)
        return g

    def reachable_tasks(self) -> tuple[str, ...]:
        """The tasks below the root (root first, then in a topological order)."""
        g = self.hierarchy()
        below = nx.descendants(g, self.root) | {self.root}
        return tuple(n for n in nx.topological_sort(g) if n in below)

    # ---------------------------------------------------------- validation
    def _check_tasks(self) -> None:
        for key, t in self.tasks.items():
            tick("checking the GTN's tasks", every=64)
            if not isinstance(t, Task):
                raise SemanticError(f"tasks[{key!r}] is not a Task")
            if key != t.name:
                raise SemanticError(f"tasks[{key!r}] holds a task named {t.name!r}", t.span)
            for s in t.subtasks:
                if s not in self.tasks:
                    raise SemanticError(f"task {t.name}: unknown sub-task {s!r}", t.span)
        if self.root not in self.tasks:
            raise SemanticError(f"the root task {self.root!r} is not a task of the GTN")
        h = self.hierarchy()
        try:  # the cycle's path only where there is one (a topological sort is the cheaper test)
            cycle = None if nx.is_directed_acyclic_graph(h) else nx.find_cycle(h)
        except nx.NetworkXNoCycle:
            cycle = None
        if cycle:
            path = " -> ".join([cycle[0][0], *(v for _, v in cycle)])
            raise SemanticError(
                f"the task hierarchy is cyclic ({path}): a GTN's tasks must form a DAG"
            )
        labels: dict[str, str] = {}
        for t in self.tasks.values():
            if t.label in labels:
                raise SemanticError(
                    f"tasks {labels[t.label]!r} and {t.name!r} share the event label {t.label!r}",
                    t.span,
                )
            labels[t.label] = t.name

    def _check_declarations(self) -> None:
        seen: dict[str, str] = {}
        kinds = (
            ("variable", [d.name for d in self.variables]),
            ("constant", list(self.consts)),
            ("goal", list(self.goals)),
            ("function", list(self.funcs)),
        )
        from .to_csp import _IDENT, KEYWORDS  # the names are written into the CSP# model as they are

        for kind, names in kinds:
            for n in names:
                if not _IDENT.match(n) or n in KEYWORDS:
                    why = "a CSP# keyword" if n in KEYWORDS else "not a CSP# identifier (ASCII letters, digits, _)"
                    raise SemanticError(f"{kind} {n!r}: {why}")
                if n in seen:
                    also = "" if seen[n] == kind else f" (as a {seen[n]} and as a {kind})"
                    raise SemanticError(f"{kind if not also else 'the name'} {n!r} is declared twice{also}")
                seen[n] = kind
        decls = {d.name: d for d in self.variables}
        obj = decls.get(self.objective)
        if obj is None or obj.shape or obj.is_bool:
            raise SemanticError(
                f"the objective {self.objective!r} must be a declared integer scalar variable"
            )
        launch: dict[str, int] = {}
        for r in self.resources:  # a second declaration first: its launch amount is not the variable's fault
            if r.name in launch:
                amounts = f"launch amounts {launch[r.name]} and {r.initial}" if launch[r.name] != r.initial \
                    else f"both launching with {r.initial}"
                raise SemanticError(f"resource {r.name!r} is declared twice ({amounts}): one resource, one entry")
            launch[r.name] = r.initial
        for r in self.resources:
            d = decls.get(r.name)
            if r.name == self.objective:
                raise SemanticError(f"the objective {self.objective!r} cannot be a resource")
            if d is None or d.shape or d.is_bool:
                raise SemanticError(
                    f"resource {r.name!r} must be a declared integer scalar variable"
                )
            if d.init != (r.initial,):
                raise SemanticError(
                    f"resource {r.name!r}: its variable starts at {d.init[0]}, but its launch amount is "
                    f"{r.initial} (they must be equal; make_gtn and gravitas-gtn/1 files declare a resource's "
                    "variable for you, starting at its launch amount)"
                )
        rnames = set(launch)
        self._check_objective_changes()
        for t in self.tasks.values():
            for r, _ in (*t.consumes, *t.produces):
                if r not in rnames:
                    raise SemanticError(
                        f"task {t.name}: {r!r} is not a resource of the GTN", t.span
                    )
        for c in self.critical:
            if c not in self.goals:
                raise SemanticError(f"critical goal {c!r} is not a named goal")
            parts = set(conjuncts(self.goal))
            if Name(c) not in parts and not set(conjuncts(self.goals[c])) <= parts:
                raise SemanticError(f"critical goal {c!r} is not a conjunct of the goal")

    def _check_objective_changes(self) -> None:
        """A named objective that no task can change is a misspelt one: every plan would have the same Λ.

        Only a rename is checked (``Lambda``, the default, may well stay constant in a GTN that asks for any
        plan reaching the goal): ``objective="scor"`` beside a variable ``score`` that the effects raise would
        otherwise be planned as a constant 0 (make_gtn declares an objective it does not find)."""
        if self.objective == "Lambda":
            return
        for t in self.tasks.values():
            if t.consumes or (t.reward != 0 and t.reward != Const(0)) or self.objective in written_names(t.effect):
                return
        others = ", ".join(d.name for d in self.variables if d.name != self.objective) or "none"
        raise SemanticError(
            f"the objective {self.objective!r} is never changed: no task has a reward or consumes a resource, "
            f"and no effect writes it, so every plan would have the same value (misspelt? the other "
            f"variables: {others})"
        )

    def _check_scope(self) -> None:
        scope = Scope(
            {d.name for d in self.variables}, set(self.consts), set(self.goals), set(self.funcs)
        )
        for t in self.tasks.values():
            tick("checking the GTN's expressions", every=16)
            _in_part(t.name, "guard", scope.check_expr, t.guard, f"guard of task {t.name}")
            _in_part(t.name, "effect", scope.check_stmt, t.effect, f"effect of task {t.name}")
            for kind, amounts in (("consumes", t.consumes), ("produces", t.produces)):
                for r, a in amounts:
                    _in_part(t.name, f"{kind}.{r}", scope.check_expr, a, f"amount of {r} in task {t.name}")
            if isinstance(t.reward, Expr):
                _in_part(t.name, "reward", scope.check_expr, t.reward, f"reward of task {t.name}")
        _in_part(None, "goal", scope.check_expr, self.goal, "the goal")
        for n, g in self.goals.items():
            _in_part(None, f"goals.{n}", scope.check_expr, g, f"goal {n}")
        _check_goal_cycles(self.goals)


class PartError(SemanticError):
    """An error in one part of a GTN's text: ``task`` (None for a goal) and ``part`` (``guard``, ``effect``,
    ``reward``, ``consumes.energy``, ``goal``, ``goals.NAME``) say where, ``problem`` and ``at`` (the span within
    that part's own text) what; a loader that knows the file's fields names them (:mod:`.load`)."""

    def __init__(self, task: str | None, part: str, where: str, exc: SemanticError) -> None:
        self.task, self.part, self.at = task, part, exc.span
        self.problem = exc.message.removeprefix(f"{where}: ")  # the field says where
        super().__init__(exc.message, exc.span, exc.context)


def _in_part(task: str | None, part: str, check: Callable, what, where: str) -> None:
    """``check(what, where)``, a :class:`SemanticError` it raises as a :class:`PartError` of ``task``'s ``part``."""
    try:
        check(what, where)
    except SemanticError as exc:
        raise PartError(task, part, where, exc) from None


def derived(gtn: GTN, *, check: bool = True, **changes) -> GTN:
    """``dataclasses.replace(gtn, **changes)``, validated only when ``check`` is true.

    The stages that rewrite a GTN (:func:`~.resources.lower`, :func:`~.semantics.resolve`) build
    intermediate forms from an already validated GTN; they skip the checks (the hierarchy's cycle
    search, every expression's scope) on those and run them once on the form they return.
    """
    new = object.__new__(GTN)
    for f in fields(GTN):
        value = changes.pop(f.name) if f.name in changes else getattr(gtn, f.name)
        object.__setattr__(new, f.name, dict(value) if isinstance(value, Mapping) else value)
    if changes:
        raise TypeError(f"GTN has no fields {sorted(changes)}")
    if check:
        new.check()
    return new


def _check_goal_cycles(goals: Mapping[str, Expr]) -> None:
    g = nx.DiGraph()
    g.add_nodes_from(goals)
    g.add_edges_from((n, m) for n, e in goals.items() for m in names_read(e) if m in goals)
    if nx.is_directed_acyclic_graph(g):
        return
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        return
    raise SemanticError(f"named goals refer to each other in a cycle: {[u for u, _ in cycle]}")
