"""The SAT certificate of :mod:`.maxsat_cert` checked case by case: R's steps concretely or by PySAT, the bound by
arithmetic.

The proposal is :func:`.maxsat_cert.propose`'s (the certificate's best-first search: ``opt``, the run to it, the
states ``R`` it expanded above ``opt``). The invariant is :mod:`.maxsat_cert`'s without its window on Λ, over the
*exact* task-level states (configuration, discrete cells, counted resources and Λ as integers)::

    Inv(s) = Base(s) ∧ (M(s) ∨ P(s))

``M``: ``s`` is dominated by a row of ``R`` (R's states grouped by configuration and discrete cells, the groups of
one configuration merged; a row bounds Λ and each counted resource from above); ``P``: one of the search's bound
forms holds, ``qq·Λ + const_q + Σ_open w_q + p·budget <= qq·opt`` (the gains bound, ``p = 0``, and the knapsack's
multipliers, each coefficient the largest over the configuration's locations). The obligations, split so that
none needs the arithmetic CDCL does by enumeration (the bound's step took 20 of the 28 s at 4 segments as one
query, ``docs/decisions/2026-12-17-maxsat-certificate.md``):

- **the bound, by exact arithmetic** (``bound``, both ways): for every automaton edge ``q → q'`` and leaf of its
  task, each form's value after the leaf is at most its value before, from every state the leaf fires in (the
  leaf's Λ change and resource outcome are constants, a flag it does not write keeps its value, a cell it does not
  fix takes its worst value): so ``P(s) ⇒ P(s')``; every weight and ``const_q`` is non-negative, so ``P`` at a
  goal gives ``Λ <= opt``.
- **R's steps concretely** (:data:`CONCRETE`, the default where the rows are upper bounds on Λ and the counted
  resources and R's cells are discrete cells of the encoding): PySAT proves over
  :meth:`.task_maxsat.TaskMaxSAT.one_step` (the clauses of every step of the unrolling, from a free state), each
  ``unsat`` under assumptions, ``Base ∧ T ∧ ¬Base'`` (``base``), ``Base ∧`` a fault leaf fires (``faults``), that
  every step is some automaton edge with one of its task's outcomes (leaves) (``complete``), and per edge and
  outcome a *lemma* (``lemma``): from a Base state, the step is from the edge's configuration to its target, the
  outcome's cube and requirements hold before it, each discrete cell after it is the outcome's write or its value
  before, and each counted resource after it is at most the outcome's successor of its value before (a set
  value, or ``r - c``: for the last, the two clauses ``y -> d`` and ``d -> (r' >= x -> r >= x + c)`` for every
  ``x`` are looked up in the CNF, a resolution, so that no query enumerates the values; an untouched resource by
  its frame clauses and the lemma's "no outcome that jumps it fired"). Λ after it is Λ plus the outcome's change
  by the encoding's own definition (the soft clauses weigh the outcomes). Then, with no solver, per group and
  row of R and each outcome enabled at the group's cells (a cell R does not read matches any value) whose
  requirement the row's top meets, the outcome's successor of the top is under the bound or dominated by a row of
  its target group; no row's top with Λ above ``opt`` meets a goal leaf; the initial state is in a row and
  satisfies Base. Every state a row dominates fires only outcomes the top fires (same cells, less of each
  resource), to a successor the lemma puts below the top's (the outcomes move the resources monotonically), and
  ``M`` and ``P`` are closed downwards: so its successor is in ``M ∨ P``.
- **R's steps by PySAT, one query per row** (``concrete=False`` or where the concrete check does not apply): on
  one incremental solver (renewed every :data:`REFRESH` queries), ``base`` and ``faults`` as above; per row of R,
  "a state the row dominates takes a leaf, other than those the arithmetic bounds, to a state in none of the rows
  of the groups the row's leaves lead to" (``rows``: the row's cube and upper bounds, the bounded leaves'
  negations and one selector per target group as assumptions); per group whose rows need no such query, "no leaf
  but the enabled ones fires" (``leaves``); per row that allows ``Λ > opt``, none of its states is a goal state
  with ``Λ > opt`` (``goal``); and a model of the initial state in a row (``initial``). The leaves a ``rows``
  query need not follow are found by arithmetic: those whose successor from the row's top satisfies ``P`` (``P``
  grows with Λ and the budget, and a leaf moves them by constants, so the successor of every state the row
  dominates does too), and those whose requirement exceeds the row's top.

A case that does not hold fails the certificate (the caller's linear search goes on), never a weaker claim.
Soundness as :mod:`.maxsat_cert`'s: the encoding's states are lower bounds of the exact ones (order encodings; Λ
clamped at the window's floor), so each SAT check covers the exact successor. Then every reachable state
satisfies ``Inv``, no task faults, and no plan ends in the goal with Λ above ``opt``. Why one query per row, on
that path: with the cube and the bounds assumed, unit propagation settles each leaf (a conflict or two per
query), where one query over all of R searched them; MiniSat watches the first two literals of a sorted clause,
so the selectors and gates are numbered first and a group's clauses are visited only when it is a target. The
concrete check replaced those queries (a few hundred lemmas instead of 5-15k queries at 10-12 segments).
Figures: ``docs/decisions/2026-12-17-maxsat-cases.md``, ``docs/decisions/2026-12-17-maxsat-pipeline-10.md``.
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from operator import itemgetter

from .maxsat_cert import CertificateSkipped, Proposal, _Checks, antichain, increasing, location_configs
from .task_maxsat import TaskMaxSAT, _neg, _Ok

#: the SAT solver of the checks: MiniSat 2.2 (thousands of small queries under assumptions; it answered them in
#: 0.83 s against Glucose 4.2's 0.99 s at 10 segments, docs/decisions/2026-12-17-maxsat-cases.md)
SOLVER = "m22"
#: a fresh solver every this many queries: a query's learnt clauses name one row's cube and help no other, and
#: MiniSat keeps them all (at 12 segments, 22k of them slowed each query; every 3,000: about 20 % off the SAT
#: time, docs/decisions/2026-12-17-maxsat-cases.md)
REFRESH = 3000
#: R's steps, goal and initial state checked concretely: per group and row, each task outcome enabled at the group's
#: cells taken from the row's top by its own numbers (its successor then in a row of R or under the bound), and per
#: automaton edge and outcome one SAT lemma that the encoding's step is that outcome's, bounded by its successor;
#: False: one SAT query per row (docs/decisions/2026-12-17-maxsat-pipeline-10.md)
CONCRETE = True


def proof_reason(stats: dict) -> str:
    """Why a proven certificate's value is optimal (the stats' ``proof:`` line), naming what proved what."""
    knap = stats.get("knapsack")
    if stats.get("method") == "concrete":
        return (f"an inductive invariant over one task step: {stats['states']} states of a best-first search (the "
                f"certificate's) in {stats['rows']} rows, their steps checked from each task outcome's successor by "
                "exact arithmetic; that each outcome bounds the encoding's step, the base and the faults proven by "
                "SAT (PySAT); every other state bounded by the gains bound" + (f" or a knapsack over {knap}" if knap
                                                                                 else "")
                + ", whose step is checked per leaf by exact arithmetic")
    return (f"an inductive invariant over one task step: {stats['states']} states of a best-first search (the "
            f"certificate's) in {stats['rows']} rows, whose steps, base, faults and goal are proven by SAT (PySAT); "
            "every other state bounded by the gains bound" + (f" or a knapsack over {knap}" if knap else "")
            + ", whose step is checked per leaf by exact arithmetic")


def bound_steps(ch: _Checks, enc: TaskMaxSAT) -> str | None:
    """The ``bound`` obligation of the module docstring over ``ch``'s forms: None when every leaf keeps every
    form from growing (and every form's constant and weights are non-negative), else which leaf does not."""
    forms, tmx = ch.forms, ch.tmx
    aut = enc.aut
    dom = enc.cells.domain

    def weights(form) -> dict[int, dict]:
        out: dict[int, dict] = {}  # encoding cell -> {open value: weight}
        for c, a, w in form[2]:
            d = out.setdefault(tmx[c][2], {})
            d[a] = d.get(a, 0) + w
        return out

    budget = None
    wf: dict[int, list] = {}
    for q, fs in forms.items():
        if fs is True:
            continue
        wf[q] = [weights(f) for f in fs]
        for qq, const, ws, p, cells in fs:
            if qq <= 0 or const < 0 or p < 0 or any(w < 0 for _, _, w in ws):
                return f"a bound form at configuration {q} has a negative coefficient"
            for c in cells:
                budget = tmx[c][0]
    for e in aut.edges:
        fa, fb = forms.get(e.src), forms.get(e.dst)
        if fa is None or fb is True:
            continue  # no state of R's configurations there, or no goal reachable after the step
        if fa is True or fb is None:
            return f"{e.task}: the bound has a form at configuration {e.src} but not at {e.dst}"
        for cube, out in enc.leaves[e.task]:
            if not isinstance(out, _Ok):
                continue
            writes = dict(out.writes)
            need = dict(out.req)
            spent = 0
            for r, kind, v in out.res:
                if r == budget:
                    # a reset to v from at least its requirement, and never from below the resource's bottom
                    spent = v if kind == "d" else v - max(enc.bottom[r], need.get(r, enc.bottom[r]))
            for k, (before, after) in enumerate(zip(fa, fb, strict=True)):
                qq, p = before[0], before[3]
                if after[0] != qq or after[3] != p:
                    return f"the bound forms of configurations {e.src} and {e.dst} differ in kind"
                delta = qq * out.lam + after[1] - before[1] + p * spent
                wa, wb = wf[e.src][k], wf[e.dst][k]
                for o in set(wa) | set(wb):
                    if o in cube:
                        vals = (cube[o],)
                    elif o in dom:
                        vals = dom[o]
                    elif o in enc.cells.const:
                        vals = (enc.cells.const[o],)
                    else:
                        return f"a flag of the bound is not a discrete cell of the encoding ({o})"
                    worst = None
                    for v in vals:
                        v2 = writes.get(o, v)
                        t = wb.get(o, {}).get(v2, 0) - wa.get(o, {}).get(v, 0)
                        worst = t if worst is None else max(worst, t)
                    delta += worst or 0
                if delta > 0:
                    return f"{e.task}: the bound may grow by {delta} (form {k}, configuration {e.src} -> {e.dst})"
    return None


class _Forms:
    """The bound's forms evaluated exactly on a task-level state (configuration, encoding cells, resources, Λ)."""

    def __init__(self, ch: _Checks) -> None:
        self.ch = ch
        self.budget = None
        self.at: dict[int, list | bool] = {}
        for q, fs in ch.forms.items():
            if fs is True:
                self.at[q] = True
                continue
            out = []
            for qq, const, ws, p, cells in fs:
                for c in cells:
                    self.budget = ch.tmx[c][0]
                out.append((qq, const, [(ch.tmx[c][2], a, w) for c, a, w in ws], p))
            self.at[q] = out

    def flags(self, q: int, cells: dict, free: set):
        """Per form at configuration ``q``: ``(qq, const + the open flags' weights, p)`` for the discrete values
        ``cells`` (a cell in ``free`` counts its worst value: open wherever it weighs); True: no goal reachable
        (the bound holds), None: no form (it does not)."""
        fs = self.at.get(q)
        if fs is None or fs is True:
            return fs
        out = []
        for qq, const, ws, p in fs:
            t = const
            for o, a, w in ws:
                if o in free or cells.get(o) == a:
                    t += w
            out.append((qq, t, p))
        return out

    def holds(self, fl, lam: int, budget: int) -> bool:
        """Some form of ``fl`` (:meth:`flags`'s) holds at Λ ``lam`` and the budget ``budget``."""
        if fl is None or fl is True:
            return fl is True
        opt = self.ch.prop.opt
        return any(qq * lam + t + p * budget <= qq * opt for qq, t, p in fl)


def _initial_base(enc: TaskMaxSAT) -> bool:
    """The initial state satisfies Base (every invariant clause of the encoding)."""
    init = enc.init
    return all(any((init[o] == v) == p for o, v, p in clause) for clause in enc.invariants)


def _initial_bounded(enc: TaskMaxSAT, ch: _Checks, forms: _Forms, free: set) -> bool:
    """The initial state satisfies Base and the bound ``P`` (exact arithmetic on its values): ``Inv`` holds there
    without a row of R (R holds the states the search expanded, which need not include a root the bound cuts)."""
    if not _initial_base(enc):
        return False
    init = enc.init
    cells = {ch.tmx[o][2]: init[ch.tmx[o][2]] for o in ch.disc} | dict(enc.cells.const)
    budget = forms.budget
    return forms.holds(forms.flags(enc.aut.initial, cells, free), enc.lambda0,
                       0 if budget is None else int(enc.steps.decl(budget).init[0]))


def _getter(idx: list[int]):
    """``values -> tuple(values[i] for i in idx)``, as :func:`operator.itemgetter` (which gives no tuple for one)."""
    if len(idx) == 1:
        i = idx[0]
        return lambda v: (v[i],)
    return itemgetter(*idx) if idx else (lambda v: ())


def _merged(ch: _Checks) -> list[tuple[int, tuple, list]]:
    """R's groups with those of one configuration and discrete values merged, each an antichain of rows."""
    merged: dict = {}
    for q, dv, rows in ch.groups:
        merged.setdefault((q, dv), set()).update(rows)
    groups = []
    for (q, dv), rows in merged.items():
        groups.append((q, dv, antichain(rows)))
    return groups


def _base_selectors(cnf, one, invariants, fresh, steps: tuple[int, ...]):
    """Selector literals: "Base holds at step j" for each of ``steps``, "some clause of Base fails at step 1", and
    "some fault fires in the step" (the ``base`` and ``faults`` queries assume them)."""
    base = [fresh() for _ in steps]
    broken1 = fresh()
    bs = []
    for clause in invariants:
        for sel, j in zip(base, steps, strict=True):
            cnf.add([-sel, *(one._lit(a, j) for a in clause)])
        b = fresh()
        bs.append(b)
        for a in clause:
            cnf.add([-b, _neg(one._lit(a, 1))])
    cnf.add([-broken1, *bs])
    fault = fresh()
    cnf.add([-fault, *(y for _, _, y, _ in one.faults)])
    return base, broken1, fault


@contextmanager
def _interrupting(deadline: float | None, current: list):
    """While the block runs, a timer interrupts ``current[0]`` (the solver in use, or None) at ``deadline``
    (``time.monotonic``); yields False when the deadline has already passed."""
    if deadline is None:
        yield True
        return
    left = deadline - time.monotonic()
    if left <= 0:
        yield False
        return
    timer = threading.Timer(left, lambda: current[0] is not None and current[0].interrupt())
    timer.start()
    try:
        yield True
    finally:
        timer.cancel()


def _proved(name: str, answer: bool | None, proves: bool, stats: dict) -> bool:
    """Whether the solver's ``answer`` to query ``name`` (None: interrupted) is the one that proves it; if not,
    ``stats["failed"]`` says why."""
    if answer is None:
        stats["failed"] = f"{name}: the time limit"
    elif answer != proves:
        stats["failed"] = f"{name}: sat (the proposal is not an inductive invariant of the task-level system)"
    return answer is not None and answer == proves


def _solve_all(queries, deadline: float | None, stats: dict) -> bool:
    """Each ``(name, solver, assumptions, the answer that proves)`` of ``queries`` (an iterable, so that a query is
    built only once those before it proved) answered; False (``stats["failed"]`` says why) at the first that does
    not prove or at the time limit."""
    current: list = [None]
    counts = stats.setdefault("queries", {})
    with _interrupting(deadline, current) as in_time:
        if not in_time:
            stats["failed"] = "the time limit"
            return False
        for name, solver, assume, proves in queries:
            current[0] = solver
            r = solver.solve_limited(assumptions=assume, expect_interrupt=True)
            counts[name] = counts.get(name, 0) + 1
            if not _proved(name, r, proves, stats):
                return False
        return True


def _prove_concrete(enc: TaskMaxSAT, prop: Proposal, rel: dict, deadline: float | None, t0: float,
                    stats: dict) -> bool | None:
    """The obligations of the module docstring with R's steps, goal and initial state checked concretely (see
    :data:`CONCRETE`); None (``stats["concrete"]`` says why) where the rows are not upper bounds on Λ and the
    counted resources over discrete cells of the encoding, so that the per-row queries of :func:`prove` apply."""
    from pysat.solvers import Solver

    try:
        ch = _Checks(enc, prop, rel, margin=False, lam=False, groups=False)
        why = bound_steps(ch, enc)
    except CertificateSkipped as exc:
        why = str(exc)
    if why is not None:
        stats["failed"] = f"bound: {why}"
        return False
    stats["bound_seconds"] = round(time.process_time() - t0, 3)
    g, aut = enc.steps, enc.aut
    dom, const = enc.cells.domain, enc.cells.const
    forms = _Forms(ch)
    budget = forms.budget
    cols = [ch.tmx[o][0] for o in ch.res]  # a row's columns by name
    ci = {name: k for k, name in enumerate(cols)}
    disc = [ch.tmx[o][2] for o in ch.disc]  # encoding cell of each position of a group's values
    if any(ch.pol[o] != 1 for o in ch.res) or g.objective not in ci or (budget is not None and budget not in ci) \
            or any(c != g.objective and c not in enc.resources for c in cols):
        stats["concrete"] = "a row is not a vector of upper bounds on Λ and the counted resources"
        return None
    if any(o not in dom and o not in const for o in disc):
        stats["concrete"] = "a discrete cell of R's groups is not a discrete cell of the encoding"
        return None
    pos = {o: n for n, o in enumerate(disc)}
    free = {ch.tmx[o][2] for o in ch.tmx if o not in ch.pol and o not in ch.disc}  # the unread cells
    # R's groups per configuration and discrete values (R's locations mapped to configurations), antichains of rows
    at: dict = {}
    dget, rget = _getter(ch.disc), _getter(ch.res)
    configs = {loc: sorted(qs) for loc, qs in rel.items()}
    for loc, values in prop.inside:
        dv, row = dget(values), rget(values)
        for q in configs.get(loc, ()):
            at.setdefault((q, dv), set()).add(row)
    for key, rows in at.items():
        at[key] = antichain(rows)
    stats["rows"] = sum(len(rows) for rows in at.values())
    stats["groups"] = len(at)
    lam_k, bud_k = ci[g.objective], ci.get(budget)
    opt = prop.opt

    def matches(cube: dict, dv: tuple) -> bool:
        return all(o in free or (dv[pos[o]] if o in pos else const.get(o)) == v for o, v in cube.items())

    def covered(rows, succ) -> bool:
        return rows is not None and any(all(a >= b for a, b in zip(x, succ, strict=True)) for x in rows)

    # per task outcome: what it needs of the rows' columns, what it does to them (as positions), its writes
    shape = {}
    for t in enc.tasks:
        for i, (_, out) in enumerate(enc.leaves[t]):
            if isinstance(out, _Ok):
                shape[(t, i)] = ([(ci[r], a) for r, a in out.req if r in ci],
                                 [(ci[r], kind == "s", v) for r, kind, v in out.res if r in ci],
                                 [(pos[o], v) for o, v in out.writes if o in pos], out.lam)
    out_of: dict[int, list] = {}
    for e in aut.edges:
        out_of.setdefault(e.src, []).append(e)
    flagged: dict = {}
    fpos = sorted({pos[o] for fs in forms.at.values() if fs is not True for f in fs for o, _, _ in f[2] if o in pos})
    goals = [(cube, [(ci[r], a) for r, a in out if r in ci]) for cube, out in enc.goal_leaves if out is not False]
    # the outcomes enabled at a group's cells, per task and the values of the cells its outcomes read
    read = {t: _getter(sorted({pos[o] for cube, _ in enc.leaves[t] for o in cube if o in pos})) for t in enc.tasks}
    enabled: dict = {t: {} for t in enc.tasks}

    # SAT: the lemmas that the encoding's step is the outcomes' (their successors bound it), base, faults
    cnf, one = ch.cnf, ch.one

    def fresh() -> int:
        return cnf.pool.id()

    (base,), broken1, fault = _base_selectors(cnf, one, enc.invariants, fresh, (0,))
    moved: dict[int, int] = {}  # cell -> "it changes in the step"
    for o in disc:
        if o in dom and len(dom[o]) > 1:
            alts = []
            for v in dom[o]:
                a = fresh()
                alts.append(a)
                cnf.add([-a, one.cell(o, 0, v)])
                cnf.add([-a, _neg(one.cell(o, 1, v))])
            moved[o] = fresh()
            cnf.add([-moved[o], *alts])
    # a counted resource's step after an outcome, "r' <= r - c" at every value, by the step's own clauses (a resolution
    # of two: the outcome's ``y -> d`` and the gate's ``d -> (r' >= x -> r >= x + c)``, each looked up in the CNF),
    # so that no SAT query enumerates the values; an untouched resource by its frame ``r' >= x -> jump ∨ r >= x``
    # and the lemma's "no jump" (SAT)
    have = {frozenset(c) for c in cnf.hard}
    pool = cnf.pool.obj2id
    families: dict = {}

    def family(r: str, c: int, d) -> bool:
        """Every ``[¬d, ¬(r' >= x), r >= x + c]`` (``d`` None: ``[¬(r' >= x), r >= x]``) for ``x`` above the
        resource's bottom is a clause of the CNF (the order encoding runs from the bottom: ``r >= x + c`` at or below
        it is true, the clause too, and above the top false, so it drops out)."""
        hit = families.get((r, c, d))
        if hit is None:
            bottom, top = one.bottom[r], one.top[r]
            gate = () if d is None else (-d,)
            hit = all(frozenset((-one.at_least(r, 1, x), *gate,
                                 *((one.at_least(r, 0, x + c),) if x + c <= top else ()))) in have
                      for x in range(bottom + 1, top + 1) if x + c > bottom)
            families[(r, c, d)] = hit
        return hit

    def jump(r: str):
        """The step's "some outcome sets or produces r" literal (False: no such outcome)."""
        v = pool.get(("jump", r, 0))
        return False if v is None else v

    lemmas = []
    complete = fresh()  # no (edge, outcome) pair fires
    counted = [c for c in cols if c != g.objective]
    for k, e in enumerate(aut.edges):
        x = one.x[0][k]
        for i, (cube, out) in enumerate(enc.leaves[e.task]):
            if not isinstance(out, _Ok):
                continue
            y = cnf.var(("y", e.task, 0, i))
            cnf.add([-complete, -x, -y])
            wrong = [_neg(one.conf[0][e.src]), _neg(one.conf[1][e.dst])]
            wrong += [_neg(one.cell(o, 0, v)) for o, v in cube.items() if o in pos]
            wrong += [_neg(one.at_least(r, 0, a)) for r, a in out.req if r in ci]
            writes = dict(out.writes)
            for o in disc:
                if o in writes:
                    wrong.append(_neg(one.cell(o, 1, writes[o])))
                elif o in moved:
                    wrong.append(moved[o])
            res = {r: (kind, v) for r, kind, v in out.res}
            for r in counted:
                kind, v = res.get(r, ("d", 0))
                if kind == "s":
                    wrong.append(one.at_least(r, 1, v + 1))
                    continue
                pj = jump(r)
                if v:
                    d = pool.get(("spend", r, 0, -v))
                    ok = d is not None and frozenset((-y, d)) in have and family(r, -v, d)
                else:
                    ok = family(r, 0, None if pj is False else -pj)
                    wrong.append(pj)
                if not ok:
                    stats["failed"] = (f"lemma: the encoding's step of {e.task} (outcome {i}) does not bound {r} by "
                                       "the outcome's own change")
                    return False
            z = fresh()
            cnf.add([-z, *wrong])
            lemmas.append((x, y, z))
    if cnf.unsat:
        stats["failed"] = "the invariant's CNF is unsatisfiable as built"
        return False
    stats["variables"], stats["clauses"] = cnf.pool.top, len(cnf.hard)
    used, nofault = one.used0, ch.no_fault
    t1 = time.process_time()
    with Solver(name=SOLVER, bootstrap_with=cnf.hard) as s:
        ok = _solve_all(
            [("base", s, [base, used, nofault, broken1], False), ("faults", s, [base, used, fault], False),
             ("complete", s, [base, used, nofault, complete], False),
             *(("lemma", s, [base, used, nofault, x, y, z], False) for x, y, z in lemmas)], deadline, stats)
        stats["conflicts"] = s.accum_stats().get("conflicts", 0)
    stats["sat_seconds"] = round(time.process_time() - t1, 3)
    if not ok:
        return False
    # R's steps, the goal and the initial state, concretely
    t1 = time.process_time()
    goal_read = _getter(sorted({pos[o] for cube, _ in goals for o in cube if o in pos}))
    fget = _getter(fpos)
    reached: dict = {}
    checked = bounded = 0
    edges_of = {q: [(e.task, e.dst, read[e.task], enabled[e.task]) for e in es] for q, es in out_of.items()}
    for (q, dv), rows in at.items():
        gkey = goal_read(dv)
        reach = reached.get(gkey)
        if reach is None:
            reach = reached[gkey] = [gl for cube, gl in goals if matches(cube, dv)]
        for r in rows:
            if r[lam_k] > opt and any(all(r[k] >= a for k, a in gl) for gl in reach):
                stats["failed"] = (f"goal: a state of R's rows at configuration {q} meets the goal with Λ "
                                   f"{r[lam_k]} > {opt}")
                return False
        for task, dst, rd, cache in edges_of.get(q, ()):
            key = rd(dv)
            leaves = cache.get(key)
            if leaves is None:
                leaves = cache[key] = [shape[(task, i)] for i, (cube, out) in enumerate(enc.leaves[task])
                                       if isinstance(out, _Ok) and matches(cube, dv)]
            for req, outs, writes, dl in leaves:
                fl = nt = None
                for r in rows:
                    if req and any(r[k] < a for k, a in req):
                        continue  # needs more than the row's top: no state the row dominates takes it
                    if nt is None:
                        if writes:
                            nxt = list(dv)
                            for p, v in writes:
                                nxt[p] = v
                            nt = tuple(nxt)
                        else:
                            nt = dv
                        fkey = (dst, fget(nt))
                        fl = flagged.get(fkey)
                        if fl is None:
                            fl = flagged[fkey] = forms.flags(dst, dict(zip(disc, nt, strict=True)) | const, free)
                    if fl is True:
                        break  # no goal reachable after the step: the bound holds there
                    checked += 1
                    succ = list(r)
                    lam = succ[lam_k] = succ[lam_k] + dl
                    for k, absolute, v in outs:
                        succ[k] = v if absolute else succ[k] + v
                    b = 0 if bud_k is None else succ[bud_k]
                    if forms.holds(fl, lam, b):
                        bounded += 1
                        continue
                    if not covered(at.get((dst, nt)), succ):
                        stats["failed"] = (f"rows: {task} takes the top of a row at configuration {q} out of R's "
                                           "rows and above the bound")
                        return False
    stats["checked"], stats["bounded"] = checked, bounded
    # the initial state: Base and in a row of R
    init = enc.init
    if not _initial_base(enc):
        stats["failed"] = "initial: the initial state breaks an invariant of the encoding"
        return False
    top0 = [enc.lambda0 if c == g.objective else int(g.decl(c).init[0]) for c in cols]
    if not covered(at.get((aut.initial, tuple(init[o] for o in disc))), top0) and \
            not _initial_bounded(enc, ch, forms, free):
        stats["failed"] = "initial: the initial state is outside the proposed rows and above the bound"
        return False
    stats["concrete_seconds"] = round(time.process_time() - t1, 3)
    stats["proof_seconds"] = round(time.process_time() - t0, 3)
    return True


def prove(enc: TaskMaxSAT, prop: Proposal, tasks_of, deadline: float | None = None,
          concrete: bool = CONCRETE, configs: dict[int, set[int]] | None = None) -> tuple[bool, dict]:
    """The obligations of the module docstring for ``prop`` over ``enc``: ``(proven, stats)``; ``stats["failed"]``
    says which did not hold (or why none was tried). ``concrete``: R's steps checked concretely from the task
    outcomes' successors where the rows allow it (:data:`CONCRETE`), else one SAT query per row. ``configs``: per
    location of ``prop.system``, the configurations of ``enc``'s automaton a run can be in there, when the caller
    knows them (the block system's own encoding, :mod:`.block_maxsat`: its locations are the configurations);
    otherwise :func:`~.maxsat_cert.location_configs` with ``tasks_of``."""
    from pysat.solvers import Solver

    t0 = time.process_time()
    stats: dict = {"states": prop.stats.get("states", len(prop.inside))}
    why = increasing(enc)
    if why is not None:
        stats["failed"] = why
        return False, stats
    rel = configs if configs is not None else location_configs(prop.system, enc.aut, tasks_of)
    if concrete:
        done = _prove_concrete(enc, prop, rel, deadline, t0, stats)
        if done is not None:
            stats["method"] = "concrete"
            return done, stats
    try:
        ch = _Checks(enc, prop, rel, margin=False)
        why = bound_steps(ch, enc)
    except CertificateSkipped as exc:
        why = str(exc)
    if why is not None:
        stats["failed"] = f"bound: {why}"
        return False, stats
    stats["bound_seconds"] = round(time.process_time() - t0, 3)
    cnf, one = ch.cnf, ch.one
    forms = _Forms(ch)
    aut = enc.aut
    lay = prop.system.layout

    def fresh() -> int:
        return cnf.pool.id()  # a new variable, no object

    groups = _merged(ch)
    stats["rows"] = sum(len(rows) for _, _, rows in groups)
    stats["groups"] = len(groups)
    # "not in group h's rows at step 1" behind a selector per group, assumed for the groups a row's leaves lead to;
    # the selectors and the chains of the rows (``a -> l1 ∨ k1``, ``k1 -> l2 ∨ k2`` ...) are numbered first (below):
    # the solver watches the first two literals of a sorted clause, so a group's clauses are only visited when its
    # selector is assumed, not at every query
    aux: list[int] = []

    def fresh_aux() -> int:
        v = fresh()
        aux.append(v)
        return v

    index = {(q, dv): h for h, (q, dv, _) in enumerate(groups)}
    atoms: dict = {}  # (position in the discrete cells, value, step) -> its literals

    def cube_of(q: int, dv: tuple, j: int) -> list:
        """``ch.cube`` with each cell's literals computed once."""
        out = [one.conf[j][q]]
        for n, v in enumerate(dv):
            hit = atoms.get((n, v, j))
            if hit is None:
                hit = atoms[(n, v, j)] = ch.equal(ch.disc[n], v, j)
            out += hit
        return out

    bounds: dict = {}  # (row column, bound, step) -> the literals of "at most the bound"

    def row_of(r: tuple, j: int) -> list:
        """``ch.row`` with each column's literals computed once."""
        out = []
        for o, b in zip(ch.res, r, strict=True):
            hit = bounds.get((o, b, j))
            if hit is None:
                hit = bounds[(o, b, j)] = ch.at_most(o, ch.pol[o], b, j)
            out += hit
        return out

    sel = []
    for q, dv, rows in groups:
        z, a = fresh_aux(), fresh_aux()
        sel.append(z)
        cnf.add([-z, a, *(_neg(x) for x in cube_of(q, dv, 1))])
        for r in rows:
            lits = [_neg(x) for x in row_of(r, 1)]
            if True in lits:
                continue
            lits = [x for x in lits if x is not False]
            k = a
            for x in lits[:-1]:
                k2 = fresh_aux()
                cnf.hard.append([-z, -k, k2, x])
                k = k2
            cnf.hard.append([-z, -k, *lits[-1:]])
    base, broken1, fault = _base_selectors(cnf, one, enc.invariants, fresh, (0, 1))
    goal = ch.goal(fresh)
    init = ch.initial()
    if cnf.unsat:
        stats["failed"] = "the invariant's CNF is unsatisfiable as built"
        return False, stats
    stats["variables"], stats["clauses"] = cnf.pool.top, len(cnf.hard)
    stats["build_seconds"] = round(time.process_time() - t0, 3)
    used, nofault = one.used0, ch.no_fault
    lam_over = ch.lam(0, prop.opt + 1)
    obj = lay[enc.steps.objective].offset
    res_of = {o: ch.tmx[o][0] for o in ch.res}  # block offset of a row column -> its name
    free = {ch.tmx[o][2] for o in ch.tmx if o not in ch.pol and o not in ch.disc}  # the unread cells
    out_of: dict[int, list] = {}
    for e in aut.edges:
        out_of.setdefault(e.src, []).append(e)
    stats["bounded"] = 0
    budget = forms.budget
    cols = [res_of[o] for o in ch.res]
    if any(ch.pol[o] != 1 for o in ch.res) or enc.steps.objective not in cols or (budget is not None
                                                                               and budget not in cols):
        cols = None  # a row is not a vector of upper bounds on Λ and the budget: every leaf to SAT
    pos = {ch.tmx[o][2]: n for n, o in enumerate(ch.disc)}  # encoding cell -> its position in a group's values
    const = dict(enc.cells.const)
    flag_cells = sorted({o for fs in forms.at.values() if fs is not True for f in fs for o, _, _ in f[2]})
    if any(o not in pos and o not in const and o not in free for o in flag_cells):
        stats["failed"] = "a flag of the bound is neither a discrete cell nor a constant of the encoding"
        return False, stats
    enabled: dict = {}  # (task, values of the cells its leaves read) -> [(leaf literal, leaf, writes by position)]
    flagged: dict = {}  # (configuration, the flag cells' values) -> forms.flags
    fpos = [pos[o] for o in flag_cells if o in pos]
    read_pos = {t: [pos[o] for o in sorted({o for cube, _ in enc.leaves[t] for o in cube}) if o in pos]
                for t in enc.tasks}

    def leaves_at(t: str, dv: tuple) -> list:
        key = (t, *(dv[p] for p in read_pos[t]))
        hit = enabled.get(key)
        if hit is None:
            hit = enabled[key] = [(-cnf.var(("y", t, 0, i)), leaf, [(pos[o], v) for o, v in leaf.writes if o in pos])
                                  for i, (cube, leaf) in enumerate(enc.leaves[t]) if isinstance(leaf, _Ok)
                                  and all(o in free or (dv[pos[o]] if o in pos else const.get(o)) == v
                                          for o, v in cube.items())]
        return hit

    def steps_of(q: int, dv: tuple) -> list:
        """Per leaf enabled at the group's cube: its literal, requirements, resource outcomes, change of Λ, the
        bound's flag part after it (:meth:`_Forms.flags`) and the group of its successor (None: none)."""
        out = []
        for e in out_of.get(q, ()):
            for neg_y, leaf, writes in leaves_at(e.task, dv):
                nxt = list(dv)
                for p, v in writes:
                    nxt[p] = v
                nt = tuple(nxt)
                key = (e.dst, *(nxt[p] for p in fpos))
                fl = flagged.get(key)
                if fl is None:
                    after = dict(zip((ch.tmx[o][2] for o in ch.disc), nt, strict=True)) | const
                    fl = flagged[key] = forms.flags(e.dst, after, free)
                out.append((neg_y, leaf.req, leaf.res, leaf.lam, fl, index.get((e.dst, nt))))
        return out

    def split(steps: list, r: tuple) -> tuple[list[int], set[int]] | None:
        """The leaves enabled at the row's top: the literals (step 0) of those whose successor from the top, and so
        from every state the row dominates, satisfies the bound (exact arithmetic; the SAT query need not follow
        them), and the groups the others lead to (None: one leads to no group)."""
        skip, targets = [], set()
        top = dict(zip(cols, r, strict=True)) if cols is not None else None
        for neg_y, req, res, dl, fl, h in steps:
            if top is not None:
                if any(top.get(name, amount) < amount for name, amount in req):
                    continue
                b = top.get(budget, 0)
                for name, kind, v in res:
                    if name == budget:
                        b = v if kind == "s" else b + v
                if forms.holds(fl, top[enc.steps.objective] + dl, b):
                    skip.append(neg_y)
                    continue
            if h is None:
                return None
            targets.add(h)
        return skip, targets

    def queries():
        yield "base", [base[0], used, nofault, broken1], False
        yield "faults", [base[0], used, fault], False
        lam_col = sorted(ch.pol).index(obj) if ch.pol.get(obj) == 1 else None
        for q, dv, rows in groups:
            at = cube_of(q, dv, 0)
            assume0 = [*at, base[0], base[1], used, nofault]
            steps = steps_of(q, dv)
            complete = False  # some row's leaves are all bounded: the group's query that no other leaf fires
            for r in rows:
                row = row_of(r, 0)
                found = split(steps, r)
                if found is None:
                    yield "rows", None, "a leaf leads out of R's groups and above the bound"
                    return
                skip, targets = found
                stats["bounded"] += len(skip)
                if lam_col is None or r[lam_col] > prop.opt:
                    yield "goal", [*at, *row, goal, lam_over], False
                if targets or cols is None:
                    yield "rows", [*assume0, *row, *skip, *(sel[h] for h in sorted(targets))], False
                else:  # every leaf that can fire below the row's top is bounded there, the others need more
                    complete = True
            if complete:
                yield "leaves", [*at, base[0], used, nofault, *(st[0] for st in steps)], False

    top = cnf.pool.top
    # the selectors and chains first, then every other variable but the state's (configuration, cells, resources,
    # Λ: the literals that propagation assigns at every query), then those: a gate's clauses (a leaf's spending
    # ``spend -> (r' >= x -> r >= x + c)``, Λ's change, a frame) are watched on the gate, not on two state
    # literals that each query's bounds assign
    state = {v for key, v in cnf.pool.obj2id.items() if isinstance(key, tuple) and key[0] in ("q", "c", "r", "lam")}
    new = [0] * (top + 1)
    k = 0
    for v in aux:
        k += 1
        new[v] = k
    for later in (False, True):
        for v in range(1, top + 1):
            if not new[v] and (v in state) == later:
                k += 1
                new[v] = k

    def lit(x: int) -> int:
        return new[x] if x > 0 else -new[-x]

    clauses = [[new[x] if x > 0 else -new[-x] for x in c] for c in cnf.hard]
    current = [Solver(name=SOLVER, bootstrap_with=clauses)]  # the solver in use (the timer interrupts it)
    conflicts = 0

    def refreshed() -> None:
        nonlocal conflicts
        conflicts += current[0].accum_stats().get("conflicts", 0)
        current[0].delete()

    counts: dict = {}
    t_sat = 0.0
    try:
        with _interrupting(deadline, current) as in_time:
            if not in_time:
                stats["failed"] = "the time limit"
                return False, stats
            for name, assume, proves in queries():
                if assume is None:
                    stats["failed"] = f"{name}: {proves}"
                    return False, stats
                if any(x is False for x in assume):
                    continue  # an assumption the encoding rules out: the case is empty
                assume = [lit(x) for x in assume if x is not True]
                t1 = time.process_time()
                done = sum(counts.values())
                if done and done % REFRESH == 0:
                    refreshed()
                    current[0] = Solver(name=SOLVER, bootstrap_with=clauses)
                r = current[0].solve_limited(assumptions=assume, expect_interrupt=True)
                t_sat += time.process_time() - t1
                counts[name] = counts.get(name, 0) + 1
                if not _proved(name, r, proves, stats):
                    return False, stats
            # the initial state: a model of it inside a row of R (from there on the cases above cover every step)
            inside = _initial_bounded(enc, ch, forms, free)
            for q, dv, rows in () if inside else ch.groups:
                if q != aut.initial:
                    continue
                for r in rows:
                    assume = [*init, base[0], *cube_of(q, dv, 0), *row_of(r, 0)]
                    if any(x is False for x in assume):
                        continue
                    if current[0].solve_limited(assumptions=[lit(x) for x in assume if x is not True],
                                                expect_interrupt=True):
                        inside = True
                        break
                if inside:
                    break
            if not inside:
                stats["failed"] = "initial: the initial state is outside the proposed rows and above the bound"
                return False, stats
    finally:
        refreshed()
    stats["queries"] = counts
    stats["conflicts"] = conflicts
    stats["sat_seconds"] = round(t_sat, 3)
    stats["proof_seconds"] = round(time.process_time() - t0, 3)
    return True, stats
