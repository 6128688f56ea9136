"""The optimum of ``reaches goal with max/min(v)`` proven by an inductive invariant that Z3 checks in one step.

:func:`certify` runs a best-first branch and bound over the concrete states
of the system searched (the large-block system): a state is expanded while
its bound, :meth:`.potential.GainsBound.concrete` (``sign * v`` plus what the
state can still gain, the same numbers as the per-step bound of
:mod:`.bmc`), beats the best goal value met; a state that a stored one
dominates (:mod:`gravitas_smt.ts.resources`: the same location and other
cells, every resource no better) is not stored. That gives a candidate
optimum ``opt``, the run to it (replayed by the caller before it is
reported), and the set ``R`` of the states it expanded with a bound above
``opt``. It then asks Z3 to prove, over the one-step transition relation of
:mod:`.unroll` (the encoding every other answer of ``--engine smt`` rests on),
that

    Inv(s) = ranges(s) ∧ r >= 0 ∧ P(s) ∧ (s ⪯ some state of R  ∨  excluded(loc)  ∨  B(s) <= sign·opt)

(``B``: the least of ``sign·v + ahead(s)`` and, where a budget ``r`` is
found (:mod:`.arcs`), the Lagrangian knapsack bounds of :class:`Knapsack`
and the potentials of :mod:`.cert_lp` (one LP over the position's arcs, made
least at the initial state and, as the search goes, at a few states it
expands), which the search uses too, all rounded down since ``v`` is an
integer (``B < opt + 1``); ``⪯``: dominated, as above, R kept as its
antichains per group (below); ``P``: the projections of :mod:`gravitas_smt.ts.gains`, the values a
few cells take together at each location; ``excluded``: a location from which
no goal location is reachable) holds initially, is preserved by every step
that does not fault, admits no faulty step and no goal state with
``sign·v > sign·opt``. Then every reachable state satisfies ``Inv``, no step
of the model goes wrong, and no reachable goal state beats ``opt``: the
optimum is proven, whatever the search, the dominance or the analysis got
wrong (a wrong bound makes a check fail, never a wrong answer). Each check is
``unsat`` of the negation; ``sat`` or ``unknown`` gives no proof (the caller
goes on with its ``Λ > best`` loop; the search's run stays a bounded answer).

How the checks are split (:func:`prove`; each piece is ``unsat`` of its
negation, and each is at least as strong as the part of the obligation it
stands for). Write ``Inv = Base ∧ (M ∨ P)``: ``Base`` the ranges, the floor
and the projections, ``P`` the bound part, ``M = ⋁_g M_g`` one disjunct per
group ``g`` of R (a location and the values of the other cells, with its
antichain of resource rows), built by the same code at steps 0 and 1.

- initial: ``init ⇒ Base ∧ (M_g0 ∨ P)`` for the initial state's own group
  ``g0`` (else with all of ``M``);
- faults: ``Base ∧ fault`` alone (else with ``M ∨ P``);
- goal: the two cases ``Base ∧ P`` and ``Base ∧ M``;
- step: (1) ``Base ∧ T ⇒ Base'``; then, with ``Base'`` a hypothesis and
  ``¬Inv' = ¬M' ∧ ¬P'``, (2) the case ``P`` once per edge ``i`` taken
  (the unrolling's step keeps the edge in ``0..E-1``, so the cases cover it):
  ``Base ∧ P ∧ T ∧ edge = i ∧ Base' ∧ ¬P'`` (else with ``¬M'`` too), and (3)
  per group ``g``: ``Base ∧ M_g ∧ T ∧ Base' ∧ ¬P' ∧ ⋀_{h ∈ H(g)} ¬M'_h``
  where ``H(g)`` is a subset of the groups (those the search met as successors
  of ``g``'s states: a guess that makes the check stronger, never weaker; a
  miss gives ``sat`` and the case is tried again with all of ``¬M'``); all
  the groups of one location at once first, when no step leaves it. The
  cases are the disjuncts of ``Inv`` (``P``, and ``M``'s own ``M_g``), so they
  cover ``Inv ∧ T`` by construction. When (1) fails, the step is one query
  (as with :data:`SPLIT_STEP` false, the form measured before, where ``M``
  is a trie over the cells).

Why: with the discrete cells of a group known, Z3 only follows the edges of
one location with known tables and the few groups they lead to, where the one
query searched all of ``Inv`` against all of ``¬Inv'``; one incremental
solver per location holds ``Base ∧ T ∧ Base' ∧ ¬P' ∧ loc = l`` and takes one
group per frame (fresh solvers per case, or groups batched in one
disjunction, measured slower: ``docs/decisions/2026-12-17-certificate-split.md``).
Faster still (:mod:`.cert_edges`, ``docs/decisions/2026-12-17-certificate-faster.md``):
the bound's case (2) per edge on the relation specialised to that edge and its
two locations, or (:mod:`.cert_rows`) without ``P`` in the query at all: Z3 proves the edge's effect on the
objective, the budgets, the flags and the position (its arcs rows), and each bound's change along the rows is
checked ``<= 0`` in Python, from the same description its formula is built from; on a system of many block
edges (:mod:`.cert_groups`) the bound's cases (2) are first asked per group of edges (the terms the step
leaves ``P``'s cells at, ``P`` at the source and ``P'`` at the target), each group one query, an edge a group
leaves open going edge by edge as above; and the groups' cases (3)
without a query each, by a
simulation Z3 proves once per edge (a state that dominates another takes the
same edge to a state that dominates its successor) and a check of the
antichain's concrete successors; a group it does not close keeps its query.

Why a certificate at all: the step-indexed encoding proves the optimum of the pipeline family with
tens of thousands of conflicts, relearning the same facts at every step
index (``docs/decisions/2026-12-17-bmc-profile.md``); an invariant over states
is checked once, for one step. The one-step check grows with ``R``
(``docs/decisions/2026-12-17-bmc-arcs.md``), split as above about linearly: above
:data:`MAX_PROOF_STATES` antichain states it is not tried.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass
from fractions import Fraction
from operator import itemgetter

import z3

from ..errors import GravitasError
from ..lang.ast import TRUE, Assign
from ..lang.codegen import Closures, compile_expr
from ..lang.interp import evaluate, execute
from ..ts.gains import Cells, NoBound, stmts
from ..ts.resources import analyse
from .arcs import analyse_arcs
from .cert_cases import Members, and_all, by_cases, or_any, solver_until, why_not
from .cert_floor import floor as objective_floor
from .cert_rows import gains_form
from .unroll import Unrolling, written_names
from .z3expr import as_bool, as_int

#: at most this many states are expanded before the search gives up (no certificate)
MAX_STATES = 200_000
#: no proof is tried for an invariant with more states than this (the one-step check grows faster than them)
MAX_PROOF_STATES = 100_000
#: at most this many multipliers of the budget in :class:`Knapsack`
MAX_LAMBDAS = 3
#: the share of the time left that a caller gives the certificate before its own search (``check``'s
#: ``Λ > best`` loop, ``plan_gtn``'s task-level loop): a wrong proposal fails fast; one that runs out of
#: time is on a model where those loops do not finish either (``docs/decisions/2026-12-17-certificate-split.md``)
CERTIFICATE_SHARE = 0.75
#: the ``search`` of an answer that a proven certificate gave (``check`` and ``plan`` print it)
SEARCH = "z3 proof of an inductive invariant (certificate)"


def proof_reason(stats: dict, where: str = "") -> str:
    """Why a proven certificate's value is optimal, from its ``stats``; ``where`` names the step's system."""
    knap = stats.get("knapsack")
    return (f"an inductive invariant, proven by z3 over one step{where}: {stats['states']} states of a best-first "
            "search, every other state bounded by the gains bound" + (f" or a knapsack over {knap}" if knap else ""))
#: the step check as the case split of the module docstring (False: one query, as before; for comparison)
SPLIT_STEP = True


@dataclass
class Certificate:
    """The search's best value and the original events of a run to it, whether Z3 proved it optimal (``proven``;
    why not: ``stats["failed"]``), and what it took."""

    value: int
    trace: tuple[str, ...]
    stats: dict
    proven: bool = True


def _moves(system, state, closures: Closures | None = None):
    """``(events, successor)`` for every edge of ``system`` that runs from ``state``.

    ``closures`` (:class:`gravitas_smt.lang.codegen.Closures` of the system's environment): the guards and
    updates compiled to Python, the interpreter's semantics (a property test of ``lang`` checks that they
    agree) at a fraction of its cost; None: interpreted.

    On a large-block system, :meth:`~gravitas_smt.ts.blocks.BlockSystem.expand` of each block, with the
    state after each prefix of original edges kept for the blocks that share it (a task's edge and then its
    two ways on: half the interpreter's work in the search; the same steps, tested).
    """
    if getattr(system, "expand", None) is None:
        for label, t in system.successors(state):
            yield (label,), t
        return
    base = system.original
    env = base.env
    runs: dict = {(): (state[1], ())}  # prefix of original edges -> (values after it, its events), None: stuck
    for i in system.out[state[0]]:
        parts = system.edges[i].parts
        hit = runs.get(parts, False)
        if hit is False:
            k = len(parts) - 1
            while parts[:k] not in runs:
                k -= 1
            hit = runs[parts[:k]]
            for m in range(k, len(parts)):
                if hit is not None:
                    e = base.edges[parts[m]]
                    if closures is not None:
                        g = closures.guard((e.guard,) if e.guard != TRUE else ())
                        if g is None or g(hit[0]):
                            f = closures.update(e.update)
                            hit = (hit[0] if f is None else f(hit[0]), (*hit[1], e.label))
                        else:
                            hit = None
                    elif evaluate(e.guard, env, hit[0]):
                        new = list(hit[0])
                        execute(e.update, env, new)
                        hit = (tuple(new), (*hit[1], e.label))
                    else:
                        hit = None
                runs[parts[: m + 1]] = hit
        if hit is not None:
            yield hit[1], (base.edges[parts[-1]].dst, hit[0])


class Mover:
    """:func:`_moves` with every original edge's guard and update compiled once, and the prefixes a location's
    blocks share laid out once (a list per location: the parent prefix, the edge's compiled guard and
    update; the events of a prefix are the same for every state): the same ``(events, successor)`` pairs in
    the same order, at a fraction of the cost per state (``docs/decisions/2026-12-17-certificate-search.md``).
    """

    def __init__(self, system) -> None:
        self.system = system
        self.closures = Closures(getattr(system, "original", system).env)
        self._plans: dict = {}  # location -> (nodes, ends)

    def _plan(self, loc: int) -> tuple:
        system, c = self.system, self.closures
        base = system.original
        index: dict = {(): 0}
        nodes: list = [None]  # node -> (parent node, guard or None, update or None)
        events: list = [()]
        ends = []
        for i in system.out[loc]:
            parts = system.edges[i].parts
            for m in range(len(parts)):
                key = parts[: m + 1]
                if key not in index:
                    e = base.edges[parts[m]]
                    index[key] = len(nodes)
                    nodes.append((index[parts[:m]], c.guard((e.guard,) if e.guard != TRUE else ()), c.update(e.update)))
                    events.append((*events[index[parts[:m]]], e.label))
            n = index[parts]
            ends.append((n, events[n], base.edges[parts[-1]].dst))
        hit = self._plans[loc] = (nodes, ends)
        return hit

    def __call__(self, state):
        if getattr(self.system, "expand", None) is None:
            yield from _moves(self.system, state, self.closures)
            return
        plan = self._plans.get(state[0])
        nodes, ends = plan if plan is not None else self._plan(state[0])
        vals: list = [state[1]]
        for k in range(1, len(nodes)):
            par, g, f = nodes[k]
            v = vals[par]
            if v is not None and (g is None or g(v)):
                vals.append(v if f is None else f(v))
            else:
                vals.append(None)
        for n, ev, dst in ends:
            v = vals[n]
            if v is not None:
                yield ev, (dst, v)


#: the potential bound of :mod:`.cert_lp` (one LP over the position's arcs) beside the others, where it applies
#: (False: as before, for comparison)
POTENTIAL = True
#: with POTENTIAL, every this many states the search adds a potential made least at the state it expands next,
#: up to MAX_REFRESH in all (1: the initial state's alone, as first measured)
REFRESH = 256
MAX_REFRESH = 16
#: with POTENTIAL, a proof that fails is tried again without the potentials (their search and proof, as before)
RETRY = True
#: the search with :class:`Mover`, integer bounds and dominance keys over the written cells only (False: as
#: before, for comparison: ``experiments/bench_blocks.py --compare before,once``)
FAST_SEARCH = True
#: with FAST_SEARCH, a successor's bounds are computed only until one cuts it (the same search, a few per cent
#: less of it at Level 1 with 12 survey areas: ``docs/decisions/2026-12-17-certificate-fixed-costs.md``)
EARLY_CUT = True
#: with FAST_SEARCH, a successor that a stored state dominates is dropped before its bounds are computed (the same
#: search: nothing is stored until after the bounds; at Level 2 with 8 survey areas 19 of 30 thousand successors
#: are dominated and 5 cut by a bound: ``docs/decisions/2026-12-17-certificate-fixed-costs.md``)
DOMINANCE_FIRST = True


def search(system, gb, goal, objective, deadline: float | None, resources=(), knap=None,
           successors: dict | None = None, unread=(), integral: bool = False, extra=(),
           refresh=None) -> tuple | Stopped | str:
    """Best-first branch and bound on ``system``: ``(opt, trace, R, expanded, transitions)``, or where it
    stopped early (time, :data:`MAX_STATES`) the best run met (:class:`Stopped`), or why none.

    With ``resources`` (:func:`gravitas_smt.ts.resources.analyse`), a state that a state already stored
    dominates (the same location and other cells, each resource no better) is not stored; the cells of
    ``unread`` (variables nothing reads: :attr:`gravitas_smt.ts.resources.Analysis.unread`) are not compared,
    since no step, goal or objective depends on them. With ``knap``
    (:class:`Knapsack`), a state's bound is the least of the two. With ``successors``, every expanded state
    is mapped there to the list of its successors (:func:`prove` reads them, to pick its cases' targets).
    ``integral``: the knapsack's bound rounded down (the objective is an integer,
    so no reachable value lies between; :func:`prove` is then given ``integral`` too, and its bound part
    says ``bound < opt + 1``), and the states expanded with a bound ``> opt`` in those terms. ``extra``: more
    bounds (:class:`.cert_lp.PotentialBound`, with ``integral``), the least counts; with ``refresh`` (a state ->
    such a bound or None; ``extra`` then a list), every :data:`REFRESH` states one made least at the state
    about to be expanded joins ``extra`` (at most :data:`MAX_REFRESH`), and a state whose bound the new ones
    lower is put back in its new place (or cut).
    """
    extra = extra if isinstance(extra, list) else list(extra)
    ts = getattr(system, "original", system)
    env = ts.env
    sign = gb.sign
    s0 = system.initial()
    fast = FAST_SEARCH

    def bound(t, cut=None):
        """The least of the bounds at ``t``; with ``cut`` (integral bounds), the first found at most ``cut`` instead
        (the state is cut either way: the answer to ``bound(t) <= cut`` is the same, the rest not computed)."""
        b = gb.concrete(system, t)
        if b is None or (cut is not None and b <= cut):
            return b
        for x in reversed(extra) if cut is not None else extra:  # the newest first: made least nearest to t
            y = x.floor_at(t)
            if y is not None and y < b:
                if cut is not None and y <= cut:
                    return y
                b = y
        if knap is None:
            return b
        return min(b, knap.floor_at(t)) if integral else min(Fraction(b), knap.concrete(t))

    b0 = bound(s0)
    if b0 is None:
        return "no goal location is reachable from the initial state"
    parent: dict = {s0: None}
    best: list = [None, None]  # sign * value, (state, events) of the goal reached
    closures = Closures(env)
    moves_of = Mover(system) if fast else (lambda st: _moves(system, st, closures))
    is_goal, value = compile_expr(goal, env), compile_expr(objective, env)
    if is_goal(s0[1]):
        best = [sign * int(value(s0[1])), (s0, None)]
    heap = [(-b0, 0, s0, len(extra))]  # (-bound, tie, state, how many of extra the bound saw)
    n = moves = 0
    expanded: list = []
    lay = system.layout
    pol = {lay[r.name].offset: r.polarity for r in resources if not lay[r.name].decl.shape}
    kept: dict = {}
    dead = {lay[n].offset + i for n in unread for i in range(lay[n].decl.size)}
    others = [i for i in range(len(s0[1])) if i not in pol and i not in dead]
    signed = list(pol.items())
    if fast:  # a cell no edge writes has its initial value in every state: not compared
        names: set = set()
        for e in ts.edges:
            written_names(e.update, names)
        wrote = {lay[n].offset + i for n in names if n in lay for i in range(lay[n].decl.size)}
        others = [i for i in others if i in wrote]
    pick = itemgetter(*others) if len(others) > 1 else (lambda v: tuple([v[i] for i in others]))

    def dominated(t) -> bool:
        values = t[1]
        key = (t[0], tuple([values[i] for i in others]))
        mine = tuple([p * values[i] for i, p in signed])
        rows = kept.setdefault(key, [])
        if any(all(a >= b for a, b in zip(r, mine, strict=True)) for r in rows):
            return True
        rows.append(mine)
        return False

    def dominated_fast(t, store: bool = True) -> bool:
        """The same answer; the rows kept an antichain (a row mine covers dropped); ``store`` false: only the answer,
        nothing stored."""
        values = t[1]
        key = (t[0], pick(values))
        mine = tuple([p * values[i] for i, p in signed])
        rows = kept.get(key)
        if rows is None:
            if store:
                kept[key] = [mine]
            return False
        if len(mine) == 1:
            m = mine[0]
            if any(r[0] >= m for r in rows):
                return True
            if store:
                rows[:] = [r for r in rows if r[0] > m]
        elif len(mine) == 2:
            m0, m1 = mine
            if any(r[0] >= m0 and r[1] >= m1 for r in rows):
                return True
            if store:
                rows[:] = [r for r in rows if not (m0 >= r[0] and m1 >= r[1])]
        else:
            if any(all(a >= b for a, b in zip(r, mine, strict=True)) for r in rows):
                return True
            if store:
                rows[:] = [r for r in rows if not all(b >= a for a, b in zip(r, mine, strict=True))]
        if store:
            rows.append(mine)
        return False

    if fast:
        dominated = dominated_fast  # noqa: F811

    if pol or dead:
        dominated(s0)
    first = fast and DOMINANCE_FIRST and bool(pol or dead)
    pops = 1
    while heap:
        nb, _, s, seen = heapq.heappop(heap)
        if best[0] is not None and -nb <= best[0]:
            break
        if refresh is not None and seen == len(extra) and pops % REFRESH == 0 and len(extra) < MAX_REFRESH:
            got = refresh(s)  # a bound made least at this state: the others it covers lose their place too
            if got is not None:
                extra.append(got)
        pops += 1
        if seen < len(extra):  # bounds added since it was pushed: its place again
            b = -nb
            for x in extra[seen:]:
                y = x.floor_at(s)
                if y is not None and y < b:
                    b = y
            if b < -nb:
                if best[0] is None or b > best[0]:
                    n += 1
                    heapq.heappush(heap, (-b, n, s, len(extra)))
                continue
        expanded.append((s, -nb, len(extra)))
        if len(expanded) > MAX_STATES or (deadline is not None and len(expanded) % 256 == 0
                                          and time.monotonic() >= deadline):
            why = f"the search stopped after {len(expanded)} states"
            return why if best[0] is None else Stopped(why, best[0], _run_to(parent, best[1]))
        succ = None if successors is None else successors.setdefault(s, [])
        for events, t in moves_of(s):
            moves += 1
            if succ is not None:
                succ.append(t)
            if is_goal(t[1]):
                v = sign * int(value(t[1]))
                if best[0] is None or v > best[0]:
                    best = [v, (s, events)]
            if t in parent:
                continue
            parent[t] = (s, events)
            if first and dominated(t, False):  # what the check after the bound would answer, without the bound
                continue
            b = bound(t, best[0] if fast and integral and EARLY_CUT else None)
            if b is None or (best[0] is not None and b <= best[0]) or ((pol or dead) and dominated(t)):
                continue
            n += 1
            heapq.heappush(heap, (-b, n, t, len(extra)))
    if best[0] is None:
        return "no goal state was met"
    opt = best[0]

    def above(s, b, seen) -> bool:  # the bound at expansion, and those added since, above opt
        for x in extra[seen:]:
            y = x.floor_at(s)
            if y is not None and y < b:
                b = y
        return b > opt

    return opt, _run_to(parent, best[1]), [s for s, b, seen in expanded if above(s, b, seen)], len(expanded), moves


@dataclass(frozen=True)
class Stopped:
    """:func:`search` stopped (``why``) after it met a goal state: the best value met (``sign * value``) and the
    events of the run to it."""

    why: str
    opt: int
    trace: tuple[str, ...]


def _run_to(parent: dict, best: tuple) -> tuple[str, ...]:
    """The original events of the run to the goal reached by ``best`` (a state and the events of its last step,
    None for the state itself), through the search's ``parent`` links."""
    end, last = best
    trace: list[tuple[str, ...]] = [] if last is None else [last]
    cur = end
    while parent[cur] is not None:
        cur, events = parent[cur]
        trace.append(events)
    return tuple(x for events in reversed(trace) for x in events)


def prove(system, gb, goal, objective, opt: int, inside: list, resources, deadline: float | None,
          knap=None, successors: dict | None = None, split: bool | None = None, unread=(),
          integral: bool = False, extra=()) -> tuple[bool, dict]:
    """Z3's checks of the module docstring for ``opt`` (``sign * value``) and the states ``inside`` (R).

    ``successors`` (:func:`search`'s; the states of R not in it are expanded again) give the targets of the
    step check's cases; with ``split`` false (None: :data:`SPLIT_STEP`) every check is one query, as before.
    R's groups leave the variables of ``unread`` (:func:`search`'s) free. ``integral``: the knapsack's part of
    the bound says ``bound < opt + 1`` (:func:`search`'s rounded bound; sound, the objective being an integer).
    ``extra``: :func:`search`'s (their ``B < opt + 1`` joins the bound part, their floors the base).
    """
    u = Unrolling(system, stutter=False, prefix="@cert:")
    sign = gb.sign
    lay = system.layout
    cells = [(d.name, i) for d in lay.decls if d.name in u.written for i in range(d.size)]
    offsets = [lay[name].offset + i for name, i in cells]

    def val(t):
        return z3.BoolVal(bool(t)) if isinstance(t, bool) else z3.IntVal(int(t))

    # R as antichains: per location and values of the other cells, the resource values no other state of R
    # dominates (a state that one of them dominates is in the invariant too; the checks say whether that holds)
    pol = {lay[r.name].offset: r.polarity for r in resources if r.name in u.written and not lay[r.name].decl.shape}
    disc = [(t, o) for t, o in zip(cells, offsets, strict=True) if o not in pol and t[0] not in unread]
    res = [(t, o) for t, o in zip(cells, offsets, strict=True) if o in pol]
    groups: dict = {}
    state_of: dict = {}  # (group, row) -> a state of R with them
    for loc, values in inside:
        key = (loc, tuple(values[o] for _, o in disc))
        row = tuple(pol[o] * values[o] for _, o in res)
        groups.setdefault(key, []).append(row)
        state_of.setdefault((key, row), (loc, values))
    for key, rows in groups.items():
        rows.sort(reverse=True)
        top: list = []
        for r in rows:
            if not any(all(a >= b for a, b in zip(t, r, strict=True)) for t in top):
                top.append(r)
        groups[key] = top
    stats_groups = (len(groups), sum(len(v) for v in groups.values()))

    # the discrete cells in the order of a trie: fewest distinct values over R first, so that prefixes are shared
    distinct = [len({k[1][n] for k in groups}) for n in range(len(disc))]
    order = sorted(range(len(disc)), key=lambda n: (distinct[n], n))

    def member(j: int) -> z3.BoolRef:
        """The state at step ``j`` is one of R's or dominated by one, as a trie over the location and the other
        cells: with the cells known, Z3 follows one path of it instead of visiting every state of R."""
        dterms = [u.var(name, j, i) for (name, i), _ in disc]
        rterms = [pol[o] * u.var(name, j, i) for (name, i), o in res]

        def leaf(rows) -> z3.BoolRef:
            if not res:
                return z3.BoolVal(True)
            return z3.Or([z3.And([t <= v for t, v in zip(rterms, r, strict=True)]) for r in rows])

        def node(items: list, depth: int) -> z3.BoolRef:
            if depth == len(order):
                return leaf(items[0][1])
            n = order[depth]
            by: dict = {}
            for dv, rows in items:
                by.setdefault(dv[n], []).append((dv, rows))
            if len(by) == 1:
                ((v, sub),) = by.items()
                return z3.And(dterms[n] == val(v), node(sub, depth + 1))
            return z3.Or([z3.And(dterms[n] == val(v), node(sub, depth + 1)) for v, sub in sorted(by.items())])

        by_loc: dict = {}
        for (loc, dv), rows in groups.items():
            by_loc.setdefault(loc, []).append((dv, rows))
        out = [z3.And(u.loc(j) == loc, node(items, 0)) for loc, items in sorted(by_loc.items())]
        return z3.Or(out) if out else z3.BoolVal(False)

    proj = gb.gains.proj
    computed = proj.computed if proj is not None else list  # read when used: the search may add more
    decl = gb.gains.cells.decl if gb.gains.cells is not None else {}
    kept = [x for x in range(len(system.locations)) if x not in getattr(system, "eliminated", ())]

    def projected(j: int) -> list[z3.BoolRef]:
        at = {x: u.loc(j) == x for x in kept}
        out = [or_any(list(at.values()))]
        for track, sets in computed():
            terms = []
            for c in track:
                name, k, _ = decl[c]
                terms.append(u.var(name, j, k))
            eqs: dict = {}  # (cell, value) -> the atom, shared by the rows
            alts = []
            for x in kept:
                rows = []
                for tup in sets[x]:
                    row = []
                    for n, v in enumerate(tup):
                        a = eqs.get((n, v))
                        if a is None:
                            a = eqs[(n, v)] = terms[n] == val(v)
                        row.append(a)
                    rows.append(and_all(row))
                alts.append(and_all([at[x], or_any(rows) if rows else z3.BoolVal(False)]))
            out.append(or_any(alts))
        return out

    # the bounds of P, each a Form (:mod:`.cert_rows`): its Z3 term below and its arithmetic per edge alike
    gform, excluded = gains_form(gb, system, opt)
    forms = [gform, *(knap.forms(opt, integral) if knap is not None else ()),
             *(x.form(x.q * opt + (x.q - 1 if integral else 0)) for x in extra)]

    def pruned(j: int) -> z3.BoolRef:
        loc = u.loc(j)
        v = sign * as_int(u.prop(objective, j))
        excl = [loc != x for x in kept if x in excluded]
        out = [z3.Not(z3.And(excl)) if excl else z3.BoolVal(False)]
        return z3.Or(out + [f.term(u, j, v) <= f.limit for f in forms])

    lifted: list = []  # the objective's floor (:mod:`.cert_floor`), when the base alone admits a fault

    built: dict = {}  # (j, number of floors) -> base(j)

    def base(j: int) -> list[z3.BoolRef]:
        """``ranges(s) ∧ r >= 0 ∧ P(s) ∧ F(s)`` at step ``j``: the part of the invariant that does not name R."""
        key = (j, len(lifted), len(computed()))
        hit = built.get(key)
        if hit is None:
            floor = [] if knap is None else [knap.floor(u, j)]  # the budget stays at least 0 (checked as the rest)
            floor += [f for x in extra for f in x.floors(u, j) if all(not f.eq(y) for y in floor)]
            hit = built[key] = [*u.ranges(j), *floor, *projected(j), *(f.at(u, objective, sign, j) for f in lifted)]
        return list(hit)

    def inv(j: int) -> z3.BoolRef:
        return z3.And(*base(j), z3.Or(member(j), pruned(j)))

    stats: dict = {"states": len(inside), "groups": stats_groups[0], "antichain": stats_groups[1]}
    if stats_groups[1] > MAX_PROOF_STATES:
        stats["failed"] = f"{stats_groups[1]} states in the invariant, more than {MAX_PROOF_STATES}"
        return False, stats
    stats["checks"] = ["faults", "initial", "goal", "step"]
    t_floor = time.process_time()
    fault = u.fault(0)
    fault_free = None  # the base's conjuncts (ids) when the query below shows it admits no fault
    if not z3.is_false(fault):  # a faulty step from the base: conjoin a floor of the objective, if one is found
        s = solver_until(deadline)
        if s is not None:
            s.add(*base(0), fault)
            r = s.check()
            if r == z3.unsat:
                fault_free = [c.get_id() for c in base(0)]
            if r == z3.sat:
                f = objective_floor(system, u, base, objective, sign, resources, successors or {}, deadline)
                if f is not None:
                    lifted.append(f)
                    stats["floor"] = f"{f.q}·{'' if sign > 0 else '-'}objective - {f.p}·{f.name} >= {f.k}"
    stats["floor_seconds"] = round(time.process_time() - t_floor, 3)
    if SPLIT_STEP if split is None else split:
        closures = Closures(getattr(system, "original", system).env)
        mover = Mover(system) if FAST_SEARCH else (lambda st: _moves(system, st, closures))
        mem = Members(u, disc, res, pol, groups, state_of, mover, successors)
        s0 = system.initial()
        start = (s0[0], tuple(s0[1][o] for _, o in disc))

        def flat(j: int) -> z3.BoolRef:  # inv(j) with M as the disjunction of the groups, not a trie
            return and_all([*base(j), or_any([mem.any(j), pruned(j)])])

        rows = _edge_rows(system, u, gb, goal, objective, forms, excluded) if EDGE_ROWS else None
        ok = by_cases(u, mem, base, pruned, flat, goal, objective, sign, opt, start, deadline, stats,
                      (disc, res, pol, unread), rows, fault_free)
        if rows is not None:
            stats["edge_rows"] = rows.stats
        stats["variables"] = len(u.pool)
        return ok, stats
    t0 = time.process_time()
    inv0 = inv(0)
    stats["inv0_build"] = round(time.process_time() - t0, 3)
    pairs = [(u.loc(0), u.loc(1))] + [(u.var(name, 0, i), u.var(name, 1, i)) for name, i in cells]
    inv1 = z3.substitute(inv0, *pairs)  # the same invariant one step on (building it again costs more)
    checks = {
        "faults": [inv0, u.fault(0)],
        "initial": [u.init(), z3.Not(inv0)],
        "goal": [inv0, as_bool(u.prop(goal, 0)), sign * as_int(u.prop(objective, 0)) > opt],
        "step": [inv0, *u.trans(0), z3.Not(inv1)],
    }
    stats["build_seconds"] = round(time.process_time() - t0, 3)
    stats["variables"] = len(u.pool)
    for name, cons in checks.items():
        if z3.is_false(cons[-1]):
            continue
        s = solver_until(deadline)
        if s is None:
            stats["failed"] = f"{name}: the time limit"
            return False, stats
        s.add(*cons)
        r = s.check()
        stats[f"{name}_seconds"] = round(time.process_time() - t0, 3)
        if r != z3.unsat:
            stats["failed"] = f"{name}: {why_not(s, r)}"
            return False, stats
    return True, stats


#: the bound's step case of an edge closed by its effect lemma and the bounds' arithmetic where both hold
#: (:mod:`.cert_rows`; False: every edge by its query with P, as before; for comparison)
EDGE_ROWS = True


def _edge_rows(system, u, gb, goal, objective, forms: list, excluded: set):
    """The :class:`.cert_rows.EdgeRows` of the proof, or None where the arcs analysis finds no position."""
    from .cert_edges import EdgeSteps, case_solver
    from .cert_rows import EdgeRows, effects

    arcs = arcs_of(system, goal, objective, "max" if gb.sign > 0 else "min")
    g = gb.gains
    if arcs is None or g.cells is None:
        return None
    flag_cells = {c for f in forms for _, _, c, _, _ in f.flags}
    d = system.layout[arcs.pos[0]].decl
    positions = range(d.lo, d.hi + 1) if d.lo is not None and d.hi is not None else None
    return EdgeRows(u, EdgeSteps.of(u), forms, excluded, effects(system, arcs, flag_cells, g.cells), gb.sign,
                    objective, positions, case_solver)


def best_first(system, gb, goal, objective, deadline: float | None, *, knapsack: bool = True,
               successors: dict | None = None, integral: bool = False, extra=(), refresh=None):
    """:func:`search` set up as :func:`certify` runs it (the resources of :func:`~gravitas_smt.ts.resources.analyse`,
    the :class:`Knapsack` unless ``knapsack`` is false): ``(found, knapsack, resources)``, or why not (a step the
    interpreter rejects: the caller's fault check reports it). ``integral``, ``extra``, ``refresh``: as
    :func:`search` takes them."""
    resources = analyse(getattr(system, "original", system), goal, objective, "max" if gb.sign > 0 else "min")
    try:
        knap = _knapsack(system, gb, goal, objective) if knapsack else None
        found = search(system, gb, goal, objective, deadline, resources.resources, knap, successors,
                       resources.unread, integral, extra, refresh)
    except GravitasError as exc:
        return f"the search met an error: {exc}"
    return found, knap, resources


def certify(system, gb, goal, objective, deadline: float | None = None, potential: bool | None = None
            ) -> Certificate | str:
    """The optimum proven by an inductive invariant (module docstring), the best run found when the proof fails or
    the search stops early (``proven`` false, ``stats["failed"]`` says why), or why there is neither.
    ``potential`` (None: :data:`POTENTIAL`): with the bounds of :mod:`.cert_lp`; a proof that fails with them is
    tried again without them (:data:`RETRY`)."""
    t0 = time.process_time()
    successors: dict = {}
    use = POTENTIAL if potential is None else potential
    integral = FAST_SEARCH or use
    extra: list = []
    refresh = None
    if use:
        from .cert_lp import potential_bound

        pb = potential_bound(system, gb, goal, objective)
        if pb is not None:
            extra.append(pb)
            if MAX_REFRESH > 1:
                def refresh(st):
                    return potential_bound(system, gb, goal, objective, state=st)
    t_lp = time.process_time() - t0
    ran = best_first(system, gb, goal, objective, deadline, successors=successors, integral=integral,
                     extra=extra, refresh=refresh)
    if isinstance(ran, str):
        return ran
    found, knap, resources = ran
    if isinstance(found, str):
        return found
    if isinstance(found, Stopped):  # no proof, but a run: the caller's incumbent (replayed before it is shown)
        return Certificate(gb.sign * found.opt, found.trace, {"failed": found.why, "knapsack": None if knap is None
                                                                else knap.budget}, False)
    opt, trace, inside, expanded, moves = found
    t1 = time.process_time()
    ok, stats = prove(system, gb, goal, objective, opt, inside, resources.resources, deadline, knap, successors,
                      unread=resources.unread, integral=integral, extra=extra)
    if not ok and extra and RETRY and (deadline is None or time.monotonic() < deadline):
        # a potential Z3 does not find inductive (the arcs analysis ruled a value out by projections the base
        # does not have, say): the search and the proof again without it, as before it
        again = certify(system, gb, goal, objective, deadline, potential=False)
        if isinstance(again, Certificate) and again.proven:
            again.stats["potential"] = f"not inductive ({stats.get('failed')}): proven without it"
            return again
    stats["knapsack"] = None if knap is None else knap.budget
    stats["potential"] = (f"root {extra[0].root}, {t_lp:.3f} s, {len(extra)} made least at states of the search"
                          if extra else None)
    stats |= {"expanded": expanded, "transitions": moves, "search_seconds": round(t1 - t0, 3),
              "proof_seconds": round(time.process_time() - t1, 3)}
    return Certificate(gb.sign * opt, trace, stats, ok)


class Knapsack:
    """``sign·v + ahead(loc)`` plus a Lagrangian bound of the knapsack of the open once-flags in one budget.

    A budget (:mod:`.arcs`: a variable that stays at least 0, every decrement
    guarded) that only edges closing once-flags refill: what a run can still
    spend is at most ``cap = r + Σ refills still open``. Each open flag of
    :mod:`gravitas_smt.ts.gains` is an item worth its value there
    (:meth:`.potential.GainsBound.concrete`'s) that costs at least the least
    amount of ``r`` an edge that writes its cell spends. For every ``λ >= 0``,
    ``Σ_open max(0, value - λ·cost) + λ·cap`` bounds what the items still
    closed can gain (weak duality of the knapsack's LP), and it never grows
    along a step (closing a flag gains at most its value and spends at least
    its cost; other steps gain nothing and spend); a few fixed ``λ`` (the
    items' ratios) are tried, the least counts. Z3 checks all that anyway.
    Linear, so it costs the solver about what the gains bound does.
    """

    def __init__(self, gb, budget: str, cell: int, refills: list, items: list, lambdas: list) -> None:
        self.gb, self.budget, self.cell, self.refills, self.items = gb, budget, cell, refills, items
        self.lambdas = lambdas  # Fractions
        self._at: dict = {}  # location -> _scaled(location)

    def concrete(self, state) -> Fraction:
        return Fraction(*self._least(state))

    def floor_at(self, state) -> int:
        """:meth:`concrete` rounded down (an integer objective cannot lie between)."""
        t, q = self._least(state)
        return t // q

    def _least(self, state) -> tuple[int, int]:
        """``(q·bound, q)`` of the least bound over the multipliers."""
        loc, values = state
        g = self.gb.gains
        cap = values[self.cell] + sum(up for c, a, up in self.refills if values[c] == a)
        base = self.gb.sign * values[g.cell] + g.ahead[loc]
        best = None  # (q * bound, q) of the least bound so far, in integers (Fractions cost the search 2x)
        for p, q, items in self._scaled(loc):
            t = q * base + p * cap
            for c, a, w in items:
                if values[c] == a:
                    t += w
            if best is None or t * best[1] < best[0] * q:
                best = (t, q)
        return best

    def _scaled(self, loc: int) -> list:
        """Per ``λ = p / q``: ``(p, q, [(cell, open value, max(0, q·value - p·cost))...])`` at ``loc``."""
        hit = self._at.get(loc)
        if hit is None:
            hit = self._at[loc] = []
            for lam in self.lambdas:
                p, q = lam.numerator, lam.denominator
                items = [(c, a, q * vals[loc] - p * cost) for c, a, vals, cost in self.items]
                hit.append((p, q, [(c, a, w) for c, a, w in items if w > 0]))
        return hit

    def floor(self, u, j: int) -> z3.BoolRef:
        """The budget is at least 0 at step ``j``."""
        name, idx, _ = self.gb.gains.cells.decl[self.cell]
        return u.var(name, j, idx) >= 0

    def forms(self, opt: int = 0, integral: bool = False) -> list:
        """Per ``λ = p / q``: ``q`` times the bound as a :class:`.cert_rows.Form`, its limit ``q·opt`` (``+ q - 1``
        with ``integral``: the bound rounded down is at most ``opt``)."""
        from .cert_rows import Form

        g = self.gb.gains
        decl = g.cells.decl
        locs = sorted({x for _, _, vals, _ in self.items for x in vals})
        name, idx, _ = decl[self.cell]
        out = []
        for lam in self.lambdas:
            p, q = lam.numerator, lam.denominator
            flags = [(decl[c][0], decl[c][1], c, a, p * up) for c, a, up in self.refills]
            for c, a, vals, cost in self.items:
                scaled = {x: max(0, q * vals[x] - p * cost) for x in locs}
                if any(scaled.values()):
                    flags.append((decl[c][0], decl[c][1], c, a, scaled))
            out.append(Form(q, q * opt + (q - 1 if integral else 0), [(name, idx, self.cell, p)], flags, None,
                            {x: q * g.ahead[x] for x in locs}))
        return out

    def terms(self, u, j: int, signed_v) -> list[tuple[z3.ArithRef, int]]:
        """Per ``λ = p / q``: ``q`` times the bound at step ``j`` (``signed_v``: ``sign * v`` there), and ``q``."""
        return [(f.term(u, j, signed_v), f.v) for f in self.forms()]


def _knapsack(system, gb, goal, objective) -> Knapsack | None:
    """The :class:`Knapsack` of the first budget that only once-flagged edges refill, or None."""
    arcs = arcs_of(system, goal, objective, "max" if gb.sign > 0 else "min")
    if arcs is None:
        return None
    lay = system.layout
    g = gb.gains
    cells = g.cells if g.cells is not None else Cells(getattr(system, "original", system))
    rows_of = {**{e: list(t.values()) for e, t in arcs.tabled.items()}, **{e: [r] for e, r in arcs.fixed.items()}}
    flag_of = {e: (c, a) for c, a, edges in arcs.flags for e in edges}
    locs = [x for x in range(len(system.locations)) if x not in getattr(system, "eliminated", ())
            and g.ahead[x] is not None]
    for r, (name, idx, _) in enumerate(arcs.budgets):
        refills, ok = {}, True
        for e, rows in rows_of.items():
            up = max((row[2][r] for row in rows), default=0)
            if up > 0:
                if e not in flag_of:
                    ok = False
                    break
                refills[flag_of[e]] = max(refills.get(flag_of[e], 0), up)
        if not ok:
            continue
        costs = []
        for f in g.flags:
            spent = [row[1][r] for e in range(len(system.edges)) if _writes_cell(system, cells, e, f.cell)
                     for row in rows_of.get(e, ())]
            costs.append(min(spent) if spent else 0)
        if not any(costs):
            continue
        items, ratios = [], set()
        for f, cost in zip(g.flags, costs, strict=True):
            vals = {x: max(0, gb._value(f, x)) for x in locs}
            if any(vals.values()):
                items.append((f.cell, f.open, vals, cost))
                if cost > 0:
                    ratios |= {Fraction(v, cost).limit_denominator(4) for v in vals.values() if v > 0}
        lambdas = sorted(ratios)
        if not lambdas:
            continue
        if len(lambdas) > MAX_LAMBDAS:  # evenly spread over the ratios
            lambdas = [lambdas[round(k * (len(lambdas) - 1) / (MAX_LAMBDAS - 1))] for k in range(MAX_LAMBDAS)]
        cell = lay[name].offset + idx
        return Knapsack(gb, name, cell, [(c, a, up) for (c, a), up in refills.items()], items, lambdas)
    return None


_ARCS: list = [None, None]  # the last (key, answer) of arcs_of; the key holds the system, so its id stays its own


def arcs_of(system, goal, objective, sense: str):
    """:func:`.arcs.analyse_arcs` of the query, or None where it finds none; the last answer kept (the knapsack
    and :mod:`.cert_lp` ask for the same one)."""
    key = (system, id(system), goal, objective, sense)
    if _ARCS[0] is not None and _ARCS[0][0] is system and _ARCS[0][1:] == key[1:]:
        return _ARCS[1]
    try:
        out = analyse_arcs(system, goal, objective, sense)
    except NoBound:
        out = None
    _ARCS[:] = [key, out]
    return out


def _writes_cell(system, cells: Cells, e: int, cell: int) -> bool:
    """Whether block edge ``e`` of ``system`` (its chain of original edges) assigns ``cell``."""
    chain = system.chain(e) if hasattr(system, "chain") else (system.edges[e],)
    return any(isinstance(s, Assign) and cells.element(s.target) == cell for p in chain for s in stmts(p.update))
