"""The optimum of a GTN proven by an inductive invariant that a SAT solver checks over one task step.

The maxsat engine's analogue of :mod:`.certificate` (which Z3 checks over one step of the CSP# model's
large-block system). The *proposal* is the certificate's own: :func:`propose` runs its best-first
branch and bound (:func:`.certificate.search`, with the gains bound and the knapsack it uses) on the
GTN's large-block system, which gives a best value ``opt``, the run to it (the caller maps it to task
names and replays it before anything is claimed) and the set ``R`` of the states it expanded with a
bound above ``opt``. :func:`prove` then states, over the task-level system of
:class:`.task_maxsat.TaskMaxSAT` (configurations of the hierarchy automaton, discrete cells,
order-encoded counted resources, and Λ order-encoded in a window ``lo..hi``),

    Inv(s) = Base(s) ∧ Λ <= Λmax ∧ (M(s) ∨ P(s))

with ``Base`` the encoding's one- and two-literal invariants, ``M`` "``s`` is dominated by a state of
``R``" (per group: the configuration, the values of the other cells, and an antichain of rows
``Λ <= a ∧ r <= b ...`` over the resources of :func:`gravitas_smt.ts.resources.analyse`, each a single
order-encoding literal), ``P`` the search's bound ``B(s) <= opt`` (the gains bound and each of the
knapsack's multipliers as a PB constraint over the Λ, budget and once-flag literals), and asks the SAT
solver (PySAT) for ``unsat`` of each obligation:

- initial: ``init ∧ ¬Inv``;
- base: ``Base ∧ T ∧ ¬Base'`` (``T``: one step of :meth:`.task_maxsat.TaskMaxSAT.one_step`, the
  same clauses as every step of the unrolling);
- step: ``Inv ∧ T ∧ Base' ∧ (Λ' > Λmax ∨ (¬M' ∧ ¬P'))``;
- faults: ``Inv ∧`` a fault leaf fires;
- goal: ``Inv ∧ goal ∧ Λ >= opt + 1``.

Then every reachable task-level state satisfies ``Inv``, no task faults, and no plan (an attempt of
the root, of any length) ends in the goal with Λ above ``opt``: ``opt`` is optimal, whatever the
search, the mapping of its states or the bound got wrong (a wrong proposal makes a check ``sat``, never
a wrong answer; a test checks that a wrong ``opt`` and a wrong ``R`` are rejected).

Soundness of the encoding's approximations: ``Inv`` is downward closed in Λ and in every resource of
polarity +1 (fewer of them is dominated, and the bound grows with them), and the step allows every
value at or below the exact successor's (the order encodings are lower bounds, and Λ's window is
clamped at ``lo``: ``Λ <= lo`` stands for any value up to ``lo``), so each check covers the exact
successor; where a counted resource is ever increased by an amount (not reset), the check is not
tried (the exact successor could leave the order encoding's range). A counted resource's value is
counted from the encoding's bottom (:attr:`.task_maxsat.TaskMaxSAT.bottom`, below 0 where a task
spends more than its guard requires): ``r = bottom + Σ [r >= x]`` over ``bottom < x <= top``, the
same order encoding as the unrolling's, so that the certificates apply to such GTNs too.

How ``R``'s block locations become configurations: a product of the block system's location graph
and the automaton along the tasks of each block edge (:func:`location_configs`); a group of ``R`` at
location ``l`` stands for every configuration paired with ``l``, and ``P`` at a configuration takes
each coefficient's largest value over its locations. Figures: docs/decisions/2026-12-17-maxsat-certificate.md.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field

from ..errors import InternalError
from .task_maxsat import TaskMaxSAT, _neg

#: the SAT solver of the checks (a :class:`pysat.solvers.SolverNames` name)
SOLVER = "g42"
#: PB encoding of the bound's constraints (a :class:`pysat.pb.EncType` name)
PB = "binmerge"
#: the ``search`` of an answer the SAT certificate gave (``plan`` prints it)
SEARCH = "pysat proof of an inductive invariant over one task step (SAT certificate)"


@dataclass
class Proposal:
    """:func:`propose`'s answer: the search's best value (``sign * value``, ``sign`` +1 for max), its run (original
    events), the states of ``R``, and what :func:`prove` reads of the search's set-up."""

    opt: int
    trace: tuple[str, ...]
    inside: list
    system: object
    gb: object
    knap: object
    resources: tuple
    unread: tuple
    stats: dict = field(default_factory=dict)


