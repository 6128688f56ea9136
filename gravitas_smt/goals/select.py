"""Goal selection: the achievable subset that maximises Λ subject to the critical goals, with its plan.

This is ``reaches (critical goals) with max(Λ)``: one optimisation over the
reachable states (explicit or SMT checker), where Λ is

* the model's own objective when it has one (a mission's ``Lambda``, in
  which the goals' rewards are already paid by the model), or otherwise
* the sum of the rewards of the goals that hold in the final state.

Ties between equally rewarded states are broken towards more goals
achieved, so a model without rewards gets a largest achievable subset.
The chosen subset is the set of goals that hold in the optimal state; the
plan is the trace that reaches it (replayed by the checker). ``optimal``
only when the checker's search is complete; a bounded one reports
``feasible`` with "optimal within k steps". Without a state where the
critical goals hold the answer is ``infeasible`` when that is proven, and
``unknown`` (with the bound) when it only holds within k steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import reduce

from ..errors import OptionError
from ..lang.ast import TRUE, Cond, Const, Expr
from ..lang.build import add, conj, mul
from ..lang.interp import evaluate
from ..result import Status
from .checker import Checker, Optimum


@dataclass(frozen=True, slots=True)
class Selection:
    """The chosen goals, what Λ they give and the plan that achieves them."""

    status: Status
    chosen: tuple[str, ...] = ()
    dropped: tuple[str, ...] = ()
    value: int | None = None  # Λ of the optimal state
    plan: tuple[str, ...] | None = None
    reason: str | None = None
    values: dict = field(default_factory=dict)  # the final state's variables, by name

    def __post_init__(self) -> None:
        found = self.status in Status.POSITIVE
        if found != (self.plan is not None and self.value is not None):
            raise ValueError(f"a {self.status.value} selection {'needs' if found else 'has no'} plan and value")

    def as_dict(self) -> dict:
        return {
            "status": self.status.value,
            "chosen": list(self.chosen),
            "dropped": list(self.dropped),
            "lambda": self.value,
            "plan": list(self.plan) if self.plan is not None else None,
            "reason": self.reason,
            "final_state": self.values,
        }


def selection_objective(checker: Checker, objective: Expr | None = None) -> Expr:
    """Λ (``objective``, or the rewards of the goals that hold) weighted above the number of goals held."""
    count = _sum([Cond(g.condition, Const(1), Const(0)) for g in checker.goals])
    return add(mul(objective if objective is not None else rewards(checker), len(checker.goals) + 1), count)


def rewards(checker: Checker) -> Expr:
    """The sum of the rewards of the goals that hold (rewards must not be negative)."""
    if any(g.reward < 0 for g in checker.goals):
        raise OptionError("goal rewards must not be negative")
    return _sum([Cond(g.condition, Const(g.reward), Const(0)) for g in checker.goals if g.reward])


def _sum(terms: list[Expr]) -> Expr:
    return reduce(add, terms) if terms else Const(0)


def select(checker: Checker, objective: Expr | None = None, condition: Expr = TRUE) -> Selection:
    """The subset maximising Λ that includes every critical goal, and the plan to it.

    ``condition`` is required of the final state besides the critical goals
    (a mission's "not in the middle of a move").

    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> from gravitas_smt.lang.build import eq, ge
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.goals.goal import Goal, GoalSet
    >>> from gravitas_smt.goals.explicit_checker import ExplicitChecker
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=3)])
    >>> up = Edge(0, 0, "up", guard=ge(2, "x"), update=Block((Assign(Name("x"), "+=", Const(1)),)))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (up,))
    >>> goals = GoalSet((Goal("one", eq("x", 1), reward=5), Goal("three", eq("x", 3), reward=7)))
    >>> s = select(ExplicitChecker(ts, goals))
    >>> s.status.value, s.chosen, s.value, s.plan
    ('optimal', ('three',), 7, ('up', 'up', 'up'))
    """
    weighted = selection_objective(checker, objective)
    base = objective if objective is not None else rewards(checker)
    required = conj(checker.goals.condition(checker.goals.critical), condition)
    checker.calls += 1
    best = checker.optimise(required, weighted)
    bounded = None if checker.complete else f"within {checker.horizon} steps"
    if best is None:  # infeasible only when proven; a bounded "none" decides nothing
        if bounded:
            return Selection(Status.UNKNOWN, reason=f"no state satisfies the critical goals {bounded}")
        return Selection(Status.INFEASIBLE, reason="no state satisfies the critical goals")
    status = Status.OPTIMAL if bounded is None else Status.FEASIBLE
    return selection_of(checker, best, base, status, None if bounded is None else f"optimal {bounded}")


def selection_of(checker: Checker, best: Optimum, base: Expr, status: Status, reason: str | None) -> Selection:
    """The selection of the state ``best`` reaches: the goals that hold there, Λ (``base``) and the plan."""
    env = checker.system.env  # type: ignore[attr-defined]  (the engine checkers have one)
    chosen = tuple(g.name for g in checker.goals if evaluate(g.condition, env, best.values))
    dropped = tuple(n for n in checker.goals.names if n not in chosen)
    value = int(evaluate(base, env, best.values))
    return Selection(
        status, chosen, dropped, value, best.witness, reason, env.layout.describe(best.values)
    )


def stopped_selection(checker: Checker, objective: Expr | None, best: Optimum, reason: str) -> Selection:
    """A selection the run's time limit stopped with a replayed plan: ``feasible``, never ``optimal``."""
    base = objective if objective is not None else rewards(checker)
    return selection_of(checker, best, base, Status.FEASIBLE, reason)


__all__ = ["Selection", "rewards", "select", "selection_objective", "selection_of", "stopped_selection"]
