"""Builders: tasks from CSP# strings, and a GTN with its resource and Λ variables declared.

:func:`make_task` accepts guards, effects and amounts as CSP# text (parsed by
the project's own front-end, :func:`gravitas_smt.csp.parse_expr` and
:func:`gravitas_smt.csp.parse_block`) or as expressions. :func:`make_gtn`
declares what the GTN needs besides the caller's variables: one variable per
resource (starting at its launch amount) and the objective
``Lambda`` (starting at 0), and puts every critical goal into the goal.

>>> from gravitas_smt.lang.build import ge
>>> g = make_gtn([Task("a", reward=3), Task("main", subtasks=("a",))], "main",
...              goals={"rich": ge("Lambda", 3)}, critical=("rich",))
>>> [d.name for d in g.variables], g.goal
(['Lambda'], Name(name='rich'))
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from ..errors import InputError, ParseError, SemanticError
from ..lang.ast import EMPTY_BLOCK, TRUE, Block, Expr, Name, Value
from ..lang.build import conj
from ..lang.decl import VarDecl
from .model import GTN, Resource, Task, conjuncts


def expr(x: Expr | str | int | bool) -> Expr:
    """An expression from an expression, CSP# text, or a Python int/bool."""
    if isinstance(x, Expr):
        return x
    if isinstance(x, bool | int):
        from ..lang.ast import Const

        return Const(x)
    if isinstance(x, str):
        from ..csp import parse_expr

        return parse_expr(x)
    raise SemanticError(f"not an expression: {x!r}")


def block(x: Block | str) -> Block:
    """A statement block from a Block or CSP# statements (``"x = 1; y += x;"``)."""
    if isinstance(x, Block):
        return x
    if isinstance(x, str):
        if not x.strip():
            return EMPTY_BLOCK
        from ..csp import parse_block

        return parse_block(x)
    raise SemanticError(f"not a statement block: {x!r}")


def make_task(
    name: str,
    guard: Expr | str = TRUE,
    effect: Block | str = EMPTY_BLOCK,
    subtasks: Iterable[str] = (),
    *,
    ordered: bool = False,
    event: str | None = None,
    consumes: Mapping[str, Expr | str | int] | Iterable[tuple[str, Expr | str | int]] = (),
    produces: Mapping[str, Expr | str | int] | Iterable[tuple[str, Expr | str | int]] = (),
    reward: int | Expr | str = 0,
) -> Task:
    """A :class:`Task` whose guard, effect, amounts and reward may be given as CSP# text."""

    def text(what: str, parse, x):
        """``parse(x)``; CSP# text that does not parse names the task and the field (its span is the text's)."""
        try:
            return parse(x)
        except InputError as exc:
            at = f" {exc.span.line}:{exc.span.column}" if exc.span else ""
            kind = ParseError if isinstance(exc, ParseError) else SemanticError
            raise kind(f"task {name}: {what}{at}: {exc.message}", None, exc.context) from None

    def pairs(kind: str, x):
        items = x.items() if isinstance(x, Mapping) else x
        return tuple((r, text(f"{kind} {r}", expr, a)) for r, a in items)

    rew = reward if isinstance(reward, int) and not isinstance(reward, bool) else text("reward", expr, reward)
    return Task(
        name,
        text("guard", expr, guard),
        text("effect", block, effect),
        tuple(subtasks),
        ordered,
        event,
        pairs("consumes", consumes),
        pairs("produces", produces),
        rew,
    )


def make_gtn(
    tasks: Iterable[Task] | Mapping[str, Task],
    root: str,
    variables: Iterable[VarDecl] = (),
    *,
    consts: Mapping[str, Value | tuple] | None = None,
    funcs: Mapping[str, Callable] | None = None,
    resources: Iterable[Resource] = (),
    goal: Expr | str = TRUE,
    critical: Iterable[str] = (),
    goals: Mapping[str, Expr | str] | None = None,
    objective: str = "Lambda",
    objective_init: int = 0,
    name: str = "",
) -> GTN:
    """A :class:`GTN`, declaring the resource variables, the objective and the critical goals.

    A resource already declared in ``variables`` is kept as declared (its
    initial value must equal the launch amount); otherwise it is declared as
    ``var r = initial`` without a range (CSP# ranges are closed intervals, and
    the consumption guard ``r >= amount`` already keeps ``r`` from going below
    zero for non-negative amounts). The objective ``Lambda`` is declared unbounded when ``variables`` do not
    declare it; any other objective must be declared there. Each critical
    goal ``c`` is conjoined to ``goal`` as ``Name(c)`` unless already a conjunct.
    """
    decls = list(variables)
    names = {d.name for d in decls}
    resources = tuple(resources)
    for r in resources:
        if r.name not in names:
            decls.append(VarDecl(r.name, (r.initial,)))
            names.add(r.name)
    if objective not in names:
        if objective != "Lambda":  # a misspelt name would be a new variable only the rewards and costs change
            raise SemanticError(
                f"the objective {objective!r} is not among the variables ({', '.join(sorted(names)) or 'none'}): "
                "Lambda, the default, is declared for you; any other objective must be declared in variables"
            )
        decls.append(VarDecl(objective, (objective_init,)))
    goals_e = {k: expr(v) for k, v in (goals or {}).items()}
    g = expr(goal)
    for c in critical:
        parts = set(conjuncts(g))
        if c in goals_e and Name(c) not in parts and not set(conjuncts(goals_e[c])) <= parts:
            g = conj(g, Name(c))
    if isinstance(tasks, Mapping):
        task_map = dict(tasks)
    else:
        task_map = {}
        for t in tasks:
            if t.name in task_map:
                raise SemanticError(f"two tasks are named {t.name!r}", t.span)
            task_map[t.name] = t
    return GTN(
        task_map,
        root,
        tuple(decls),
        dict(consts or {}),
        dict(funcs or {}),
        resources,
        g,
        tuple(critical),
        goals_e,
        objective,
        name,
    )