def propose(query, deadline: float | None = None, knapsack: bool = True, runs: bool = False):
    """The certificate's search (:func:`.certificate.search`) on ``query`` (:func:`.query.compile_query`'s), set up
    as :func:`.certificate.certify` does: a :class:`Proposal`, or a string that says why there is none (no bound, no
    goal met, stopped). ``runs``: a search stopped after it met a goal state gives its best run instead of the
    string (:class:`.certificate.Stopped`: an incumbent to replay, nothing to prove)."""
    from . import certificate as cert
    from .blocks import derive
    from .potential import gains_bound

    t0 = time.process_time()
    if query.objective is None or query.sense != "max":
        return "the SAT certificate proves max(objective) only"
    system = derive(query.ts, [query.goal, query.objective])
    gb = gains_bound(query.ts, query.objective, query.goal, query.sense)
    if isinstance(gb, str):
        return f"no gains bound: {gb}"
    ran = cert.best_first(system, gb, query.goal, query.objective, deadline, knapsack=knapsack)
    if isinstance(ran, str):
        return ran
    found, knap, res = ran
    if isinstance(found, str):
        return found
    if isinstance(found, cert.Stopped):
        return found if runs else found.why
    opt, trace, inside, expanded, moves = found
    return Proposal(opt, trace, inside, system, gb, knap, res.resources, res.unread,
                    {"states": len(inside), "expanded": expanded, "transitions": moves,
                     "knapsack": None if knap is None else knap.budget,
                     "search_seconds": round(time.process_time() - t0, 3)})


def location_configs(system, automaton, tasks_of) -> dict[int, set[int]]:
    """Per location of ``system``, the configurations of ``automaton`` a run can be in there.

    Breadth first over pairs (location, configuration) from the initial pair: a block edge's tasks
    (``tasks_of`` of its events) are followed through the automaton's edges (each consumes its
    :attr:`~.task_level.TaskEdge.tasks`); trivial tasks the automaton never fires on their own (a compound
    task's transition at the end of a run) are skipped. A pair the automaton cannot follow is dropped.
    """
    base = getattr(system, "original", system)
    fired = {e.task for e in automaton.edges}
    out_of: dict[int, list] = {}
    for e in automaton.edges:
        out_of.setdefault(e.src, []).append(e)
    by_src: dict[int, list[tuple[str, ...]]] = {}
    for e in system.edges:
        labels = [base.edges[p].label for p in e.parts] if hasattr(e, "parts") else [e.label]
        by_src.setdefault(e.src, []).append((e.dst, tuple(tasks_of(tuple(labels)))))

    def follow(q: int, seq: tuple[str, ...]) -> set[int]:
        if all(t not in fired for t in seq):
            return {q}
        ends = set()
        for e in out_of.get(q, ()):
            n = len(e.tasks)
            if seq[:n] == e.tasks:
                ends |= follow(e.dst, seq[n:])
        if seq[0] not in fired:  # a trivial task the automaton folded elsewhere
            ends |= follow(q, seq[1:])
        return ends

    start = (system.initial()[0], automaton.initial)
    seen = {start}
    todo = [start]
    while todo:
        loc, q = todo.pop()
        for dst, seq in by_src.get(loc, ()):
            for q2 in follow(q, seq):
                if (dst, q2) not in seen:
                    seen.add((dst, q2))
                    todo.append((dst, q2))
    rel: dict[int, set[int]] = {}
    for loc, q in seen:
        rel.setdefault(loc, set()).add(q)
    return rel


