"""The Goals Manager's Python API: consistency, minimal conflicts, enumeration and goal selection.

>>> from gravitas_smt.csp import parse_model
>>> m = parse_model('''var r = 0; var seen = 0;
...     P() = acoustic{r = 1} -> Skip [] surface{seen = 1} -> sat{r = 1} -> Skip;
...     #define done r == 1; #assert P() reaches done;''')
>>> consistent(m, ["done", "seen == 1"]).achievable
True
>>> report = minimal_conflicts(m, ["done", "seen == 1", "r == 0"], method="both")
>>> sorted(report.conflicts["minimise"]), report.agree, report.qualifier
(['done', 'r == 0'], True, 'proven')

``model`` is a CSP# :class:`~gravitas_smt.csp.ast.Model` (with ``goals`` as
``#define`` names or inline conditions), a survey
:class:`~gravitas_smt.mission.spec.Mission` (``goals`` then names areas and
``rendezvous``; None means all), or a ready :class:`~.problem.Problem`.
Every conflict returned is verified minimal (each one-goal-smaller subset is
achievable); a failed verification, or the two methods disagreeing where
the goal set has one minimal conflict, is an :class:`InternalError`.

``timeout`` (seconds; also an open :func:`gravitas_smt.budget.limited` of the
caller, ``goals --timeout``'s) bounds the whole call: building the problem and
the checkers (the explicit search, the completeness bound, the Z3 unrolling),
every query of every method, and goal selection's optimisation. Past it the
answer says so instead of raising: :attr:`ConflictReport.limit` and a
selection ``unknown``, with what was proven before (the goal sets decided, the
methods that finished, each conflict only once verified minimal). The core
method's own ``core_timeout`` ends that method only (:attr:`ConflictReport.undecided`);
the nearer of the two limits holds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from .. import budget
from ..errors import InternalError, OptionError
from ..result import Status
from .checker import Checker, StoppedWithBest, is_minimal_conflict
from .cores import core_conflict, shrink_core
from .enumerate import Enumeration, enumerate_all, shrink_minimise
from .goal import GoalSet
from .minimise import minimal_conflict
from .problem import Problem, mission_problem, model_problem
from .select import Selection, select, stopped_selection
from .smt_checker import CheckerTimeout

METHODS = ("core", "minimise", "both")
#: how a selection the run's time limit stopped begins its reason
STOPPED = "time limit: "


def problem_of(
    model, goals=None, *, process: str | None = None, level: int = 2, rewards=None, critical=(), objective=None
):
    """The :class:`Problem` for a model, mission or problem (see the module docstring)."""
    from ..csp.ast import Model
    from ..mission.spec import Mission

    if isinstance(model, Problem):
        problem = model
    elif isinstance(model, Mission):
        problem = mission_problem(model, level)
    elif isinstance(model, Model):
        if goals is None and not critical:
            raise OptionError("name the goals to reason about")
        return model_problem(model, list(goals or ()), process, rewards, critical, objective)
    else:
        raise TypeError(f"not a model, mission or problem: {type(model).__name__}")
    if goals is None:
        return problem
    keep = problem.goals.ordered(goals)
    return Problem(
        problem.system, GoalSet(tuple(problem.goals[n] for n in keep)), problem.objective,
        problem.condition, problem.resource, problem.name, problem.bound,
    )


@dataclass(frozen=True, slots=True)
class Consistency:
    """Whether the goals are jointly achievable, with the witness, and how a "no" is qualified."""

    goals: tuple[str, ...]
    achievable: bool
    witness: tuple[str, ...] | None
    engine: str
    qualifier: str  # "proven" or "within k steps"


def consistent(model, goals=None, *, engine: str = "explicit", horizon: int | None = None, **kw) -> Consistency:
    """Can one execution reach a state where every goal holds? (``#assert P() reaches g1 && g2 ...``)."""
    problem = problem_of(model, goals, **kw)
    checker = problem.checker(engine, horizon)
    ok = checker.achievable(problem.goals.names)
    return Consistency(problem.goals.names, ok, checker.last.witness if ok else None, engine, checker.qualifier())


@dataclass(frozen=True)
class ConflictReport:
    """Minimal conflicts by each method, with checker calls, and (optionally) the full enumeration.

    ``conflicts[method]`` is a verified-minimal conflict, or None when all the
    goals are jointly achievable. ``calls[method]`` counts the checker calls
    the method made (verification not included). ``enumerations[method]``
    holds MARCO's MUSes/MSSes/MCSes with that method as its shrink step.
    """

    goals: tuple[str, ...]
    achievable: bool | None  # None: the run's time limit came first
    witness: tuple[str, ...] | None
    conflicts: dict[str, frozenset[str] | None]
    calls: dict[str, int]
    engines: dict[str, str]
    qualifier: str
    horizon: int | None
    bound_reason: str | None = None
    enumerations: dict[str, Enumeration] = field(default_factory=dict)
    #: method -> why it gave no answer (``core_timeout`` or the run's ``timeout`` ran out); not in ``conflicts``
    undecided: dict[str, str] = field(default_factory=dict)
    #: why the run's time limit stopped the call (None: it finished); ``achievable`` is then None when undecided
    limit: str | None = None
    #: method -> the goal sets its checker decided, ``(goals, achievable)``, each once in the order first asked
    #: (verification included)
    decided: dict[str, tuple[tuple[frozenset[str], bool], ...]] = field(default_factory=dict)
    #: method -> how its checker's "no" is qualified ("proven", "within k steps")
    qualifiers: dict[str, str] = field(default_factory=dict)

    @property
    def agree(self) -> bool:
        found = list(self.conflicts.values())
        return all(c == found[0] for c in found)


def minimal_conflicts(
    model,
    goals=None,
    *,
    method: str = "both",
    engine: str = "explicit",
    horizon: int | None = None,
    enumerate: bool = False,
    core_timeout: float | None = None,
    timeout: float | None = None,
    **kw,
) -> ConflictReport:
    """Minimal incompatible subsets of the goals: by unsat cores (SMT), by Algorithm 1, or both.

    ``engine`` is the oracle Algorithm 1 uses (``explicit`` or ``smt``); the core
    method always runs on the SMT checker (to ``horizon``, or to a completeness
    bound). With ``both``, where the two checkers answer the same question (both
    proven, or the same horizon) and the goals have a single MUS, the two
    conflicts must be equal. ``core_timeout`` (seconds) bounds the core method, run after
    ``minimise``: Z3's unsat answers are bounded model checking proofs that can take far longer
    than the explicit oracle's, and a method past its time is reported in ``undecided``. The limit
    covers the core's smt checker too (its completeness bound and its unrolling, built when the core's
    turn comes) and, under ``method="core"``, the achievability query, whose timeout raises
    :class:`~.smt_checker.CheckerTimeout` (there is no other method to answer). ``timeout`` bounds the
    whole call (module docstring): past it the report's ``limit`` says where it stopped, ``achievable`` is
    None unless decided before, and every method not finished is in ``undecided``.
    """
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    run = _Run(method, engine, horizon, enumerate, core_timeout)
    with budget.limited(timeout):
        try:
            run.problem = problem_of(model, goals, **kw)
            return run.report()
        except budget.LimitReached as exc:
            return run.stopped(exc, goals)


class _Run:
    """One :func:`minimal_conflicts` call, kept as it goes so that a time limit can report what it proved."""

    def __init__(self, method: str, engine: str, horizon: int | None, enumerate: bool, core_timeout) -> None:
        self.method, self.engine, self.horizon = method, engine, horizon
        self.enumerate, self.core_timeout = enumerate, core_timeout
        self.problem: Problem | None = None
        self.checkers: dict[str, Checker] = {}
        self.engines: dict[str, str] = {}  # method -> its checker's engine (the core's always smt)
        if method in ("core", "both"):
            self.engines["core"] = "smt"
        if method in ("minimise", "both"):
            self.engines["minimise"] = engine
        self.achievable: bool | None = None
        self.witness: tuple[str, ...] | None = None
        self.lead: Checker | None = None
        self.found: dict[str, frozenset[str] | None] = {}
        self.calls: dict[str, int] = {}
        self.undecided: dict[str, str] = {}
        self.enumerations: dict[str, Enumeration] = {}
        self.running: str | None = None  # the method whose work the limit may stop
        self.since: dict[str, int] = {}  # method -> its checker's answers before this call (a problem's cache)

    def report(self) -> ConflictReport:
        problem, method, horizon, core_timeout = self.problem, self.method, self.horizon, self.core_timeout
        names = problem.goals.names
        checkers, engines = self.checkers, self.engines
        budget.tick("starting the search for minimal conflicts", every=1)  # a limit already past: nothing started
        if method in ("minimise", "both"):
            self.running = "minimise"
            checkers["minimise"] = problem.checker(self.engine, horizon)
            self.since["minimise"] = len(checkers["minimise"].answered)
            engines["minimise"] = checkers["minimise"].engine
        if method == "core":  # the core checker answers achievability too: all of it under the core's time
            self.running = "core"
            deadline = _deadline(core_timeout)
            checkers["core"] = _core_checker(problem, horizon, deadline, core_timeout)
            self.since["core"] = len(checkers["core"].answered)
            checkers["core"].deadline = deadline
            try:
                self.achievable = checkers["core"].achievable(names)
            except CheckerTimeout as exc:
                raise CheckerTimeout(f"the core method did not decide within {core_timeout:g} s ({exc})") from None
            finally:
                checkers["core"].deadline = None
            self.lead = checkers["core"]
        else:
            self.lead = checkers["minimise"]
            self.achievable = self.lead.achievable(names)
        self.witness = self.lead.last.witness if self.achievable else None
        run = {"core": core_conflict, "minimise": minimal_conflict}
        shrinks = {"core": shrink_core, "minimise": shrink_minimise}
        found, calls, undecided, enumerations = self.found, self.calls, self.undecided, self.enumerations
        for m in ("minimise", "core"):  # the bounded core method last
            if m not in engines:
                continue
            self.running = m
            checker = checkers.get(m)
            before = checker.calls if checker is not None else 0
            try:
                if checker is None:  # the core's checker: its unrolling and completeness bound are the core's time
                    deadline = _deadline(core_timeout)
                    checker = checkers[m] = _core_checker(problem, horizon, deadline, core_timeout)
                    before, self.since[m] = checker.calls, len(checker.answered)
                if m == "core":
                    checker.deadline = deadline
                conflict = run[m](checker, names)
                calls[m] = checker.calls - before  # the method's own calls: its verification is not counted
                if conflict is not None and not is_minimal_conflict(checker, conflict):
                    raise InternalError(f"the {m} method returned {sorted(conflict)}, which is not a minimal conflict")
                found[m] = conflict
                if self.enumerate:
                    enumerations[m] = enumerate_all(checker, names, shrink=shrinks[m])
            except CheckerTimeout as exc:
                calls.setdefault(m, checker.calls - before if checker is not None else 0)
                found.pop(m, None)
                enumerations.pop(m, None)
                what = getattr(exc, "building", None) or "Z3's unsat proofs over the unrolling"
                undecided[m] = f"not decided within {core_timeout:g} s ({what})"
            except budget.LimitReached:
                calls.setdefault(m, checker.calls - before if checker is not None else 0)
                raise
            finally:
                if m == "core" and checker is not None:
                    checker.deadline = None
        self.running = "the cross-check of the two methods"
        _cross_check(checkers, self.conflicts(), enumerations)
        return self._report(None)

    def conflicts(self) -> dict[str, frozenset[str] | None]:
        return {m: self.found[m] for m in ("core", "minimise") if m in self.found}

    def stopped(self, exc: budget.LimitReached, goals) -> ConflictReport:
        """The report of a call the run's time limit stopped: what was proven before it, nothing more."""
        for m in self.engines:
            if m in self.found or m in self.undecided:
                continue
            self.enumerations.pop(m, None)  # a conflict found but not yet enumerated (or verified) stays out
            if m == self.running:
                self.undecided[m] = f"not decided: the time limit stopped it ({exc.reason})"
            else:
                self.undecided[m] = "not started before the time limit"
        if self.problem is None:
            return ConflictReport(tuple(goals or ()), None, None, {}, {}, self.engines, "not decided", self.horizon,
                                  undecided=self.undecided, limit=f"{exc.reason} (building the problem)")
        return self._report(exc.reason)

    def _report(self, limit: str | None) -> ConflictReport:
        checkers, lead = self.checkers, self.lead
        qualifiers = {c.qualifier() for c in checkers.values()}
        smt = checkers.get("core") or (lead if lead is not None and lead.engine == "smt" else None)
        return ConflictReport(
            self.problem.goals.names, self.achievable, self.witness, self.conflicts(), self.calls, self.engines,
            " / ".join(sorted(qualifiers)) or "not decided", getattr(smt, "horizon", None) if smt else self.horizon,
            getattr(smt, "bound_reason", None), self.enumerations, self.undecided, limit,
            {m: tuple(dict.fromkeys(c.answered[self.since.get(m, 0):])) for m, c in checkers.items()},
            {m: c.qualifier() for m, c in checkers.items()},
        )


def _deadline(seconds: float | None) -> float | None:
    """The ``time.monotonic()`` instant ``seconds`` from now (None: no limit)."""
    return None if seconds is None else time.monotonic() + seconds


def _core_checker(problem: Problem, horizon: int | None, deadline: float | None, seconds: float | None) -> Checker:
    """The core method's smt checker, built before ``deadline``: its completeness bound and its unrolling are
    Z3 work of the core method as its queries are (the case study's recurrence diameter alone took 18 s),
    so ``--core-timeout`` covers them. A build past the limit raises :class:`CheckerTimeout` with
    ``building`` saying which stage it was in (the stages tick :mod:`gravitas_smt.budget`). The core's budget
    opens inside the run's (``timeout``), so the nearer deadline holds; a build stopped when the run's has no
    time left either is the run's limit, and its :class:`~gravitas_smt.budget.LimitReached` goes on."""
    if deadline is None:
        return problem.checker("smt", horizon)
    try:
        with budget.limited(timeout=max(deadline - time.monotonic(), 0.0)):
            return problem.checker("smt", horizon)
    except budget.LimitReached as exc:
        if budget.exhausted():  # the run's limit (the open budget, outside the core's own) has passed
            raise
        what = f"its Z3 unrolling and completeness bound still being built: {exc.where or 'the smt checker'}"
        timeout = CheckerTimeout(f"the core method did not decide within {seconds:g} s ({what})")
        timeout.building = what
        raise timeout from None




def _cross_check(checkers: dict[str, Checker], conflicts: dict, enumerations: dict) -> None:
    """The two methods on one question: a single MUS means one answer."""
    if len(conflicts) < 2:  # one method asked, or one undecided
        return
    a, b = checkers["core"], checkers["minimise"]
    same_question = (a.complete and b.complete) or (a.horizon is not None and a.horizon == b.horizon)
    if not same_question:
        return
    if (conflicts["core"] is None) != (conflicts["minimise"] is None):
        raise InternalError("the core and minimise methods disagree on whether the goals conflict")
    if conflicts["core"] == conflicts["minimise"]:
        return
    found = enumerations.get("minimise") or enumerate_all(b, tuple(a.goals.names))
    if len(found.muses) == 1:
        raise InternalError(
            f"one minimal conflict {sorted(found.muses[0])}, but core gave {sorted(conflicts['core'])} "
            f"and minimise {sorted(conflicts['minimise'])}"
        )
    for m, c in conflicts.items():
        if c not in found.muses:
            raise InternalError(f"the {m} conflict {sorted(c)} is not among the enumerated MUSes")


def select_goals(
    model, goals=None, *, engine: str = "explicit", horizon: int | None = None, timeout: float | None = None, **kw
) -> Selection:
    """The goals to pursue: the subset maximising Λ subject to the critical goals, and its plan.

    Past ``timeout`` seconds (or the caller's open budget) ``unknown``, its reason saying where the limit fell:
    no plan is given as the best unless proven so.
    """
    with budget.limited(timeout):
        try:
            problem = problem_of(model, goals, **kw)
            checker = problem.checker(engine, horizon)
            return select(checker, problem.objective, problem.condition)
        except StoppedWithBest as exc:  # Z3 Optimize's best so far, replayed
            return stopped_selection(checker, problem.objective, exc.best,
                                     f"{STOPPED}{exc.reason}: the best plan found before it, replayed; "
                                     "not proven optimal")
        except budget.LimitReached as exc:
            return Selection(Status.UNKNOWN, reason=f"{STOPPED}{exc.reason}")


def enumerate_goals(
    model, goals=None, *, engine: str = "explicit", horizon: int | None = None, method: str = "minimise", **kw
) -> Enumeration:
    """Every minimal conflict and maximal achievable subset (MARCO), shrinking by ``method``."""
    problem = problem_of(model, goals, **kw)
    checker = problem.checker("smt" if method == "core" else engine, horizon)
    return enumerate_all(checker, problem.goals.names, shrink=shrink_core if method == "core" else shrink_minimise)


__all__ = [
    "METHODS", "STOPPED", "ConflictReport", "Consistency", "consistent", "enumerate_goals", "minimal_conflicts",
    "problem_of", "select_goals",
]
