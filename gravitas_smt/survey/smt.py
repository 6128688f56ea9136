"""The survey's Z3 encoding: one step per survey decision, Λ maximised by a ``Λ > best`` loop.

A step chooses one option of :mod:`.decisions` (an area, and at Level 2 its
pattern) or nothing; leg and survey costs are table lookups keyed on the
previous exit point, so the horizon is the number of decisions, not of model
events, and the complete bound of :func:`.decisions.mission_bound` makes
``optimal`` optimal over all plans. Implied constraints, all sound, carry the
proof: a knapsack relaxation over the surveyed areas, the dominance rules of
:func:`.dominance.dominated_pairs`, prefix branch-and-bound cuts and, given a
:class:`~.walk_bound.WalkBound`, its Lagrangian walk bound at the root and as
``prefix -> Λ <= bound`` for the plan's first decisions (breadth first, within
a budget, below the prefixes whose bound still exceeds the incumbent).
The incumbent the loop must beat is the best of the un-trusted heuristic's
plan and a short label search's with local search (:mod:`.labels`), each
scored exactly: it is only a start, never part of the proof. With ``split``, the
same bounds, the LP bound of :mod:`.lp_bound` and the label search's dominance
build a depth-first prefix tree (:mod:`.walk_tree`) that raises the start plan
to the best it meets and whose clauses Z3 refutes as a propositional problem;
Z3 runs on the whole encoding only below the prefixes the tree leaves open.
The assertions
are written as SMT-LIB text and parsed by Z3 in one call (building them
term by term through the Python API cost more than solving at Level 2).
What each technique bought, and what was tried and dropped:
``docs/decisions/2026-12-13-survey-smt-encoding.md``,
``docs/decisions/2026-12-13-survey-smt-warm-start.md``,
``docs/decisions/2026-12-17-survey-smt-targets.md``,
``docs/decisions/2026-12-17-survey-smt-3x.md``,
``docs/decisions/2026-12-17-survey-smt-lp-tree.md`` and
``docs/decisions/2026-12-17-survey-smt-margin.md`` (the kicked incumbent, cheaper node LPs, the small
tree's check, and a time limit that answers the best plan so far with the bound proved by then) and
``docs/decisions/2026-12-17-smt-cold.md`` (without a warm start, the ``Λ > best`` loop alone).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import z3

from ..deadline import NEVER, Deadline, TimeUp, solver_time_left
from ..errors import InternalError, SolverError
from ..mission.evaluate import evaluate_plan
from ..mission.spec import Mission
from ..mission.tables import FINAL, START
from ..result import PlanResult, Stats, Status, peak_rss_bytes
from .decisions import DecisionProblem, decision_problem, plan_of, result_of
from .dominance import dominated_pairs
from .labels import FIRST_LABELS, LP_MARGIN, LabelSearch
from .local_search import Moves, local_search
from .lp_bound import LPBound
from .smtlib import _and, _at_most_one, _imp, _ite, _n, _not, _or, _sum
from .walk_bound import NO, WalkBound
from .walk_tree import TreeStopped, prefix_tree, skeleton_text

METHODS = ("loop", "optimize", "binary")
#: wall seconds of the ``loop`` on z3's plain solver before the QF_LIA solver (:meth:`MissionSMT.solve`)
QUICK_SECONDS = 0.5


class MissionSMT:
    """The Z3 encoding of one decision problem; build once, then :meth:`solve`.

    ``walk``: a :class:`WalkBound` optimised on the same problem; its root bound
    is asserted as ``Λ <= ⌊bound⌋`` (sound for any penalties, see
    :mod:`.walk_bound`) and, up to ``walk_depth`` decisions, the exact prefix
    cuts of :meth:`_walk_prefix_cuts` (below prefixes whose bound exceeds
    ``lower``, at most ``walk_cuts`` of them).
    """

    def __init__(
        self,
        prob: DecisionProblem,
        nearest: bool = False,
        cuts: bool = True,
        pairs: bool = True,
        deadline: Deadline = NEVER,
        walk: WalkBound | None = None,
        walk_depth: int = 1000,
        lower: int | None = None,
        walk_cuts: int | None = None,
    ) -> None:
        t0 = time.process_time()
        self.deadline = deadline  # checked while encoding: TimeUp past it
        self.prob = prob
        m = prob.mission
        H, opts = prob.horizon, prob.options
        self._decls: list[str] = []
        self.x = [[self._bool(f"x{j}_{n}") for n in range(len(opts))] for j in range(H)]
        self.used = [self._bool(f"used{j}") for j in range(H)]
        rep, rend, lam = self._bool("report"), self._bool("rendezvous"), self._int("Lambda")
        self.rep, self.rend, self.lam = z3.Bool(rep), z3.Bool(rend), z3.Int(lam)
        A: list[str] = []
        self.legs: list[tuple[str, str]] = []
        self.surveyed: dict[int, str] = {}
        gains, energy = [], []
        # exit point after step j: a point index, as one-hot Booleans over its possible values
        prev: dict[int, str] = {START: "true"}
        self.before: list[dict[int, str]] = []  # position just before step j
        for j in range(H):
            self.before.append(prev)
            xs = self.x[j]
            A.append(f"(= {self.used[j]} {_or(xs)})" if xs else _not(self.used[j]))
            if (c := _at_most_one(xs)) is not None:
                A.append(c)
            if j > 0:
                A.append(_imp(self.used[j], self.used[j - 1]))  # an unused step stays unused
            leg_cost, leg_cons = self._int(f"legcost{j}"), self._int(f"legcons{j}")
            self.legs.append((leg_cost, leg_cons))
            lo_cost, lo_cons = [], []
            for n, o in enumerate(opts):
                deadline.check()
                src = set(prob.sources(o))
                ok_from = [p for p in prev if p in src]
                bad = [prev[p] for p in prev if p not in src]
                if bad:
                    A.append(_imp(xs[n], _not(_or(bad))))
                for p in ok_from:
                    A.append(
                        _imp(
                            _and([prev[p], xs[n]]),
                            f"(and (= {leg_cost} {_n(prob.leg_cost[p][o.entry])})"
                            f" (= {leg_cons} {_n(prob.leg_cons[p][o.entry])}))",
                        )
                    )
                if ok_from:
                    lo_cost.append((xs[n], min(prob.leg_cost[p][o.entry] for p in ok_from)))
                    lo_cons.append((xs[n], min(prob.leg_cons[p][o.entry] for p in ok_from)))
                else:
                    A.append(_not(xs[n]))
            A.append(_imp(_not(self.used[j]), f"(and (= {leg_cost} 0) (= {leg_cons} 0))"))
            if lo_cost:  # relaxation: a leg costs at least the cheapest way into its option
                A.append(f"(>= {leg_cost} {_sum([_ite(b, c) for b, c in lo_cost])})")
                A.append(f"(>= {leg_cons} {_sum([_ite(b, c) for b, c in lo_cons])})")
            gains.append(f"(- {_sum([_ite(xs[n], o.gain) for n, o in enumerate(opts)])} {leg_cost})")
            energy.append(f"(+ {_sum([_ite(xs[n], o.cons) for n, o in enumerate(opts)])} {leg_cons})")
            nxt: dict[int, list[str]] = {}
            for p, b in prev.items():
                nxt.setdefault(p, []).append(_and([b, _not(self.used[j])]))
            for n, o in enumerate(opts):
                nxt.setdefault(o.exit, []).append(xs[n])
            prev = {p: self._bool(f"at{j}_{p}") for p in nxt}
            for p, bs in nxt.items():
                A.append(f"(= {prev[p]} {_or(bs)})")
        # each area at most once over all steps; critical areas exactly once
        surveyed, best_gain, min_energy = [], [], []
        best_gain_of: dict[int, int] = {}
        min_energy_of: dict[int, int] = {}
        for i in range(len(m.areas)):
            deadline.check()
            lits = [self.x[j][n] for j in range(H) for n, o in enumerate(opts) if o.area == i]
            # the cheapest way into each option (from any point that can precede it)
            mine = [
                (
                    o,
                    min(prob.leg_cons[p][o.entry] for p in prob.sources(o)),
                    min(prob.leg_cost[p][o.entry] for p in prob.sources(o)),
                )
                for o in opts
                if o.area == i and prob.sources(o)
            ]
            if lits and mine:
                si = self._bool(f"surveyed{i}")
                A.append(f"(= {si} {_or(lits)})")
                surveyed.append(si)
                self.surveyed[i] = si
                best_gain.append(max(o.gain - c for o, _, c in mine))
                min_energy.append(min(o.cons + e for o, e, _ in mine))
                best_gain_of[i], min_energy_of[i] = best_gain[-1], min_energy[-1]
            if i in m.critical:
                A.append(_or(lits))
            if (c := _at_most_one(lits)) is not None:
                A.append(c)
        # report: at the position after the surveys, no hostile near
        if m.report == "none":
            A.append(_not(rep))
        else:
            if m.report == "required":
                A.append(rep)
            A.append(_imp(rep, _not(_or([b for p, b in prev.items() if prob.near[p]]))))
        # rendezvous: transit from the last position to final
        rc, re = self._int("rendcost"), self._int("rendcons")
        for p, b in prev.items():
            if prob.leg_ok(p, FINAL):
                A.append(
                    _imp(
                        _and([b, rend]),
                        f"(and (= {rc} {_n(prob.leg_cost[p][FINAL])}) (= {re} {_n(prob.leg_cons[p][FINAL])}))",
                    )
                )
            else:
                A.append(_imp(b, _not(rend)))
        A.append(_imp(_not(rend), f"(and (= {rc} 0) (= {re} 0))"))
        if m.rendezvous == "required":
            A.append(rend)
        gains.append(f"(- {_ite(rend, m.reward_rendezvous)} {rc})")
        energy.append(re)
        A.append(f"(= {lam} {_sum(gains)})")
        A.append(f"(<= {_sum(energy)} {_n(m.energy)})")
        # implied knapsack relaxation over the set of surveyed areas: it lets the search discard
        # area subsets early (docs/decisions/2026-12-13-survey-smt-encoding.md)
        fin = [prob.leg_cons[p][FINAL] for p in range(len(prob.near)) if prob.leg_ok(p, FINAL)]
        fcost = [prob.leg_cost[p][FINAL] for p in range(len(prob.near)) if prob.leg_ok(p, FINAL)]
        if surveyed:
            terms = [_ite(b, e) for b, e in zip(surveyed, min_energy, strict=True)]
            A.append(f"(<= {_sum([*terms, _ite(rend, min(fin, default=0))])} {_n(m.energy)})")
            terms = [_ite(b, g) for b, g in zip(surveyed, best_gain, strict=True)]
            rend_gain = _ite(rend, m.reward_rendezvous - min(fcost, default=0))
            A.append(f"(<= {lam} {_sum([*terms, rend_gain])})")
        # a sound upper bound on Λ: every affordable area's best gain, plus the rendezvous
        best_gain = {}
        for o in opts:
            best_gain[o.area] = max(best_gain.get(o.area, 0), o.gain)
        self.upper = sum(g for g in best_gain.values() if g > 0) + max(m.reward_rendezvous, 0)
        A.append(f"(<= {lam} {_n(self.upper)})")
        self.walk_root: int | None = None
        if walk is not None and walk.ok and walk.table is not None and math.isfinite(walk.root):
            # the walk bound at the root (the start, nothing surveyed): sound for any penalties
            self.walk_root = math.floor(walk.root + 1e-6)
            A.append(f"(<= {lam} {_n(self.walk_root)})")
            if walk_depth > 0:
                A.extend(self._walk_prefix_cuts(walk, walk_depth, NO if lower is None else lower, walk_cuts))
        if cuts and surveyed:
            A.extend(self._prefix_cuts(gains[:H], energy[:H], best_gain_of, min_energy_of, fin, fcost))
        if pairs:
            A.extend(self._pair_dominance())
        if nearest:
            A.extend(self._nearest_bounds())
        deadline.check()
        #: the encoding as SMT-LIB text: a solver reads it in one call (:meth:`load`)
        self.text = "\n".join(self._decls) + "\n" + "\n".join(f"(assert {a})" for a in A)
        self.encode_seconds = time.process_time() - t0

    @property
    def assertions(self) -> z3.AstVector:
        """The encoding's assertions as Z3 terms (parsed from :attr:`text`)."""
        return z3.parse_smt2_string(self.text)

    def load(self, solver) -> int:
        """Assert the encoding into ``solver`` (a ``Solver`` or ``Optimize``); the number of assertions."""
        solver.from_string(self.text)
        return len(solver.assertions())

    def _walk_prefix_cuts(self, wb: WalkBound, depth: int, lower: int, budget: int | None = None) -> list[str]:
        """Implied: for first decisions of the plan, ``prefix -> Λ <= bound``.

        Every prefix of one decision, and below each prefix whose bound exceeds
        ``lower`` (the incumbent's Λ) its extensions by one more decision, up
        to ``depth`` decisions and ``budget`` (:data:`WALK_CUTS`) prefixes in all.

        The prefix is exact (its options fix the position, the energy used and
        the Λ so far), so the bound of every plan that starts with it is the
        label bound of :mod:`.labels` at that label: the smaller of the
        knapsack bound (:meth:`~.labels.LabelSearch.upper`) and the walk
        bound (:meth:`WalkBound.upper`), each admissible; a prefix neither
        admits (``NO``) is forbidden.
        """
        s, out, x = wb.s, [], self.x
        budget = WALK_CUTS if budget is None else budget
        # breadth first, so that the budget is shared by all the prefixes of one length
        level = [([], 0, 0.0, START, 0, 0)]  # (literals, set, Σ π over it, position, energy, Λ)
        while level and budget > 0:
            nxt = []
            for lits, done, pi, q, used, lam in level:
                for bit, n, q2, de, dl in s.moves[q]:
                    if bit & done or used + de > s.energy:
                        continue
                    if budget <= 0:
                        return out
                    self.deadline.check()
                    budget -= 1
                    here = [*lits, x[len(lits)][n]]
                    d2, pi2, u2, l2 = done | bit, pi + wb.pi_bit[bit], used + de, lam + dl
                    b = min(s.upper(d2, q2, u2, l2), wb.upper(pi2, q2, u2, l2, q))
                    out.append(_not(_and(here)) if b <= NO else _imp(_and(here), f"(<= Lambda {_n(b)})"))
                    if b > lower and len(here) < min(depth, self.prob.horizon):
                        nxt.append((here, d2, pi2, q2, u2, l2))
            level = nxt
        return out

    def _bool(self, name: str) -> str:
        self._decls.append(f"(declare-const {name} Bool)")
        return name

    def _int(self, name: str) -> str:
        self._decls.append(f"(declare-const {name} Int)")
        return name

    def _prefix_cuts(self, gains, energy, best_gain_of, min_energy_of, fin, fcost) -> list[str]:
        """Implied branch-and-bound cuts: the exact prefix plus a relaxation of the rest.

        For every step ``k`` let ``Λ_k``/``E_k`` be the Λ and energy of steps
        ``0..k-1`` (exact: real legs and surveys) and ``d_k(a)`` whether area
        ``a`` was surveyed among them. Every area surveyed after step ``k``
        is entered by some leg from a point that can precede one of its
        options, so it adds at most ``best_gain_a = max_o (gain_o - min leg
        cost into o)`` to Λ and at least ``min_energy_a = min_o (cons_o + min
        leg energy into o)`` to the energy; the rendezvous adds at most
        ``reward - min cost of a leg to final`` and uses at least the least
        energy of a leg to final. Hence, for every plan,

            Λ <= Λ_k + Σ_{a surveyed, not d_k(a)} best_gain_a + [rend] (R - min fcost)
            E_k + Σ_{a surveyed, not d_k(a)} min_energy_a + [rend] min fin <= energy

        (sound: each is the plan's exact sum with every later term replaced by
        a bound on it). ``k = 0`` is the knapsack relaxation above; for ``k >
        0`` the prefix is exact, so once the solver has fixed the first steps
        it can refute their extension without choosing the later ones.
        """
        prob, m = self.prob, self.prob.mission
        out: list[str] = []
        lam_k, en_k = "0", "0"
        done = {i: "false" for i in self.surveyed}
        rend_gain = _ite("rendezvous", m.reward_rendezvous - min(fcost, default=0))
        rend_en = _ite("rendezvous", min(fin, default=0))
        for k in range(1, prob.horizon):
            self.deadline.check()
            lk, ek = self._int(f"lamprefix{k}"), self._int(f"enprefix{k}")
            out.append(f"(= {lk} (+ {lam_k} {gains[k - 1]}))")
            out.append(f"(= {ek} (+ {en_k} {energy[k - 1]}))")
            lam_k, en_k = lk, ek
            for i in done:
                here = [self.x[k - 1][n] for n, o in enumerate(prob.options) if o.area == i]
                if here:
                    dk = self._bool(f"done{k}_{i}")
                    out.append(f"(= {dk} {_or([done[i], *here])})")
                    done[i] = dk
            rest = [f"(and {self.surveyed[i]} {_not(done[i])})" for i in done]
            gain = _sum([lk, *[_ite(r, best_gain_of[i]) for r, i in zip(rest, done, strict=True)], rend_gain])
            out.append(f"(<= Lambda {gain})")
            used = _sum([ek, *[_ite(r, min_energy_of[i]) for r, i in zip(rest, done, strict=True)], rend_en])
            out.append(f"(<= {used} {_n(m.energy)})")
        return out

    def _pair_dominance(self) -> list[str]:
        """Forbid two consecutive decisions that another pair of the same two areas beats.

        See :func:`dominated_pairs`; each dominated ``(p, o1, o2)`` becomes, at
        every pair of steps ``j, j+1``, the clause "not (at ``p`` before step
        ``j`` and ``o1`` at ``j`` and ``o2`` at ``j+1``)".
        """
        out: list[str] = []
        bad = dominated_pairs(self.prob, self.deadline)
        grouped: dict[int, dict[int, list[int]]] = {}
        cache: dict[tuple[int, tuple[int, ...]], str] = {}
        for p, pairs in bad.items():
            for n1, n2 in pairs:
                grouped.setdefault(p, {}).setdefault(n1, []).append(n2)
        for j in range(self.prob.horizon):
            for p, b in self.before[j].items():
                self.deadline.check()
                for n1, n2s in grouped.get(p, {}).items():
                    if -1 in n2s:  # a dominated single decision
                        out.append(_not(_and([b, self.x[j][n1]])))
                    elif j + 1 < self.prob.horizon:
                        key = (j, tuple(n2s))
                        if key not in cache:  # the shorter of "none of n2s" and "one of the rest"
                            xs = self.x[j + 1]
                            bad_set = set(n2s)
                            rest = [xs[n] for n in range(len(xs)) if n not in bad_set]
                            if len(rest) + 1 < len(n2s):
                                cache[key] = _or([_not(self.used[j + 1]), *rest])
                            else:
                                cache[key] = _not(_or([xs[n] for n in n2s]))
                        out.append(_imp(_and([b, self.x[j][n1]]), cache[key]))
        return out

    def _nearest_bounds(self) -> list[str]:
        """Implied: the leg into area ``i`` costs at least the cheapest leg from a *surveyed* area or start.

        For each area the possible predecessors (other areas, and start, which
        is always there) are sorted by their cheapest leg into it; if the
        ``r - 1`` closest are not surveyed, the leg costs at least the ``r``-th
        (sound: the real predecessor is a surveyed area or start).
        """
        prob = self.prob
        out: list[str] = []
        for i in self.surveyed:
            self.deadline.check()
            mine = [o for o in prob.options if o.area == i]
            for table, which in ((prob.leg_cost, 0), (prob.leg_cons, 1)):

                def cheapest(points: list[int]) -> int | None:
                    vals = [
                        table[p][o.entry] for o in mine for p in points if prob.leg_ok(p, o.entry)
                    ]
                    return min(vals) if vals else None

                cands: list[tuple[int, int | None]] = []
                for k in self.surveyed:
                    if k != i:
                        c = cheapest([o.exit for o in prob.options if o.area == k])
                        if c is not None:
                            cands.append((c, k))
                c0 = cheapest([START])
                if c0 is not None:
                    cands.append((c0, None))
                cands.sort(key=lambda t: t[0])
                for j, (cost, con) in enumerate(self.legs):
                    at_i = _or([self.x[j][n] for n, o in enumerate(prob.options) if o.area == i])
                    leg = (cost, con)[which]
                    absent: list[str] = []
                    for d, k in cands:
                        out.append(_imp(_and([at_i, *[_not(b) for b in absent]]), f"(>= {leg} {_n(d)})"))
                        if k is None:
                            break  # start is always a possible predecessor
                        absent.append(self.surveyed[k])
        return out

    def decode(self, model: z3.ModelRef):
        prob = self.prob
        true = {d.name() for d in model.decls() if d.arity() == 0 and z3.is_true(model[d])}
        chosen = []
        for j in range(prob.horizon):
            hit = [n for n, b in enumerate(self.x[j]) if b in true]
            if not hit:
                break
            chosen.append(prob.options[hit[0]])
        rep, rend = "report" in true, "rendezvous" in true
        return plan_of(prob, chosen, rep, rend), model.eval(self.lam).as_long()

    def beat(self, q, best, stop: float | None, *assumptions):
        """The ``Λ > best`` loop: check ``q`` (told to beat ``best`` already, if any) under ``assumptions``
        until it is not ``sat`` or ``stop`` (a ``time.monotonic()`` reading, None: no limit) has passed,
        each model decoded and ``q`` told to beat it; ``(best, the last answer)`` (``unknown`` at ``stop``)."""
        while solver_time_left(q, stop):
            r = q.check(*assumptions)
            if r != z3.sat:
                return best, r
            best = self.decode(q.model())
            q.add(self.lam > best[1])
        return best, z3.unknown

    def solve(
        self,
        method: str = "loop",
        timeout: float | None = None,
        incumbent: tuple[tuple, int] | None = None,
        quick: float = QUICK_SECONDS,
    ) -> PlanResult:
        """Maximise Λ; ``optimal`` only when the search proved no better plan exists.

        ``incumbent``: a valid plan and its exact Λ (checked again by the spec's
        arithmetic before anything is reported). The search then asks only
        for plans with a larger Λ, and "none" proves the incumbent optimal:
        the encoding keeps at least one optimal plan (every pruning rule is
        proven to), so no plan of the encoding beating it means no plan at all
        does. ``quick``: seconds of the loop on Z3's plain solver before the
        QF_LIA one (``loop`` only; 0: none).
        """
        t0 = time.process_time()
        deadline = None if timeout is None else time.monotonic() + timeout
        best = incumbent  # (plan, lambda)
        proven = False
        if method == "optimize":
            opt = z3.Optimize()
            if timeout is not None:
                opt.set("timeout", max(1, int(timeout * 1000)))
            n_assert = self.load(opt)
            if incumbent is not None:
                opt.add(self.lam > incumbent[1])
            opt.maximize(self.lam)
            r = opt.check()
            if r == z3.sat:
                best = self.decode(opt.model())
                proven = True  # Optimize returns sat only with the optimum
            elif r == z3.unsat:
                proven = True  # no plan at all, or none better than the incumbent
        else:
            n_assert = 0
            if method == "loop" and quick > 0:
                # first Z3's plain solver for a moment: it does a short final unsat in half the time of
                # QF_LIA, which is faster on the long ones (docs/decisions/2026-12-17-survey-smt-targets.md)
                q = z3.SimpleSolver()
                n_assert = self.load(q)
                if best is not None:
                    q.add(self.lam > best[1])
                stop = time.monotonic() + quick if deadline is None else min(deadline, time.monotonic() + quick)
                best, r = self.beat(q, best, stop)
                proven = r == z3.unsat
            # the QF_LIA tactic solver, faster than the default one on this encoding
            # (docs/decisions/2026-12-13-survey-smt-encoding.md)
            s = z3.SolverFor("QF_LIA")
            if not proven:
                n_assert = self.load(s)
                if best is not None:
                    s.add(self.lam > best[1] if method == "loop" else self.lam >= best[1])
            hi = self.upper
            while not proven:
                if not solver_time_left(s, deadline):
                    break
                if method == "binary" and best is not None:
                    if best[1] >= hi:
                        proven = True
                        break
                    mid = (
                        best[1] + 1 + hi + 1
                    ) // 2  # some plan better than best with lambda >= mid?
                    s.push()
                    s.add(self.lam >= mid)
                    r = s.check()
                    if r == z3.sat:
                        best = self.decode(s.model())
                        s.pop()
                        s.add(self.lam >= best[1])
                    elif r == z3.unsat:
                        s.pop()
                        hi = mid - 1
                        s.add(self.lam <= hi)
                    else:
                        s.pop()
                        break
                    continue
                if method == "loop":
                    best, r = self.beat(s, best, deadline)
                    proven = r == z3.unsat
                    break
                r = s.check()  # ``binary`` without a plan yet: its first
                if r != z3.sat:
                    proven = r == z3.unsat
                    break
                best = self.decode(s.model())
        solve_s = time.process_time() - t0
        stats = Stats(
            engine="smt",
            seconds=self.encode_seconds + solve_s,
            horizon=self.prob.horizon,
            bound=self.prob.horizon,
            bound_reason=self.prob.bound_reason,
            variables=len(self.prob.options) * self.prob.horizon + 3,
            clauses=n_assert,
            encode_seconds=self.encode_seconds,
            solve_seconds=solve_s,
            peak_memory_bytes=peak_rss_bytes(),
            search=f"z3 {method}",
        )
        return result_of(self.prob, best, proven, stats, "smt")


