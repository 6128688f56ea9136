"""The ``gravitas`` engine of the unified-planning framework (a ``OneshotPlannerMixin``).

``supported_kind`` lists exactly what :mod:`.compile` translates and
:mod:`.solve` answers: action-based problems with Boolean and integer
fluents (bounded or not), negative, disjunctive, equality and quantified
conditions, conditional, increase and decrease effects, Boolean and bounded
integer action parameters, and one quality metric among plan length,
integer action costs (static), a final value to minimise or maximise, and
integer oversubscription gains. Real fluents are not in it: a PDDL problem
whose numbers are all integers is retyped first (:mod:`.integers`).

Parameters (``OneshotPlanner(name="gravitas", params={...})``): ``engine``
(``explicit``, the default, or ``smt``), ``max_states`` (explicit),
``max_horizon`` (smt). ``SOLVED_OPTIMALLY`` is returned only when the
optimum is proven (an exhaustive search, or a complete horizon); otherwise a
plan is ``SOLVED_SATISFICING`` and the log says why. Every plan has been
replayed on the project's transition system before it is mapped back to
the problem's actions with their parameters.

This project's addition: :meth:`GravitasEngine.goal_conflicts` gives the
minimal conflicting sets of an oversubscription problem's goals (the soft
goals, with the hard goals as critical ones), by the Goals Manager
(:func:`gravitas_smt.goals.manager.minimal_conflicts`) on the same
transition system.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import IO

import unified_planning as up
from unified_planning.engines import Credits, Engine, LogLevel, LogMessage, PlanGenerationResult
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.engines.mixins.oneshot_planner import OneshotPlannerMixin, OptimalityGuarantee
from unified_planning.model import FNode, ProblemKind
from unified_planning.plans import ActionInstance, SequentialPlan

from ..errors import GravitasError, InternalError, OptionError, SolverError, UnsupportedError
from .compile import Compiled, compile_problem
from .solve import ENGINES, Outcome, check_limits, solve

NAME = "gravitas"

_STATUS = {
    "optimal": Status.SOLVED_OPTIMALLY,
    "satisficing": Status.SOLVED_SATISFICING,
    "unsolvable": Status.UNSOLVABLE_PROVEN,
    "incomplete": Status.UNSOLVABLE_INCOMPLETELY,
    "timeout": Status.TIMEOUT,
}

_CREDITS = Credits(
    "gravitas",
    "the gravitas_smt project",
    "",
    "",
    "",
    "Planning by model checking: a guarded transition system answered by explicit-state search or Z3 BMC.",
    "Explicit-state and bounded-SMT planning with proven optima, and minimal goal conflicts.",
)


def _kind() -> ProblemKind:
    k = ProblemKind(version=up.model.problem_kind_versioning.LATEST_PROBLEM_KIND_VERSION)
    k.set_problem_class("ACTION_BASED")
    for t in ("FLAT_TYPING", "HIERARCHICAL_TYPING"):
        k.set_typing(t)
    k.set_numbers("BOUNDED_TYPES")
    k.set_problem_type("SIMPLE_NUMERIC_PLANNING")
    k.set_problem_type("GENERAL_NUMERIC_PLANNING")
    k.set_fluents_type("INT_FLUENTS")
    for p in ("BOOL_FLUENT_PARAMETERS", "BOUNDED_INT_FLUENT_PARAMETERS", "BOOL_ACTION_PARAMETERS",
              "BOUNDED_INT_ACTION_PARAMETERS"):
        k.set_parameters(p)
    for c in ("NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EQUALITIES", "EXISTENTIAL_CONDITIONS",
              "UNIVERSAL_CONDITIONS"):
        k.set_conditions_kind(c)
    for e in ("CONDITIONAL_EFFECTS", "INCREASE_EFFECTS", "DECREASE_EFFECTS", "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS",
              "STATIC_FLUENTS_IN_NUMERIC_ASSIGNMENTS", "FLUENTS_IN_BOOLEAN_ASSIGNMENTS",
              "FLUENTS_IN_NUMERIC_ASSIGNMENTS"):
        k.set_effects_kind(e)
    for m in ("ACTIONS_COST", "FINAL_VALUE", "PLAN_LENGTH", "OVERSUBSCRIPTION"):
        k.set_quality_metrics(m)
    k.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
    k.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
    k.set_oversubscription_kind("INT_NUMBERS_IN_OVERSUBSCRIPTION")
    return k


_SUPPORTED = _kind()


@dataclass(frozen=True)
class GoalConflicts:
    """Minimal conflicting goal sets of a problem (this project's addition to the framework).

    ``conflicts`` holds every minimal set of goals (UP expressions) that no
    plan achieves together; ``achievable`` says whether all goals are
    achievable at once; ``qualifier`` is ``proven`` for an exhaustive check
    (or ``within k steps``). ``maximal`` lists the maximal achievable subsets.
    """

    goals: tuple[FNode, ...]
    achievable: bool
    conflicts: tuple[frozenset[FNode], ...]
    maximal: tuple[frozenset[FNode], ...]
    qualifier: str
    engine: str


class GravitasEngine(Engine, OneshotPlannerMixin):
    """``OneshotPlanner(name="gravitas")``: see the module docstring."""

    def __init__(self, engine: str = "explicit", max_states: int | None = None, max_horizon: int | None = None,
                 **kwargs) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        if kwargs:
            raise OptionError(f"unknown parameter(s) of the gravitas engine: {', '.join(sorted(kwargs))}")
        if engine not in ENGINES:
            raise OptionError(f"unknown engine {engine!r}: choose one of {', '.join(ENGINES)}")
        check_limits(max_states, max_horizon)  # when the planner is made, not at its first solve
        self.engine = engine
        self.max_states = max_states
        self.max_horizon = max_horizon

    @property
    def name(self) -> str:
        return NAME

    @staticmethod
    def supported_kind() -> ProblemKind:
        return _SUPPORTED

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= _SUPPORTED

    @staticmethod
    def outside(kind: ProblemKind) -> str:
        """The features of ``kind`` beyond :meth:`supported_kind`, comma-separated."""
        return ", ".join(sorted(set(kind.features) - set(GravitasEngine.supported_kind().features)))

    @staticmethod
    def satisfies(optimality_guarantee: OptimalityGuarantee) -> bool:
        return optimality_guarantee in (OptimalityGuarantee.SATISFICING, OptimalityGuarantee.SOLVED_OPTIMALLY)

    @staticmethod
    def get_credits(**kwargs) -> Credits | None:
        return _CREDITS

    def _solve(
        self,
        problem: up.model.AbstractProblem,
        heuristic: Callable | None = None,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> PlanGenerationResult:
        logs = []
        if heuristic is not None:
            logs.append(LogMessage(LogLevel.WARNING, "the gravitas engine ignores the heuristic"))
        try:
            if not self.supports(problem.kind):  # asked by name, the framework only warns: say what is outside
                raise UnsupportedError(f"PDDL features outside the gravitas engine: {self.outside(problem.kind)}")
            compiled = compile_problem(problem)  # type: ignore[arg-type]
        except UnsupportedError as exc:
            return PlanGenerationResult(Status.UNSUPPORTED_PROBLEM, None, self.name,
                                        log_messages=[*logs, LogMessage(LogLevel.ERROR, str(exc))])
        try:
            out = self.solve_compiled(compiled, timeout)
        except SolverError as exc:  # z3 gave up while optimising: no answer, and no guess
            status = Status.TIMEOUT if timeout is not None else Status.UNSOLVABLE_INCOMPLETELY
            return PlanGenerationResult(status, None, self.name, log_messages=[*logs, LogMessage(LogLevel.ERROR,
                                                                                                  str(exc))])
        plan = to_plan(compiled, out.trace) if out.trace is not None else None
        if out.reason:
            logs.append(LogMessage(LogLevel.INFO, out.reason))
        if output_stream is not None and out.reason:
            output_stream.write(out.reason + "\n")
        metrics = {"engine": out.engine, "seconds": f"{out.seconds:.6f}"}
        if out.value is not None:
            metrics["value"] = str(out.value)
        if out.states is not None:
            metrics["states"] = str(out.states)
        if out.horizon is not None:
            metrics["horizon"] = str(out.horizon)
        result = PlanGenerationResult(_STATUS[out.status], plan, self.name, metrics=metrics, log_messages=logs)
        if (result.plan is None) != (result.status not in (Status.SOLVED_OPTIMALLY, Status.SOLVED_SATISFICING)):
            raise InternalError(f"status {result.status.name} with plan {result.plan}")
        return result

    def solve_compiled(self, compiled: Compiled, timeout: float | None = None) -> Outcome:
        """The engine's answer on an already compiled problem (the CLI replays and prints it)."""
        return solve(compiled, self.engine, timeout=timeout, max_states=self.max_states,
                     max_horizon=self.max_horizon)

    def goal_conflicts(self, problem: up.model.Problem, method: str = "minimise") -> GoalConflicts:
        """Every minimal conflicting set of ``problem``'s goals (see :class:`GoalConflicts`).

        The goals are the oversubscription metric's goals (when it has one)
        and the hard goals, which count as critical. ``method`` is the Goals
        Manager's: ``minimise`` (Algorithm 1, on this engine's checker),
        ``core`` (Z3 unsat cores) or ``both`` (cross-checked).
        """
        from ..goals.goal import Goal, GoalSet
        from ..goals.manager import minimal_conflicts
        from ..goals.problem import Problem as GoalsProblem

        if not self.supports(problem.kind):
            raise UnsupportedError("a problem outside the gravitas engine's supported kind")
        c = compile_problem(problem)
        nodes: dict[str, FNode] = {}
        goals = []
        for s in c.soft:
            nodes[s.name] = s.node
            goals.append(Goal(s.name, s.condition, s.gain))
        for name, cond, node in c.hard:
            if name not in nodes:
                nodes[name] = node
                goals.append(Goal(name, cond, 0, critical=True))
        if not goals:
            raise OptionError("the problem has no goals to reason about")
        gp = GoalsProblem(c.ts, GoalSet(tuple(goals)), name=c.ts.name)
        report = minimal_conflicts(gp, method=method, engine=self.engine, enumerate=True)
        if report.limit is not None:  # an open budget stopped it: no enumeration to read
            raise SolverError(f"the goal conflicts were not decided: {report.limit}")
        lead = "minimise" if "minimise" in report.enumerations else "core"
        en = report.enumerations[lead]
        back = lambda names: frozenset(nodes[n] for n in names)  # noqa: E731
        return GoalConflicts(tuple(nodes[n] for n in report.goals), report.achievable,
                             tuple(back(m) for m in en.muses), tuple(back(m) for m in en.msses),
                             report.qualifier, self.engine)


def to_plan(compiled: Compiled, trace) -> SequentialPlan:
    """The problem's own actions (with parameters) for a replayed trace of edge labels."""
    steps = []
    for label in trace:
        action = compiled.actions.get(label)
        if action is None:
            raise InternalError(f"the plan step {label!r} is no action of the problem")
        steps.append(compiled.lift(ActionInstance(action)))
    return SequentialPlan(steps)


__all__ = ["NAME", "GoalConflicts", "GravitasEngine", "GravitasError", "to_plan"]