class _Checks:
    """The CNF of :func:`prove` over ``one`` (:meth:`TaskMaxSAT.one_step`'s copy) and the obligations' literals."""

    def __init__(self, enc: TaskMaxSAT, prop: Proposal, rel: dict[int, set[int]], margin: bool = True,
                 lam: bool = True, groups: bool = True) -> None:
        """``margin`` false: Λ's window starts just below the least Λ of R, the initial state and ``opt``, not
        the largest decrease of one task lower (:mod:`.maxsat_cases`, which states no bound over the window).
        ``lam`` false: no order encoding of Λ at all (:mod:`.maxsat_cases`' concrete check, which computes Λ from
        the leaves' own changes); :meth:`lam` then raises. ``groups`` false: no :attr:`groups` (the caller groups R
        itself)."""
        self.one = one = enc.one_step()
        self.cnf = cnf = one.cnf
        self.enc, self.prop = enc, prop
        system = prop.system
        lay = system.layout
        g = enc.steps
        self.obj = g.objective
        # block cell offset -> (name, index) -> the encoding's cell offset
        self.tmx = {lay[d.name].offset + i: (d.name, i, enc.layout[d.name].offset + i)
                    for d in lay.decls for i in range(d.size) if d.name in {v.name for v in g.variables}}
        pol = {lay[r.name].offset: r.polarity for r in prop.resources if not lay[r.name].decl.shape}
        self.pol = pol
        dead = {lay[n].offset + i for n in prop.unread for i in range(lay[n].decl.size)}
        width = len(system.initial()[1])
        self.disc = [i for i in range(width) if i not in pol and i not in dead]
        if any(i not in self.tmx for i in (*self.disc, *pol)):
            raise CertificateSkipped("the CSP# model has cells the GTN does not declare")
        # Λ's window
        lams = [v for _, v in one.y_lambda]
        rows_lam = [s[1][lay[self.obj].offset] for s in prop.inside]
        up, down = max([0, *lams]), max([0, *(-v for v in lams)])
        self.lmax = max([prop.opt, *rows_lam])
        self.lo = min([enc.lambda0, *rows_lam, prop.opt]) - (down if margin else 0) - 1
        self.hi = self.lmax + up + 1
        self.has_lam = lam
        for j in (0, 1) if lam else ():
            for x in range(self.lo + 1, self.hi):
                cnf.add([_neg(self.lam(j, x + 1)), self.lam(j, x)])
        by_delta: dict[int, list[int]] = {}
        for y, v in one.y_lambda:
            by_delta.setdefault(v, []).append(y)
        for v, ys in by_delta.items() if lam else ():
            d = cnf.var(("lamd", v))
            for y in ys:
                cnf.add([-y, d])
            for x in range(self.lo + 1, self.hi + 1):
                cnf.add([-d, _neg(self.lam(1, x)), self.lam(0, x - v)])
        #: assumed by the step checks: no fault leaf fires (the faults check asks the opposite)
        self.no_fault = cnf.var(("no_fault",))
        for _, _, y, _ in one.faults:
            cnf.add([-self.no_fault, -y])
        self.res = sorted(self.pol)
        if groups:
            self._groups(rel)
        self._bounds(rel)

    def lam(self, j: int, x: int):
        """The literal "Λ >= x at step j" (True at or below the window's floor, False above its top)."""
        if not self.has_lam:
            raise InternalError("the SAT certificate's checks were built without Λ's order encoding")
        if x <= self.lo:
            return True
        if x > self.hi:
            return False
        return self.cnf.var(("lam", j, x))

    def initial(self) -> list:
        """The literals of the initial state at step 0: its configuration, every discrete cell, each counted
        resource and Λ at their initial values."""
        enc, one = self.enc, self.one
        init = [one.conf[0][enc.aut.initial]]
        for o, vals in one.cells.domain.items():
            init += [one.cell(o, 0, v) if v == enc.init[o] else _neg(one.cell(o, 0, v)) for v in vals]
        for r in one.resources:
            v0 = int(enc.steps.decl(r).init[0])
            init += [one.at_least(r, 0, v0), _neg(one.at_least(r, 0, v0 + 1))]
        return init + [self.lam(0, enc.lambda0), _neg(self.lam(0, enc.lambda0 + 1))]

    def goal(self, fresh) -> int:
        """A new literal (from ``fresh``) that implies some goal leaf holds at step 0: its cube and the resources
        it needs."""
        cnf, one = self.cnf, self.one
        goal, gl = fresh(), []
        for cube, out in self.enc.goal_leaves:
            if out is False:
                continue
            z = fresh()
            gl.append(z)
            for o, v in cube.items():
                cnf.add([-z, one.cell(o, 0, v)])
            for r, amount in out:
                cnf.add([-z, one.at_least(r, 0, amount)])
        cnf.add([-goal, *gl])
        return goal

    # ---- atoms, each a conjunction (a list of literals or constants)
    def equal(self, off: int, v, j: int) -> list:
        name, i, o = self.tmx[off]
        one = self.one
        if name == self.obj:
            return [self.lam(j, int(v)), _neg(self.lam(j, int(v) + 1))]
        if name in one.resources:
            return [one.at_least(name, j, int(v)), _neg(one.at_least(name, j, int(v) + 1))]
        if o in one.cells.domain:
            return [one.cell(o, j, v)]
        return [one.cells.const.get(o) == v]

    def at_most(self, off: int, p: int, b: int, j: int) -> list:
        """``p * cell <= b`` at step ``j``."""
        name, i, o = self.tmx[off]
        one = self.one
        if name == self.obj:
            return [_neg(self.lam(j, b + 1))] if p > 0 else [self.lam(j, -b)]
        if name in one.resources:
            return [_neg(one.at_least(name, j, b + 1))] if p > 0 else [one.at_least(name, j, -b)]
        if o in one.cells.domain:
            return [_neg(one.cell(o, j, v)) for v in one.cells.domain[o] if p * v > b]
        return [p * one.cells.const.get(o) <= b]

    def _groups(self, rel) -> None:
        """R's groups per configuration: (cube over the discrete cells, antichain of resource rows)."""
        groups: dict[tuple, set] = {}
        res = sorted(self.pol)
        for loc, values in self.prop.inside:
            key = (loc, tuple(values[i] for i in self.disc))
            groups.setdefault(key, set()).add(tuple(self.pol[o] * values[o] for o in res))
        self.groups = []
        for (loc, dv), rows in groups.items():
            rows = antichain(rows)
            for q in sorted(rel.get(loc, ())):
                self.groups.append((q, dv, rows))
        self.res = res

    def cube(self, q: int, dv: tuple, j: int) -> list:
        conf = self.one.conf[j][q]
        return [conf, *(x for i, v in zip(self.disc, dv, strict=True) for x in self.equal(i, v, j))]

    def row(self, r: tuple, j: int) -> list:
        return [x for o, b in zip(self.res, r, strict=True) for x in self.at_most(o, self.pol[o], b, j)]

    def _bounds(self, rel) -> None:
        """Per configuration, the bound forms of ``P``: ``(weighted literals at step j, bound)`` makers, or True
        (no goal reachable from any of its locations)."""
        prop, system = self.prop, self.prop.system
        gains = prop.gb.gains
        flags = [(f.cell, f.open) for f in gains.flags]
        self.forms: dict[int, list | bool] = {}
        by_q: dict[int, list[int]] = {}
        for loc, qs in rel.items():
            for q in qs:
                by_q.setdefault(q, []).append(loc)
        s0 = system.initial()
        for q, locs in by_q.items():
            live = [x for x in locs if gains.ahead[x] is not None]
            if not live:
                self.forms[q] = True
                continue
            # the gains bound: Λ + ahead + Σ_open w_f <= opt, each coefficient its largest over the locations
            closed = list(s0[1])
            for c, a in flags:
                closed[c] = (not a) if isinstance(a, bool) else a + 1
            closed[gains.cell] = 0
            ahead = max(prop.gb.concrete(system, (x, tuple(closed))) for x in live)
            ws = []
            for c, a in flags:
                v = list(closed)
                v[c] = a
                w = max(prop.gb.concrete(system, (x, tuple(v))) for x in live) - ahead
                if w > 0:
                    ws.append((c, a, w))
            forms = [(1, ahead, ws, 0, [])]
            knap = prop.knap
            if knap is not None:
                for k in range(len(knap.lambdas)):
                    pq = [knap._scaled(x)[k] for x in live]
                    p, qq = pq[0][0], pq[0][1]
                    items: dict = {}
                    for _, _, its in pq:
                        for c, a, w in its:
                            items[(c, a)] = max(items.get((c, a), 0), w)
                    refills = [(c, a, p * up) for c, a, up in knap.refills]
                    # q·(Λ + ahead) + p·(budget + Σ_open refills) + Σ_open w <= q·opt
                    forms.append((qq, qq * max(gains.ahead[x] for x in live),
                                  [(c, a, w) for (c, a), w in items.items()] + refills, p, [knap.cell]))
            self.forms[q] = forms

    def bound_pbs(self, q: int, j: int) -> list[tuple[list[int], list[int], int]]:
        """``P`` at configuration ``q`` and step ``j`` as ``(literals, weights, k)``: each form holds iff
        ``Σ weights·literals <= k``."""
        out = []
        for qq, const, ws, p, budget in self.forms[q]:
            lits, weights = [], []
            k = qq * self.prop.opt - const - qq * self.lo
            for x in range(self.lo + 1, self.hi + 1):
                lits.append(self.lam(j, x))
                weights.append(qq)
            for c, a, w in ws:
                lit = self._flag(c, a, j)
                if lit is True:
                    k -= w
                elif lit is not False:
                    lits.append(lit)
                    weights.append(w)
            for c in budget:
                name, _, _ = self.tmx[c]
                if name not in self.one.resources:
                    raise CertificateSkipped(f"the budget {name} is not a counted resource of the task-level encoding")
                # the value is bottom + Σ [r >= x] over bottom < x <= top (the order encoding from the floor)
                bottom = self.one.bottom[name]
                k -= p * bottom
                for x in range(bottom + 1, self.one.top[name] + 1):
                    lits.append(self.one.at_least(name, j, x))
                    weights.append(p)
            out.append((lits, weights, k))
        return out

    def _flag(self, c: int, a, j: int):
        """The literal "the flag cell ``c`` is ``a``" (one literal: flags are discrete cells of the encoding)."""
        eq = self.equal(c, a, j)
        if len(eq) != 1:
            raise CertificateSkipped(f"the flag {self.tmx[c][0]} is not a discrete cell of the task-level encoding")
        return eq[0]