#: at most this many prefix cuts of the walk bound (:meth:`MissionSMT._walk_prefix_cuts`)
WALK_CUTS = 150000
#: labels of the second, walk-bounded label search that looks for the incumbent (:func:`_label_start`)
LABEL_START = 2000
#: subgradient steps on the walk bound's penalties (:meth:`WalkBound.optimise`) before the encoding
WALK_STEPS = 40


def _label_start(prob: DecisionProblem, deadline: Deadline, incumbent, walk: bool, labels: int,
                 steps: int | None = None, lean: bool = False):
    """The incumbent and the walk bound: ``(best plan with its Λ or None, WalkBound or None, where from,
    the label search's options and ending of that plan or None)``.

    A short label search (:data:`~.labels.FIRST_LABELS` labels) and local search from its plan and
    from scratch (``lean``: not when the search finished: its plan is optimal); then (``walk``) the
    walk bound optimised against the best of them and of ``incumbent`` (the heuristic's), and a
    second label search of at most ``labels`` labels with it. Every plan is scored by the spec's
    arithmetic; only the best is kept, as an incumbent: nothing here is trusted for the proof (what
    the encoding asserts of the walk bound holds for any penalties).
    """
    m = prob.mission
    best, where, seq = incumbent, "the heuristic's", None

    def scored(options, rendezvous) -> None:
        nonlocal best, where, seq
        steps = plan_of(prob, [prob.options[n] for n in options], m.report == "required", rendezvous)
        ev = evaluate_plan(m, prob.level, steps)
        if ev.ok and (best is None or ev.lambda_ > best[1]):
            best, where, seq = (steps, ev.lambda_), "the label search's", (tuple(options), rendezvous)

    search = LabelSearch(prob)
    if search.impossible:
        return best, None, where, seq
    first = search.run(deadline, limit=FIRST_LABELS)
    if first.options is not None:
        scored(first.options, first.rendezvous)
    wb = None
    try:  # the deadline checked between the stages too: a short limit answers the plans found so far
        for start in () if lean and first.proven else (first.options, None):
            deadline.check()
            found = local_search(search, start)
            if found is not None:
                scored(found[0], found[1])
                if first.lambda_ is None or found[2] > first.lambda_:
                    first = replace(first, options=found[0], rendezvous=found[1], lambda_=found[2])
        if not walk:
            return best, None, where, seq
        deadline.check()
        wb = WalkBound(search)
        if not wb.ok:
            return best, None, where, seq
        iters = WALK_STEPS if steps is None else SMALL_WALK_STEPS if first.proven else steps
        wb.optimise(None if best is None else best[1], iters=iters, deadline=deadline)
        if labels > 0 and not first.proven:
            more = search.run(deadline, first if first.options is not None else None, walk=wb, limit=labels)
            if more.options is not None:
                scored(more.options, more.rendezvous)
    except TimeUp:  # the plans found so far stay the start (the caller's next stage stops in time)
        if wb is None or wb.table is None:
            return best, None, where, seq
    return best, wb, where, seq


