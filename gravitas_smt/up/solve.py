"""Answer a compiled UP problem with the explicit or the smt engine; every plan replayed first.

The question asked of the engines is the project's own ``reaches goal``
(``with max/min(objective)`` when the problem has a final-state metric):

- no metric, or plan length: ``reaches goal``. A breadth-first search (and
  the smt engine's deepening, which finds the first horizon with a plan)
  returns a shortest plan, so a plan-length optimum is proven;
- a final value or oversubscription gains: ``reaches goal with max/min``,
  proven when the search is exhaustive (explicit) or the horizon complete
  (smt);
- action costs: the cost is a function of the path, so first any plan is
  found (as above), its cost ``C`` becomes a bound, and then ``reaches goal
  with min(cost)`` runs on the system that counts the cost and forbids
  exceeding ``C`` (finite, since costs are never negative): the optimum over
  it is the optimum.

``optimal`` is reported only when proven; a limit or an incomplete horizon
leaves a plan ``satisficing`` (with the reason) or no answer. Every plan is
replayed on the transition system it came from, its end state checked
against the goal and its value recomputed, before it is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ..errors import InternalError, OptionError
from ..explicit.optimise import reaches_optimum
from ..explicit.reach import reaches
from ..explicit.store import Limits
from ..lang.ast import Expr
from ..lang.codegen import compile_expr
from ..lang.interp import evaluate
from ..options import time_limit
from ..result import CheckResult, Verdict
from ..ts.replay import replay
from ..ts.system import TransitionSystem
from .compile import Compiled

ENGINES = ("explicit", "smt")


@dataclass(frozen=True, slots=True)
class Outcome:
    """What an engine answered: ``status`` one of optimal, satisficing, unsolvable, incomplete, timeout.

    ``trace`` is the replayed plan (edge labels), ``value`` the metric's value
    of it (cost, length, final value or gains), ``reason`` why a plan is not
    proven optimal or why there is none.
    """

    status: str
    trace: tuple[str, ...] | None
    value: int | None
    reason: str | None
    engine: str
    seconds: float
    states: int | None = None
    horizon: int | None = None
    proof: str | None = None  # how an optimal plan was proven optimal, or an unsolvable problem unsolvable

    def __post_init__(self) -> None:
        if (self.trace is None) != (self.status not in ("optimal", "satisficing")):
            raise ValueError(f"status {self.status} with plan {self.trace}")


def check_limits(max_states: int | None, max_horizon: int | None) -> None:
    """An OptionError unless ``max_states`` and ``max_horizon`` are each None (the default) or a positive integer
    (``max_states=-5`` had answered "state limit -5 reached", ``max_horizon="x"`` a TypeError)."""
    for name, value in (("max_states", max_states), ("max_horizon", max_horizon)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
            raise OptionError(f"{name} must be a positive integer (None: the default), got {value!r}")


def solve(
    c: Compiled,
    engine: str = "explicit",
    *,
    timeout: float | None = None,
    max_states: int | None = None,
    max_horizon: int | None = None,
) -> Outcome:
    """The best plan ``engine`` can prove for ``c`` (see the module docstring); ``timeout`` a positive number of
    seconds (None or ``inf``: none), the limits as :func:`check_limits` takes them, else an OptionError."""
    if engine not in ENGINES:
        raise OptionError(f"unknown engine {engine!r}: choose one of {', '.join(ENGINES)}")
    timeout = time_limit("timeout", timeout)  # -1, 0 or NaN had been run as 0.01 s ("timeout of 0.01 s reached")
    check_limits(max_states, max_horizon)
    started = time.perf_counter()
    deadline = None if timeout is None else time.monotonic() + timeout
    run = _Runner(engine, deadline, max_states, max_horizon)
    if c.metric in (None, "length"):
        r = run.reach(c.ts, c.goal)
        return _outcome(c, c.ts, r, c.metric == "length", started, engine)
    if c.metric == "cost":
        first = run.reach(c.ts, c.goal)
        if first.verdict is not Verdict.VALID:
            return _outcome(c, c.ts, first, False, started, engine)
        bound = c.plan_cost(first.witness)
        ts = c.with_costs(bound)
        best = run.optimise(ts, c.goal, c.objective, "min")
        if best.verdict is not Verdict.VALID:
            why = best.reason or "the cost-bounded search found no plan"
            return _outcome(c, c.ts, first, False, started, engine, f"cost {bound} not proven minimal: {why}")
        return _outcome(c, ts, best, best.reason is None, started, engine)
    r = run.optimise(c.ts, c.goal, c.objective, c.sense)
    if r.verdict is Verdict.INCONCLUSIVE and r.witness is None:
        first = run.reach(c.ts, c.goal)
        if first.verdict is Verdict.VALID:
            return _outcome(c, c.ts, first, False, started, engine, f"not proven {c.sense}imal: {r.reason}")
    return _outcome(c, c.ts, r, r.verdict is Verdict.VALID and r.reason is None, started, engine)


class _Runner:
    def __init__(self, engine: str, deadline: float | None, max_states: int | None, max_horizon: int | None):
        self.engine = engine
        self.deadline = deadline
        self.max_states = max_states
        self.max_horizon = max_horizon

    def left(self) -> float | None:
        return None if self.deadline is None else max(0.01, self.deadline - time.monotonic())

    def limits(self) -> Limits:
        return Limits(timeout=self.left()) if self.max_states is None else Limits(self.max_states, self.left())

    def reach(self, ts: TransitionSystem, goal: Expr) -> CheckResult:
        if self.engine == "explicit":
            return reaches(ts, compile_expr(goal, ts.env), "reaches goal", self.limits())
        return self.bmc(ts, goal, None, None)

    def optimise(self, ts: TransitionSystem, goal: Expr, objective: Expr | None, sense: str | None) -> CheckResult:
        if self.engine == "explicit":
            env = ts.env
            return reaches_optimum(ts, compile_expr(goal, env), compile_expr(objective, env), sense or "max",
                                   f"reaches goal with {sense}", self.limits())
        return self.bmc(ts, goal, objective, sense)

    def bmc(self, ts, goal, objective, sense) -> CheckResult:
        from ..encode.bmc import DEFAULT_MAX_HORIZON, bmc_reaches

        return bmc_reaches(ts, goal, objective, sense, timeout=self.left(),
                           max_horizon=self.max_horizon or DEFAULT_MAX_HORIZON)


def _outcome(c: Compiled, ts: TransitionSystem, r: CheckResult, proven: bool, started: float, engine: str,
             reason: str | None = None) -> Outcome:
    seconds = time.perf_counter() - started
    st = r.stats
    # a certificate's horizon and bound are its one proof step, not the plan's length ("horizon: 1" of a 4-step plan)
    horizon = st.horizon if st and not _certified(r) else None
    common = dict(engine=engine, seconds=seconds, states=st.states if st else None, horizon=horizon)
    if r.verdict is Verdict.VALID:
        trace = tuple(r.witness or ())
        value = _confirm(c, ts, trace)
        if r.value is not None and value != r.value:
            raise InternalError(f"the engine valued its plan {r.value}, its replay {value}")
        optimal = proven and c.metric is not None
        return Outcome("optimal" if optimal else "satisficing", trace, value, reason or r.reason, **common,
                       proof=_proof(c, r, engine) if optimal else None)
    if r.verdict is Verdict.NOT_VALID:  # proven by what proved it: the smt engine's is no search
        proof = _exhausted(r, engine)
        return Outcome("unsolvable", None, None, f"no plan: {proof}", **common, proof=proof)
    why = r.reason or "undecided"
    timed_out = "timeout" in why or "canceled" in why
    return Outcome("timeout" if timed_out else "incomplete", None, None, why, **common)


def _proof(c: Compiled, r: CheckResult, engine: str) -> str:
    """What made an optimum proven: the exhaustive search, or the smt engine's complete bound."""
    st = r.stats
    if c.metric == "length" and engine == "explicit":
        return f"breadth-first search: the first plan found is a shortest one ({st.states} states)"
    if c.metric == "length":
        return f"z3 deepening: horizon {st.horizon} is the first with a plan"
    return _exhausted(r, engine)


