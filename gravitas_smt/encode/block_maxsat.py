"""``check --engine maxsat``: a CSP# ``reaches`` assertion as weighted MaxSAT over the large-block system.

The same encoder as ``gravitas plan GTN --engine maxsat`` (:class:`.task_maxsat.TaskMaxSAT`), on other
:class:`~.task_maxsat.Steps`: one symbolic step is one block of the model's large-block system
(:func:`.blocks.derive` for the goal and objective; for a GTN-template model one block is one task
execution), the blocks with the same chain of guards and updates one *kind* (its parts, run in sequence
by the reference interpreter over the discrete cells), the locations the configurations.

For ``max(E)``, first the SAT certificate (:func:`check_model`'s ``search``): an inductive invariant over one
block step, proven by PySAT, so optimal over every run. Otherwise the linear search over a horizon: the ranking
bound of the block system (:func:`.bounds.ranking_bound`, what ``--engine smt`` unrolls), cut to the sum of the
kinds' execution bounds read off their leaves (:meth:`~.task_maxsat.TaskMaxSAT.leaf_bounds`, :func:`tightened`)
and checked on the encoding one step longer (:func:`check_runs`): under it an answer is ``optimal`` (for
``reaches G``: a witness, or "no state reaches G"); without one, or with ``max_horizon`` below it, the answer is
the best within ``k`` block steps and says so. Why the block system answers the original's question:
:mod:`gravitas_smt.ts.blocks`. Figures: docs/decisions/2026-12-18-check-maxsat.md.

The fragment is :mod:`.task_maxsat`'s: the objective a variable that steps change only by ``+=``/``-=`` of
amounts that do not read it (Λ a sum of per-execution terms; ``min(E)`` is ``max(-E)``), every other
written cell a finite range or a counted resource. Outside it, :class:`~.task_maxsat.NotApplicable` (an
``OptionError``: exit 2) says what, never a silent fallback. Reachable faults (a write outside a range)
are a :class:`~gravitas_smt.errors.ModelError` with their trace, as smt's. The witness is the blocks' events,
replayed on the original transition system (goal and value checked) before it is reported.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from .. import budget
from ..errors import InternalError, ModelError, OptionError
from ..lang.ast import Name
from ..lang.interp import evaluate
from ..result import CheckResult, Stats, Verdict, peak_rss_bytes
from ..ts.blocks import chain
from ..ts.replay import replay
from .task_level import TaskAutomaton
from .task_maxsat import METHOD, NotApplicable, Steps, TaskMaxSAT

#: the horizon without a proven bound and without ``max_horizon`` (the answer is then "best within k")
DEFAULT_HORIZON = 40
#: window dominance over the blocks' leaves (:meth:`~.task_maxsat.TaskMaxSAT._find_dominance`): off by default, as
#: measured on the pipeline CSP# (6/8/10 segments: its search cost 0.3-2.4 s, the solve gained nothing;
#: docs/decisions/2026-12-18-check-maxsat.md)
DOMINANCE = False
#: the share of the time limit the certificate's search may take (``search``)
SEARCH_SHARE = 0.5


@dataclass(frozen=True, slots=True)
class BlockStep:
    """Block ``block`` as an automaton edge: from location index ``src`` to ``dst``, running kind ``task``;
    ``tasks`` are its original events (what the witness shows)."""

    src: int
    task: str
    dst: int
    tasks: tuple[str, ...]
    block: int


def _kinds(system) -> tuple[dict[str, tuple], list[str]]:
    """The kinds of ``system``'s edges (one per distinct chain of guards and updates) and each edge's kind.

    A kind is named by its chain's events other than ``tau`` (``dive``), numbered where two differ
    (``dive#2``)."""
    by_parts: dict[tuple, str] = {}
    kinds: dict[str, tuple] = {}
    of_edge: list[str] = []
    for i in range(len(system.edges)):
        edges = chain(system, i)
        parts = tuple((e.guard, e.update) for e in edges)
        name = by_parts.get(parts)
        if name is None:
            base = " -> ".join(lab for e in edges if not e.tau for lab in e.trace) or "tau"
            name, k = base, 1
            while name in kinds:
                k += 1
                name = f"{base}#{k}"
            by_parts[parts] = name
            kinds[name] = parts
        of_edge.append(name)
    return kinds, of_edge


def block_steps(ts, goal, objective, sense, max_horizon: int | None = None, *, system=None) -> Steps:
    """The :class:`~.task_maxsat.Steps` of ``reaches goal [with sense(objective)]`` on ``ts``'s large-block system.

    ``system``: the block system to use (default :func:`.blocks.derive` of ``ts`` for the goal and objective).
    ``max_horizon`` below the proven bound is honoured (not complete), at or above it capped at the bound.
    """
    from .blocks import derive
    from .bounds import ranking_bound

    if objective is not None and not isinstance(objective, Name):
        raise NotApplicable("the objective is an expression, not a variable: Λ must be a variable that the "
                            "steps change by += / -= (a sum of per-execution terms)")
    if ts.env.bound:
        raise NotApplicable(f"the system's expressions read process parameters ({', '.join(sorted(ts.env.bound))})")
    if system is None:
        system = derive(ts, [goal, objective])
    kinds, of_edge = _kinds(system)
    src = {e.src for e in system.edges} | {e.dst for e in system.edges}
    init_loc = ts.initial()[0]
    locs = sorted(src | {init_loc})
    index = {q: i for i, q in enumerate(locs)}
    edges = tuple(BlockStep(index[e.src], of_edge[i], index[e.dst], tuple(e.trace), i)
                  for i, e in enumerate(system.edges))
    aut = TaskAutomaton(tuple(locs), edges, index[init_loc])
    init = ts.initial()[1]
    lay = ts.layout
    variables = tuple(replace(d, init=tuple(init[lay[d.name].offset:lay[d.name].offset + d.size]))
                      for d in lay.decls)
    rb = ranking_bound(system)
    if max_horizon is not None and (isinstance(max_horizon, bool) or not isinstance(max_horizon, int)
                                    or max_horizon < 0):
        raise OptionError(f"max_horizon must be a non-negative integer, got {max_horizon!r}")
    if rb is None:
        k = DEFAULT_HORIZON if max_horizon is None else max_horizon
        horizon, complete = k, False
        why = (f"no complete bound (no ranking measure of the block system found); within {k} block steps"
               + ("" if max_horizon is not None else " (the default; max_horizon sets k)"))
    else:
        bound, reason = rb
        if max_horizon is None or max_horizon >= bound:
            horizon, complete = bound, True
            why = reason if max_horizon is None or max_horizon == bound else \
                f"max_horizon {max_horizon} capped at the proven bound {bound}: {reason}"
        else:
            horizon, complete = max_horizon, False
            why = f"within {max_horizon} block steps, below the proven bound {bound} ({reason})"
    return Steps(variables, ts.env.consts, ts.env.funcs, kinds, goal,
                 None if objective is None else objective.name, aut, horizon, complete, why, {},
                 -1 if sense == "min" else 1)


def tightened(enc: TaskMaxSAT) -> Steps:
    """``enc``'s steps with the horizon cut to the sum of the kinds' leaf bounds (:meth:`~.task_maxsat.TaskMaxSAT.
    leaf_bounds`) where every kind has one and the sum is shorter (or the horizon had no proof)."""
    steps = enc.steps
    lb = enc.leaf_bounds()
    if set(lb) != set(steps.kinds):
        return steps
    total = sum(b for b, _ in lb.values())
    execs = {k: b for k, (b, _) in lb.items()}
    why = "every block step runs one kind, each bounded by its leaves: " + "; ".join(
        f"{k} <= {b} ({arg})" for k, (b, arg) in sorted(lb.items()) if b)
    if steps.complete and total < steps.horizon:
        return replace(steps, horizon=total, executions=execs,
                       bound_reason=f"{why} (the ranking bound: {steps.horizon})")
    if not steps.complete and total <= steps.horizon:
        return replace(steps, horizon=total, complete=True, executions=execs, bound_reason=why)
    return replace(steps, executions=execs) if steps.complete else steps


def check_runs(steps: Steps, timeout: float | None = None, bound: bool = True) -> None:
    """The faults and (``bound``) the plan-length bound of ``steps``, on the encoding of ``horizon + 1`` steps.

    A fault is a step from a state the runs reach within the horizon, the last included, so the encoding
    one step longer asks for it (a :class:`~gravitas_smt.errors.ModelError` with its trace, or one that says
    the limit came first); with ``bound``, a run of ``horizon + 1`` steps without a fault means the bound is
    wrong (an :class:`~gravitas_smt.errors.InternalError`: a test gives one too small and sees it caught).
    """
    from pysat.solvers import Solver

    one_more = TaskMaxSAT(replace(steps, horizon=steps.horizon + 1, complete=False), dominance=False)
    one_more.kind_word = "block"
    one_more.check_faults(timeout)
    if not (bound and steps.complete):
        return
    clauses = [*one_more.base, *([-y] for _, _, y, _ in one_more.faults), [one_more.cnf.var(("used", steps.horizon))]]
    with Solver(name="g4", bootstrap_with=clauses) as s:
        if s.solve():
            trace = one_more.decode({v for v in s.get_model() if v > 0})
            raise InternalError(f"the plan-length bound {steps.horizon} is wrong ({steps.bound_reason}): a run of "
                                f"{steps.horizon + 1} steps exists: {' -> '.join(trace)}")


def _cpu() -> float:
    """CPU seconds of this process and its waited-for children (the solver runs in a child process)."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def check_model(model, assertion, *, timeout: float | None = None, **options) -> CheckResult:
    """The ``maxsat`` engine (:func:`_check_model`), every stage under the time limit: a stage that does not
    check its deadline (the large blocks' proofs, the encoding) stops at the budget's tick, INCONCLUSIVE."""
    from .blocks import grace, timed_out

    t0 = _cpu()
    try:
        with budget.limited(grace(timeout)):
            return _check_model(model, assertion, timeout=timeout, **options)
    except budget.LimitReached as exc:
        return timed_out(assertion.text, "maxsat", exc, _cpu() - t0, timeout)


def _check_model(model, assertion, *, timeout: float | None = None, max_horizon: int | None = None,
                 method: str = METHOD, dominance: bool = DOMINANCE, search: bool = True,
                 verify: bool = True) -> CheckResult:
    """The ``maxsat`` engine of :func:`gravitas_smt.api.check` (``reaches`` assertions only; module docstring).

    ``search`` (``max``, the linear search): the best-first search of smt's certificate
    (:func:`.maxsat_cert.propose`, at most :data:`SEARCH_SHARE` of the time) proposes an optimum, and PySAT
    proves it over one block step of this encoding, case by case (:func:`.maxsat_cases.prove`, as ``gravitas
    plan GTN --engine maxsat`` does: an inductive invariant, so over every run, with no bound needed, and no
    fault reachable); when that fails, its run is the incumbent of the linear search (under a proven bound),
    which starts at "better than it": where it is optimal, one unsat call over the horizon is the proof. Either
    way the answer is a run, replayed. ``verify``: the plan-length bound checked on the encoding first
    (:func:`check_runs`).
    """
    from ..csp.ast import AssertKind
    from .blocks import derive
    from .query import compile_query

    if assertion.kind is not AssertKind.REACHES:
        raise OptionError(f"the maxsat engine answers reaches assertions, not {assertion.kind.value}")
    t0 = _cpu()
    start = time.monotonic()
    try:
        q = compile_query(model, assertion)
    except OptionError as exc:  # its words name the smt engine, whose set-up it is
        raise OptionError(str(exc).replace("the smt engine", "the maxsat engine")) from None
    system = derive(q.ts, [q.goal, q.objective])  # under check_model's budget
    steps = block_steps(q.ts, q.goal, q.objective, q.sense, max_horizon, system=system)
    enc = TaskMaxSAT(steps, method=method, dominance=dominance, unroll=False)
    enc.kind_word = "block"
    steps = tightened(enc)
    if steps is not enc.steps:
        enc.bound_executions(steps)

    def left() -> float | None:
        return None if timeout is None else max(0.001, timeout - (time.monotonic() - start))

    def stats(st: dict | None = None, proof: str | None = None) -> Stats:
        st = st or {}
        horizon = 1 if proof else steps.horizon
        return Stats(engine="maxsat", seconds=_cpu() - t0, horizon=horizon,
                     bound=horizon if proof or steps.complete else None, bound_reason=proof or steps.bound_reason,
                     variables=st.get("variables"), clauses=st.get("clauses"),
                     encode_seconds=enc.encode_seconds, solve_seconds=st.get("solve_seconds"),
                     peak_memory_bytes=peak_rss_bytes(), search=st.get("search", "pysat"),
                     extra={"kinds": len(steps.kinds), "block_edges": len(steps.automaton.edges),
                            "soft_clauses": st.get("softs"), "models": st.get("models", 0),
                            "forbidden_windows": len(enc.forbidden), **extra})

    inc, note, extra = None, "", {}
    if search and q.sense == "max" and enc.method == "lsu":
        from .maxsat_cert import propose

        deadline = None if timeout is None else start + SEARCH_SHARE * timeout
        found = propose(q, deadline)
        if isinstance(found, str):
            note = f"; the certificate's search: {found}"
        elif _same_blocks(found.system, system):
            inc = found
            proof = _certified(enc, found, deadline, extra)
            if proof is not None:
                st = {"search": SAT_CERTIFICATE, "variables": extra["cases"].get("variables"),
                      "clauses": extra["cases"].get("clauses"), "solve_seconds": extra["cases"].get("proof_seconds")}
                return _replayed(q, found.trace, found.opt, stats(st, proof), None)
            note = f"; the SAT certificate: {extra['cases'].get('failed', 'not proven')}"
        else:
            note = "; the certificate's search ran on another block system"
    try:
        check_runs(steps, left(), verify)
    except ModelError as exc:
        if not exc.trace:
            if not str(exc).startswith("could not decide"):
                raise
            return CheckResult(q.text, Verdict.INCONCLUSIVE, stats(), reason=f"time limit: {exc}")
        if q.objective is None:  # a goal within the block steps before the fault comes first, as for smt
            short = TaskMaxSAT(replace(steps, horizon=exc.fault_step, complete=False), method=method,
                               dominance=False)
            short.kind_word = "block"
            found_goal, _, st = short.solve(left())
            if found_goal is not None:
                return _replayed(q, found_goal[0], None, stats(st), None)
        raise _first_fault(q.ts, exc) from None
    if not steps.complete:
        inc = None  # its run may be longer than the horizon
    enc.unroll()
    best, proven, st = enc.solve(left(), incumbent=None if inc is None else inc.opt)
    st["search"] += note
    if inc is not None and best is None:
        best = (inc.trace, inc.opt)  # nothing within the bound beats it (proven) or the limit came first
        st["search"] += (": no plan within the horizon beats it (the first call unsat)"
                         if st.get("incumbent") == "optimal" else "")
    within = "" if steps.complete else f" ({steps.bound_reason})"
    if best is None:
        if not proven:
            return CheckResult(q.text, Verdict.INCONCLUSIVE, stats(st), reason="time limit before any witness")
        if steps.complete:
            return CheckResult(q.text, Verdict.NOT_VALID, stats(st))
        return CheckResult(q.text, Verdict.INCONCLUSIVE, stats(st), reason=f"no witness{within}")
    trace, lam = best
    value = None if q.objective is None else steps.sense * lam
    if q.objective is None or (proven and steps.complete):
        reason = None
    elif not proven:
        reason = f"time limit: the best {q.sense} found, not proven optimal{within}"
    else:
        reason = f"the best {q.sense}{within}, not proven optimal beyond it"
    return _replayed(q, trace, value, stats(st), reason)


#: the search named when the SAT certificate proved the optimum
def _first_fault(ts, exc: ModelError) -> ModelError:
    """The fault :meth:`~.task_maxsat.TaskMaxSAT.check_faults` found, named on the model as the explicit engine
    names it (:func:`.bmc._named_fault`: the write, its position, the run to it): searched breadth first from
    the start, where the explicit engine meets it first, else from the end of the block steps before it."""
    from .bmc import _named_fault

    named = _named_fault(ts, ())
    if named.span is None:
        named = _named_fault(ts, exc.before)
    return named if named.span is not None else exc


SAT_CERTIFICATE = "pysat proof of an inductive invariant over one block step (SAT certificate)"


def _same_blocks(a, b) -> bool:
    """Whether two block systems have the same edges (the certificate's search derives its own)."""
    return [(e.src, e.dst, getattr(e, "parts", None)) for e in a.edges] == \
        [(e.src, e.dst, getattr(e, "parts", None)) for e in b.edges]


def _certified(enc: TaskMaxSAT, prop, deadline: float | None, extra: dict) -> str | None:
    """The proposal's optimum proven over every run by :func:`.maxsat_cases.prove` on ``enc`` (the block system's
    locations are its configurations): the proof's reason, or None (``extra["cases"]`` says why)."""
    from . import maxsat_cases

    configs = {loc: {i} for i, loc in enumerate(enc.aut.configs)}
    ok, cst = maxsat_cases.prove(enc, prop, None, deadline, configs=configs)
    extra["cases"] = cst
    extra["search_stats"] = prop.stats
    return maxsat_cases.proof_reason({**prop.stats, **cst}).replace("task step", "block step") if ok else None


def _replayed(q, trace, value, stats: Stats, reason) -> CheckResult:
    """The witness ``trace`` (original events) replayed on ``q.ts``: some end state meets the goal with ``value``."""
    rep = replay(q.ts, trace)
    if not rep.ok:
        raise InternalError(f"maxsat witness of {q.text} does not replay: {rep.reason}")
    env = q.ts.env
    if not any(evaluate(q.goal, env, s[1]) and (q.objective is None or int(evaluate(q.objective, env, s[1])) == value)
               for s in rep.states):
        raise InternalError(f"maxsat witness of {q.text} does not end in a goal state"
                            + ("" if q.objective is None else f" of value {value}"))
    return CheckResult(q.text, Verdict.VALID, stats, witness=tuple(trace), value=value, reason=reason)