class _Progress:
    """What a run of :func:`plan_smt` holds when its time limit falls: the best plan scored so far, where it
    came from, the least upper bound on Λ proved so far (``None``: none) and the stage it is in."""

    def __init__(self, found, where: str) -> None:
        self.found, self.where, self.upper, self.stage = found, where, None, "while starting"

    def bound(self, value: float, what: str) -> None:
        """An upper bound on every plan's Λ (admissible: the knapsack's, the walk bound's, the LP's)."""
        if math.isfinite(value) and value > NO and (self.upper is None or math.floor(value) < self.upper[0]):
            self.upper = (math.floor(value), what)

    def said(self, found) -> str:
        """The reason's tail for a plan that is not proven optimal: the bound, if any."""
        if self.upper is None or found is None:
            return ""
        return f"; {self.upper[1]} proves lambda <= {self.upper[0]}"


def _kicked(search: LabelSearch, seq: tuple[int, ...], value: int, deadline: Deadline):
    """A better plan than ``seq`` (options, Λ ``value``) one removal and a climb away, or ``None``.

    Local search (:mod:`.local_search`) climbs only: a plan that needs one area out and another in
    elsewhere (Level 1 / 16 seed 1: 2.4 % below the optimum) stays where it is. Here each decision of the
    plan is taken out in turn and from what is left the best of the moves valued in O(1)
    (:meth:`~.local_search.Moves.changed`: an insertion, removal or replacement) is taken while one
    improves (no relocations: a quarter of the cost for the same plans at Level 1 with 12-20 areas);
    the best plan found (options, rendezvous, Λ by the label search's tables) if it beats ``value``.
    An incumbent only: it is scored again, and proves nothing."""
    mv, best = Moves(search), None
    for i in range(len(seq)):
        deadline.check()
        t = list(seq[:i] + seq[i + 1:])
        cur = mv.score(t)
        while cur is not None:
            step = None
            for t2, v in mv.changed(t):
                if v is not None and (v[0] > cur[0] or (v[0] == cur[0] and v[1] < cur[1])):
                    step, cur = t2, v
            if step is None:
                break
            t = step
        if cur is not None and cur[0] > (value if best is None else best[2]):
            best = (tuple(t), cur[2], cur[0])
    return best


