"""``reaches C`` and ``reaches C with max/min(e)`` by bounded model checking with Z3.

One incremental solver holds the unrolling (:mod:`.unroll`) and grows it a
step at a time; the goal at step ``k`` is an assumption literal (pyPMT's
trick), so no constraint is ever retracted and learnt clauses carry over
between horizons. Because of the stutter step, "goal at step k" means "goal
within k steps".

Completeness — when does a horizon ``k`` cover every plan?

- a static bound from :func:`.bounds.ranking_bound` (a measure that strictly
  moves inside every cycle of the location graph), computed once;
- otherwise the recurrence diameter, checked as we deepen
  (:func:`.bounds.loop_free_bound`): no loop-free path of length ``k + 1``
  means every reachable state is reachable within ``k`` steps;
- at any horizon, a relaxed suffix (:mod:`.relaxed`, after OMTPlan): when
  not even a run with its guards dropped can go on from a state reachable
  within ``k`` steps to the goal (with a better objective value than the best
  found), no longer run can either (``relaxed=False`` turns it off).

With an objective and a static bound ``K`` (at most :data:`AT_ONCE_MAX`),
the ``K`` steps are encoded at once instead (``at_once=False`` deepens as
above): one solver, the goal at step ``K``, a ``Λ > best`` loop until
``unsat`` proves the last plan optimal. The intermediate horizons' proofs are
skipped, which is what the deepening spends its time on
(``docs/decisions/2026-12-16-bmc-complete-horizon.md``). A time limit met
there gives the best plan found, reported as not proven.

With an objective, before any unrolling, :mod:`.certificate` is tried: a
best-first search over the concrete states gives a candidate optimum and a
set of states, and Z3 proves over one step that they and the gains bound form
an inductive invariant that no better goal state satisfies (it gets at most
:data:`CERTIFICATE_SHARE` of the time left; when it fails, the search goes on as above with the
search's run, replayed, as the incumbent every plan must beat: the answer is
never worse than that run, and it is optimal only when the loop proves that
nothing beats it). The arc relaxation (:mod:`.arcs`, ``arcs=True``) is off: it measured
slower (``docs/decisions/2026-12-17-bmc-arcs.md``).

Until one holds, an unreachable goal is INCONCLUSIVE ("no witness within k
steps") and an optimum is reported as "optimal up to k steps"; only with a
complete horizon is NOT_VALID (proven) or the optimum final. An ``unknown``
from Z3 is INCONCLUSIVE (with an incumbent in hand, that plan, replayed, as a bounded answer),
never "no plan". Every witness is replayed on the
transition system (:func:`gravitas_smt.ts.replay.replay`) and its end state
checked against the goal before it is reported.

A step the interpreter would reject (division by zero, a write outside a
range) is excluded from plans; whether one is reachable within the horizon is
checked too, and raised as :class:`~gravitas_smt.errors.ModelError` with its
trace, as the explicit engine would. That check runs under the time limit as
well: when it does not finish, no exhaustive answer is given (INCONCLUSIVE, or
an optimum "up to k steps only"), since an unchecked fault could be the answer.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Protocol

import z3

from .. import budget
from ..deadline import Deadline, solver_time_left
from ..errors import InternalError, ModelError, OptionError
from ..lang.ast import Expr
from ..lang.interp import evaluate
from ..result import CheckResult, Stats, Verdict, peak_rss_bytes
from ..ts.gains import NoBound
from ..ts.replay import replay
from ..ts.system import TransitionSystem
from .arcs import analyse_arcs
from .block_dominance import WindowHook
from .blocks import derive, grace, timed_out
from .bounds import loop_free_bound, ranking_bound
from .certificate import CERTIFICATE_SHARE, Certificate, certify, proof_reason
from .certificate import SEARCH as CERTIFICATE_SEARCH
from .potential import GainsBound, gains_bound, potential
from .query import compile_query
from .relaxed import RelaxedSuffix
from .unroll import Unrolling
from .z3expr import as_bool, as_int

#: horizon at which deepening stops without a completeness argument
DEFAULT_MAX_HORIZON = 200
#: the largest static bound that is encoded at once (beyond it, deepening: a relaxed suffix may close earlier)
AT_ONCE_MAX = 64


class StepConstraints(Protocol):
    """Extra constraints on the steps of an unrolling: the extension point of :func:`bmc_reaches`.

    Called as ``hook(u, j)`` once for every step ``j`` whose transition
    ``j -> j + 1`` is in the solver (``j = 0, 1, ...`` in order), with ``u``
    the :class:`~.unroll.Unrolling` of the system searched (``u.system``: the
    large-block system when blocks are on). It returns Z3 constraints over
    steps ``0..j + 1`` only: the edge literals ``u.takes(i, e)`` (``e ==
    STUTTER``: step ``i`` stutters, and every later one then does too),
    ``u.loc(i)``, ``u.state(i)`` / ``u.var(name, i)`` for ``i <= j + 1``; so a
    window of ``w`` consecutive edges ends at step ``j``
    (``u.takes(j - w + 1, a), ..., u.takes(j, c)``). A hook may keep what it
    derives from ``u.system`` across calls.

    Soundness is the hook's: it may exclude a run of ``j + 1`` steps only when
    some run that it keeps, of at most ``j + 1`` steps (the stutter pads it),
    ends in a state from which every continuation of the excluded run is
    possible, ends with the goal holding whenever the excluded one's does, and
    with an objective no worse (dominance; faults are checked on a separate
    solver that sees no hook). Then every horizon keeps an optimal plan and
    every completeness argument stays valid. Witnesses are replayed whatever
    a hook says.
    """

    def __call__(self, u: Unrolling, j: int) -> Iterable[z3.BoolRef]: ...


def bmc_reaches(
    ts: TransitionSystem,
    goal: Expr,
    objective: Expr | None = None,
    sense: str | None = None,
    text: str = "reaches",
    *,
    timeout: float | None = None,
    max_horizon: int = DEFAULT_MAX_HORIZON,
    relaxed: bool = True,
    blocks: bool | None = None,
    prune: bool = True,
    at_once: bool = True,
    step_constraints: Sequence[StepConstraints] = (),
    dominance: bool = True,
    arcs: bool = False,
    certificate: bool = True,
) -> CheckResult:
    """Answer ``reaches goal [with sense(objective)]`` on ``ts`` by incremental BMC.

    The unrolling is of the large-block system for the goal and objective
    (:func:`.blocks.derive`; ``blocks=False`` unrolls ``ts`` itself, ``None``
    follows :func:`gravitas_smt.ts.blocks.large_blocks_enabled`), so horizons
    and bounds count block steps; the witness is the original's events. A model
    error met on the block system is answered again on ``ts``, so that the
    error (or the witness found before it) is the one of the original.
    ``prune`` bounds what the objective can still gain on the way of a better
    plan (:mod:`.potential`), inside the optimisation and the relaxed suffix
    of the deepening. ``at_once`` encodes a complete static horizon at once
    (module docstring). ``step_constraints`` are added on every step of the
    search (:class:`StepConstraints`: the contract a hook must keep). With an
    objective, ``dominance`` adds the window-dominance hook
    (:mod:`.block_dominance`; it adds nothing where it is not proven sound);
    the statistics say whether it forbade windows and how many.

    >>> from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, Location
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=4)])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),),
    ...     (Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=inc),))
    >>> odd = Binary(Op.EQ, Binary(Op.MOD, Name("x"), Const(2)), Const(1))
    >>> r = bmc_reaches(ts, odd, Name("x"), "max")
    >>> r.verdict.value, r.value, r.witness
    ('VALID', 3, ('inc', 'inc', 'inc'))
    """
    if sense not in (None, "max", "min"):
        raise OptionError(f"sense must be max or min, not {sense!r}")
    started = time.process_time()
    try:  # every stage under the time limit: the large blocks' proofs, the encoding (their ticks)
        with budget.limited(grace(timeout)):
            return _reaches(ts, goal, objective, sense, text, timeout, blocks, dominance,
                            (max_horizon, relaxed, prune, at_once, step_constraints, arcs, certificate))
    except budget.LimitReached as exc:
        return timed_out(text, "smt", exc, time.process_time() - started, timeout)


def _reaches(ts, goal, objective, sense, text, timeout, blocks, dominance, opts) -> CheckResult:
    max_horizon, relaxed, prune, at_once, step_constraints, arcs, certificate = opts
    t_begin = time.monotonic()
    system = derive(ts, [goal, objective], blocks=blocks)  # under bmc_reaches' budget
    window = (WindowHook(goal, objective, sense, deadline=Deadline(timeout))
              if dominance and objective is not None else None)
    hooks = tuple(step_constraints) + ((window,) if window is not None else ())
    opts = (max_horizon, relaxed, prune, at_once, hooks, arcs, certificate)
    if timeout is not None:  # what the large blocks left
        timeout = max(0.001, timeout - (time.monotonic() - t_begin))
    t0 = time.monotonic()
    try:
        r = _bmc(ts, system, goal, objective, sense, text, timeout, *opts)
    except ModelError:
        if system is ts:
            raise
        left = None if timeout is None else max(0.001, timeout - (time.monotonic() - t0))
        r = _bmc(ts, ts, goal, objective, sense, text, left, *opts)
    if window is not None:
        r.stats.extra.update(window.stats())
    return r


def _bmc(ts, system, goal, objective, sense, text, timeout, max_horizon, relaxed, prune, at_once,
         hooks, arcs=False, certificate=True) -> CheckResult:
    """:func:`bmc_reaches` on ``system`` (``ts`` or its large-block system), witnesses replayed on ``ts``."""
    t_start = time.process_time()
    deadline = None if timeout is None else time.monotonic() + timeout
    u = Unrolling(system)
    cert_stats: dict = {}
    found = None  # the certificate's search: its best run, when Z3 did not prove it optimal
    # one gains analysis for the certificate and the at-once loop after it
    gb = gains_bound(ts, objective, goal, sense) if prune and objective is not None else "turned off"
    if certificate and prune and objective is not None:
        c = _certified(ts, system, gb, goal, objective, sense, text, deadline, t_start)
        if isinstance(c, CheckResult):
            return c
        if isinstance(c, Certificate):
            found, c = c, f"not proven: {c.stats['failed']}"
        cert_stats = {"certificate": c}
    static = ranking_bound(system)
    bound, bound_reason = static if static else (None, None)
    # the complete horizon at once only where the caller's max_horizon allows that many steps
    if at_once and objective is not None and bound is not None and bound <= min(AT_ONCE_MAX, max_horizon):
        return _at_once(ts, system, u, goal, objective, sense, text, deadline, bound, bound_reason, hooks,
                        t_start, gb, arcs, cert_stats, found)
    relax = RelaxedSuffix(system, u.written) if relaxed else None
    pot = potential(system, u, objective, sense) if prune else None
    extra = {"locations": len(ts.locations), "edges": len(ts.edges), **cert_stats}
    if system is not ts:
        extra |= {"block_edges": len(system.edges), "eliminated_locations": len(system.eliminated)}
    s = z3.Solver()
    s.add(u.init())
    fault_check = z3.Solver()
    fault_check.add(u.init())
    goal_at = []
    obj_at = []
    # (value, Decoded), or (value, None): the certificate's replayed run, the incumbent every plan must beat
    best = None if found is None else (found.value, None)
    if found is not None:
        extra["incumbent"] = f"the certificate's run ({found.value})"
    k = 0
    complete = False
    checks = 0

    def left_ms() -> int | None:
        if deadline is None:
            return None
        return max(1, int((deadline - time.monotonic()) * 1000))

    def stats(horizon: int) -> Stats:
        el = time.process_time() - t_start
        return Stats(
            engine="smt",
            seconds=el,
            horizon=horizon,
            bound=bound,
            bound_reason=bound_reason,
            variables=len(u.pool),
            clauses=len(s.assertions()),
            solve_seconds=el,
            peak_memory_bytes=peak_rss_bytes(),
            search="z3 incremental bmc",
            extra={"checks": checks, **extra},
        )

    def timed_out() -> bool:
        return deadline is not None and time.monotonic() >= deadline

    while True:
        g = z3.Bool(f"goal@{k}")
        s.add(g == as_bool(u.prop(goal, k)))
        goal_at.append(g)
        if objective is not None:
            obj_at.append(as_int(u.prop(objective, k)))
        if bound is not None and k >= bound:
            complete = True
        elif k > 0 and bound is None:
            lf = loop_free_bound(system, k - 1, timeout_ms=left_ms())
            if lf:
                complete, bound = True, k - 1
                bound_reason = f"recurrence diameter: no loop-free path of length {k}"
        if timeout is not None:
            s.set("timeout", left_ms())
        checks += 1
        r = s.check(g)
        if r == z3.unknown:
            z3_why = s.reason_unknown()
            why = (f"time limit reached at horizon {k} (z3 stopped)" if timeout is not None
                   and z3_why in ("timeout", "canceled") else f"z3 gave up at horizon {k}: {z3_why}")
            if best is not None:  # an incumbent in hand (a plan of the loop's, or the certificate's run)
                by = "" if best[1] is not None else " by the certificate's search"
                return _answer(ts, text, best, found, goal, objective, stats(k),
                               f"best {sense} found{by}, not proven optimal ({why})")
            return CheckResult(text, Verdict.INCONCLUSIVE, stats(k), reason=why)
        if r == z3.sat:
            if objective is None:
                d = u.decode(s.model(), k)
                return _confirmed(ts, text, d, goal, None, stats(k), None)
            best = _optimise(s, g, obj_at, sense, u, k, best, left_ms, pot)
            checks += 1
        if not complete and relax is not None and (r == z3.unsat or objective is not None):
            checks += 1
            if _relaxed_closed(s, u, relax, k, goal, objective, sense, best, pot):
                complete, bound = True, k
                better = "" if best is None else f" with a {sense}imum beyond {best[0]}"
                bound_reason = (
                    f"relaxed suffix: no run from a state within {k} steps reaches the goal{better}, "
                    "even with every guard dropped"
                )
        why = f"no completeness argument within {k} steps"
        stop = timed_out() or k >= max_horizon
        try:
            if complete:
                # an exhaustive answer expands every state within the bound, as the explicit engine
                # does, so a faulty step from one of them is the model's error (a plain reaches that
                # found its goal returned above: a breadth-first search stops there too)
                _check_faults(ts, u, fault_check, k, deadline)
                if best is None:
                    return CheckResult(text, Verdict.NOT_VALID, stats(k))
                return _answer(ts, text, best, found, goal, objective, stats(k), None)
            if not stop:
                _check_faults(ts, u, fault_check, k, deadline)
        except _FaultsUnknown as exc:
            why, stop = f"the check of step {k} for faults did not finish {exc.args[1]}", True
        if stop:
            if best is None:
                return CheckResult(
                    text,
                    Verdict.INCONCLUSIVE,
                    stats(k),
                    reason=f"no witness within {k} steps; {why}",
                )
            within = (f"{sense} optimal up to {k} steps only ({why})" if best[1] is not None else
                      f"best {sense} found by the certificate's search, not proven optimal: no better plan within "
                      f"{k} steps ({why})")
            return _answer(ts, text, best, found, goal, objective, stats(k), within)
        s.add(*u.trans(k))
        for hook in hooks:
            s.add(*hook(u, k))
        k += 1


def _certified(ts, system, gb: GainsBound | str, goal, objective, sense, text, deadline,
               t_start: float) -> CheckResult | Certificate | str:
    """The optimum proven by an inductive invariant (:mod:`.certificate`) with the gains bound ``gb`` (or why
    there is none), else the unproven certificate (its search's best run) or why there is none: the search goes
    on."""
    if isinstance(gb, str):
        return f"no gains bound: {gb}"
    # the proof gets a share of the time left, so that the loop still has time when it fails
    until = None if deadline is None else time.monotonic() + (deadline - time.monotonic()) * CERTIFICATE_SHARE
    c = certify(system, gb, goal, objective, until)
    if not isinstance(c, Certificate) or not c.proven:
        return c
    el = time.process_time() - t_start
    extra = {"checks": len(c.stats["checks"]), "locations": len(ts.locations), "edges": len(ts.edges),
             "certificate": c.stats, "gains_bound": True, "gains_bound_root": gb.root}
    if system is not ts:
        extra |= {"block_edges": len(system.edges), "eliminated_locations": len(system.eliminated)}
    reason = proof_reason(c.stats)
    stats = Stats(engine="smt", seconds=el, horizon=1, bound=1, bound_reason=reason, states=c.stats["expanded"],
                  transitions=c.stats["transitions"],
                  variables=c.stats["variables"], clauses=len(c.stats["checks"]),
                  encode_seconds=c.stats["search_seconds"], solve_seconds=c.stats["proof_seconds"],
                  peak_memory_bytes=peak_rss_bytes(), search=CERTIFICATE_SEARCH,
                  extra=extra)
    return _confirmed_trace(ts, text, c.trace, goal, objective, stats, c.value)


def _at_once(ts, system, u: Unrolling, goal, objective, sense, text, deadline, bound: int, bound_reason: str,
             hooks, t_start: float, gb: GainsBound | str = "turned off", arcs: bool = False,
             cert_stats: dict | None = None, found: Certificate | None = None) -> CheckResult:
    """The optimum over the complete horizon ``bound``, encoded at once: a ``Λ > best`` loop on one solver.

    With ``found`` (an unproven certificate: its search's run, replayed when reported), the loop starts
    above its value: ``unsat`` then proves that run optimal, and a time limit gives it as the bounded answer.

    Every state within the bound is checked for a faulty step first (as the
    deepening does on its way), on a solver without hooks. With a gains bound
    ``gb`` (a string says why there is none), every step also bounds what the
    objective can still gain from its state (independent of the best value, added once):
    on the 8-segment pipeline it cut the proof about fourfold, where the
    potential against each new best (the deepening's) measured slower. The statistics
    split the CPU time: ``encode_seconds`` (ranking bound, fault check,
    unrolling, hooks; ``hook_seconds`` of it in the hooks), ``solve_seconds``
    (the loop), ``improvements`` (each better value and when, in CPU seconds
    of the loop) and ``last_check_seconds`` (the final check: the proof of
    optimality when it is ``unsat``), because the last one is where the time
    goes (``docs/decisions/2026-12-17-bmc-profile.md``).
    """
    cpu = time.process_time
    fault_check = z3.Solver()
    fault_check.add(u.init())
    try:
        for k in range(bound + 1):
            _check_faults(ts, u, fault_check, k, deadline)
    except _FaultsUnknown as exc:
        el = cpu() - t_start
        stats = Stats(engine="smt", seconds=el, horizon=bound, bound=bound, bound_reason=bound_reason,
                      variables=len(u.pool), clauses=0, encode_seconds=el, peak_memory_bytes=peak_rss_bytes(),
                      search="z3 complete horizon at once", extra={"checks": 0, "at_once": True})
        why = f"the check of step {exc.args[0]} for faults did not finish {exc.args[1]}"
        if found is not None:  # the certificate's run, replayed: a plan, with no claim beyond it
            return _answer(ts, text, (found.value, None), found, goal, objective, stats,
                           f"best {sense} found by the certificate's search, not proven optimal ({why}; the "
                           f"complete horizon is {bound} steps)")
        return CheckResult(text, Verdict.INCONCLUSIVE, stats,
                           reason=f"{why}, so no answer is given (the complete horizon is {bound} steps)")
    cert_stats = cert_stats or {}
    s = z3.Solver()
    s.add(u.init())
    hook_seconds = 0.0
    for k in range(bound):
        s.add(*u.trans(k))
        t_hook = cpu()
        for hook in hooks:
            s.add(*hook(u, k))
        hook_seconds += cpu() - t_hook
    s.add(as_bool(u.prop(goal, bound)))
    obj = as_int(u.prop(objective, bound))
    if isinstance(gb, str):
        gains_stats = {"gains_bound": False, "gains_bound_reason": gb, **cert_stats}
    else:
        for j in range(bound):
            s.add(*gb.at(u, j, as_int(u.prop(objective, j)), obj))
        gains_stats = {"gains_bound": True, "gains_bound_root": gb.root, **cert_stats}
    if arcs:
        try:
            ab = analyse_arcs(system, goal, objective, sense)
        except NoBound as exc:
            gains_stats["arcs"] = f"none: {exc.reason}"
        else:
            cons = ab.constraints(u, bound, as_int(u.prop(objective, 0)), obj)
            s.add(*cons)
            gains_stats["arcs"] = f"{ab.pos[0]}: {len(cons)} constraints"
    best = None if found is None else (found.value, None)  # (value, Decoded), or the certificate's run
    if found is not None:
        s.add(obj > found.value if sense == "max" else obj < found.value)
        gains_stats["incumbent"] = f"the certificate's run ({found.value})"
    checks = 0
    r = z3.unknown
    t_solve = t_check = cpu()
    improvements = []  # (value, CPU seconds since the loop began): the profile of the loop
    while solver_time_left(s, deadline):
        checks += 1
        t_check = cpu()
        r = s.check()
        if r != z3.sat:
            break
        m = s.model()
        v = m.eval(obj, model_completion=True).as_long()
        best = (v, u.decode(m, bound))
        improvements.append((v, round(cpu() - t_solve, 3)))
        s.add(obj > v if sense == "max" else obj < v)
    t_end = cpu()
    el = t_end - t_start
    extra = {"checks": checks, "locations": len(ts.locations), "edges": len(ts.edges), "at_once": True,
             "hook_seconds": round(hook_seconds, 3), "improvements": improvements,
             "last_check_seconds": round(t_end - t_check, 3), **gains_stats}
    if system is not ts:
        extra |= {"block_edges": len(system.edges), "eliminated_locations": len(system.eliminated)}
    stats = Stats(
        engine="smt", seconds=el, horizon=bound, bound=bound, bound_reason=bound_reason,
        variables=len(u.pool), clauses=len(s.assertions()), encode_seconds=t_solve - t_start,
        solve_seconds=t_end - t_solve, peak_memory_bytes=peak_rss_bytes(), search="z3 complete horizon at once",
        extra=extra,
    )
    if r == z3.unsat:
        if best is None:
            return CheckResult(text, Verdict.NOT_VALID, stats)
        return _answer(ts, text, best, found, goal, objective, stats, None)
    unknown = s.reason_unknown() if r == z3.unknown and checks else "timeout"
    why = "the time limit" if r == z3.sat or unknown in ("timeout", "canceled") else f"z3 giving up ({unknown})"
    if best is None:
        return CheckResult(text, Verdict.INCONCLUSIVE, stats,
                           reason=f"no witness found within {why} (the complete horizon is {bound} steps)")
    by = "" if best[1] is not None else " by the certificate's search"
    return _answer(ts, text, best, found, goal, objective, stats,
                   f"best {sense} found{by} within {why}, not proven optimal (the complete horizon is {bound} steps)")


def _optimise(s: z3.Solver, g, obj_at, sense, u: Unrolling, k: int, best, left_ms, pot=None):
    """Tighten the objective at step ``k`` with a solver loop (``obj > best``) under the goal literal.

    With a potential (:mod:`.potential`) every step on the way of a better plan
    must still be able to beat ``best`` (:meth:`.potential.Potential.beats`).
    """
    obj = obj_at[k]

    def beat(v) -> list:
        better = [obj > v] if sense == "max" else [obj < v]
        return better + ([c for j in range(k) for c in pot.beats(j, obj_at[j], v)] if pot else [])

    s.push()
    if best is not None:  # the optimum never gets worse with the horizon (stutter)
        s.add(*beat(best[0]))
    while True:
        ms = left_ms()
        if ms is not None:
            s.set("timeout", ms)
        r = s.check(g)
        if r != z3.sat:
            break
        m = s.model()
        v = m.eval(obj, model_completion=True).as_long()
        best = (v, u.decode(m, k))
        s.add(*beat(v))
    s.pop()
    if r == z3.unknown:
        raise_unknown = best is None
        if raise_unknown:
            from ..errors import SolverError

            raise SolverError(
                f"z3 returned unknown while optimising at horizon {k}: {s.reason_unknown()}"
            )
    return best


def _relaxed_closed(s: z3.Solver, u: Unrolling, relax: RelaxedSuffix, k: int, goal, objective, sense, best,
                    pot=None) -> bool:
    """No relaxed run from step ``k`` reaches the goal (beating ``best``): see :mod:`.relaxed`.

    With a potential, a run from step ``k`` must also be able to beat ``best`` from there.
    """
    cons, end = relax.state(u, k)
    target = as_bool(u.enc.expr(goal, end.copy()))
    if objective is not None and best is not None:
        obj = as_int(u.enc.expr(objective, end.copy()))
        target = z3.And(target, obj > best[0] if sense == "max" else obj < best[0])
        if pot is not None:
            target = z3.And(target, *pot.beats(k, as_int(u.prop(objective, k)), best[0]))
    # a later faulty step would be the model's error (as breadth-first search meets it): none may be possible
    lit = z3.Bool(f"relaxed@{k}")
    s.add(z3.Implies(lit, z3.And(*cons, z3.Or(target, relax.fault(u, end)))))
    return s.check(lit) == z3.unsat


class _FaultsUnknown(Exception):
    """The fault check of step ``args[0]`` did not finish (``args[1]``: "within the time limit", or why Z3 gave
    up): no exhaustive answer."""


def _check_faults(ts, u: Unrolling, fs: z3.Solver, k: int, deadline: float | None = None) -> None:
    """Raise ModelError when a step that the interpreter rejects is reachable at step ``k`` (named on the
    model ``ts`` by :func:`_named_fault`).

    The check gets what is left until ``deadline`` (a ``time.monotonic()``
    reading); when it does not finish, :class:`_FaultsUnknown`, never "no fault".
    """
    f = u.fault(k)
    if not z3.is_false(f):
        if not solver_time_left(fs, deadline):
            raise _FaultsUnknown(k, "within the time limit")
        fs.push()
        fs.add(*u.trans(k, exclude_faults=False), f)
        r = fs.check()
        if r == z3.sat:
            d = u.decode(fs.model(), k)
            raise _named_fault(ts, d.trace)
        fs.pop()
        if r != z3.unsat:
            why = fs.reason_unknown()
            raise _FaultsUnknown(k, "within the time limit" if why in ("timeout", "canceled") else f"(z3: {why})")
    fs.add(*u.trans(k))


#: the most states :func:`_named_fault` visits after the run to find the step that faults
NAME_FAULT_STATES = 10_000


def _named_fault(ts, trace: tuple[str, ...]) -> ModelError:
    """The fault the check found after the run ``trace``, named as the explicit engine names it: the write and
    its position (``M.csp:3:28: v0 = 8 is outside its range {0..6}``), with the trace that leads to it.

    The run is replayed on the model, then the model's own steps from where it ends are searched breadth first
    (one block step is several of them) until the interpreter rejects one; where none does within
    :data:`NAME_FAULT_STATES` states, the step count alone.
    """
    plain = ModelError(f"a step of the model goes wrong after {len(trace)} steps", trace=trace)
    try:
        rep = replay(ts, trace)
        if not rep.ok:
            rep = replay(ts, trace, implicit_tau=True)
        if not rep.ok:
            return plain
        parent: dict = {ts.key(st): None for st in rep.states}
        todo = list(rep.states)
        for st in todo:  # breadth first: todo grows behind the cursor
            try:
                nxt = list(ts.successors(st))
            except ModelError as exc:
                path, key = [], ts.key(st)
                while parent[key] is not None:
                    key, label = parent[key]
                    path.append(label)
                return type(exc)(exc.message, exc.span, (*trace, *reversed(path)))  # tau kept, as in witnesses
            for label, t in nxt:
                k = ts.key(t)
                if k not in parent and len(parent) < NAME_FAULT_STATES:
                    parent[k] = (ts.key(st), label)
                    todo.append(t)
    except ModelError as exc:  # met while replaying the run itself: a fault on the way, named all the same
        return type(exc)(exc.message, exc.span, trace)
    return plain


def _answer(ts, text, best, found: Certificate | None, goal, objective, stats, reason) -> CheckResult:
    """The incumbent ``best`` replayed and reported: ``(value, Decoded)`` of the loop, or ``(value, None)``, the
    run of the unproven certificate ``found``."""
    if best[1] is None:
        return _confirmed_trace(ts, text, found.trace, goal, objective, stats, best[0], reason=reason)
    return _confirmed(ts, text, best[1], goal, objective, stats, reason, best[0])


def _replayed(ts, text, labels):
    """The replay of a witness's events on the (original) system; an InternalError if it does not replay."""
    rep = replay(ts, labels)
    if not rep.ok:
        raise InternalError(f"smt witness of {text} does not replay: {rep.reason}")
    return rep


def _confirmed(ts, text, d, goal, objective, stats, reason, value=None) -> CheckResult:
    """Replay the decoded path's events on the (original) system and check its end before reporting it."""
    labels = d.trace
    rep = _replayed(ts, text, labels)
    end = d.states[-1]
    if end not in rep.states:
        raise InternalError(f"smt witness of {text} ends in {end}, the replay in {rep.states}")
    env = ts.env
    if not evaluate(goal, env, end[1]):
        raise InternalError(f"smt witness of {text} does not reach the goal")
    if objective is not None and int(evaluate(objective, env, end[1])) != value:
        raise InternalError(
            f"smt witness of {text}: objective {evaluate(objective, env, end[1])} != {value}"
        )
    return CheckResult(
        text, Verdict.VALID, stats, witness=tuple(labels), value=value, reason=reason
    )


def _confirmed_trace(ts, text, labels, goal, objective, stats, value, reason=None) -> CheckResult:
    """Replay a run given by its events on the (original) system before reporting it: one end state of the
    replay (it may end in several) reaches the goal with ``value``."""
    rep = _replayed(ts, text, labels)
    env = ts.env
    if not any(evaluate(goal, env, st[1]) and int(evaluate(objective, env, st[1])) == value for st in rep.states):
        raise InternalError(f"smt witness of {text} does not end in a goal state of value {value}")
    return CheckResult(text, Verdict.VALID, stats, witness=tuple(labels), value=value, reason=reason)


def check_model(
    model,
    assertion,
    *,
    timeout: float | None = None,
    max_horizon: int = DEFAULT_MAX_HORIZON,
    blocks: bool | None = None,
    at_once: bool = True,
    step_constraints: Sequence[StepConstraints] = (),
    dominance: bool = True,
    certificate: bool = True,
    **_: object,
) -> CheckResult:
    """The ``smt`` engine of :func:`gravitas_smt.api.check`: ``reaches`` assertions only.

    ``blocks=False`` unrolls the model's own transition system instead of its
    large-block system (for comparison); ``at_once``, ``step_constraints`` and
    ``dominance`` as in :func:`bmc_reaches`.
    """
    q = compile_query(model, assertion)
    try:
        return bmc_reaches(
            q.ts,
            q.goal,
            q.objective,
            q.sense,
            q.text,
            timeout=timeout,
            max_horizon=max_horizon,
            blocks=blocks,
            at_once=at_once,
            step_constraints=step_constraints,
            dominance=dominance,
            certificate=certificate,
        )
    except z3.Z3Exception as exc:
        from ..errors import SolverError

        raise SolverError(f"z3 failed: {exc}") from None
