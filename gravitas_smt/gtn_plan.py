"""Planning for any GTN: ``plan_gtn(gtn, engine=...)`` with every plan replayed before it is returned.

:data:`GTN_ENGINES` is a plain registry (engine name -> ``f(gtn, *, timeout, **options) ->
GtnPlanResult``): ``explicit`` (the explicit engine on the GTN's CSP# model: exhaustive, so
``optimal`` when it finishes), ``smt`` (first the certificate ``check --engine smt`` proves on the
GTN's CSP# model, :mod:`gravitas_smt.encode.certificate`, then, when Z3 does not prove it, the
task-level Z3 encoding, :mod:`gravitas_smt.encode.task_smt`, ``optimal`` only under the proven
plan-length bound),
``maxsat`` (where Λ is a sum of per-execution terms: the certificate's best-first search proposes a plan
and an invariant; PySAT proves over one task step of the task-level encoding that each task outcome bounds
the encoding's step, and exact arithmetic checks the reached part's steps from the outcomes' successors and the
bound's step, :mod:`gravitas_smt.encode.maxsat_cases`; where
that does not hold, the same encoding as weighted MaxSAT, a linear search from the proposed plan by
default, RC2 on request: :mod:`gravitas_smt.encode.task_maxsat`) and ``heuristic`` (an un-trusted greedy
planner, always ``feasible``). An engine's answer is a sequence of task names; :func:`plan_gtn` replays
it twice, on the GTN's own semantics (each task's guard and effect, :mod:`gravitas_smt.gtn.semantics`)
and on the transition system of its CSP# model (:func:`gravitas_smt.ts.replay.replay`, which also checks
the hierarchy), and raises :class:`~gravitas_smt.errors.InternalError` unless both replay, reach the goal
and give the engine's Λ. An engine that has replayed its plan already (an incumbent, a certificate's run)
hands that :func:`replay_gtn` answer over (:attr:`GtnPlanResult.replay`), which plan_gtn takes for exactly
that plan instead of replaying it again.

Extension point for a front end that knows more about its family than the generic analysis
(the survey's, :mod:`gravitas_smt.survey.task_level`): two plain keyword arguments of
:func:`plan_gtn`, both optional, both only ever *removing* plans that some optimal plan
replaces, so an answer stays proven. ``pruning`` (``smt`` and ``maxsat``) is a callable
``TaskProblem -> TaskProblem`` applied to the task problem before it is encoded: a tighter
proven horizon with its argument in ``bound_reason``, say. ``constraints`` (``smt``) is a
callable ``TaskSMT -> list of z3 Booleans`` over the encoding's own terms (``fire[j][task]``,
``S[j][variable]``, ``lam``) added to the search for a best plan, never to the fault check:
dominance between consecutive tasks as forbidden windows, an upper bound on Λ (the greedy
incumbent is not subject to them: a replayed plan to beat). ``incumbent`` (``smt``) is a
callable ``deadline -> plan or None`` (``deadline`` a :func:`time.monotonic` instant or None;
a plan is a tuple of task names, or ``(tasks, Λ)`` with the Λ its maker claims) called when the
certificate has not proven the answer: the front end's best plan, never trusted: it is
replayed on the GTN (:func:`replay_gtn`) and used, with the replay's Λ, only when it replays,
within the horizon, with the claimed Λ if one is given; it is then the first bound of the
``Λ > best`` loop (and the answer if the limit falls first) when it beats the greedy plan and
the certificate's run. ``groups`` (``smt``) is a callable ``TaskProblem -> [(task names, cap)]``:
sets of tasks claimed to execute at most ``cap`` times in all in any attempt (each area surveyed
once, say), which the encoding checks on the unrolling before its fault check uses them
(:meth:`~.encode.task_smt.TaskSMT.check_groups`; one not proven is dropped). Whatever they
prune, the plan is replayed as every other.

>>> import importlib.util, pathlib, sys
>>> p = pathlib.Path(__file__).parents[1] / "examples/gtn/auv_survey.py"
>>> spec = importlib.util.spec_from_file_location("auv_survey_doc", p)
>>> mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)
>>> r = plan_gtn(mod.auv_gtn(), engine="smt")
>>> r.status.value, r.lambda_, r.plan[-1]
('optimal', 141, 'rendezvous')
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from . import budget
from .deadline import NEVER, Deadline, TimeUp
from .encode.task_level import task_problem
from .encode.task_smt import METHODS, SOLVERS, TaskSMT
from .errors import GravitasError, InternalError, ModelError, OptionError
from .gtn.model import GTN, default_label
from .options import check_options, state_limit, time_limit
from .result import Stats, Status, check_plan_agrees
from .ts.replay import replay


@dataclass(frozen=True)
class GtnPlanResult:
    """A planner's answer for a GTN: task names in execution order, Λ, the resources left.

    ``optimal``/``feasible`` carry a plan; ``infeasible``/``unknown`` none. ``trace`` is the
    plan as events of the CSP# model; :meth:`as_dict` follows the shape of the survey report.
    """

    status: Status
    engine: str
    plan: tuple[str, ...] | None = None
    lambda_: int | None = None
    resources: dict[str, int] = field(default_factory=dict)
    trace: tuple[str, ...] = ()
    seconds: float = 0.0
    stats: Stats | None = None
    reason: str | None = None
    #: the engine's own replay of :attr:`plan` (:func:`replay_gtn`), handed to :func:`plan_gtn` so that a plan the
    #: engine has replayed is not replayed again; used only when it is the replay of exactly this plan
    replay: GtnReplay | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_plan_agrees(self.status, self.plan, self.lambda_)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "status": self.status.value,
            "lambda": self.lambda_,
            "resources_left": dict(self.resources) if self.plan is not None else None,
            "plan": [task_step(t) for t in self.plan] if self.plan is not None else None,
            "trace": list(self.trace),
            "engine": self.engine,
            "seconds": round(self.seconds, 6),
        }
        if self.reason:
            out["reason"] = self.reason
        if self.stats is not None:
            out["stats"] = self.stats.as_dict()
        return out


def task_step(name: str) -> dict[str, Any]:
    """A task name as a plan step: ``inspect(3)`` -> ``{"task": "inspect", "args": [3]}``.

    >>> task_step("inspect(3)"), task_step("dock")
    ({'task': 'inspect', 'args': [3], 'name': 'inspect(3)'}, {'task': 'dock', 'args': [], 'name': 'dock'})
    """
    label = default_label(name)
    if label != name:
        head, *args = label.split(".")
        return {"task": head, "args": [int(a) for a in args], "name": name}
    return {"task": name, "args": [], "name": name}


# ---------------------------------------------------------------- replay
@dataclass(frozen=True)
class GtnReplay:
    """A plan replayed: ``ok`` with Λ and the values left, or the step that failed and why."""

    ok: bool
    lambda_: int | None = None
    values: tuple = ()
    resources: dict[str, int] = field(default_factory=dict)
    trace: tuple[str, ...] = ()
    failed_at: int | None = None
    reason: str | None = None
    tasks: tuple[str, ...] = ()  # the plan replayed


def _fire(steps, task, v, tasks: tuple[str, ...], k: int):
    """``steps.fire(task, v)`` as the ``k``-th task of ``tasks``: a fault carries the tasks before it, a prefix
    built only then (building it for every step made a replay quadratic in the plan's length)."""
    try:
        return steps.fire(task, v)
    except ModelError as exc:  # the run before it as CSP# events, as the fault's own is; its part kept
        raise exc.retraced((*steps.events(tuple(steps.gtn.tasks[t].label for t in tasks[:k])), *exc.trace)) from None


def replay_gtn(gtn: GTN, tasks: tuple[str, ...], deadline: Deadline = NEVER) -> GtnReplay:
    """Replay ``tasks`` on the GTN semantics and on its transition system; both must agree.

    The GTN semantics fires each task's (lowered) guard and effect in turn; the transition
    system of the CSP# model follows the tasks' events with tau steps in between, which
    checks that the sequence is an attempt of the root (the hierarchy). ``ok`` only when both
    replay, the final values agree and satisfy the goal. Linear in the plan's length;
    :class:`~gravitas_smt.deadline.TimeUp` once ``deadline`` has passed (checked at every task).
    """
    from .gtn.pipeline import gtn_model_and_names, gtn_system
    from .gtn.semantics import _Steps, resolve

    tasks = tuple(tasks)
    g = resolve(gtn)
    steps = _Steps(g)
    v = steps.layout.initial()
    for k, name in enumerate(tasks):
        deadline.check()
        if name not in g.tasks:
            return GtnReplay(False, failed_at=k, reason=f"no task named {name!r}", tasks=tasks)
        try:
            w = _fire(steps, g.tasks[name], v, tasks, k)
        except ModelError:  # the model's fault only where the plan up to it is an attempt of the root
            off = _off_the_hierarchy(gtn, tasks, k)
            if off is not None:
                return off
            raise
        if w is None:
            return GtnReplay(False, failed_at=k, reason=f"the guard of {name} is false", tasks=tasks)
        v = w
    model, names = gtn_model_and_names(gtn)
    system = gtn_system(gtn)
    trace = tuple(names.event[t] for t in tasks)
    try:
        r = replay(system, trace, implicit_tau=True, deadline=deadline)
    except ModelError as exc:  # a tau step beside the plan faults (the tau closure follows every tau edge)
        raise _fault_beside(gtn, model, names, system, trace, exc) from None
    if not r.ok:
        return GtnReplay(False, failed_at=r.failed_at, reason=f"the transition system: {r.reason}", tasks=tasks)
    if not any(s[1] == v for s in r.states):
        raise InternalError(f"the GTN semantics and the transition system disagree on the state after {tasks}")
    if not steps.holds(g.goal, v):
        return GtnReplay(False, failed_at=len(tasks), reason="the goal does not hold at the end", tasks=tasks)
    res = {r_.name: int(steps.value(r_.name, v)) for r_ in g.resources}
    return GtnReplay(True, int(steps.value(g.objective, v)), v, res, trace, tasks=tasks)


def _off_the_hierarchy(gtn: GTN, tasks: tuple[str, ...], k: int) -> GtnReplay | None:
    """The replay's answer where ``tasks[:k + 1]``, whose last task faults on the GTN semantics, is no attempt of
    the root: the transition system does not follow it (that step cannot be taken, so its fault is not the
    model's); None where it does (an error path: the prefix replayed once)."""
    from .gtn.pipeline import gtn_model_and_names, gtn_system

    _, names = gtn_model_and_names(gtn)
    try:
        r = replay(gtn_system(gtn), tuple(names.event[t] for t in tasks[:k + 1]), implicit_tau=True)
    except ModelError:  # the system meets the fault too: it is the model's
        return None
    if r.ok:
        return None
    return GtnReplay(False, failed_at=r.failed_at, reason=f"the transition system: {r.reason}", tasks=tasks)


def _fault_beside(gtn: GTN, model, names, system, trace: tuple[str, ...], exc: ModelError) -> ModelError:
    """A fault the transition system's replay of a plan met on a step beside it (its span in the generated CSP#,
    no trace), named as the explicit engine names it (:func:`_named_fault`): its trace the shortest prefix of the
    plan whose replay meets it (an error path: the plan replayed once per prefix); ``exc`` where none does."""
    for k in range(len(trace) + 1):
        try:
            replay(system, trace[:k], implicit_tau=True)
        except ModelError as e:
            return _named_fault(gtn, model, names, e.retraced(trace[:k]))
    return exc


# ---------------------------------------------------------------- engines
Engine = Callable[..., GtnPlanResult]


def _peak_rss() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


#: the share of ``--timeout`` the explicit engine keeps for replaying the best run a stopped search hands over
EXPLICIT_REPLAY_SHARE = 0.1


def explicit_engine(gtn: GTN, *, timeout: float | None = None, max_states: int | None = 5_000_000) -> GtnPlanResult:
    """``reaches goal with max(Lambda)`` by the explicit engine on the GTN's CSP# model.

    Stopped by a limit, the answer is ``feasible`` with the best goal run the search hands over (replayed), else
    ``unknown`` with the best value it met; a time limit is worded as the other GTN engines word it. The
    limit covers the whole call: the search gets what the model's build left of it less
    :data:`EXPLICIT_REPLAY_SHARE`, the best run's replay the rest (a task that repeats without end makes that
    run as long as the states searched: 85,000 tasks in 5 s, a minute to replay); a run not replayed in time
    is not printed (``unknown``, with its length). Where the search proves Λ unbounded (a reachable cycle that
    gains Λ, after which the end stays reachable: :mod:`gravitas_smt.explicit.unbounded`), the answer is at once
    ``feasible`` with the lasso plan (prefix, the cycle once, the way to the end), a :class:`GtnUnboundedResult`
    whose report adds ``"unbounded": true`` and the ``cycle`` (decision record 2026-12-18-unbounded-lambda); where
    the end is reachable only after more rounds than a plan is written out with, ``unknown`` (no plan) with the
    same ``unbounded`` and ``cycle`` (its ``rounds`` too)."""
    from .explicit.check import check_assertion
    from .explicit.store import Limits
    from .gtn.pipeline import gtn_model_and_names
    from .result import Verdict

    state_limit("max_states", max_states)  # -1 had answered feasible "state limit -1 reached" (audit-8 P2)
    t0 = time.process_time()
    deadline = Deadline(timeout)
    model, names = gtn_model_and_names(gtn)
    left = deadline.left()
    search_limit = None if left is None else max(left * (1 - EXPLICIT_REPLAY_SHARE), 1e-3)
    try:
        r = check_assertion(model, model.assertions[0], limits=Limits(max_states, search_limit))
    except ModelError as exc:
        raise _named_fault(gtn, model, names, exc) from None
    stats = replace(r.stats, engine="explicit", seconds=time.process_time() - t0, peak_memory_bytes=_peak_rss())
    pump = stats.extra.get("unbounded")
    if r.verdict is Verdict.VALID and pump is not None:
        return _unbounded_plan(gtn, names, pump, stats)
    if r.verdict is Verdict.VALID:
        return GtnPlanResult(Status.OPTIMAL, "explicit", names.tasks_of(r.witness), r.value, stats=stats,
                             reason="exhaustive explicit-state search" + _dead_cycles(stats))
    if r.verdict is Verdict.NOT_VALID:
        return GtnPlanResult(Status.INFEASIBLE, "explicit", stats=stats,
                             reason="exhaustive search: no reachable state satisfies the goal" + _dead_cycles(stats))
    reason = r.reason
    if timeout is not None and reason and reason.startswith("timeout of "):
        # worded as the other GTN engines word it ("time limit of T s reached", T as given)
        reason = f"time limit of {timeout:g} s reached" + reason.partition(" reached")[2]
    if r.witness is not None:  # the best goal run met before the limit, where the search hands it over
        full = names.tasks_of(r.witness)
        try:
            rp = replay_gtn(gtn, full, deadline)
            if rp.ok:
                plan, rp = _replayed_run(gtn, full, rp.lambda_, deadline, whole=rp)
                return GtnPlanResult(Status.FEASIBLE, "explicit", plan, rp.lambda_, stats=stats, replay=rp,
                                     reason=f"{reason}: the best plan found, optimality not proven")
        except TimeUp:
            reason = (f"{reason}; the best run found ({len(full):,} task executions) was not replayed within "
                      f"the limit, so it is not printed")
    return GtnPlanResult(Status.UNKNOWN, "explicit", stats=stats, reason=reason)


def _dead_cycles(stats: Stats) -> str:
    """What an exhaustive answer left out: the states of cycles gaining Λ after which the end is out of reach."""
    n = stats.extra.get("pump_pruned_states")
    return (f"; not expanded: {n:,} state{'s' if n > 1 else ''} on a cycle that gains Λ, from which the end is out "
            "of reach") if n else ""


@dataclass(frozen=True)
class GtnUnboundedResult(GtnPlanResult):
    """The explicit engine's answer where Λ has no maximum (:mod:`gravitas_smt.explicit.unbounded`): ``feasible``
    with the lasso plan (the prefix, the cycle once, the way to the end), and in the report ``"unbounded": true``
    and the ``cycle`` (its tasks, where the plan enters it, Λ gained per round)."""

    cycle: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {**super().as_dict(), "unbounded": True, "cycle": dict(self.cycle)}


def _unbounded_plan(gtn: GTN, names, pump: dict, stats: Stats) -> GtnUnboundedResult:
    """The explicit search's proven pump of Λ (``stats.extra["unbounded"]``, events) as a GTN answer, by task."""
    prefix, cycle, suffix = (names.tasks_of(tuple(pump[k])) for k in ("prefix", "cycle", "suffix"))
    gain = pump["gain_per_round"]
    if not prefix:
        where = "from the start"
    elif len(prefix) <= 6:
        where = f"from the state after {', '.join(prefix)}"
    else:
        where = f"from the state after the first {len(prefix)} task executions"
    shown = ", ".join(cycle) if len(cycle) <= 6 else f"{', '.join(cycle[:4])}, ... ({len(cycle)} tasks)"
    first, last = len(prefix) + 1, len(prefix) + len(cycle)
    steps = f"step {first}" if first == last else f"steps {first}-{last}"
    lam = "Λ" if gtn.objective == "Lambda" else gtn.objective
    rounds = pump.get("rounds", 0)
    if rounds:  # the end needs more rounds first than a plan can be written out with: no plan printed
        n = len(prefix) + (rounds + 1) * len(cycle) + len(suffix)
        cyc = {"start": len(prefix), "tasks": list(cycle), "gain_per_round": gain, "events": list(pump["cycle"]),
               "rounds": rounds + 1}
        reason = (f"{lam} is unbounded: repeating {shown}, {gain:+d} each time, {where}, and after {rounds + 1:,} "
                  f"rounds the end is reachable and stays so: no plan is best. That plan ({n:,} task executions) "
                  "is not written out")
        return GtnUnboundedResult(Status.UNKNOWN, "explicit", stats=stats, reason=reason, cycle=cyc)
    reason = (f"{lam} is unbounded: repeating {shown}, {gain:+d} each time, {where}, and the end stays reachable: "
              f"no plan is best. The plan goes round once ({steps}); each further round adds {gain}")
    plan = (*prefix, *cycle, *suffix)
    rp = replay_gtn(gtn, plan)
    if not rp.ok:
        raise InternalError(f"the unbounded cycle's plan does not replay on the GTN: step {rp.failed_at}: {rp.reason}")
    cyc = {"start": len(prefix), "tasks": list(cycle), "gain_per_round": gain, "events": list(pump["cycle"])}
    return GtnUnboundedResult(Status.FEASIBLE, "explicit", plan, rp.lambda_, stats=stats, reason=reason, replay=rp,
                              cycle=cyc)


def _fired_again(gtn: GTN, exc: ModelError) -> ModelError:
    """A task's fault that names no part (the maxsat encoding's "task tick: n = 3 is outside ...", its trace the
    tasks up to the faulting one) fired again on the GTN semantics (:meth:`~gravitas_smt.gtn.semantics._Steps.fire`),
    which names the part as the explicit engine does; ``exc`` itself where the trace does not end in that fault."""
    from .gtn.semantics import _Steps, resolve

    if exc.part_of is not None or not exc.trace:
        return exc
    g = resolve(gtn)
    by_label = {t.label: t for t in g.tasks.values() if t.primitive}
    by_name = {t.name: t for t in g.tasks.values() if t.primitive}  # the maxsat encoding's trace names tasks
    table = by_label if all(x in by_label for x in exc.trace) else by_name
    if any(x not in table for x in exc.trace):
        return exc
    tasks = [table[x] for x in exc.trace]
    try:
        _fire_all(_Steps(g), tasks, tuple(t.label for t in tasks))
    except ModelError as named:
        return named if len(named.trace) == len(exc.trace) else exc
    return exc


def _fire_all(steps, tasks: list, trace: tuple[str, ...]):
    """``tasks`` fired in turn from the initial values, the ``k``-th with ``trace[:k]`` as the run before it (a
    fault's trace: the error paths here, where a plan is short); the values after them, None where a guard fails."""
    v = steps.layout.initial()
    for k, t in enumerate(tasks):
        v = steps.fire(t, v, tuple(trace[:k]))
        if v is None:
            return None
    return v


def _named_fault(gtn: GTN, model, names, exc: ModelError) -> ModelError:
    """A fault the explicit search met in the GTN's generated CSP# (its span points there: ``<input>:8:42``) as
    the GTN semantics names it (``task a: effect 1:1: ...``, :meth:`~.gtn.semantics._Steps.fire`): the task is the
    one whose event the span's line fires, fired again after the search's trace; ``exc`` itself where that fails."""
    import re

    from .gtn.semantics import _Steps, resolve

    lines = model.text.splitlines()
    if exc.span is None or not 0 < exc.span.line <= len(lines):
        return exc
    line = lines[exc.span.line - 1]
    hit = [t for t, ev in names.event.items() if re.search(rf"(?<![\w.]){re.escape(ev)}(?![\w.])", line)]
    try:
        prefix = names.tasks_of(exc.trace)
    except KeyError:
        return exc
    if len(hit) != 1:
        return exc
    g = resolve(gtn)
    steps = _Steps(g)
    labels = tuple(g.tasks[t].label for t in prefix)  # a fault's trace is of events, the faulting one's too
    try:
        v = _fire_all(steps, [g.tasks[t] for t in prefix], labels)
        if v is None:
            return exc
        steps.fire(g.tasks[hit[0]], v, labels)
    except ModelError as named:
        return named
    return type(exc)(f"task {hit[0]}: {exc.message}", None, (*exc.trace, names.event[hit[0]]))


#: how the task-level fault check says that it ran out of time (:meth:`~.encode.task_smt.TaskSMT.check_faults`)
FAULTS_UNDECIDED = "could not decide within the time limit"


@dataclass(frozen=True)
class GtnCertificate:
    """The certificate over a GTN's compiled system (:func:`certify_gtn`): the plan as task names (replayed),
    its Λ, whether Z3 proved it optimal, the certificate's statistics."""

    plan: tuple[str, ...]
    lambda_: int
    proven: bool
    stats: dict
    replay: GtnReplay | None = None  # the plan's replay


def certify_gtn(gtn: GTN, deadline: float | None = None) -> GtnCertificate | str:
    """:func:`gravitas_smt.encode.certificate.certify` on the GTN's compiled model, as ``check --engine smt`` runs it.

    :func:`gravitas_smt.encode.query.certify_model`, the set-up ``check`` shares: the transition system of the
    model's assertion (``reaches goal with max(Lambda)``), its large-block system for the goal and Λ, the gains
    bound of the original. ``deadline`` is a :func:`time.monotonic` instant. The run found is mapped to task
    names (:meth:`~gravitas_smt.gtn.to_csp.CspNames.tasks_of`), without the tasks at its end that
    change neither the goal nor Λ (the root's own transition, say), and replayed (:func:`replay_gtn`;
    a run that does not replay is an :class:`~gravitas_smt.errors.InternalError`). A string says why
    there is no certificate.
    """
    from .encode.query import certify_model
    from .gtn.pipeline import gtn_model_and_names

    model, names = gtn_model_and_names(gtn)
    try:  # under the deadline: the set-up (large blocks, gains bound) ticks the budget, the search its deadline
        with budget.limited(None if deadline is None else max(0.0, deadline - time.monotonic())):
            mc = certify_model(model, model.assertions[0], deadline)
    except OptionError as exc:
        return str(exc)
    except budget.LimitReached as exc:  # its share of the limit, not the limit asked for: name the stage only
        return f"the time limit was reached while {exc.where}" if exc.where else f"time limit: {exc.reason}"
    c, system, ts = mc.certificate, mc.system, mc.query.ts
    if isinstance(c, str):
        return c
    plan, rp = _replayed_run(gtn, names.tasks_of(c.trace), c.value)
    if not rp.ok or rp.lambda_ != c.value:
        raise InternalError(f"the certificate's run does not replay with Λ {c.value}: "
                            f"{rp.reason or f'Λ {rp.lambda_}'} (step {rp.failed_at})")
    stats = {k: v for k, v in c.stats.items() if k != "checks"}
    if system is not ts:
        stats |= {"block_edges": len(system.edges), "eliminated_locations": len(system.eliminated)}
    return GtnCertificate(plan, c.value, c.proven, stats, rp)


def _replayed_run(gtn: GTN, full: tuple[str, ...], value: int, deadline: Deadline = NEVER,
                  whole: GtnReplay | None = None):
    """A search's run ``full`` (task names) cut after its goal (:func:`_trimmed`) where the cut run still replays
    with Λ ``value``, else whole (the hierarchy does not stop there), and its replay: ``(plan, replay)``.
    ``whole``: the replay of ``full`` where the caller has made it (not made again)."""

    def replayed(plan):
        return whole if whole is not None and plan == full else replay_gtn(gtn, plan, deadline)

    plan = _trimmed(gtn, full, value, deadline)
    rp = replayed(plan)
    if plan != full and not (rp.ok and rp.lambda_ == value):
        plan, rp = full, replayed(full)
    return plan, rp


def _trimmed(gtn: GTN, tasks: tuple[str, ...], value: int, deadline: Deadline = NEVER) -> tuple[str, ...]:
    """The run may go on past its goal: its shortest prefix that ends, on the GTN semantics, with the goal
    holding and Λ ``value`` after every longer prefix too (one pass; :func:`replay_gtn` then checks it whole)."""
    from .gtn.semantics import _Steps, resolve

    g = resolve(gtn)
    steps = _Steps(g)
    v = steps.layout.initial()
    ends = []  # per prefix length: the goal holds with Λ value
    ends.append(steps.holds(g.goal, v) and int(steps.value(g.objective, v)) == value)
    for k, name in enumerate(tasks):
        deadline.check()
        w = _fire(steps, g.tasks[name], v, tasks, k) if name in g.tasks else None
        if w is None:
            return tasks
        v = w
        ends.append(steps.holds(g.goal, v) and int(steps.value(g.objective, v)) == value)
    k = len(tasks)
    while k > 0 and ends[k - 1]:
        k -= 1
    return tasks[:k]


def smt_engine(gtn: GTN, *, timeout: float | None = None, horizon: int | None = None,
               method: str = "loop", warm_start: bool = True, window: bool = True,
               arcs: bool = False, solver: str = "fd", certificate: bool = True,
               pruning: Callable | None = None, constraints: Callable | None = None,
               incumbent: Callable | None = None, groups: Callable | None = None) -> GtnPlanResult:
    """The certificate, then the task-level Z3 encoding; ``optimal`` only when proven.

    ``certificate`` (first, at most :data:`~.encode.certificate.CERTIFICATE_SHARE` of ``timeout``):
    :func:`certify_gtn`, the inductive invariant ``check --engine smt`` proves on the GTN's CSP# model;
    when Z3 proves it, that is the answer (``stats.search`` says so, ``stats.extra["certificate"]`` has
    its statistics). It
    answers the question without a plan-length bound, so it is not tried when ``horizon`` cuts the
    plans below the complete bound (the question is then the best within ``horizon``). Otherwise the
    task-level loop runs in the time left, from the certificate's replayed run when it beats the
    greedy plan (``warm_start``: start from the greedy plan at all). ``certificate=False``: the
    task-level loop alone. A time limit met before the task-level search (the fault check
    unfinished) gives the best replayed plan in hand as ``feasible``, or ``unknown``.
    The providers ``pruning`` and ``constraints`` constrain the task-level encoding only; the
    certificate works on the model itself and is tried with them too (sound either way: it proves
    over every run of the model, a superset of what they keep).

    ``window``: exclude consecutive task executions that another order does at least as well
    (:mod:`gravitas_smt.encode.window_dominance`; only where its monotonicity proof holds).
    ``method``: ``loop`` (``Λ > best``) or ``optimize``; ``solver``: the loop's solver, ``fd``
    (Z3's finite-domain solver where every integer is bounded, else the default one) or ``lia``;
    ``arcs``: add the arc relaxation's rows (:mod:`gravitas_smt.encode.step_arcs`; off: slower
    where measured, docs/decisions/2026-12-17-task-arcs.md).
    ``pruning``, ``constraints``, ``incumbent``, ``groups``: a front end's providers (the module docstring).
    """

    if method not in METHODS:  # before the certificate, which might answer without the loop
        raise OptionError(f"unknown smt method {method!r}; choose one of {', '.join(METHODS)}")
    if solver not in SOLVERS:
        raise OptionError(f"unknown smt solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    t0 = time.process_time()
    start = time.monotonic()
    prob = task_problem(gtn, horizon)
    if pruning is not None:
        prob = pruning(prob)
    cert: GtnCertificate | str | None = None
    if certificate and (horizon is None or prob.complete):
        from .encode.certificate import CERTIFICATE_SHARE  # here: the module and its own imports take 0.1-0.3 s

        cert = certify_gtn(gtn, None if timeout is None else start + CERTIFICATE_SHARE * timeout)
        if isinstance(cert, GtnCertificate) and cert.proven:
            return _certified(cert, t0)
    elif certificate:
        cert = f"not tried: the horizon {horizon} is not a complete bound, the question is the best within it"
    # the greedy walk within the horizon (every incumbent is a plan of the question asked: at most K steps)
    inc = _greedy_incumbent(gtn, prob, None if timeout is None else start + timeout) if warm_start else None
    where = "the greedy plan"
    if isinstance(cert, GtnCertificate) and (inc is None or cert.lambda_ > inc[1]) \
            and _executions(prob, cert.plan) <= prob.horizon:  # not a plan of the question "within K"
        inc, where = (cert.plan, cert.lambda_), "the certificate's run"
    given_note = ""
    # the replays made here (the certificate's run, the front end's plan), handed with the answer to plan_gtn
    replays = {cert.plan: cert.replay} if isinstance(cert, GtnCertificate) and cert.replay is not None else {}
    if incumbent is not None:
        given, given_note, rp = _given_incumbent(gtn, prob, incumbent, None if timeout is None else start + timeout)
        if rp is not None:
            replays[rp.tasks] = rp
        if given is not None and (inc is None or given[1] > inc[1]):
            inc, where = given, "the front end's plan"
    note = None if cert is None else (
        cert if isinstance(cert, str) else f"not proven: {cert.stats.get('failed', 'no proof')}")
    unproven = "" if note is None else f"; the certificate: {note}"
    start_note = ("" if inc is None else f", from {where} (Λ {inc[1]})") + given_note
    extra: dict[str, Any] = {}
    if cert is not None:
        extra["certificate"] = cert if isinstance(cert, str) else {**cert.stats, "lambda": cert.lambda_}

    def left() -> float | None:
        return None if timeout is None else timeout - (time.monotonic() - start)

    def unfinished(why: str) -> GtnPlanResult:
        # the task-level part did not get as far as its fault check: the best replayed run in hand, no claim
        stats = Stats(engine="smt", seconds=time.process_time() - t0, peak_memory_bytes=_peak_rss(),
                      search=f"z3 {method}, stopped before its search{start_note}"
                      + (f"; the certificate first: {note}" if note else ""), extra=extra)
        if inc is None:
            return GtnPlanResult(Status.UNKNOWN, "smt", stats=stats,
                                 reason=f"time limit before any plan: {why}{unproven}")
        return GtnPlanResult(Status.FEASIBLE, "smt", inc[0], inc[1], stats=stats, replay=replays.get(tuple(inc[0])),
                             reason=f"time limit: {why}; the best replayed plan, optimality not proven{unproven}")

    if timeout is not None and left() <= 0:
        return unfinished("no time left for the task-level encoding")
    try:  # the encoding's construction (the data state, built by the fault check) ticks the budget
        with budget.limited(None if timeout is None else max(0.0, left())):
            enc = TaskSMT(prob, window=window, arcs=arcs, solver=solver,
                          groups=None if groups is None else groups(prob))
            enc.check_faults(None if timeout is None else max(0.001, left()))
    except budget.LimitReached as exc:
        return unfinished(f"{exc.where or 'the task-level encoding'} did not finish")
    except ModelError as exc:
        if exc.trace or not str(exc).startswith(FAULTS_UNDECIDED):  # a fault found is the model's error
            raise _fired_again(gtn, exc) from None
        return unfinished("the task-level check for faults did not finish")
    if constraints is not None:  # into the search only (the fault check covers every attempt)
        enc.extra = constraints(enc)  # part of the search's base (TaskSMT.base)
    try:  # its analyses (window dominance, step ranges) and the search's encoding tick the budget too
        with budget.limited(None if timeout is None else max(0.0, left())):
            best, proven, st = enc.solve(method, None if timeout is None else max(0.001, left()), inc)
    except budget.LimitReached as exc:
        return unfinished(f"{exc.where or 'the task-level search'} did not finish")
    extra |= {"models": st["models"], **({"window_dominance": st["window_dominance"]}
                                         if "window_dominance" in st else {}), "faults": enc.fault_stats}
    stats = Stats(engine="smt", seconds=time.process_time() - t0, horizon=prob.horizon,
                  bound=prob.horizon if prob.complete else None, bound_reason=prob.bound_reason,
                  variables=st["variables"], clauses=st["clauses"], encode_seconds=st["encode_seconds"],
                  solve_seconds=st["solve_seconds"], peak_memory_bytes=_peak_rss(),
                  search=f"z3 {method}" + (f" ({st['solver']})" if method == "loop" else "") + start_note
                  + _window_note(st.get("window_dominance"))
                  + (f"; the certificate first: {note}" if note else ""),
                  extra=extra)
    within = "" if prob.complete else f" within {prob.horizon} task executions"
    if best is None:
        if proven:
            status = Status.INFEASIBLE if prob.complete else Status.UNKNOWN
            why = (f"no plan within the complete bound: {prob.bound_reason}" if prob.complete
                   else f"no plan{within} ({prob.bound_reason})")
            return GtnPlanResult(status, "smt", stats=stats, reason=why)
        return GtnPlanResult(Status.UNKNOWN, "smt", stats=stats, reason="time limit before any plan" + unproven)
    if proven and prob.complete:
        return GtnPlanResult(Status.OPTIMAL, "smt", best[0], best[1], stats=stats, replay=replays.get(tuple(best[0])),
                             reason=f"proven over every plan: {prob.bound_reason}")
    why = (f"best{within}" if proven else "time limit: best plan found, optimality not proven") + unproven
    return GtnPlanResult(Status.FEASIBLE, "smt", best[0], best[1], stats=stats, reason=why,
                         replay=replays.get(tuple(best[0])))


def _given_incumbent(gtn: GTN, prob, incumbent: Callable, deadline: float | None):
    """A front end's ``incumbent`` (the module docstring) replayed: ``((tasks, Λ) or None, a note for the
    search's statistics, the replay or None)``. Never trusted: a plan that does not replay, replays with another
    Λ than its maker claims, or has more executions than the horizon is not used, and the note says why. The
    replay (the model's build included) runs under ``deadline`` (a :func:`time.monotonic` instant): one not done
    by then is not used either, so that the engine answers at its limit."""
    got = incumbent(deadline)
    if got is None:
        return None, ", the front end gave no plan", None
    plan, claimed = (got[0], got[1]) if len(got) == 2 and isinstance(got[1], int) else (tuple(got), None)
    plan = tuple(plan)
    left = None if deadline is None else max(0.0, deadline - time.monotonic())
    try:
        with budget.limited(left):
            rp = replay_gtn(gtn, plan, Deadline(left))
    except (TimeUp, budget.LimitReached):
        return None, ", the front end's plan not replayed within the time limit", None
    if not rp.ok:
        return None, f", the front end's plan rejected (it does not replay: step {rp.failed_at}: {rp.reason})", None
    if claimed is not None and claimed != rp.lambda_:
        return None, f", the front end's plan rejected (Λ {claimed} claimed, the replay gives {rp.lambda_})", None
    if _executions(prob, plan) > prob.horizon:
        return None, (f", the front end's plan rejected (more task executions than the horizon "
                      f"{prob.horizon})"), None
    return (plan, rp.lambda_), "", rp


def _executions(prob, plan: tuple[str, ...]) -> int:
    """The task executions of ``plan`` as the horizon counts them (trivial transitions ride on the next step)."""
    from .encode.task_level import _trivial

    return sum(1 for t in plan if not _trivial(prob.gtn.tasks[t]))


def _certified(cert: GtnCertificate, t0: float) -> GtnPlanResult:
    """The answer of a proven certificate (:func:`certify_gtn`)."""
    from .encode.certificate import SEARCH, proof_reason

    st = cert.stats
    proof = proof_reason(st, " of the model")
    why = "proven over every plan: " + proof
    # as check --engine smt states it: the bound is the invariant's one step, and the proof is its reason
    stats = Stats(engine="smt", seconds=time.process_time() - t0, horizon=1, bound=1, bound_reason=proof,
                  states=st.get("expanded"),
                  transitions=st.get("transitions"), variables=st.get("variables"),
                  encode_seconds=st.get("search_seconds"), solve_seconds=st.get("proof_seconds"),
                  peak_memory_bytes=_peak_rss(), search=SEARCH,
                  extra={"certificate": st})
    return GtnPlanResult(Status.OPTIMAL, "smt", cert.plan, cert.lambda_, stats=stats, reason=why, replay=cert.replay)


def _window_note(w: dict | None) -> str:
    if w is None:
        return ""
    if not w["sound"]:
        return f", no window dominance ({w['reason']})"
    return f", {w['exclusions']} window-dominance exclusions"


#: the maxsat engine first runs the certificate's search for a replayed plan, whose Λ the linear search
#: then only has to prove (one unsat call where the search found the optimum:
#: docs/decisions/2026-12-17-maxsat-certificate.md)
MAXSAT_SEARCH = True
#: ... and proves that plan optimal by the SAT certificate checked case by case (:mod:`.encode.maxsat_cases`)
#: before the linear search (docs/decisions/2026-12-17-maxsat-cases.md)
MAXSAT_CASES = True
#: the share of ``timeout`` the maxsat engine gives that search (and the SAT certificates): all of it. It is the
#: path that answers without a limit (pipeline(8, 0): optimal in 0.26 s); at 0.5 a loaded machine missed it under
#: ``--timeout 1`` and fell to the linear search, whose encoding alone (1.2 s there) is built in one piece that
#: cannot be interrupted: unknown after 4.1 s where no limit gave optimal in 0.8 s. The linear search runs in the
#: time left when the certificate fails for another reason than the limit.
MAXSAT_SEARCH_SHARE = 1.0
#: the most seconds of the limit (at most 10% of it) the maxsat engine's stages leave for the greedy walk, which
#: runs only where they stop or fail (0.005-0.02 s on pipeline(6..30): walked first, it cost 2-4% where the
#: certificate answers in 0.2 s)
MAXSAT_GREEDY_RESERVE = 0.25
#: the most seconds of that share the search leaves for the replay of the run it found (at most 10% of the
#: share): the search reads the clock every 256 states, 0.1-0.25 s apart on pipeline(30, 1)
MAXSAT_REPLAY_RESERVE = 0.5


def maxsat_engine(gtn: GTN, *, timeout: float | None = None, horizon: int | None = None,
                  pruning: Callable | None = None, encoding: dict | None = None,
                  search: bool = MAXSAT_SEARCH, cases: bool = MAXSAT_CASES,
                  certificate: bool = False, concrete: bool | None = None) -> GtnPlanResult:
    """The certificate's search proven by PySAT, else the task-level encoding as weighted MaxSAT; ``optimal`` only
    when proven.

    ``search`` (only where the horizon is the complete bound): first the best-first search of the certificate
    (:func:`gravitas_smt.encode.maxsat_cert.propose` on the GTN's CSP# model); its run, mapped to task names and
    replayed, is the plan to prove. ``cases`` (with ``search``): the SAT certificate case by case
    (:func:`gravitas_smt.encode.maxsat_cases.prove`): PySAT proves, over one step of the task-level encoding, that
    every state the search's rows dominate steps into them or under the bound, and the base, faults and goal; the
    bound's own step is checked per leaf by exact arithmetic; when it holds, that is the answer (``stats.search``
    says so, the ``proof:`` line says what proved what). Otherwise the plan is the linear search's incumbent: the
    search starts at "Λ > the incumbent's", so where the incumbent is optimal the one unsat call over the horizon
    is the proof. ``concrete`` (None: :data:`~.encode.maxsat_cases.CONCRETE`): the certificate's rows checked
    concretely from the task outcomes' successors (each outcome's SAT lemma), False: one SAT query per row.
    ``certificate``: before that, the SAT certificate as one query per obligation
    (:func:`gravitas_smt.encode.maxsat_cert.prove`, slower). ``pruning``: a front end's provider (the module
    docstring); ``encoding``: options of :class:`~.encode.task_maxsat.TaskMaxSAT` (the benchmark's variants).

    Under a ``timeout``, where no certificate proves the plan, the engine goes on from the best plan in hand,
    as smt does: the certificate's search's run (its best run met where the search stops at the limit too) or
    the greedy plan within the horizon (:func:`_greedy_incumbent`, walked only then, in the last
    :data:`MAXSAT_GREEDY_RESERVE` of the limit that the stages leave it), whichever is better; the linear search
    starts above it. A run stopped before or in the linear search answers ``feasible`` with the best of these
    and the linear search's models ("optimality not proven", with the stage the limit stopped), or ``unknown``
    without any; ``optimal`` only when proven. The plan is replayed by :func:`plan_gtn` before it is printed.
    """
    from .encode.task_maxsat import TaskMaxSAT

    t0 = time.process_time()
    start = time.monotonic()
    prob = task_problem(gtn, horizon)
    if pruning is not None:
        prob = pruning(prob)
    extra, inc_replay, inc, where = {}, None, None, ""
    # the stages' own limit: the greedy walk, wanted only where they stop (or fail), gets the rest
    limit = None if timeout is None else timeout - min(MAXSAT_GREEDY_RESERVE, 0.1 * timeout)

    def left(floor: float) -> float | None:  # the stages' seconds left, at least ``floor`` (None: no limit)
        return None if limit is None else max(floor, limit - (time.monotonic() - start))

    def greedy() -> None:  # the incumbent where no proof came (without a limit none is needed: nothing stops)
        nonlocal inc, where, inc_replay
        # by the limit, or (where a stage ran past its own) in a short walk after it: 5-20 ms on pipeline(30, s)
        walked = None if timeout is None else _greedy_incumbent(
            gtn, prob, max(start + timeout, time.monotonic() + min(MAXSAT_GREEDY_RESERVE, 0.1 * timeout)))
        if walked is not None and (inc is None or walked[1] > inc[1]):
            inc, where, inc_replay = walked, "the greedy plan", None

    def started() -> str:
        return "" if inc is None else f", from {where} (Λ {inc[1]})"

    def stopped(why: str) -> GtnPlanResult:
        # the limit met before the linear search: the best replayed plan in hand, or nothing; no claim
        greedy()
        stats = Stats(engine="maxsat", seconds=time.process_time() - t0, peak_memory_bytes=_peak_rss(),
                      search="pysat linear search, not started" + started() + note, extra=extra)
        if inc is None:
            return GtnPlanResult(Status.UNKNOWN, "maxsat", stats=stats, reason=f"time limit before any plan: {why}")
        return GtnPlanResult(Status.FEASIBLE, "maxsat", inc[0], inc[1], stats=stats, replay=inc_replay,
                             reason=f"time limit: {why}; the best replayed plan ({where}), optimality not proven")

    note = ""
    try:  # its leaves and invariants tick the budget: minutes on some models, before any other check of the limit
        with budget.limited(left(0.0)):
            enc = TaskMaxSAT(prob, **{**(encoding or {}), "unroll": False})
    except budget.LimitReached as exc:
        return stopped(f"{exc.where or 'the maxsat encoding'} did not finish")
    if (search or certificate) and prob.complete and enc.method == "lsu":
        deadline = None if timeout is None else start + MAXSAT_SEARCH_SHARE * limit
        found = _maxsat_proposal(gtn, deadline)
        if isinstance(found, str):
            note = f"; the certificate's search: {found}"
        else:
            from .encode import maxsat_cert
            from .encode.certificate import Stopped

            prop, names, plan, rp = found
            inc, inc_replay, where = (plan, prop.opt), rp, "the certificate's search's plan"
            if isinstance(prop, Stopped):  # its best run at the limit: an incumbent, nothing to prove
                note = f"; the certificate's search: {prop.why}"
            else:
                extra["search"] = prop.stats
            from .encode import maxsat_cases

            provers = [] if isinstance(prop, Stopped) else (
                ([("cases", maxsat_cases)] if cases and search else [])
                + ([("certificate", maxsat_cert)] if certificate else []))
            for key, prover in provers:
                kw = {"concrete": concrete} if key == "cases" and concrete is not None else {}
                ok, cst = prover.prove(enc, prop, names.tasks_of, deadline, **kw)
                extra[key] = cst
                if ok:
                    proof = prover.proof_reason({**prop.stats, **cst})
                    stats = Stats(engine="maxsat", seconds=time.process_time() - t0, horizon=1, bound=1,
                                  bound_reason=proof, states=prop.stats["expanded"],
                                  transitions=prop.stats["transitions"], variables=cst.get("variables"),
                                  clauses=cst.get("clauses"), encode_seconds=prop.stats["search_seconds"],
                                  solve_seconds=cst.get("proof_seconds"), peak_memory_bytes=_peak_rss(),
                                  search=maxsat_cert.SEARCH, extra=extra)
                    return GtnPlanResult(Status.OPTIMAL, "maxsat", plan, prop.opt, stats=stats, replay=rp,
                                         reason="proven over every plan: " + proof)
                note += f"; the SAT certificate{' case by case' if key == 'cases' else ''}: " \
                        f"{cst.get('failed', 'not proven')}"

    if timeout is not None and time.monotonic() - start >= limit:
        # its encoding is built in one piece that cannot be interrupted: not started once the limit has passed
        return stopped("no time left for the linear search")
    greedy()  # the linear search starts above it (where the certificate's search gave no plan)
    try:  # the unrolling (its window dominance and steps) ticks the budget, the solver calls get the time left
        with budget.limited(left(0.0)):
            enc.check_faults(left(0.001))
    except budget.LimitReached as exc:
        return stopped(f"{exc.where or 'the maxsat encoding'} did not finish")
    except ModelError as exc:
        if exc.trace or not str(exc).startswith(FAULTS_UNDECIDED):  # a fault found is the model's error
            raise _fired_again(gtn, exc) from None
        return stopped("the check for faults did not finish")
    best, proven, st = enc.solve(left(0.001), incumbent=None if inc is None else inc[1])
    if inc is not None:
        extra["incumbent"] = st.get("incumbent")
        if best is None:
            best = inc
        st["search"] += f" ({where}, Λ {inc[1]})" + (
            ": no plan within the horizon beats it (the first call unsat)" if st.get("incumbent") == "optimal" else "")
    stats = Stats(engine="maxsat", seconds=time.process_time() - t0, horizon=prob.horizon,
                  bound=prob.horizon if prob.complete else None, bound_reason=prob.bound_reason,
                  variables=st["variables"], clauses=st["clauses"], encode_seconds=st["encode_seconds"],
                  solve_seconds=st["solve_seconds"], peak_memory_bytes=_peak_rss(), search=st["search"] + note,
                  extra={"soft_clauses": st["softs"], "models": st["models"], **extra})
    within = "" if prob.complete else f" within {prob.horizon} task executions"
    if best is None:
        if proven:
            return GtnPlanResult(Status.INFEASIBLE if prob.complete else Status.UNKNOWN, "maxsat", stats=stats,
                                 reason=f"no plan{within}: {prob.bound_reason}")
        return GtnPlanResult(Status.UNKNOWN, "maxsat", stats=stats, reason="time limit before any plan")
    if not proven:
        return GtnPlanResult(Status.FEASIBLE, "maxsat", best[0], best[1], stats=stats, replay=inc_replay,
                             reason="time limit: best plan found, optimality not proven")
    if prob.complete:
        return GtnPlanResult(Status.OPTIMAL, "maxsat", best[0], best[1], stats=stats, replay=inc_replay,
                             reason=f"proven over every plan: {prob.bound_reason}")
    return GtnPlanResult(Status.FEASIBLE, "maxsat", best[0], best[1], stats=stats, reason=f"best{within}",
                         replay=inc_replay)


def _greedy_incumbent(gtn: GTN, prob, deadline: float | None) -> tuple[tuple[str, ...], int] | None:
    """An engine's first incumbent: :func:`greedy_plan` within ``prob``'s horizon by ``deadline`` (a
    :func:`time.monotonic` instant), ``(tasks, Λ)``, or None where the walk meets no goal or its plan has more
    task executions than the horizon (no plan of the question "within K"). Un-trusted: :func:`plan_gtn` replays
    whatever plan is answered. smt's warm start and maxsat's incumbent where no certificate proves."""
    inc = greedy_plan(gtn, max_steps=prob.horizon, deadline=deadline)
    return None if inc is None or _executions(prob, inc[0]) > prob.horizon else inc


def _maxsat_proposal(gtn: GTN, deadline: float | None):
    """The certificate's search on ``gtn``'s CSP# model (:func:`~.encode.maxsat_cert.propose`) with its run as task
    names, replayed: ``(proposal, names, plan, replay)``, or why there is none (a run that does not replay is none).
    The proposal is a :class:`~.encode.certificate.Stopped` where the search stopped after a goal state (its best
    run, nothing to prove). The model, the search's set-up analyses (which tick the budget opened here) and the
    search keep ``deadline`` (a :func:`time.monotonic` instant); the replay of the run found too, or takes at most
    :data:`MAXSAT_REPLAY_RESERVE` past it where the search ran over (it reads the clock every 256 states)."""
    from .encode.maxsat_cert import propose
    from .encode.query import compile_query
    from .gtn.pipeline import gtn_model_and_names

    left = None if deadline is None else max(0.0, deadline - time.monotonic())
    # the search stops a little before the budget, so that its best run met is replayed within the limit
    # (a tick of the budget first, in the lazily compiled model say, would lose the run)
    search_by = None if deadline is None else deadline - min(MAXSAT_REPLAY_RESERVE, 0.1 * left)
    try:
        with budget.limited(left):
            model, names = gtn_model_and_names(gtn)
            try:
                prop = propose(compile_query(model, model.assertions[0]), search_by, runs=True)
            except GravitasError as exc:  # a model the search cannot take: the linear search alone answers
                return str(exc)
    except budget.LimitReached as exc:  # its share of the limit: name the stage only
        return f"the time limit was reached while {exc.where}" if exc.where else f"time limit: {exc.reason}"
    if isinstance(prop, str):
        return prop
    try:
        full = names.tasks_of(prop.trace)
    except KeyError as exc:
        return f"the search's run has an event of no task: {exc}"
    try:  # by the deadline, or in a short time past it where the search ran over (it reads the clock every 256 states)
        plan, rp = _replayed_run(gtn, full, prop.opt, NEVER if deadline is None else Deadline(
            max(deadline - time.monotonic(), min(MAXSAT_REPLAY_RESERVE, 0.1 * left))))
    except TimeUp:
        return "the time limit was reached while replaying the search's run"
    if not rp.ok or rp.lambda_ != prop.opt:
        return f"the search's run does not replay with Λ {prop.opt}: {rp.reason or f'Λ {rp.lambda_}'}"
    return prop, names, plan, rp


#: the most task executions :func:`greedy_plan` takes when neither a step cap nor a proven plan-length bound is
#: given (a task that may repeat for ever, say: each step is a new state, so the walk would never end)
GREEDY_STEPS = 1_000


@dataclass(frozen=True)
class GreedyRun:
    """:func:`greedy_plan`'s walk: the best goal plan on it (None: none), its Λ, and why the walk stopped
    (``"end"``: nothing enabled or a state met again; ``"steps"``: the step cap; ``"time"``: the deadline)."""

    plan: tuple[str, ...] | None
    lambda_: int | None
    stopped: str
    steps: int
    capped_by_bound: bool = False  # the cap was the proven plan-length bound: no plan has more steps


def greedy_plan(gtn: GTN, *, max_steps: int | None = None, deadline: float | None = None) -> tuple[
        tuple[str, ...], int] | None:
    """An un-trusted greedy plan ``(tasks, Λ)`` or None: the best goal state met while always taking the locally
    best task (:func:`greedy_run`, whose docstring says where the walk stops)."""
    run = greedy_run(gtn, max_steps=max_steps, deadline=deadline)
    return None if run.plan is None else (run.plan, run.lambda_)


def greedy_run(gtn: GTN, *, max_steps: int | None = None, deadline: float | None = None) -> GreedyRun:
    """The greedy walk: from the current configuration and state execute the enabled task with the largest
    Λ gain over it and the best next task (a two-step look-ahead; ties: name order) until nothing is
    enabled, a state is met again, ``max_steps`` task executions (steps of the task automaton, trivial
    compound transitions riding on them, as ``--horizon`` counts) are taken, or the :func:`time.monotonic`
    instant ``deadline`` passes. Without ``max_steps`` the cap is the proven plan-length bound
    (:func:`~.encode.task_bound.task_bound`) where there is one, else :data:`GREEDY_STEPS`. The best state
    on the way where the goal holds is the answer; every plan it returns has at most the cap's steps. No
    claim of optimality.
    """
    from .encode.task_bound import task_bound
    from .encode.task_level import task_automaton
    from .gtn.semantics import _Steps, resolve

    g = resolve(gtn)
    by_bound = False
    if max_steps is None:
        max_steps = task_bound(g).horizon
        by_bound = max_steps is not None
        if max_steps is None:
            max_steps = GREEDY_STEPS
    aut = task_automaton(g)
    steps = _Steps(g)
    lam = steps.layout[g.objective].offset
    q, v, seq = aut.initial, steps.layout.initial(), []
    done: tuple[str, ...] = ()  # the labels of seq's tasks (a fault's trace), kept beside it
    best = (tuple(seq), int(v[lam])) if steps.holds(g.goal, v) else None

    def moves(q, v, done):  # done: the labels of the tasks fired so far (a fault's trace)
        for e in aut.successors(q):
            u, at = v, done
            for t in e.tasks:
                u = steps.fire(g.tasks[t], u, at) if u is not None else None
                at = (*at, g.tasks[t].label)
            if u is not None:
                yield e, u

    seen = set()
    taken, stopped = 0, "end"
    while (q, v) not in seen:
        if taken >= max_steps:
            stopped = "steps"
            break
        if deadline is not None and time.monotonic() >= deadline:
            stopped = "time"
            break
        seen.add((q, v))
        cands = []
        for e, u in moves(q, v, done):
            # the look-ahead only where a second step is still allowed
            ahead = max((w[lam] - u[lam] for _, w in moves(e.dst, u, (*done, *(g.tasks[t].label for t in e.tasks)))),
                        default=0) if taken + 1 < max_steps else 0
            cands.append((not steps.holds(g.goal, u), -(u[lam] - v[lam] + max(ahead, 0)), e.tasks, e.dst, u))
        if not cands:
            break
        cands.sort(key=lambda c: (c[1], c[2]))
        for c in cands:
            if not c[0] and (best is None or c[4][lam] > best[1]):
                best = ((*seq, *c[2]), int(c[4][lam]))
        _, _, tasks, q, v = cands[0]
        seq.extend(tasks)
        done = (*done, *(g.tasks[t].label for t in tasks))
        taken += 1
    return GreedyRun(None if best is None else best[0], None if best is None else best[1], stopped, taken,
                     by_bound and stopped == "steps")


def heuristic_engine(gtn: GTN, *, timeout: float | None = None, horizon: int | None = None) -> GtnPlanResult:
    """:func:`greedy_run` as an engine: ``feasible`` (never ``optimal``), or ``unknown``; ``timeout`` is the walk's
    deadline (its best goal plan so far is the answer when it passes), ``horizon`` its step cap (None: the
    default of :func:`greedy_run`)."""
    if horizon is not None and (isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 0):
        raise OptionError(f"horizon must be a non-negative integer, got {horizon!r}")
    t0 = time.process_time()
    run = greedy_run(gtn, max_steps=horizon, deadline=None if timeout is None else time.monotonic() + timeout)
    stats = Stats(engine="heuristic", seconds=time.process_time() - t0, peak_memory_bytes=_peak_rss(),
                  search="greedy on the immediate gain")
    cut = (f"; the walk stopped at the time limit ({timeout:g} s) after {run.steps} task executions"
           if run.stopped == "time" else
           f"; the walk stopped at its step cap ({run.steps} task executions)"
           if run.stopped == "steps" and not run.capped_by_bound else "")
    if run.plan is None:
        return GtnPlanResult(Status.UNKNOWN, "heuristic", stats=stats,
                             reason="the greedy planner found no plan" + cut)
    return GtnPlanResult(Status.FEASIBLE, "heuristic", run.plan, run.lambda_, stats=stats,
                         reason="un-trusted greedy planner: optimality not claimed" + cut)


#: engine name -> ``f(gtn, *, timeout=None, **options) -> GtnPlanResult``
GTN_ENGINES: dict[str, Engine] = {
    "explicit": explicit_engine,
    "smt": smt_engine,
    "maxsat": maxsat_engine,
    "heuristic": heuristic_engine,
}


def plan_gtn(gtn: GTN, engine: str = "smt", timeout: float | None = None, **options: Any) -> GtnPlanResult:
    """Plan ``gtn`` (``reaches goal with max(objective)``) with ``engine``; the plan has been replayed."""
    try:
        fn = GTN_ENGINES[engine]
    except KeyError:
        raise OptionError(f"unknown engine {engine!r} for a GTN; choose one of {', '.join(GTN_ENGINES)}") from None
    timeout = time_limit("timeout", timeout)  # NaN refused, infinity no limit: as plan's and the CLI's
    check_options(f"engine {engine!r}", fn, options)
    t0 = time.perf_counter()
    result = fn(gtn, timeout=timeout, **options)
    if result.plan is None:
        return replace(result, seconds=time.perf_counter() - t0)
    rp = result.replay  # the engine's own replay of this very plan, else one here
    if rp is None or rp.tasks != tuple(result.plan):
        rp = replay_gtn(gtn, result.plan)
    if not rp.ok:
        raise InternalError(f"engine {engine} reported a plan that does not replay: step {rp.failed_at}: {rp.reason}")
    if rp.lambda_ != result.lambda_:
        raise InternalError(f"engine {engine} reported lambda {result.lambda_}, the replay gives {rp.lambda_}")
    return replace(result, resources=dict(rp.resources), trace=rp.trace, seconds=time.perf_counter() - t0, replay=rp)