def _stage(prob: DecisionProblem, found, seconds: float, timeout: float | None, progress: _Progress) -> PlanResult:
    """The answer when the time limit fell before Z3 could search: the best plan so far, or unknown."""
    stats = Stats(
        engine="smt",
        seconds=seconds,
        encode_seconds=seconds,
        peak_memory_bytes=peak_rss_bytes(),
        search=f"z3 (stopped {progress.stage})",
        extra={} if progress.upper is None else {"lambda_upper_bound": progress.upper[0]},
    )
    r = result_of(prob, found, False, stats, "smt")
    why = f"time limit of {timeout:g} s reached {progress.stage}"
    if found is None:
        return replace(r, reason=f"{why}, before any plan{progress.said(True)}")
    return replace(r, reason=f"{why}: the best plan found so far ({progress.where}, replayed), "
                              f"optimality not proven{progress.said(found)}")


#: labels the split path's label search may take for its incumbent (:func:`_label_start`)
LABEL_SPLIT = 200000
#: prefixes of the split path's tree (:func:`~.walk_tree.prefix_tree`): its clauses are propositional and
#: few a prefix, so it may grow far past :data:`WALK_CUTS` (Level 2 / 12 seed 1 closes at 152 480)
TREE_PREFIXES = 1_000_000
#: at most this many frontier prefixes are searched one by one (:func:`_split_solve`); past it the whole
#: search runs instead (a query per prefix is slow by the hundred: the decision record)
FRONTIER_MAX = 16
#: subgradient steps on the walk bound's penalties on the split path (fewer than :data:`WALK_STEPS`: the
#: tree has the optimum to prune against)
SPLIT_WALK_STEPS = 20
#: the same when the first label search has finished (its plan is optimal, the tree small): fewer still
SMALL_WALK_STEPS = 5
#: with the LP (``tree_lp``): subgradient steps before the first tree, the prefixes it may look at (by level),
#: the steps in all before the second tree (with the LP), and that tree's node LPs (by level; the measurements:
#: docs/decisions/2026-12-17-survey-smt-lp-tree.md)
FIRST_WALK_STEPS = 6
FIRST_TREE = {1: 3000, 2: 20000}
TREE_WALK_STEPS = 20
TREE_NODE_DEPTH = {1: 8, 2: 0}
#: the label search's child bound in the tree, by level: 15-25 % fewer prefixes and less time at Level 1 with
#: 16 areas, none at Level 2 (docs/decisions/2026-12-17-survey-smt-3x.md)
TREE_CHILD = {1: True, 2: False}
#: ``lean``: the tree's check on z3's QF_FD solver when the step structure has at most this many decision
#: literals and the tree at most this many node literals (its start costs ~2 ms against ~10 ms for the
#: ``sat`` tactic, which scales better: docs/decisions/2026-12-17-survey-smt-margin.md)
CHECK_FD_LITERALS = 500
CHECK_FD_NODES = 600


