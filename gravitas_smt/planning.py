"""The planning front door: ``plan(mission, level, engine=...)`` for every engine.

:data:`ENGINES` is a plain registry (the CLI's ``--engine`` choices): engine
name -> function ``engine(mission, level, *, timeout=None, **options) ->
PlanResult``. An engine returns its answer unchecked; :func:`plan` replays
every plan it reports on the mission model (:func:`~gravitas_smt.mission.validate.validate`,
one path, no search, cross-checked against the spec's arithmetic) and raises
:class:`~gravitas_smt.errors.InternalError` when the plan does not replay, its
Λ differs, or its trace does not decode to the plan. No engine can skip this.

The registry is one dict literal at the end of this module, as pyperplan's
``SEARCHES``: ``"explicit"`` (:func:`explicit_engine`, defined here),
``"smt"`` and ``"maxsat"`` (the survey's own decision encodings, :mod:`.survey`),
``"heuristic"`` (the un-trusted planner behind the verified model), ``"labels"``
(the survey's exact label-setting search, :mod:`.survey.labels`: the fastest survey engine
measured, on every cell of ``experiments/bench_engines.py``, and the one to use for surveys;
``plan``'s and the CLI's default stays ``"explicit"``, whose options other callers pass:
``docs/decisions/2026-12-17-survey-label-setting.md``), and
``"gtn-smt"`` (the mission's GTN through the generic task-level
encoding, the survey's analysis as providers; the task-level maxsat does not apply to the
mission GTN, whose Λ has a declared range: :mod:`.survey.task_level`; not yet the
default, see ``docs/decisions/2026-12-16-survey-task-level.md``). This module sits above the
stages and imports them; no stage imports it to register itself. An option
an engine does not declare is an :class:`~gravitas_smt.errors.UnknownOptionError`
(:func:`~gravitas_smt.options.check_options`), never silently dropped.

>>> from gravitas_smt.mission import load_mission
>>> import pathlib
>>> m = load_mission(pathlib.Path(__file__).parents[1] / "examples/missions/tiny.json")
>>> r = plan(m, 1)
>>> r.status.value, [str(s) for s in r.plan]
('optimal', ['A', 'rendezvous'])
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from . import budget
from .csp import compile as _compile  # noqa: F401 - loaded with this module: see load_grammar() below
from .csp.parser import load_grammar
from .errors import InternalError, OptionError
from .mission.plan import plan_from_trace, trace_from_plan
from .mission.spec import Mission
from .mission.validate import model_system, validate
from .options import check_options, state_limit, time_limit
from .result import PlanResult
from .survey.labels import plan_labels
from .survey.maxsat import plan_maxsat
from .survey.smt import plan_smt
from .survey.task_level import plan_task_level
from .verify.heuristic_engine import heuristic_engine

Engine = Callable[..., PlanResult]

# every plan() builds the replay model: its compiler (imported above) and the CSP# grammar are loaded with
# this module, once per process, as any import is; a run's time limit counts the model's build, not them
load_grammar()


def engine_names() -> tuple[str, ...]:
    """The engines of :data:`ENGINES`, for ``--engine`` choices."""
    return tuple(ENGINES)


def plan(mission: Mission, level: int, engine: str = "explicit", timeout: float | None = None,
         **options: Any) -> PlanResult:
    """Plan ``mission`` at ``level`` with ``engine``; the answer's plan has been replayed on the model."""
    if isinstance(level, bool) or level not in (1, 2):  # True == 1: it had been planned as Level 1
        raise OptionError(f"level must be 1 or 2, got {level!r}")
    try:
        fn = ENGINES[engine]
    except KeyError:
        raise OptionError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}") from None
    timeout = time_limit("timeout", timeout)  # NaN refused, infinity no limit: as the CLI's --timeout
    check_options(f"engine {engine!r}", fn, options)
    t0 = time.perf_counter()
    asked = timeout
    if timeout is not None:
        # the replay below belongs to the run: build its model first (cached), within the limit (the
        # build's parse, resolution and compilation tick the budget: :mod:`.budget`), and give the engine
        # what is left, so that the answer comes within the limit, replay included; a limit shorter than
        # the build leaves no plan that could be replayed in time: unknown, at the limit
        from .result import Status

        try:
            with budget.limited(timeout):
                model_system(mission, level)
            built = time.perf_counter() - t0 <= timeout  # a stage between two ticks may run past the limit
        except budget.LimitReached:
            built = False
        if not built:
            return PlanResult(Status.UNKNOWN, engine, level, seconds=time.perf_counter() - t0,
                              reason=f"time limit of {timeout:g} s reached while building the model plans are "
                                     "replayed on, before the engine ran")
        timeout = max(0.001, timeout - (time.perf_counter() - t0))
    cpu0 = _cpu()
    result = fn(mission, level, timeout=timeout, **options)
    if not isinstance(result, PlanResult):
        raise InternalError(f"engine {engine} returned {type(result).__name__}, not a PlanResult")
    if result.stats is not None:
        # the engine's own CPU (tables, encoding, search; not the replay below), for the benchmarks
        result = replace(result, stats=replace(
            result.stats, extra={**result.stats.extra, "engine_cpu_seconds": round(_cpu() - cpu0, 6)}))
    if asked is not None and result.reason and f"time limit of {timeout:g} s" in result.reason:
        # the engine's share of the limit; the user gave the whole of it
        result = replace(result, reason=result.reason.replace(f"time limit of {timeout:g} s",
                                                              f"time limit of {asked:g} s"))
    if result.plan is None:
        return replace(result, seconds=time.perf_counter() - t0)
    trace = result.trace or trace_from_plan(mission, level, result.plan)
    decoded = plan_from_trace(mission, level, trace)
    if decoded != result.plan:
        raise InternalError(f"engine {engine}: its trace decodes to {decoded}, not to its plan {result.plan}")
    v = validate(mission, level, result.plan)
    if not v.ok:
        raise InternalError(f"engine {engine} reported a plan that does not replay on the model: {v.describe()}")
    if v.lambda_ != result.lambda_:
        raise InternalError(f"engine {engine} reported lambda {result.lambda_}, the model gives {v.lambda_}")
    if result.energy_used is not None and result.energy_used != v.energy_used:
        raise InternalError(f"engine {engine} reported energy {result.energy_used}, the model gives {v.energy_used}")
    return replace(result, trace=tuple(trace), energy_used=v.energy_used, seconds=time.perf_counter() - t0)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (an engine may solve in one)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def explicit_engine(mission: Mission, level: int, *, timeout: float | None = None,
                    max_states: int | None = None, dominance: bool = True,
                    branch_and_bound: bool | None = None) -> PlanResult:
    """``reaches goal with max(Lambda)`` on the mission model, by exhaustive explicit search.

    The breadth-first exploration of the explicit engine (:class:`~.explicit.store.Search`),
    as :func:`~.explicit.optimise.reaches_optimum` runs it, keeping the best goal
    state seen: ``optimal`` when the search finishes (every reachable state
    was seen), ``infeasible`` when no reachable state satisfies the goal. When
    the time or state limit stops it first: ``feasible`` with the best goal
    state found so far (its plan is replayed like any other), or ``unknown``
    when none was found; the reason names the limit. Unless ``dominance`` is
    False, states dominated in energy and Λ are pruned
    (:mod:`~.explicit.dominance`, proven sound by the resource analysis).
    ``branch_and_bound`` (None: the default of :mod:`~.explicit.bound`) prunes by an
    admissible bound too (:func:`~.explicit.optimise.branch_and_bound`).

    The limit covers the analyses before the search (resources, the bound's gains and fault check:
    3-4 s at Level 2 with 14 areas), which tick a budget (:mod:`.budget`): a limit the resource analysis
    reaches answers ``unknown`` before the search; the bound's analysis may take half the time left
    (:func:`~.explicit.bound.bound_for_within`), past it the search runs without the bound (the stats say
    why); the search gets what they left.
    """
    from .explicit.bound import bound_for_within
    from .explicit.dominance import antichains_for
    from .explicit.store import LimitHit, Limits, Search
    from .lang.ast import Name
    from .lang.codegen import compile_expr
    from .result import Status

    state_limit("max_states", max_states)  # before the model's build: -1 had answered "state limit -1 reached"
    t0 = time.perf_counter()
    _, system, goal = model_system(mission, level)
    env = system.env
    lam = system.layout["Lambda"].offset
    reached = compile_expr(goal, env)
    try:
        with budget.limited(timeout):
            chains, extra = antichains_for(system, goal, Name("Lambda"), "max", enabled=dominance)
    except budget.LimitReached as exc:
        return PlanResult(Status.UNKNOWN, "explicit", level, seconds=time.perf_counter() - t0,
                          reason=f"time limit of {timeout:g} s reached while {exc.where or 'analysing the model'}, "
                                 "before the search ran")
    left = None if timeout is None else max(0.0, timeout - (time.perf_counter() - t0))
    gains, more = bound_for_within(system, goal, Name("Lambda"), "max", left, enabled=branch_and_bound)
    if chains is not None:
        chains.stop = reached
    extra = {**extra, **more}
    left = None if timeout is None else max(0.001, timeout - (time.perf_counter() - t0))
    limits = Limits(max_states=max_states, timeout=left)
    if gains is not None:
        return _said(_explicit_bnb(mission, level, system, reached, lam, chains, gains, extra, t0, limits),
                     left, timeout)
    search = Search(system, limits, dominance=chains)
    best: list = [None, None]  # value, state id

    def before(i: int, s) -> bool:
        values = s[1]
        if (best[0] is None or values[lam] > best[0]) and reached(values):
            best[0], best[1] = values[lam], i
        return False

    limit = None
    try:
        search.run(lambda i, s, nxt: False, before=before)
    except LimitHit as exc:
        limit = _said_limit(exc.reason, left, timeout)
    seconds = time.perf_counter() - t0
    stats = search.stats(**extra)
    if best[1] is None:
        if limit:
            return PlanResult(Status.UNKNOWN, "explicit", level, seconds=seconds, stats=stats,
                              reason=f"{limit} before any goal state was found")
        return PlanResult(Status.INFEASIBLE, "explicit", level, seconds=seconds, stats=stats,
                          reason="exhaustive search: no reachable state satisfies the goal")
    trace = tuple(e for e in search.store.trace(best[1]) if e not in ("tau", "terminate"))
    status, reason = Status.OPTIMAL, "exhaustive explicit-state search"
    if limit:
        status, reason = Status.FEASIBLE, f"{limit}: the best plan found so far, optimality not proven"
    return PlanResult(status, "explicit", level, plan_from_trace(mission, level, trace), int(best[0]),
                      trace=trace, seconds=seconds, stats=stats, reason=reason)


