"""Goals: named conditions over a model's state, with a reward in Λ and a critical flag.

A :class:`Goal` is what the Goals Manager reasons about: its ``condition`` is
an expression of :mod:`gravitas_smt.lang` over the model's variables (a
CSP# ``#define``, an inline condition such as ``hvContact == 0``, or a GTN /
mission goal). A :class:`GoalSet` is an ordered collection of goals with
unique names; every algorithm of this package works on *names* of goals of
one set, so a core or a selection prints the way the user wrote it.

Goal sets are made from a CSP# model (:func:`goals_from_model`: each token
is a ``#define`` name or an inline expression) or from a mission
(:func:`goals_from_mission` in :mod:`gravitas_smt.goals.mission_goals`).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

from ..errors import InputError, SemanticError
from ..lang.ast import Expr, Name
from ..lang.build import conj
from ..lang.show import show  # noqa: F401  (used by the doctests)


@dataclass(frozen=True, slots=True)
class Goal:
    """A named goal condition with its reward in the common currency Λ.

    ``critical`` goals are always required: goal selection never drops them.

    >>> from gravitas_smt.lang.build import eq
    >>> g = Goal("safe", eq("hvContact", 0), reward=5)
    >>> g.name, g.condition, g.reward, g.critical
    ('safe', Binary(op=<Op.EQ: '=='>, left=Name(name='hvContact'), right=Const(value=0)), 5, False)
    """

    name: str
    condition: Expr
    reward: int = 0
    critical: bool = False


@dataclass(frozen=True)
class GoalSet:
    """Goals with unique names, in the order the user gave them.

    >>> from gravitas_smt.lang.build import eq
    >>> gs = GoalSet((Goal("a", eq("x", 1)), Goal("b", eq("y", 2), critical=True)))
    >>> gs.names, gs.critical
    (('a', 'b'), frozenset({'b'}))
    >>> show(gs.condition(["b", "a"]))
    '((x == 1) && (y == 2))'
    """

    goals: tuple[Goal, ...]

    def __post_init__(self) -> None:
        seen: set[str] = set()
        for g in self.goals:
            if g.name in seen:
                raise SemanticError(f"goal {g.name!r} given twice")
            seen.add(g.name)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.goals)

    @property
    def critical(self) -> frozenset[str]:
        return frozenset(g.name for g in self.goals if g.critical)

    def __len__(self) -> int:
        return len(self.goals)

    def __iter__(self) -> Iterator[Goal]:
        return iter(self.goals)

    def __getitem__(self, name: str) -> Goal:
        for g in self.goals:
            if g.name == name:
                return g
        raise SemanticError(f"unknown goal {name!r}")

    def ordered(self, names: Iterable[str]) -> tuple[str, ...]:
        """``names`` in the set's order (unknown names are an error)."""
        wanted = frozenset(names)
        unknown = wanted - frozenset(self.names)
        if unknown:
            raise SemanticError(f"unknown goal {sorted(unknown)[0]!r}")
        return tuple(n for n in self.names if n in wanted)

    def condition(self, names: Iterable[str]) -> Expr:
        """The conjunction of the named goals' conditions, in the set's order."""
        return conj(*(self[n].condition for n in self.ordered(names)))

    def reward(self, names: Iterable[str]) -> int:
        return sum(self[n].reward for n in self.ordered(names))


def split_goals(text: str) -> list[str]:
    """Split a ``--goals`` list at the commas that are not inside brackets.

    >>> split_goals("a, hvContact == 0,call(f, 1, 2) > 0")
    ['a', 'hvContact == 0', 'call(f, 1, 2) > 0']
    """
    parts: list[str] = []
    depth, start = 0, 0
    for i, ch in enumerate(text):
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    out = [p.strip() for p in parts]
    if any(not p for p in out):
        raise SemanticError(f"empty goal in the list {text!r}")
    return out


def goals_from_model(
    model,
    tokens: Iterable[str],
    rewards: Mapping[str, int] | None = None,
    critical: Iterable[str] = (),
) -> GoalSet:
    """A goal set over a CSP# model: each token a ``#define`` name or an inline condition.

    A ``#define`` goal keeps its name; an inline condition (``hvContact == 0``)
    is named by its text as written. Inline conditions are parsed with the
    CSP# front-end and may use the model's variables, constants and named
    conditions (replaced by their definitions) only.
    ``rewards`` and ``critical`` refer to goals by those names; a critical goal
    that is not among ``tokens`` is added after them, since a critical goal is a goal.
    """
    from ..csp import parse_expr
    from ..csp.semantics import resolve_conditions

    known = {v.name for v in model.variables} | set(model.consts) | set(model.conditions)
    rewards = dict(rewards or {})
    critical_order = list(dict.fromkeys(c.strip() for c in critical))
    critical = frozenset(critical_order)
    tokens = [t.strip() for t in tokens]
    tokens += [c for c in critical_order if c not in tokens]
    goals = []
    for token in tokens:
        try:
            expr = Name(token) if token in model.conditions else parse_expr(token, names=known, funcs=model.funcs)
        except InputError as exc:  # name the goal: the span is within the goal's own text
            at = f"{exc.span.line}:{exc.span.column}: " if exc.span else ""
            kind = "critical goal" if token in critical else "goal"
            raise SemanticError(f"{kind} {token!r}: {at}{exc.message} (a goal is a #define condition of the model "
                                "or a condition over its variables)", None, exc.context) from None
        cond = resolve_conditions(expr, model.conditions)
        goals.append(Goal(token, cond, int(rewards.pop(token, 0)), token in critical))
    for extra in rewards:  # what no goal took
        raise SemanticError(f"a reward for {extra!r}, which is not among the goals")
    return GoalSet(tuple(goals))


__all__ = ["Goal", "GoalSet", "goals_from_model", "split_goals"]