def _split_solve(prob: DecisionProblem, found, wb: WalkBound | None, deadline: Deadline, budget: int,
                 lp: bool = False, seq=None, lean: bool = False, progress: _Progress | None = None):
    """``split``: the walk bound's prefix tree checked by Z3, then Z3 below each prefix it left open.

    Returns ``(PlanResult or None, extra, the best plan so far)``: ``None`` when the tree's check is
    not ``unsat`` or it left more than :data:`FRONTIER_MAX` prefixes open (the caller then runs the
    whole search).
    The proof is Z3's: ``unsat`` of the tree's clauses with the step structure
    (:func:`~.walk_tree.skeleton_text`: every plan better than the tree's ``lower`` is matched by
    one below a frontier prefix), and ``unsat`` of the whole encoding with ``Λ > best`` under each
    frontier prefix as assumptions (without the pair dominance, whose choice of a kept pair could
    leave the prefix: the encoding below a prefix is then exact).

    ``lp``: the tree raises ``found`` to the best plan it meets (``improve``), first within
    :data:`FIRST_TREE` prefixes (by level) with the bounds as they are; when that leaves prefixes open, the
    walk bound takes :data:`TREE_WALK_STEPS` steps in all, the LP bound of :mod:`.lp_bound` is
    solved and the tree is built again with it, node LPs to :data:`TREE_NODE_DEPTH` decisions.
    ``lean`` (with ``lp``): before that second tree, :func:`_kicked` from the best plan (``seq``: its
    options and ending, when known), the LP's cuts slack at its root solution dropped and node LPs that
    close their node not finished (:meth:`~.lp_bound.LPBound.node`'s ``need``); the check on QF_FD when
    the tree is small (:data:`CHECK_FD_LITERALS`). ``progress`` follows the best plan and the bounds, for
    an answer when the time limit falls (the tree stops with :class:`~.walk_tree.TreeStopped`).
    """
    t0 = time.process_time()
    progress = progress or _Progress(found, "the label search's")
    search = wb.s if wb is not None else LabelSearch(prob)
    m = prob.mission
    child = TREE_CHILD[prob.level]
    progress.bound(search.upper(0, START, 0, 0), "the knapsack bound")
    if wb is not None:
        progress.bound(wb.root + 1e-6, "the walk bound")

    def take(options, rendezvous, value, where) -> None:
        """A plan of the tree or of a kick, scored by the spec's arithmetic, as the best so far if it is."""
        nonlocal found, seq
        if value <= found[1]:
            return
        steps = plan_of(prob, [prob.options[n] for n in options], m.report == "required", rendezvous)
        ev = evaluate_plan(m, prob.level, steps)
        if not ev.ok or ev.lambda_ != value:
            raise InternalError(f"{where}'s plan {[str(x) for x in steps]} scores "
                                f"{ev.lambda_ if ev.ok else 'invalid'}, not its Λ {value}")
        found, seq = (steps, value), (tuple(options), rendezvous)
        progress.found, progress.where = found, where

    def grown(*args, **kw):
        """:func:`~.walk_tree.prefix_tree`, its best plan taken, also when the time limit stops it."""
        progress.stage = "in the prefix tree"
        try:
            tree = prefix_tree(*args, deadline=deadline, **kw)
        except TreeStopped as stop:
            if stop.tree.best is not None:
                take(*stop.tree.best, "the prefix tree")
            raise
        if tree.best is not None:
            take(*tree.best, "the prefix tree")
        return tree

    if not lp:
        tree = grown(search, wb, found[1], prob.horizon, budget, child=child)
    else:
        first_budget = FIRST_TREE[prob.level]
        tree = grown(search, wb, found[1], prob.horizon, min(budget, first_budget), child=child, improve=True)
        if tree.frontier and budget > first_budget:
            progress.stage = "before the LP prefix tree"
            if lean and seq is not None:
                kick = _kicked(search, seq[0], found[1], deadline)
                if kick is not None:
                    take(*kick, "local search")
            if wb is not None and wb.steps < TREE_WALK_STEPS:
                wb.more(found[1], TREE_WALK_STEPS - wb.steps, deadline)
                progress.bound(wb.root + 1e-6, "the walk bound")
            bound = LPBound(search)
            bound.solve(deadline=deadline)
            if bound.ok:
                progress.bound(bound.value + LP_MARGIN - bound.tail[START], "the LP bound")
                if lean:
                    bound.drop_slack_cuts()
            tree = grown(search, wb, found[1], prob.horizon, budget, child=child, lp=bound if bound.ok else None,
                         node_depth=TREE_NODE_DEPTH[prob.level], improve=True, node_need=lean)
    progress.stage = "while checking the prefix tree"
    text = skeleton_text(prob.horizon, len(prob.options), tree)
    # propositional: Z3's SAT solver (docs/decisions/2026-12-17-survey-smt-3x.md), or for a small tree QF_FD
    small = lean and prob.horizon * len(prob.options) <= CHECK_FD_LITERALS and len(tree.decls) <= CHECK_FD_NODES
    sk = z3.SolverFor("QF_FD") if small else z3.Then("simplify", "sat").solver()
    left = deadline.left()
    if left is not None:
        sk.set("timeout", max(1, int(left * 1000)))
    sk.from_string(text)
    r = sk.check()
    extra = {"tree_prefixes": tree.nodes, "tree_frontier": len(tree.frontier), "tree_node_lps": tree.node_lps,
             "tree_check": str(r), "tree_seconds": round(time.process_time() - t0, 4)}
    if r != z3.unsat or len(tree.frontier) > FRONTIER_MAX:
        return None, extra, found
    n_tree = text.count("(assert ")
    del sk, text
    best, proven, n_assert, encode_s = found, True, 0, 0.0
    if tree.frontier:
        progress.stage = "while encoding"
        encoding = MissionSMT(prob, pairs=False, deadline=deadline, walk=wb, lower=found[1])
        encode_s = encoding.encode_seconds
        q = z3.SolverFor("QF_LIA")
        n_assert = encoding.load(q)
        q.add(encoding.lam > best[1])
        stop = None if deadline.left() is None else time.monotonic() + deadline.left()
        for f in tree.frontier:
            best, r = encoding.beat(q, best, stop, *(z3.Bool(f"x{j}_{n}") for j, n in enumerate(f)))
            if r != z3.unsat:
                proven = False
                break
    solve_s = time.process_time() - t0
    stats = Stats(
        engine="smt",
        seconds=solve_s,
        horizon=prob.horizon,
        bound=prob.horizon,
        bound_reason=prob.bound_reason,
        variables=len(prob.options) * prob.horizon + 3,
        clauses=n_tree + n_assert,
        encode_seconds=encode_s,
        solve_seconds=solve_s - encode_s,
        peak_memory_bytes=peak_rss_bytes(),
        search=f"z3 prefix tree ({tree.nodes} prefixes{f', {tree.node_lps} node LPs' if tree.node_lps else ''}; "
        f"{len(tree.frontier)} left open, searched by z3 on the whole encoding)",
    )
    return result_of(prob, best, proven, stats, "smt"), extra, best


