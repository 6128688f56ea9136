"""What the Goals Manager reasons about: a system, a goal set, and how Λ is read; and its checkers.

A :class:`Problem` is made from a CSP# model and one of its processes
(:func:`model_problem`), from a survey mission at a level
(:func:`mission_problem`: one goal per area and one for the rendezvous, Λ the
model's ``Lambda``, the energy left read from ``energy``), or directly from a
system and a goal set. :func:`make_checker` builds the oracle for an engine:

* ``explicit``: exhaustive breadth-first search (negative answers proven),
  or bounded by a horizon;
* ``smt``: the Z3 unrolling to a horizon. Without a horizon one is taken
  from a completeness bound of :mod:`gravitas_smt.encode.bounds` (a ranking
  measure, else the recurrence diameter, deepened from the breadth-first
  depth of the system, a lower bound of it).

Both count steps of one system, :meth:`Problem.blocks`: the large-block system
(:mod:`gravitas_smt.ts.blocks`) for the names the goals, Λ and the condition
read, where the chains of bookkeeping steps of a GTN's template (``tau``,
``if``, ``;``, ``Skip``) are one step with the task execution they lead to. A
``horizon`` ``k`` is ``k`` such steps for both checkers, so their bounded
answers are the same question; every witness stops at the first state where
its goals hold (:func:`~.checker.first_hold`), inside a block if need be.
Without a horizon too the explicit checker searches the block system (the same
reachable kept states, so the same answers; 4,766 states instead of 29,295 on 6
pipeline segments): 2x faster at 10 segments, alike on the bundled models
(docs/decisions/2026-12-18-design-debts-8.md). A model explored as process terms
has no block system: its steps are its events.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import ChoiceError, OptionError, SemanticError
from ..explicit.store import Limits
from ..lang.ast import TRUE, Expr, Name
from ..lang.build import eq
from ..ts.system import System, TransitionSystem
from .checker import Checker
from .goal import Goal, GoalSet, goals_from_model

#: deepest recurrence-diameter check tried when looking for a completeness bound
MAX_DIAMETER = 40


@dataclass(frozen=True)
class Problem:
    """A system with the goals to reason about; ``objective`` is Λ when the model keeps it."""

    system: System
    goals: GoalSet
    objective: Expr | None = None
    condition: Expr = TRUE  # required of every selected final state (besides critical goals)
    resource: str | None = None  # a variable reported as "left" (a mission's energy)
    name: str = ""
    bound: tuple[int, str] | None = None  # a completeness bound known from the model's structure
    _blocks: list = field(default_factory=list, init=False, repr=False, compare=False)
    _checkers: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def checker(self, engine: str = "explicit", horizon: int | None = None) -> Checker:
        """The oracle of ``engine`` to ``horizon`` (:func:`make_checker`), built once per problem.

        The Goals Manager's calls on one problem (its conflicts, then its selection) share it. Only a
        finished build is kept: one a time limit stopped raised and left nothing here, and a kept checker
        holds no time limit (each query reads the run's open budget when it is asked), so a checker built
        under one limit serves a later call under another, or none, as if built for it.
        """
        key = (engine, horizon)
        hit = self._checkers.get(key)
        if hit is None:
            hit = self._checkers[key] = make_checker(self, engine, horizon)
        return hit

    def blocks(self) -> System:
        """The system both checkers count steps of (module docstring), derived once."""
        if not self._blocks:
            system = self.system
            if isinstance(system, TransitionSystem):
                from ..encode.blocks import derive

                props = [g.condition for g in self.goals] + [self.objective, self.condition]
                system = derive(system, props)
            self._blocks.append(system)
        return self._blocks[0]


def model_problem(
    model, tokens, process: str | None = None, rewards=None, critical=(), objective: str | None = None
) -> Problem:
    """The goals ``tokens`` over ``process`` of a CSP# model (default: the first assertion's process).

    Λ is the model's own: ``objective`` (an expression, as text) when given, else the expression
    of the model's ``#assert P() reaches G with max(E);`` over the same process, whose ``G`` then
    becomes the condition every selected final state must meet (the end of the mission, in a GTN's
    template). A model with neither values a goal set by the goals' rewards.
    """
    from ..csp import parse_expr
    from ..csp.ast import AssertKind, ProcCall
    from ..csp.compile import build_system
    from ..csp.semantics import resolve_conditions

    if process is None:
        if not model.assertions:
            raise OptionError("the model has no assertion to take the process from; name one with --process")
        proc = model.assertions[0].process
        text = model.assertions[0].text.split(" ")[0]
    else:
        if process.endswith("()"):
            process = process[:-2]
        if process not in model.processes:
            raise SemanticError(f"unknown process {process!r}")
        if model.processes[process].params:
            raise OptionError(f"process {process} takes parameters; goals need a closed process")
        proc, text = ProcCall(process), f"{process}()"
    goals = goals_from_model(model, tokens, rewards, critical)
    value, condition = None, TRUE
    if objective is not None:
        known = {v.name for v in model.variables} | set(model.consts) | set(model.conditions)
        value = resolve_conditions(parse_expr(objective, names=known, funcs=model.funcs), model.conditions)
    else:
        for a in model.assertions:
            if a.kind is AssertKind.REACHES and a.sense == "max" and a.process == proc:
                value = resolve_conditions(a.objective, model.conditions)
                condition = resolve_conditions(a.condition, model.conditions)
                break
    return Problem(build_system(model, proc, name=text), goals, objective=value, condition=condition, name=text)


def mission_problem(mission, level: int) -> Problem:
    """Area goals (named by the areas) and the rendezvous of a mission, with Λ and the energy left."""
    from ..gtn.pipeline import gtn_system
    from ..mission.build import mission_model

    gtn = mission_model(mission, level).gtn
    critical = set(gtn.critical)
    goals = [
        Goal(a.name, gtn.goals[f"surveyed_{i}"], a.reward, f"surveyed_{i}" in critical)
        for i, a in enumerate(mission.areas)
    ]
    goals.append(Goal("rendezvous", gtn.goals["rendezvoused"], mission.reward_rendezvous, "rendezvoused" in critical))
    if "reported_goal" in gtn.goals:
        goals.append(Goal("report", gtn.goals["reported_goal"], 0, "reported_goal" in critical))
    names = {g.name for g in goals}
    if len(names) != len(goals):
        raise SemanticError("an area is called 'rendezvous' or 'report'; rename it to reason about goals")
    return Problem(
        gtn_system(gtn),
        GoalSet(tuple(goals)),
        objective=Name(gtn.objective),
        condition=eq("busy", 0),
        resource="energy",
        name=gtn.name,
    )


def completeness(ts, horizon: int | None, start: int = 0) -> tuple[int, str] | None:
    """A proven completeness bound covering ``horizon`` (or the first found from ``start`` when None), or None.

    A ranking measure first; else the recurrence diameter: the smallest ``k >= start``
    (up to :data:`MAX_DIAMETER`) with no loop-free path of ``k + 1`` steps.
    """
    from ..encode.bounds import loop_free_bound, ranking_bound

    ranked = ranking_bound(ts)
    if ranked is not None and (horizon is None or ranked[0] <= horizon):
        return ranked
    # a horizon past MAX_DIAMETER is covered by any diameter found below it (its loop-free check would unroll it)
    for k in [horizon] if horizon is not None and horizon <= MAX_DIAMETER else range(start, MAX_DIAMETER + 1):
        if loop_free_bound(ts, k):
            return k, f"no loop-free path longer than {k} steps (recurrence diameter)"
    return None


def eccentricity(system: System, max_states: int = 100_000) -> int:
    """The depth of a breadth-first search of ``system`` (0 when it exceeds ``max_states``).

    Every reachable state is this close to the initial one, so the recurrence
    diameter is at least this: a cheap place to start looking for it.
    """
    from .. import budget
    from ..errors import SolverError
    from .explicit_checker import ExplicitChecker

    try:
        return max(ExplicitChecker(system, GoalSet(()), limits=Limits(max_states=max_states)).depth)
    except SolverError:
        return 0
    except budget.LimitReached as exc:  # the run's time limit: name this stage, not the goal checker's
        where = "finding the breadth-first depth the completeness bound's search starts from"
        raise budget.LimitReached(exc.reason.replace(exc.where or "", where), where) from None


def _explicit_checker(problem: Problem, horizon: int | None, limits) -> Checker:
    from .explicit_checker import ExplicitChecker

    system = problem.blocks()
    return ExplicitChecker(system, problem.goals, horizon=horizon, limits=limits)


def _smt_checker(problem: Problem, horizon: int | None, limits) -> Checker:
    from .smt_checker import SmtChecker

    if not isinstance(problem.system, TransitionSystem):
        raise OptionError("the smt engine needs a compiled transition system; this model is explored as terms")
    # a bound in steps of the model still holds in block steps: a block is at least one step
    ts = problem.blocks()
    bound = problem.bound if problem.bound and (horizon is None or problem.bound[0] <= horizon) else None
    bound = bound or completeness(ts, horizon, eccentricity(ts) if horizon is None else 0)
    if horizon is None:
        if bound is None:
            raise OptionError(
                f"no completeness bound found (ranking, or recurrence diameter up to {MAX_DIAMETER}); "
                "give a --horizon for a bounded answer"
            )
        horizon = bound[0]
    k, reason = bound if bound is not None else (None, None)
    if k is not None and horizon > k:  # every reachable state is within k steps: a longer unrolling answers the same
        horizon = k
    return SmtChecker(ts, problem.goals, horizon, bound=k, bound_reason=reason)


#: the goal checkers, one literal: engine name -> ``f(problem, horizon, limits) -> Checker``
CHECKERS: dict[str, Callable[[Problem, int | None, Limits | None], Checker]] = {
    "explicit": _explicit_checker,
    "smt": _smt_checker,
}
ENGINES = tuple(CHECKERS)


def make_checker(problem: Problem, engine: str = "explicit", horizon: int | None = None, limits=None) -> Checker:
    """The oracle of ``engine`` for ``problem`` (see the module docstring)."""
    try:
        factory = CHECKERS[engine]
    except KeyError:
        raise ChoiceError("engine", engine, ENGINES) from None
    return factory(problem, horizon, limits)


__all__ = [
    "CHECKERS", "ENGINES", "Problem", "completeness", "eccentricity", "make_checker", "mission_problem",
    "model_problem",
]