def _exhausted(r: CheckResult, engine: str) -> str:
    """Why every plan was considered: the explicit engine's whole search, or the smt engine's complete bound."""
    st = r.stats
    if engine == "explicit":
        return f"exhaustive explicit-state search ({st.states} states)"
    if _certified(r):  # "complete bound 1: an inductive invariant ..." read as a plan of one step
        return st.bound_reason or st.search
    if st.bound is not None:
        return f"complete bound {st.bound}: {st.bound_reason}"
    return st.search or "z3 over the complete horizon"


def _certified(r: CheckResult) -> bool:
    """Whether the smt engine's answer is proven by its certificate (an inductive invariant over one step)."""
    from ..encode.certificate import SEARCH

    return r.stats is not None and r.stats.search == SEARCH


def _confirm(c: Compiled, ts: TransitionSystem, trace: tuple[str, ...]) -> int | None:
    """Replay ``trace`` on ``ts``, check the goal at its end; the metric's value of the plan."""
    rep = replay(ts, trace)
    if not rep.ok:
        raise InternalError(f"a plan does not replay on the model: {rep.reason}")
    ends = [s for s in rep.states if evaluate(c.goal, ts.env, s[1])]
    if not ends:
        raise InternalError("a plan does not reach the goal when replayed on the model")
    if c.metric == "length":
        return len(trace)
    if c.metric == "cost":
        return c.plan_cost(trace)
    if c.objective is not None:
        return int(evaluate(c.objective, ts.env, ends[0][1]))
    return None