def _said_limit(reason: str, left: float | None, timeout: float | None) -> str:
    """The search's limit message with the engine's limit in it, not the share the analyses left the search."""
    if left is None or timeout is None:
        return reason
    return reason.replace(f"timeout of {left} s", f"time limit of {timeout:g} s")


def _said(result: PlanResult, left: float | None, timeout: float | None) -> PlanResult:
    return replace(result, reason=_said_limit(result.reason, left, timeout)) if result.reason else result


def gtn_smt_engine(mission: Mission, level: int, *, timeout: float | None = None,
                   providers: bool = True, certificate: bool = True, tree: bool = True) -> PlanResult:
    """The mission's GTN through the generic task-level Z3 encoding, the survey's analysis as providers.

    (:func:`gravitas_smt.survey.task_level.plan_task_level`; ``providers=False``: the
    generic analysis alone; ``certificate=False``: without the certificate tried first; ``tree=False``:
    without the survey stage's prefix tree carrying the proof.)
    """
    return plan_task_level(mission, level, "smt", timeout=timeout, providers=providers, certificate=certificate,
                           tree=tree)


def _explicit_bnb(mission, level, system, reached, lam, chains, gains, extra, t0, limits) -> PlanResult:
    """:func:`explicit_engine` by branch and bound: the same statuses, from its outcome."""
    from .explicit.optimise import branch_and_bound
    from .result import Status

    out = branch_and_bound(system, reached, lambda v: v[lam], "max", limits, "bfs", chains, gains)
    seconds = time.perf_counter() - t0
    stats = out.search.stats(**extra, **out.counts)
    if out.value is None:
        if out.limit:
            return PlanResult(Status.UNKNOWN, "explicit", level, seconds=seconds, stats=stats,
                              reason=f"{out.limit} before any goal state was found")
        return PlanResult(Status.INFEASIBLE, "explicit", level, seconds=seconds, stats=stats,
                          reason="exhaustive search: no reachable state satisfies the goal")
    trace = tuple(e for e in out.trace if e not in ("tau", "terminate"))
    status, reason = Status.OPTIMAL, "explicit-state branch and bound (every state not cut by the bound explored)"
    if out.limit:
        status, reason = Status.FEASIBLE, f"{out.limit}: the best plan found so far, optimality not proven"
    return PlanResult(status, "explicit", level, plan_from_trace(mission, level, trace), int(out.value),
                      trace=trace, seconds=seconds, stats=stats, reason=reason)


#: engine name -> ``engine(mission, level, *, timeout=None, **options) -> PlanResult``
ENGINES: dict[str, Engine] = {
    "explicit": explicit_engine,
    "smt": plan_smt,
    "maxsat": plan_maxsat,
    "heuristic": heuristic_engine,
    "gtn-smt": gtn_smt_engine,
    "labels": plan_labels,
}
