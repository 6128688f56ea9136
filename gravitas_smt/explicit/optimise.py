"""``reaches cond with max(expr)`` / ``with min(expr)``: the best value over every reachable goal state.

The whole reachable state space is explored (the optimum is proven, not
guessed); the witness is the trace to the first state, in breadth-first
order, that attains the optimum, so among optimal states a nearest one.
With dominance pruning (:mod:`.dominance`) only the states a kept one does
not dominate are explored; the optimum is the same, and the witness an
optimal run, not always a nearest one.

Branch and bound (``bound``, a :class:`~gravitas_smt.ts.gains.Gains` from
:func:`.bound.bound_for`), for the default breadth-first order best first: the
stored state of highest bound is expanded first (ties: the earliest stored, so
a small model's witness is the breadth-first one), a successor whose bound
cannot beat the incumbent is dropped before it is stored, and the search ends
once the highest bound left is no better than the incumbent: every state it
expands has a bound above the optimum, which any branch and bound with this
bound must expand too (short of dominance). A successor's bound is asked for with the
incumbent as its ``floor``: the bound's costlier part (:mod:`gravitas_smt.ts.route`) is
solved only where the cheaper one cannot cut. Why not a dive first: on the
survey the dive cost more than the states its incumbent saved (figures:
docs/decisions/2026-12-17-explicit-best-first.md). With ``order="dfs"`` a first
incumbent comes from a greedy dive (depth first, the successor of best bound
first, :data:`DIVE` expansions); then the same depth-first search runs, but a
successor whose bound cannot beat the incumbent is dropped before it is
stored, and a stored one whose bound no longer can when it is taken up is not
expanded. Why the optimum is unchanged: the bound of a
state is no less than the objective of every goal state reachable from it
(:mod:`gravitas_smt.ts.gains`), and no step can fault (:func:`.bound.fault_free`),
so a dropped state only leads to goal states no better than the incumbent,
which is the value of a goal state already met; along an optimal run, the
first state dropped proves that the incumbent is optimal already, and if none
is, the search meets the run's goal state (best first: a state left when the
search ends is one dropped, since its bound is no better than the incumbent). Goal states are tested as they are
generated, so the incumbent is always a state met, and its witness is the
trace to it (through the store, or the dive's own path), replayed by the caller.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..errors import ChoiceError
from ..result import CheckResult, Verdict
from ..ts.system import System
from .store import LimitHit, Limits, Search
from .unbounded import Pump, PumpWatch

#: expansions of the greedy dive that gives branch and bound its first incumbent: at least DIVE, at most
#: DIVE_MAX, and it stops once it has gone on DIVE_PATIENCE times as long as it took to find its best
DIVE, DIVE_MAX, DIVE_PATIENCE = 20_000, 60_000, 3
#: for the breadth-first order, branch and bound expands the stored state of highest bound first (no dive)
BEST_FIRST = True


def reaches_optimum(
    system: System,
    goal: Callable[[tuple], object],
    objective: Callable[[tuple], object],
    sense: str,
    text: str = "reaches with",
    limits: Limits | None = None,
    order: str = "bfs",
    dominance=None,
    extra: dict | None = None,
    bound=None,
    pump=None,
) -> CheckResult:
    """The maximum (``sense="max"``) or minimum of ``objective`` over reachable goal states.

    ``pump`` (from :func:`.unbounded.pump_slot`, None: not looked for) lets the search without a bound
    prove the objective unbounded (:mod:`.unbounded`): the answer is then VALID with no optimum, the
    lasso run as its witness and value, the reason saying so and ``unbounded`` in the stats' extra.

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=4)])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),),
    ...     (Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=inc),))
    >>> r = reaches_optimum(ts, lambda v: v[0] % 2 == 1, lambda v: v[0], "max")
    >>> r.value, r.witness
    (3, ('inc', 'inc', 'inc'))
    """
    if sense not in ("max", "min"):
        raise ChoiceError("sense", sense, ("max", "min"))
    if dominance is not None:
        dominance.stop = goal
    extra = extra or {}
    if bound is not None:
        out = branch_and_bound(system, goal, objective, sense, limits, order, dominance, bound)
        stats = out.search.stats(**extra, **out.counts)
        if out.limit is not None:
            reason = out.limit
            if out.value is not None:
                reason += f"; best value found so far {out.value} (not proven {sense}imal)"
            return CheckResult(text, Verdict.INCONCLUSIVE, stats, reason=reason, witness=out.trace)
        if out.value is None:
            return CheckResult(text, Verdict.NOT_VALID, stats)
        return CheckResult(text, Verdict.VALID, stats, witness=out.trace, value=out.value)
    search = Search(system, limits, order, dominance=dominance)
    best: list = [None, None]  # value, state id
    better = (lambda a, b: a > b) if sense == "max" else (lambda a, b: a < b)
    watch = None if pump is None else PumpWatch(system, pump, goal, objective, search.succ)
    twins = None  # with dominance, the pairs a pump may be made of, met as the later state retires the earlier
    if watch is not None and dominance is not None:
        dominance.twin = watch.twin(dominance.analysis)
        twins = dominance.twins if dominance.twin is not None else None
    started = time.perf_counter()
    deadline = None if search.limits.timeout is None else started + search.limits.timeout
    expanded = [0]
    current: list = [None]

    def before(i: int, s) -> bool:
        values = s[1]
        if goal(values):
            v = objective(values)
            if best[0] is None or better(v, best[0]):
                best[0], best[1] = v, i
        if watch is not None:
            expanded[0] += 1
            current[0] = s
            if twins and watch.retired(search.store, twins, deadline, expanded[0]) is not None:
                return True
            if watch.due(expanded[0]):
                return watch.look(search.store, (i, best[1]), deadline) is not None
        return False

    def expand(i: int) -> bool:  # a dead pump's state (no goal reachable from it) is not expanded
        if watch.pruned and watch.dead_end(current[0]):
            pruned[0] += 1
            return False
        return True

    pruned = [0]
    try:
        search.run(lambda i, s, nxt: False, before=before,
                   expand=expand if watch is not None and watch.blind else None)
    except LimitHit as exc:
        reason = exc.reason
        if watch is not None and search.store:  # once more, a short suffix search past the limit
            last = len(search.store) - 1
            late = time.perf_counter() + LATE_SUFFIX_SECONDS
            found = watch.retired(search.store, twins, late, expanded[0]) if twins else None
            if found is None:
                found = watch.look(search.store, (best[1], last), late, LATE_SUFFIX_STATES)
            if found is not None:
                return _unbounded(text, found, search.stats(**extra, **_watched(watch, pruned[0])))
        if best[0] is not None:
            reason += f"; best value found so far {best[0]} (not proven {sense}imal)"
        # the best goal run met so far goes with the answer (a run of the model, not proven best)
        trace = search.store.trace(best[1]) if best[1] is not None else None
        stats = search.stats(**extra, **_watched(watch, pruned[0]))
        return CheckResult(text, Verdict.INCONCLUSIVE, stats, reason=reason, witness=trace)
    if watch is not None and watch.found is not None:
        return _unbounded(text, watch.found, search.stats(**extra, **_watched(watch, pruned[0])))
    if best[1] is None:
        return CheckResult(text, Verdict.NOT_VALID, search.stats(**extra, **_watched(watch, pruned[0])))
    value = int(best[0]) if not isinstance(best[0], bool) else int(best[0])
    return CheckResult(text, Verdict.VALID, search.stats(**extra, **_watched(watch, pruned[0])),
                       witness=search.store.trace(best[1]), value=value)


#: past a search's limit, the last look for a pump searches for its suffix this long and over this many states
LATE_SUFFIX_SECONDS, LATE_SUFFIX_STATES = 0.25, 20_000


def _watched(watch: PumpWatch | None, pruned: int = 0) -> dict:
    """The stats of the pump watch: how many checks ran, states of dead pumps not expanded (nothing where none was
    looked for)."""
    return {} if watch is None else {"pump_checks": watch.checks, "pump_pruned_states": pruned,
                                     "pump_twin_checks": watch.twin_checks}


def _unbounded(text: str, pump: Pump, stats) -> CheckResult:
    """A proven unbounded objective as an answer: VALID (a goal state is reachable), no optimum; the lasso run
    with the cycle once is the witness and its value the value; ``unbounded`` in the stats says the rest."""
    stats = replace(stats, extra={**stats.extra, "unbounded": pump.as_dict()})
    return CheckResult(text, Verdict.VALID, stats, witness=pump.witness, value=pump.value, reason=pump.reason())


@dataclass
class Outcome:
    """What :func:`branch_and_bound` found: the best value and the trace to it (None: no goal state met)."""

    search: Search
    value: int | None
    trace: tuple[str, ...] | None
    counts: dict
    limit: str | None = None


def _flat(labels) -> list[str]:
    out: list[str] = []
    for x in labels:
        if isinstance(x, tuple):
            out.extend(x)
        else:
            out.append(x)
    return out


def branch_and_bound(system: System, goal, objective, sense: str, limits: Limits | None, order: str,
                     dominance, bound) -> Outcome:
    """The optimum by branch and bound over :class:`~.store.Search` (module docstring)."""
    sign = 1 if sense == "max" else -1
    search = Search(system, limits, order, dominance=dominance)
    succ = search.succ
    est = bound.bound
    counts = {"bound_pruned_states": 0, "bound_pruned_frontier": 0, "bound_dead_states": 0}
    best: list = [None, None]  # sign * value, ("path", labels) or ("store", parent id, label)
    s0 = system.initial()
    if goal(s0[1]):
        best[0], best[1] = sign * objective(s0[1]), ("path", ())
    started = time.process_time()
    first = BEST_FIRST and order == "bfs"
    # the greedy dive: depth first, best bound first, seen states skipped
    stack: list = [(s0, ())]
    seen = {s0}
    n = last = 0
    while not first and stack and n < DIVE_MAX and (n < DIVE or n < DIVE_PATIENCE * last):
        state, path = stack.pop()
        n += 1
        kids = []
        for label, s in succ(state):
            vals = s[1]
            if goal(vals):
                v = sign * objective(vals)
                if best[0] is None or v > best[0]:
                    best[0], best[1] = v, ("path", (*path, label))
                    last = n
            if s in seen:
                continue
            seen.add(s)
            b = est(s)
            if b is None or (best[0] is not None and b <= best[0]):
                continue
            kids.append((b, label, s))
        kids.sort(key=lambda k: k[0])
        stack.extend((s, (*path, label)) for _, label, s in kids)
    del stack, seen
    counts["dive_value"] = None if best[0] is None else sign * best[0]
    counts["dive_expansions"] = n
    counts["dive_cpu_seconds"] = round(time.process_time() - started, 6)
    cur = [0]

    def pruned(state) -> list:
        out = []
        top = best[0]
        for label, s in succ(state):
            vals = s[1]
            if goal(vals):
                v = sign * objective(vals)
                if top is None or v > top:
                    best[0] = top = v
                    best[1] = ("store", cur[0], label)
            b = est(s, top)  # a bound no better than top is cut whatever it is: no tighter one is asked for
            if b is None:
                counts["bound_dead_states"] += 1
                continue
            if top is not None and b <= top:
                counts["bound_pruned_states"] += 1
                continue
            out.append((label, s, -b) if first else (label, s))
        return out

    if first:
        search = Search(system, limits, "best", dominance=dominance)
        b0 = est(s0)
        if b0 is None:  # no goal state is reachable at all
            return Outcome(search, None, None, counts)
        search.key0 = -b0
    search.succ = pruned
    states = search.store.states

    def before(i: int, s) -> bool:
        cur[0] = i
        if first and best[0] is not None and -search.popped <= best[0]:
            # best first: no state left has a bound above the incumbent, so none is expanded
            counts["bound_pruned_frontier"] += len(search.heap) + 1
            return True
        return False

    def expand(i: int) -> bool:
        top = best[0]
        if top is None or first:
            return True
        b = est(states[i])
        if b is None or b <= top:
            counts["bound_pruned_frontier"] += 1
            return False
        return True

    limit = None
    try:
        search.run(lambda i, s, nxt: False, before=before, expand=expand)
    except LimitHit as exc:
        limit = exc.reason
    counts["bound_curves"] = getattr(bound, "computed", None)
    route = getattr(bound, "route", None)
    counts["bound_route_solves"] = None if route is None else route.solved
    if best[0] is None:
        return Outcome(search, None, None, counts, limit)
    found = best[1]
    path = found[1] if found[0] == "path" else (*search.store.trace(found[1]), found[2])
    trace = tuple(_flat(path))
    return Outcome(search, sign * best[0], trace, counts, limit)
