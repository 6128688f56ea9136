"""Answer one CSP# assertion with the explicit engine: build the system, dispatch, replay the witness.

Every witness is replayed on the system (:mod:`gravitas_smt.ts.replay`) and
checked against what it claims (the goal holds at its end, the state is a
deadlock, the invariant fails) before it is reported; one that does not is an
:class:`~gravitas_smt.errors.InternalError`, never an answer.
"""

from __future__ import annotations

import time
from dataclasses import replace

from .. import budget
from ..csp.ast import LTL, Assertion, AssertKind, LBinary, LEvent, LProp, LUnary, Model
from ..csp.compile import build_system
from ..csp.semantics import NeedsData, Semantics, resolve_conditions
from ..errors import InternalError, OptionError, SemanticError, UnsupportedError
from ..lang.ast import Expr
from ..lang.build import conj, disj, neg
from ..lang.codegen import compile_expr
from ..result import CheckResult, Stats, Verdict
from ..ts.replay import replay
from ..ts.resources import ResourceError, as_pragma, declared_in
from ..ts.system import System, TransitionSystem
from .deadlock import deadlock_free
from .determinism import deterministic
from .divergence import divergence_free
from .dominance import antichains_for
from .invariant import invariant
from .ltl import check_ltl
from .nonterminating import nonterminating
from .optimise import reaches_optimum
from .reach import reaches
from .store import Limits

SEARCHES = ("bfs", "dfs")


def check_assertion(
    model: Model,
    assertion: Assertion,
    *,
    search: str = "bfs",
    limits: Limits | None = None,
    compiled: bool | None = None,
    dominance: bool = True,
    resources: tuple[str, ...] = (),
    branch_and_bound: bool | None = None,
) -> CheckResult:
    r"""The explicit engine's answer to ``assertion`` of ``model``.

    ``compiled`` chooses the exploration: None compiles to a transition
    system where possible, False explores process terms. ``reaches``
    assertions (with or without ``max``/``min``) are pruned by resource
    dominance (:mod:`.dominance`) where the resource analysis proves it sound,
    unless ``dominance`` is False; ``resources`` (and ``// @resource NAME``
    pragmas in the model text) name variables that must be proven resources,
    else :class:`~gravitas_smt.ts.resources.ResourceError`. The reported seconds
    include building the system (``build_seconds`` and ``search_seconds`` in
    the stats' extra say how they split). ``branch_and_bound`` (None: the
    default of :mod:`.bound`) answers ``with max/min`` by branch and bound
    where the bound's analysis allows it (:func:`.optimise.branch_and_bound`).

    >>> from gravitas_smt.csp import parse_model
    >>> m = parse_model("var x = 0; P() = inc{x = x + 1;} -> P();\n#define two x == 2;\n#assert P() reaches two;")
    >>> r = check_assertion(m, m.assertions[0])
    >>> r.verdict.value, r.witness
    ('VALID', ('inc', 'inc'))
    """
    if search not in SEARCHES:
        raise OptionError(f"unknown search {search!r}: choose one of {', '.join(SEARCHES)}")
    if assertion.kind is AssertKind.REFINES:
        raise UnsupportedError("refinement checking (#assert ... refines ...)", assertion.span)
    limits = limits or Limits()
    asked = limits.timeout
    started = time.perf_counter()
    system = None
    with budget.limited(limits.timeout, limits.max_states):
        try:
            system = build_system(model, assertion.process, compiled=compiled)
            if system is None:
                raise OptionError("this process cannot be compiled to a finite transition system")
            built = time.perf_counter() - started
            if limits.timeout is not None:  # the search gets what building left of the time
                limits = replace(limits, timeout=max(limits.timeout - built, 0.0))
            declared = tuple(dict.fromkeys((*resources, *declared_in(model.text))))
            try:
                result = _dispatch(model, assertion, system, search, limits, dominance, declared, branch_and_bound)
            except ResourceError as exc:  # a name the model's own comment declared: say so, not "--resource"
                raise as_pragma(exc, resources, model.text) from None
        except budget.LimitReached as exc:
            seconds = time.perf_counter() - started
            extra = {"system": "compiled" if isinstance(system, TransitionSystem) else "terms"} if system else {}
            stats = Stats(engine="explicit", seconds=seconds, states=0, transitions=0, search=search, extra=extra)
            return CheckResult(assertion.text, Verdict.INCONCLUSIVE, stats, reason=exc.reason)
    if asked is not None and result.reason and result.reason.startswith("timeout of "):
        # the search's own message gives what building left of the limit: the limit as asked
        result = replace(result, reason=f"timeout of {asked} s reached" + result.reason.partition(" reached")[2])
    s = result.stats
    extra = {**s.extra, "search_seconds": round(s.seconds, 6), "build_seconds": round(built, 6)}
    extra["system"] = "compiled" if isinstance(system, TransitionSystem) else "terms"
    return replace(result, stats=replace(s, seconds=s.seconds + built, extra=extra))


def _after_analysis(limits: Limits) -> Limits:
    """The search's limits: the time the analyses before it (resources, bound; they tick the run's budget) left."""
    return limits if limits.timeout is None else limits.within_budget()