class CertificateSkipped(Exception):
    """The proposal cannot be stated over this encoding: no proof, said why (raised by the certificates)."""



def antichain(rows) -> list[tuple]:
    """The rows of ``rows`` (resource tuples) that no other row covers componentwise, in ``rows``' order."""
    if len(rows) == 1:
        return list(rows)
    return [r for r in rows if not any(x != r and all(a >= b for a, b in zip(x, r, strict=True)) for x in rows)]

def increasing(enc: TaskMaxSAT) -> str | None:
    """Why no SAT certificate applies to ``enc``: a task outcome that increases a resource (its order encoding may
    not hold the successor), or ``None``."""
    for r in enc.resources:
        for t in enc.tasks:
            for _, out in enc.leaves[t]:
                if hasattr(out, "res") and any(n == r and kind == "d" and v > 0 for n, kind, v in out.res):
                    return f"{t} increases {r}: its order encoding may not hold the successor"
    return None


def prove(enc: TaskMaxSAT, prop: Proposal, tasks_of, deadline: float | None = None) -> tuple[bool, dict]:
    """The SAT checks of the module docstring for ``prop`` over ``enc``'s task-level system: ``(proven, stats)``;
    ``stats["failed"]`` says which check did not hold (or why none was tried)."""
    from pysat.pb import EncType, PBEnc
    from pysat.solvers import Solver

    t0 = time.process_time()
    stats: dict = {}
    why = increasing(enc)
    if why is not None:
        stats["failed"] = why
        return False, stats
    rel = location_configs(prop.system, enc.aut, tasks_of)
    try:
        ch = _Checks(enc, prop, rel)
    except CertificateSkipped as exc:
        stats["failed"] = str(exc)
        return False, stats
    cnf, one = ch.cnf, ch.one
    stats |= {"groups": len(ch.groups), "configs": {q: sorted(ls) for q, ls in
                                                   ((q, [x for x, qs in rel.items() if q in qs]) for q in ch.forms)}}
    def fresh() -> int:
        return cnf.var(("fresh", len(cnf.pool.obj2id)))

    def implies(lit: int, conj: list) -> None:
        for x in conj:
            cnf.add([-lit, x])

    def pb(lits, weights, k, geq: bool, guard: int) -> None:
        """``guard -> Σ w·l <= k`` (``geq``: ``>= k``), over the pool's fresh variables."""
        lits2, ws2 = [], []
        for x, w in zip(lits, weights, strict=True):
            if x is False or not w:
                continue
            if x is True:
                k -= w
                continue
            lits2.append(x)
            ws2.append(w)
        total = sum(ws2)
        if (k <= 0) if geq else (k >= total):
            return  # holds whatever the literals
        if (k > total) if geq else (k < 0):
            cnf.add([-guard])  # holds for no value of the literals
            return
        enc_ = (PBEnc.geq if geq else PBEnc.leq)(lits=lits2, weights=ws2, bound=k, vpool=cnf.pool,
                                                   encoding=getattr(EncType, PB))
        for c in enc_.clauses:
            cnf.add([-guard, *c])

    base_inv = enc.invariants
    # hypothesis at step 0: Base, Λ <= Λmax, M ∨ P
    hyp = fresh()
    for clause in base_inv:
        cnf.add([-hyp, *(one._lit(a, 0) for a in clause)])
    cnf.add([-hyp, _neg(ch.lam(0, ch.lmax + 1))])
    alts = []
    for q, dv, rows in ch.groups:
        m = fresh()
        alts.append(m)
        implies(m, ch.cube(q, dv, 0))
        if len(rows) == 1:
            implies(m, ch.row(rows[0], 0))
        else:
            rs = []
            for r in rows:
                z = fresh()
                rs.append(z)
                implies(z, ch.row(r, 0))
            cnf.add([-m, *rs])
    for q, forms in ch.forms.items():
        if forms is True:
            alts.append(one.conf[0][q])
            continue
        for lits, ws, k in ch.bound_pbs(q, 0):
            z = fresh()
            alts.append(z)
            cnf.add([-z, one.conf[0][q]])
            pb(lits, ws, k, False, z)
    cnf.add([-hyp, *alts])

    def negation(j: int, guard: int) -> tuple[int, int]:
        """``guard -> ¬M(j) ∧ ¬P(j)``; also the literals "some Base clause fails at j" and "Λ > Λmax at j"."""
        for q, dv, rows in ch.groups:
            a = fresh()
            cnf.add([-guard, a, *(_neg(x) for x in ch.cube(q, dv, j))])
            for r in rows:
                cnf.add([-a, *(_neg(x) for x in ch.row(r, j))])
        for q, forms in ch.forms.items():
            if forms is True:
                cnf.add([-guard, _neg(one.conf[j][q])])
                continue
            for lits, ws, k in ch.bound_pbs(q, j):
                g2 = fresh()
                cnf.add([-guard, -one.conf[j][q], g2])
                pb(lits, ws, k + 1, True, g2)
        nb = fresh()
        bs = []
        for clause in base_inv:
            b = fresh()
            bs.append(b)
            for a in clause:
                cnf.add([-b, _neg(one._lit(a, j))])
        cnf.add([-nb, *bs])
        over = fresh()
        cnf.add([-over, ch.lam(j, ch.lmax + 1)])
        return nb, over

    notinv1 = fresh()
    nb1, over1 = negation(1, notinv1)
    # the initial state: step 0 fixed to it
    init = ch.initial()
    goal = ch.goal(fresh)
    fault = fresh()
    cnf.add([-fault, *(y for _, _, y, _ in one.faults)])
    if cnf.unsat:
        stats["failed"] = "the invariant's CNF is unsatisfiable as built"  # a constant clause: no check proves
        return False, stats
    stats["variables"], stats["clauses"] = cnf.pool.top, len(cnf.hard)
    stats["build_seconds"] = round(time.process_time() - t0, 3)
    used, nofault = one.used0, ch.no_fault
    base1 = fresh()  # Base at step 1, a hypothesis of the step checks (checked by "base")
    for clause in base_inv:
        cnf.add([-base1, *(one._lit(a, 1) for a in clause)])
    # (name, assumptions, the answer that proves): the initial state satisfies Inv (a model of the hypothesis'
    # implications at the initial state is a witness: each disjunct it picks holds there); every other check unsat
    checks = [("initial", [*init, hyp], True),
              ("base", [hyp, used, nofault, nb1], False),
              ("step", [hyp, used, nofault, notinv1, base1], False),
              ("step", [hyp, used, nofault, over1, base1], False),
              ("faults", [hyp, used, fault], False),
              ("goal", [hyp, goal, ch.lam(0, prop.opt + 1)], False)]
    with Solver(name=SOLVER, bootstrap_with=cnf.hard) as s:
        for name, assume, proves in checks:
            if any(x is False for x in assume):
                stats["failed"] = f"{name}: a value the encoding cannot state"
                return False, stats
            assume = [x for x in assume if x is not True]
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                stats["failed"] = f"{name}: the time limit"
                return False, stats
            timer = threading.Timer(left, s.interrupt) if left is not None else None
            if timer is not None:
                timer.start()
            try:
                r = s.solve_limited(assumptions=assume, expect_interrupt=True)
            finally:
                if timer is not None:
                    timer.cancel()
            stats[f"{name}_seconds"] = round(time.process_time() - t0, 3)
            if r is None:
                stats["failed"] = f"{name}: the time limit"
                return False, stats
            if r != proves:
                stats["failed"] = (f"{name}: the initial state is outside the proposed invariant" if proves else
                                   f"{name}: sat (the proposal is not an inductive invariant of the task-level system)")
                return False, stats
    stats["proof_seconds"] = round(time.process_time() - t0, 3)
    return True, stats


def proof_reason(stats: dict) -> str:
    """Why a proven SAT certificate's value is optimal (the stats' ``proof:`` line)."""
    knap = stats.get("knapsack")
    return (f"an inductive invariant, proven by SAT over one task step: {stats['states']} states of a best-first "
            "search (the certificate's), every other state bounded by the gains bound"
            + (f" or a knapsack over {knap}" if knap else ""))