def plan_smt(
    mission: Mission,
    level: int,
    *,
    timeout: float | None = None,
    method: str = "loop",
    warm_start: bool = True,
    labels_start: bool = True,
    walk: bool | None = None,
    walk_depth: int = 1000,
    walk_cuts: int | None = None,
    quick: float | None = None,
    split: bool = True,
    tree_lp: bool = True,
    lean: bool = True,
) -> PlanResult:
    """Plan ``mission`` with the large-block Z3 encoding.

    ``warm_start``: first ask the un-trusted heuristic
    (:func:`gravitas_smt.heuristic.nominal.incumbent`) for a plan, score it
    with the spec's arithmetic, and make Z3 beat it (see
    :meth:`MissionSMT.solve`): the loop's slow part is often *finding* the
    optimum, not proving it. ``labels_start`` (with ``warm_start``): also a
    short label search with local search (:func:`_label_start`), the better
    of the two plans is the incumbent. ``walk``: optimise the walk bound of
    :mod:`.walk_bound` against the incumbent and assert its root value and
    prefix cuts; ``quick``: seconds of Z3's plain solver before QF_LIA
    (:meth:`MissionSMT.solve`). Both default to the warm start's setting
    (``None``): with it, the walk bound and :data:`QUICK_SECONDS`; without it
    (``warm_start=False``, the smt-cold column of Table 1), neither: the
    ``Λ > best`` loop alone on QF_LIA, as before the walk bound existed (with
    no incumbent to prune against, the walk cuts grow breadth first to
    :data:`WALK_CUTS` prefixes, 2-4 s of writing and parsing and 600 MB at
    Level 1 with 10 areas, and the wall-clock quick stage makes the loop's
    restart, and so its time, depend on the load:
    ``docs/decisions/2026-12-17-smt-cold.md``). The
    time limit covers the whole run: the starts (the heuristic may take half
    of it), the tables, the encoding (its loops check a
    :class:`~gravitas_smt.deadline.Deadline`) and the search; when it runs
    out before Z3 has answered, the answer is the best plan found so far
    (the start's, or one the prefix tree met), scored and replayed, as
    ``feasible`` with the least upper bound on Λ proved by then (the reason
    and ``lambda_upper_bound``), or ``unknown`` without a plan.

    ``split`` (with ``labels_start``): in place of the heuristic, the short
    label search and local search of the start, then the walk bound's prefix
    tree, depth first, which raises the start plan to the best it meets and
    adds the LP bound when a first tree does not close (``tree_lp``; without
    it the label search of the start runs longer, :data:`LABEL_SPLIT` labels,
    and the tree, without the LP, keeps its plan), is checked by Z3 as clauses
    (:func:`_split_solve`, :mod:`.walk_tree`) and Z3 searches the whole
    encoding below each prefix the tree leaves open; when the tree's check is
    not ``unsat`` the search above runs as without it. ``lean`` (with
    ``tree_lp``): the fixed costs cut and a better incumbent before the LP
    tree (:func:`_split_solve`); ``False``: the path as of 2026-12-17 15:41.

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
    >>> r = plan_smt(m, 1)
    >>> r.status.value, r.lambda_, [str(s) for s in r.plan]
    ('optimal', 381, ['A'])
    """
    if method not in METHODS:
        from ..errors import OptionError

        raise OptionError(f"unknown smt method {method!r}; choose one of {', '.join(METHODS)}")
    t0 = time.process_time()
    deadline = Deadline(timeout)
    walk = warm_start if walk is None else walk
    quick = (QUICK_SECONDS if warm_start else 0.0) if quick is None else quick
    found = None
    if warm_start and not (split and labels_start):  # the split path's label search replaces it
        from ..heuristic.nominal import incumbent

        found = incumbent(mission, level, timeout=None if timeout is None else timeout / 2)
    warm_seconds = time.process_time() - t0
    prob = decision_problem(mission, level)
    wb, where, start, seq = None, "the heuristic's", found, None
    lean = lean and split and tree_lp
    progress = _Progress(found, where)
    try:
        deadline.check()
        if warm_start and labels_start:
            found, wb, where, seq = (
                _label_start(prob, deadline, found, walk, 0, FIRST_WALK_STEPS, lean) if split and tree_lp
                else _label_start(prob, deadline, found, walk, LABEL_SPLIT, SPLIT_WALK_STEPS) if split
                else _label_start(prob, deadline, found, walk, LABEL_START))
            progress.found, progress.where = found, where
            deadline.check()  # past the limit already: the start's plan, not one more stage
        elif walk:
            search = LabelSearch(prob)
            wb = None if search.impossible else WalkBound(search)
            if wb is not None and wb.ok:
                wb.optimise(None if found is None else found[1], iters=WALK_STEPS, deadline=deadline)
            else:
                wb = None
        warm_seconds = time.process_time() - t0
        result, encoding, start = None, None, found
        if split and found is not None and method == "loop":
            result, tree_extra, found = _split_solve(prob, found, wb, deadline,
                                                     TREE_PREFIXES if walk_cuts is None else walk_cuts, tree_lp,
                                                     seq, lean, progress)
            progress.found = found
        if result is None:
            progress.stage = "while encoding"
            encoding = MissionSMT(prob, deadline=deadline, walk=wb, walk_depth=walk_depth,
                                  lower=None if found is None else found[1], walk_cuts=walk_cuts)
            left = deadline.left()
            result = encoding.solve(method, None if left is None else max(0.001, left), found, quick=quick)
        if split and found is not None and method == "loop":
            result = replace(result, stats=replace(result.stats, extra={**result.stats.extra, **tree_extra}))
    except z3.Z3Exception as exc:
        raise SolverError(f"z3 failed: {exc}") from None
    except TimeUp:
        found = progress.found
        result = _stage(prob, found, time.process_time() - t0 - warm_seconds, timeout, progress)
        encoding = None
    extra = dict(result.stats.extra)
    if encoding is not None and encoding.walk_root is not None:
        extra["walk_root_bound"] = encoding.walk_root
        progress.bound(encoding.walk_root, "the walk bound")
    if result.status is Status.FEASIBLE and progress.upper is not None and "lambda_upper_bound" not in extra:
        # a search stopped by the time limit: the bound it proved (the start's and the tree's bounds)
        extra["lambda_upper_bound"] = progress.upper[0]
        result = replace(result, reason=f"{result.reason}{progress.said(result.plan)}")
    if not warm_start:
        return replace(result, stats=replace(result.stats, extra=extra)) if extra else result
    extra["incumbent"] = None if start is None else start[1]
    extra["incumbent_seconds"] = round(warm_seconds, 4)
    start_from = (
        "no start plan was found"
        if start is None
        else f"from {where} plan (Λ {start[1]}; start{' and walk bound' if wb is not None else ''} "
        f"{warm_seconds:.3f} s)"
    )
    if start is not None and found is not None and found[1] != start[1]:
        start_from += f", raised to Λ {found[1]} by {progress.where if progress.where != where else 'the prefix tree'}"
    stats = replace(
        result.stats,
        seconds=result.stats.seconds + warm_seconds,
        search=f"{result.stats.search}, {start_from}",
        extra=extra,
    )
    return replace(result, stats=stats)