def _dispatch(
    model: Model,
    assertion: Assertion,
    system: System,
    search: str,
    limits: Limits,
    dominance: bool = True,
    declared: tuple[str, ...] = (),
    branch_and_bound: bool | None = None,
) -> CheckResult:
    text = assertion.text
    kind = assertion.kind

    def pred(e: Expr):
        return compile_expr(resolve_conditions(e, model.conditions), system.env)

    if kind is not AssertKind.REACHES and declared:
        raise OptionError("--resource: resource dominance prunes only reaches assertions")
    if kind is AssertKind.REACHES:
        if assertion.condition is None:
            raise SemanticError("reaches needs a condition", assertion.span)
        goal = pred(assertion.condition)
        goal_e = resolve_conditions(assertion.condition, model.conditions)
        obj_e = None if assertion.objective is None else resolve_conditions(assertion.objective, model.conditions)
        sense = assertion.sense or "max"
        chains, extra = antichains_for(
            system, goal_e, obj_e, sense if obj_e is not None else None, enabled=dominance, declared=declared
        )
        if assertion.objective is not None:
            from .bound import bound_for_within

            gains, more = bound_for_within(system, goal_e, obj_e, sense, budget.remaining(), enabled=branch_and_bound)
            limits = _after_analysis(limits)
            result = reaches_optimum(
                system, goal, pred(assertion.objective), sense, text, limits, search, chains, {**extra, **more},
                bound=gains, pump=None if gains is not None else _pump_slot(system, goal_e, obj_e, sense, declared),
            )
        else:
            result = reaches(system, goal, text, _after_analysis(limits), search, chains, extra)
        # a pump whose goal needs rounds not written out is replayed in two parts (.unbounded.PumpWatch._proven)
        if result.verdict is Verdict.VALID and not result.stats.extra.get("unbounded", {}).get("rounds"):
            _confirm(system, result, lambda s: bool(goal(s[1])), "does not reach the goal")
        return result
    if kind is AssertKind.DEADLOCKFREE:
        result = deadlock_free(system, text, limits, search)
        if result.verdict is Verdict.NOT_VALID:
            _confirm(
                system, result, lambda s: not list(system.successors(s)) and not system.terminated(s), "is no deadlock"
            )
        return result
    if kind is AssertKind.NONTERMINATING:
        result = nonterminating(system, text, limits, search)
        if result.verdict is Verdict.NOT_VALID:
            _confirm(system, result, lambda s: not list(system.successors(s)), "can still move")
        return result
    if kind is AssertKind.DIVERGENCEFREE:
        return _loop_confirmed(system, divergence_free(system, text, limits))
    if kind is AssertKind.DETERMINISTIC:
        result = deterministic(system, text, limits)
        if result.verdict is Verdict.NOT_VALID:
            # the visible trace replays (tau steps implicit) and its last event is possible there
            if not replay(system, result.witness or (), implicit_tau=True).ok:
                raise InternalError(f"witness of {text} does not replay")
        return result
    if kind is AssertKind.LTL:
        if assertion.ltl is None:
            raise SemanticError("an LTL assertion needs a formula", assertion.span)
        safety = _state_formula(assertion.ltl.arg) if _is_always(assertion.ltl) else None
        if safety is not None:
            prop = pred(safety)
            result = invariant(system, prop, text, limits, search)
            if result.verdict is Verdict.NOT_VALID:
                _confirm(system, result, lambda s: not prop(s[1]), "satisfies the invariant")
            return result
        sem = Semantics(model)

        def event_atom(ev) -> str:
            try:
                return sem.label(ev, None)
            except NeedsData:
                raise SemanticError("an LTL event's indices must be constants", ev.span) from None

        return _loop_confirmed(system, check_ltl(system, assertion.ltl, pred, event_atom, text, limits))
    raise UnsupportedError(f"assertion kind {kind.value}", assertion.span)


def _pump_slot(system: System, goal_e: Expr, obj_e: Expr, sense: str, declared: tuple[str, ...]):
    """The objective a search without a bound may prove unbounded (:func:`.unbounded.pump_slot`), or None.

    The resource analysis is the one dominance asked for (kept on the system), also with ``--no-dominance``.
    """
    from ..ts.resources import analyse
    from .unbounded import pump_slot

    if not isinstance(system, TransitionSystem):
        return None
    return pump_slot(system, analyse(system, goal_e, obj_e, sense, exhaustive=True, declared=declared), obj_e, sense,
                     goal_e)


def _is_always(f: LTL) -> bool:
    return isinstance(f, LUnary) and f.op == "[]"


def _state_formula(f: LTL) -> Expr | None:
    """``f`` as an expression when it is a boolean combination of state propositions."""
    if isinstance(f, LProp):
        return f.expr
    if isinstance(f, LEvent):
        return None
    if isinstance(f, LUnary) and f.op == "!":
        a = _state_formula(f.arg)
        return None if a is None else neg(a)
    if isinstance(f, LBinary) and f.op in ("&&", "||", "->", "<->"):
        a, b = _state_formula(f.left), _state_formula(f.right)
        if a is None or b is None:
            return None
        if f.op == "&&":
            return conj(a, b)
        if f.op == "||":
            return disj(a, b)
        if f.op == "->":
            return disj(neg(a), b)
        return disj(conj(a, b), conj(neg(a), neg(b)))
    return None


def _confirm(system: System, result: CheckResult, claim, failure: str) -> None:
    """Replay ``result``'s witness and check ``claim`` on a state it ends in."""
    r = replay(system, result.witness or ())
    if not r.ok:
        raise InternalError(f"witness of {result.assertion} does not replay: {r.reason}")
    if not any(claim(s) for s in r.states):
        raise InternalError(f"witness of {result.assertion} {failure} when replayed")


def _loop_confirmed(system: System, result: CheckResult) -> CheckResult:
    """Replay prefix + loop + loop of a lasso counterexample (it must be takeable twice)."""
    if result.verdict is Verdict.NOT_VALID and result.loop is not None:
        trace = (*result.witness, *result.loop, *result.loop)  # type: ignore[misc]
        r = replay(system, trace)
        if not r.ok and result.loop:
            raise InternalError(f"counterexample of {result.assertion} does not replay: {r.reason}")
    return result
