"""The goal checker's contract: can one execution reach a state where every goal of S holds?

Every algorithm of the Goals Manager (Algorithm 1, MARCO enumeration, goal
selection) uses a :class:`Checker` as a black box through
:meth:`Checker.achievable`, which counts its calls. A checker answers for
subsets of the names of one :class:`~gravitas_smt.goals.goal.GoalSet`.

Two kinds of "no" exist. A checker whose search is exhaustive (the explicit
engine, or the SMT engine at a horizon that reaches a proven completeness
bound) *proves* that no execution reaches the conjunction; a checker with a
bare horizon ``k`` only knows that none does *within k steps*. The
checker's :attr:`Checker.complete` says which, and every report built on it
carries the qualification. A solver's ``unknown`` is never an answer: the
checker raises :class:`~gravitas_smt.errors.SolverError`.

A witness ends at the first state where its goals hold (:func:`first_hold`):
a checker that steps through a large-block system (its horizons count task
executions) reaches that state inside a block and would otherwise run on to
the block's end through its bookkeeping (``recover -> main -> terminate``).
The two engine-backed checkers live in :mod:`.explicit_checker` and
:mod:`.smt_checker`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from .. import budget
from ..errors import InternalError, OptionError
from ..lang.ast import Expr
from ..ts.blocks import base_system
from ..ts.system import State
from .goal import GoalSet


@dataclass(frozen=True, slots=True)
class Answer:
    """One oracle answer: achievable or not, with the witness trace when achievable."""

    achievable: bool
    witness: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.achievable and self.witness is None:
            raise ValueError("an achievable answer needs its witness (use () for the initial state)")


@dataclass(frozen=True, slots=True)
class Optimum:
    """The best reachable state for goal selection: objective value, trace to it, its variable values."""

    value: int
    witness: tuple[str, ...]
    values: tuple


class StoppedWithBest(budget.LimitReached):
    """The run's time limit stopped an optimisation that held a plan, replayed: ``best``, not proven optimal."""

    def __init__(self, reason: str, where: str | None, best: Optimum) -> None:
        super().__init__(reason, where)
        self.best = best


class Checker(ABC):
    """Black-box joint-achievability oracle over the goals of one goal set.

    Subclasses implement :meth:`query`; users call :meth:`achievable`, which
    counts calls and remembers the last witness. ``horizon`` is the step bound
    (``None`` for an exhaustive search); ``complete`` is True when a negative
    answer is proven over all executions.
    """

    engine: str = "abstract"

    def __init__(self, goals: GoalSet, horizon: int | None = None, complete: bool = True) -> None:
        self.goals = goals
        self.horizon = horizon
        self.complete = complete
        self.calls = 0
        self.last: Answer | None = None
        #: every answered query in order, ``(goals, achievable)``: what a run stopped by a time limit still proved
        self.answered: list[tuple[frozenset[str], bool]] = []

    def achievable(self, goals: Iterable[str], background: Iterable[str] = ()) -> bool:
        """True when one execution reaches a state where every goal of ``goals ∪ background`` holds."""
        names = frozenset(goals) | frozenset(background)
        self.goals.ordered(names)  # unknown names are an error, not "achievable"
        self.calls += 1
        answer = self.query(names)
        if not isinstance(answer, Answer):
            raise TypeError(f"{type(self).__name__}.query returned {answer!r}")
        self.last = answer
        self.answered.append((names, answer.achievable))
        return answer.achievable

    def witness(self, goals: Iterable[str]) -> tuple[str, ...] | None:
        """The event trace reaching ``goals`` jointly, or None (one counted call)."""
        return self.last.witness if self.achievable(goals) and self.last else None

    @abstractmethod
    def query(self, names: frozenset[str]) -> Answer:
        """Decide joint achievability of ``names``; raise SolverError when undecided."""

    def optimise(self, required: Expr, objective: Expr) -> Optimum | None:
        """The reachable state maximising ``objective`` where ``required`` holds (None: there is none).

        Within the checker's horizon, like :meth:`achievable`; engines that can
        optimise override it.
        """
        raise OptionError(f"the {self.engine} checker cannot optimise (goal selection needs explicit or smt)")

    def qualifier(self) -> str:
        """How a negative answer of this checker is qualified in reports."""
        if self.complete:
            return "proven"
        return f"within {self.horizon} steps"


def first_hold(
    system, trace: Sequence[str], holds: Callable[[tuple], bool], start: State | None = None, successors=None
) -> tuple[int, tuple]:
    """The fewest events of ``trace`` after which ``holds`` of a state's values, and those values.

    The events are followed on the original system of ``system`` (a large-block system's events
    are the original's) from ``start`` (default: the initial state), every state an event may
    lead to at once, as :func:`~gravitas_smt.ts.replay.replay` does; ``successors`` is that
    system's successor function (default: its own). A trace whose states never meet ``holds`` is
    not a witness: :class:`InternalError`.

    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> lay = Layout([VarDecl("x", (0,))])
    >>> up = Edge(0, 0, "up", update=Block((Assign(Name("x"), "+=", Const(1)),)))
    >>> first_hold(TransitionSystem(lay, Env(lay), (Location("P"),), (up,)), ["up"] * 5, lambda v: v[0] == 2)
    (2, (2,))
    """
    system = base_system(system)
    succ = successors or system.successors
    s0 = system.initial() if start is None else start
    current = {system.key(s0): s0}
    for n in range(len(trace) + 1):
        for _, values in current.values():
            if holds(values):
                return n, values
        if n < len(trace):
            ev = trace[n]
            current = {system.key(t): t for s in current.values() for label, t in succ(s) if label == ev}
    raise InternalError(f"no state along the witness {tuple(trace)} meets its goals")


__all__ = ["Answer", "Checker", "Optimum", "StoppedWithBest", "conflict_by", "first_hold", "is_minimal_conflict"]


def is_minimal_conflict(checker: Checker, core: Iterable[str], background: Iterable[str] = ()) -> bool:
    """True when ``core`` is unachievable with ``background`` and each one-goal-smaller subset is achievable.

    This is the check every reported core passes: ``|core| + 1`` counted calls.
    """
    core = frozenset(core)
    background = frozenset(background)
    if checker.achievable(core, background):
        return False
    return all(checker.achievable(core - {g}, background) for g in checker.goals.ordered(core))


def conflict_by(
    shrink: Callable[[Checker, tuple[str, ...], frozenset[str]], frozenset[str]],
    checker: Checker,
    goals: Iterable[str],
    background: Iterable[str] = (),
) -> frozenset[str] | None:
    """A minimal subset of ``goals`` unachievable with ``background`` by ``shrink``, or None.

    The cases every method leaves open come first (two counted calls): ``background`` alone
    unachievable gives ``frozenset()`` (it conflicts by itself), all of ``goals`` achievable with
    it gives None (no conflict). Otherwise ``shrink(checker, goals in goal-set order, background)``
    runs right after the unachievable query of all of ``goals`` (a core method reads its core).
    """
    goals = checker.goals.ordered(goals)
    background = frozenset(background)
    if not checker.achievable((), background):
        return frozenset()
    if checker.achievable(goals, background):
        return None
    return shrink(checker, goals, background)
