"""The survey's MaxSAT encoding: the decisions of :mod:`.decisions` as weighted partial MaxSAT, solved by RC2.

The same decision problem, horizon and tables as :mod:`.smt`, as CNF:
``x[j][m]`` step ``j`` takes option ``m``; ``at[j][p]`` the vehicle may be at
point ``p`` after step ``j`` (only the forcing direction is encoded: every
other clause uses it negatively, so a spurious ``at`` can only cost more);
``z[p][m]`` the leg from ``p`` into option ``m``, one literal for all steps.
Λ is a sum of per-decision terms, so it is the objective itself: a term
``+w·l`` is the soft clause ``[l]`` of weight ``w``, ``-w·l`` the soft clause
``[-l]``, and ``Λ = positive - cost``. The energy budget is one exact
pseudo-Boolean constraint (:mod:`pysat.pb`, pindakaas); nothing is scaled or
approximated.

The time limit interrupts RC2's SAT calls (a watchdog thread). RC2's cost only
rises by the weight of proven cores, so ``positive - cost`` is a sound upper
bound on Λ at any moment (``Stats.extra["lambda_upper_bound"]``); a timed-out
run answers ``unknown``, or ``feasible`` with the model of a finished
stratification level (a real plan, replayed like any other). What each
technique bought and what was tried and dropped:
``docs/decisions/2026-12-13-survey-maxsat-encoding.md``.
"""

from __future__ import annotations

import threading
import time
from dataclasses import replace

from pysat.card import CardEnc
from pysat.card import EncType as CardType
from pysat.examples.rc2 import RC2, RC2Stratified
from pysat.formula import WCNF, IDPool

from ..deadline import NEVER, Deadline, TimeUp
from ..errors import OptionError, UnsupportedError
from ..mission.evaluate import evaluate_plan
from ..mission.spec import Mission
from ..mission.tables import FINAL, START
from ..result import PlanResult, Stats, Status, peak_rss_bytes
from .decisions import DecisionProblem, decision_problem, plan_of, result_of
from .dominance import dominated_pairs

#: the SAT oracle families (:class:`pysat.solvers.SolverNames`) that RC2 can interrupt; CaDiCaL,
#: Kissat and Lingeling cannot (checked on python-sat 1.9)
INTERRUPTIBLE = (
    "ergo", "gluecard3", "gluecard4", "glucose3", "glucose4", "glucose42", "maplechrono", "maplecm",
    "maplesat", "mergesat3", "minicard", "minisat22", "minisatgh", "minisatep",
)


def _family(solver: str) -> str:
    """The :class:`pysat.solvers.SolverNames` family of ``solver`` (any of its names)."""
    from pysat.solvers import SolverNames

    for family, names in vars(SolverNames).items():
        if not family.startswith("_") and isinstance(names, tuple) and solver in names:
            return family
    raise OptionError(f"unknown SAT oracle {solver!r} for RC2")


class _Timeout(Exception):
    """Raised inside RC2 when the deadline interrupted an oracle call."""


class _Deadline:
    """Mixin for RC2: every oracle call interruptible; past the deadline the search stops.

    RC2 calls its oracle through ``_call_oracle`` everywhere (the main loop,
    core trimming, minimisation, exhaustion); the heuristics' calls are not
    interruptible by default, and an interrupt there would be read as
    "unsatisfiable" and raise ``cost`` unsoundly, so an interrupted call
    raises :class:`_Timeout` instead of returning. ``cost`` then holds only
    the weight of cores that were proven.
    """

    stopped = False
    timed = False  # set when a deadline applies: only then are the calls made interruptible
    on_model = None  # called with each model RC2 finds before its optimum (stratification levels)

    def _call_oracle(self, assumptions=(), expect_interrupt=False):
        if self.stopped:
            raise _Timeout
        res = self.oracle.solve_limited(assumptions=list(assumptions), expect_interrupt=self.timed)
        if res is None and self.stopped:
            raise _Timeout
        return res

    def stop(self) -> None:
        self.stopped = True
        self.oracle.interrupt()


class _RC2(_Deadline, RC2):
    pass


class _RC2Stratified(_Deadline, RC2Stratified):
    def finish_level(self):
        # the model that solved this stratification level satisfies every hard clause: a plan
        if self.on_model is not None:
            self.on_model(self.oracle.get_model())
        super().finish_level()


def _watchdog(rc2: _Deadline, seconds: float, done: threading.Event) -> threading.Thread:
    """Interrupt ``rc2`` after ``seconds`` (and every 50 ms after, in case a call was starting)."""

    def run() -> None:
        if done.wait(seconds):
            return
        while True:
            rc2.stop()
            if done.wait(0.05):
                return

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def _pb_type(name: str) -> int:
    try:
        from pysat.pb import EncType
    except (ImportError, AssertionError) as exc:  # pysat asserts when its pb back end is missing
        raise UnsupportedError(f"the maxsat engine's energy constraint needs python-sat[pb] ({exc})") from None
    return _encoding(EncType, name, "pb")


def _pb_atmost(lits: list[int], weights: list[int], bound: int, pool: IDPool, encoding: int, w: WCNF) -> None:
    """Add ``Σ weights·lits <= bound`` to ``w``'s hard clauses (fresh variables above ``pool.top``)."""
    from pysat.pb import PBEnc

    enc = PBEnc.atmost(lits=lits, weights=weights, bound=bound, top_id=pool.top, encoding=encoding)
    w.hard.extend(enc.clauses)  # in bulk: WCNF.append would rescan every clause for its top variable
    pool.top = max(pool.top, enc.nv)
    w.nv = max(w.nv, pool.top)


def _most_energy(prob: DecisionProblem) -> int:
    """A sound upper bound on any plan's energy: per area its dearest option and way in, plus the way home."""
    worst: dict[int, int] = {}
    for o in prob.options:
        into = max(prob.leg_cons[p][o.entry] for p in range(len(prob.near)))
        worst[o.area] = max(worst.get(o.area, 0), o.cons + into)
    home = max(prob.leg_cons[p][FINAL] for p in range(len(prob.near)))
    return sum(worst.values()) + home


FINAL_LEG = -1  # the rendezvous leg's target in :meth:`_Potentials.leg`


def _encoding(kind, name: str, what: str) -> int:
    value = getattr(kind, name, None) if not name.startswith("_") else None
    if not isinstance(value, int):
        names = sorted(k for k, v in vars(kind).items() if isinstance(v, int) and not k.startswith("_"))
        raise OptionError(f"unknown {what} encoding {name!r}; choose one of {', '.join(names)}")
    return value


class _Potentials:
    """Who pays for each leg: the reformulated objective and energy weights (exact).

    The legs: from every point that can precede an option (not its own
    area's corners, whose area is surveyed once), allowed by the clearance
    and the energy, and not in ``never`` (dominated single decisions, see
    :func:`.dominance.dominated_pairs`). A chosen option is entered by
    exactly one leg, so the cheapest leg into it (``in``) can be paid by the
    option itself and each leg only its excess over that; the same for the
    rendezvous leg into final. When the
    rendezvous is required, every visited point (the start, and the exit of
    every chosen option) is also left by exactly one leg, so the cheapest
    excess out of it (``out``) is paid by the option whose exit it is (for
    the start, a constant). Every reduced leg weight stays >= 0, and every
    plan's Λ and energy are unchanged; a spurious leg literal can only cost
    more.
    """

    def __init__(self, prob: DecisionProblem, out_shift: bool, never: set[tuple[int, int]]) -> None:
        self.prob = prob
        opts = prob.options
        points = [p for p in range(len(prob.owner)) if p != FINAL]
        self.ok = [
            {p for p in points if prob.owner[p] != o.area and prob.leg_ok(p, o.entry) and (p, n) not in never}
            for n, o in enumerate(opts)
        ]
        self.in_cost = [min((prob.leg_cost[p][o.entry] for p in self.ok[n]), default=0) for n, o in enumerate(opts)]
        self.in_cons = [min((prob.leg_cons[p][o.entry] for p in self.ok[n]), default=0) for n, o in enumerate(opts)]
        fin = [p for p in points if prob.leg_ok(p, FINAL)]
        self.fin_cost = min((prob.leg_cost[p][FINAL] for p in fin), default=0)
        self.fin_cons = min((prob.leg_cons[p][FINAL] for p in fin), default=0)
        self.out_cost: dict[int, int] = {}
        self.out_cons: dict[int, int] = {}
        if out_shift:
            for p in points:
                red = [self.leg(p, n) for n in range(len(opts)) if self.can(p, n)]
                if prob.leg_ok(p, FINAL):
                    red.append(self.leg(p, FINAL_LEG))
                if red:
                    self.out_cost[p] = min(c for c, _ in red)
                    self.out_cons[p] = min(e for _, e in red)
        self.gain = [o.gain - self.in_cost[n] - self.out_cost.get(o.exit, 0) for n, o in enumerate(opts)]
        self.cons = [o.cons + self.in_cons[n] + self.out_cons.get(o.exit, 0) for n, o in enumerate(opts)]

    def can(self, p: int, n: int) -> bool:
        """Whether option ``n`` can follow point ``p`` (not its own area, a leg that is allowed)."""
        return p in self.ok[n]

    def leg(self, p: int, n: int) -> tuple[int, int]:
        """The reduced (cost, energy) of the leg from ``p`` into option ``n`` (or final)."""
        prob = self.prob
        if n == FINAL_LEG:
            q, c0, e0 = FINAL, self.fin_cost, self.fin_cons
        else:
            q, c0, e0 = prob.options[n].entry, self.in_cost[n], self.in_cons[n]
        return (
            prob.leg_cost[p][q] - c0 - self.out_cost.get(p, 0),
            prob.leg_cons[p][q] - e0 - self.out_cons.get(p, 0),
        )


class MissionMaxSAT:
    """The weighted CNF of one decision problem; build once, then :meth:`solve`.

    ``card`` names the :class:`pysat.card.EncType` of the at-most-one
    constraints, ``pb`` the :class:`pysat.pb.EncType` of the energy budget;
    ``pairs``, ``degree`` and ``out_shift`` switch the implied constraints and
    the reformulation described in the module docstring (all exact).
    """

    def __init__(self, prob: DecisionProblem, *, card: str = "seqcounter", pb: str = "binmerge",
                 pairs: bool = True, degree: bool = True, out_shift: bool = True,
                 deadline: Deadline = NEVER) -> None:
        t0 = time.process_time()
        card_type = _encoding(CardType, card, "card")
        pb_type = _pb_type(pb)
        self.prob = prob
        m = prob.mission
        H, opts = prob.horizon, prob.options
        pool = self.pool = IDPool()
        w = self.wcnf = WCNF()
        x = self.x = [[pool.id(("x", j, n)) for n in range(len(opts))] for j in range(H)]
        used = [pool.id(("used", j)) for j in range(H)]
        self.rep, self.rend = pool.id("report"), pool.id("rendezvous")
        energy: list[tuple[int, int]] = []
        self.positive = 0  # Λ = positive - cost

        def gain(lit: int, v: int) -> None:  # Λ += v * lit
            if v > 0:
                w.append([lit], weight=v)
                self.positive += v
            elif v < 0:
                w.append([-lit], weight=-v)

        def amo(lits: list[int]) -> None:
            if len(lits) > 1:
                enc = CardEnc.atmost(lits=lits, bound=1, top_id=pool.top, encoding=card_type)
                for c in enc.clauses:
                    w.append(c)
                pool.top = max(pool.top, enc.nv)

        dominated = dominated_pairs(prob, deadline) if pairs else {}
        singles = {(p, n1) for p, bad in dominated.items() for n1, n2 in bad if n2 == -1}
        pot = _Potentials(prob, out_shift and m.rendezvous == "required", singles)
        self.positive -= pot.out_cost.get(START, 0)  # the start is always left once
        budget = m.energy - pot.out_cons.get(START, 0)
        into: dict[int, list[int]] = {}  # option -> its leg literals
        out: dict[int, list[int]] = {}  # point -> the leg literals leaving it
        self.before: list[dict[int, int | None]] = []
        prev: dict[int, int | None] = {START: None}  # point -> literal (None: certainly there)
        for j in range(H):
            self.before.append(prev)
            w.append([-used[j], *x[j]])
            for v in x[j]:
                w.append([-v, used[j]])
            amo(x[j])
            if j > 0:
                w.append([-used[j], used[j - 1]])
            nxt: dict[int, int] = {}
            for n, o in enumerate(opts):
                deadline.check()
                for p, at in prev.items():
                    pre = [] if at is None else [-at]
                    if not pot.can(p, n):
                        w.append([*pre, -x[j][n]])
                        continue
                    fresh = ("z", p, n) not in pool.obj2id
                    z = pool.id(("z", p, n))  # one literal per leg, whatever the step
                    w.append([*pre, -x[j][n], z])
                    if fresh:
                        cost, cons = pot.leg(p, n)
                        gain(z, -cost)
                        energy.append((z, cons))
                        into.setdefault(n, []).append(z)
                        out.setdefault(p, []).append(z)
                q = nxt.setdefault(o.exit, pool.id(("at", j, o.exit)))
                w.append([-x[j][n], q])
            for p, at in prev.items():
                q = nxt.setdefault(p, pool.id(("at", j, p)))
                w.append([*([] if at is None else [-at]), used[j], q])
            prev = nxt
        # per option: chosen at some step; per area: surveyed (its best option's gain and least
        # energy; each option pays only its difference: a surveyed area has exactly one option)
        by_area: dict[int, list[int]] = {}
        for n, o in enumerate(opts):
            by_area.setdefault(o.area, []).append(n)
        for i, ns in by_area.items():
            deadline.check()
            best = max(pot.gain[n] for n in ns)
            least = min(pot.cons[n] for n in ns)
            cs = []
            for n in ns:
                c = pool.id(("c", n))
                cs.append(c)
                lits = [x[j][n] for j in range(H)]
                w.append([-c, *lits])
                for v in lits:
                    w.append([-v, c])
                gain(c, pot.gain[n] - best)
                energy.append((c, pot.cons[n] - least))
            s = pool.id(("s", i))
            w.append([-s, *cs])
            for c in cs:
                w.append([-c, s])
            amo(cs)
            gain(s, best)
            energy.append((s, least))
        for i in range(len(m.areas)):
            lits = [x[j][n] for j in range(H) for n in by_area.get(i, ())]
            if i in m.critical:
                w.append(lits)  # empty clause when it cannot be surveyed: infeasible
            amo(lits)
        if m.report == "none":
            w.append([-self.rep])
        else:
            if m.report == "required":
                w.append([self.rep])
            for p, at in prev.items():
                if prob.near[p]:
                    w.append([-self.rep] + ([] if at is None else [-at]))
        for p, at in prev.items():
            pre = [] if at is None else [-at]
            if not prob.leg_ok(p, FINAL):
                w.append([*pre, -self.rend])
                continue
            yr = pool.id(("yr", p))
            out.setdefault(p, []).append(yr)
            w.append([*pre, -self.rend, yr])
            cost, cons = pot.leg(p, FINAL_LEG)
            gain(yr, -cost)
            energy.append((yr, cons))
        gain(self.rend, m.reward_rendezvous - pot.fin_cost)
        energy.append((self.rend, pot.fin_cons))
        if m.rendezvous == "required":
            w.append([self.rend])
        self._pair_dominance([(p, n1, n2) for p, bad in dominated.items() for n1, n2 in bad if n2 != -1])
        if degree:  # implied: a chosen option has one leg in; a point is left at most once
            for n, zs in into.items():
                w.append([-pool.id(("c", n)), *zs])
                amo(zs)
            for zs in out.values():
                amo(zs)
        energy = [(lit, c) for lit, c in energy if c > 0]
        deadline.check()  # the PB encoding below is one native call: the last point to stop
        if budget < 0:
            w.append([])  # even the cheapest way out of the start exceeds the budget
        elif _most_energy(prob) > m.energy:  # else no plan can exceed the budget: no PB constraint
            _pb_atmost([lit for lit, _ in energy], [c for _, c in energy], budget, pool, pb_type, w)
        self.encode_seconds = time.process_time() - t0

    def _pair_dominance(self, pairs: list[tuple[int, int, int]]) -> None:
        """Forbid the dominated consecutive pairs of :func:`.dominance.dominated_pairs`.

        A pair ``(p, o1, o2)`` is the binary clause ``-z[p][o1] | -z[q][o2]``
        with ``q`` the exit of ``o1``, once for all steps (the dominated
        single decisions are legs that are never made, see
        :class:`_Potentials`). In a plan both legs are made exactly when ``o2``
        directly follows ``o1`` entered from ``p``: ``q`` is a corner of
        ``o1``'s area, which is surveyed once. Sound: some optimal plan has
        none of them (proven there), and a spurious leg literal only forbids
        more.
        """
        ids = self.pool.obj2id
        opts = self.prob.options
        for p, n1, n2 in pairs:
            a, b = ids.get(("z", p, n1)), ids.get(("z", opts[n1].exit, n2))
            if a is not None and b is not None:
                self.wcnf.append([-a, -b])

    def _decode(self, model: list[int]):
        prob = self.prob
        true = {v for v in model if v > 0}
        chosen = []
        for j in range(prob.horizon):
            hit = [n for n, v in enumerate(self.x[j]) if v in true]
            if not hit:
                break
            chosen.append(prob.options[hit[0]])
        return plan_of(prob, chosen, self.rep in true, self.rend in true)

    def solve(self, timeout: float | None = None, *, solver: str = "g4", stratified: bool = True,
              blo: str = "full", adapt: bool = True, exhaust: bool = True, minz: bool = False,
              trim: int = 0, started: float | None = None) -> PlanResult:
        """Minimise RC2's cost; stop ``timeout`` wall-clock seconds after ``started`` with a bound on Λ.

        ``started`` is a :func:`time.monotonic` instant (default: now), so a
        caller can count the encoding against the limit; ``stratified``
        chooses :class:`~pysat.examples.rc2.RC2Stratified` and ``blo`` its
        stratification strategy (``basic``, ``div``, ``cluster``, ``full``),
        the other flags are RC2's own; ``solver`` names the SAT oracle.
        """
        if _family(solver) not in INTERRUPTIBLE and timeout is not None:
            raise OptionError(
                f"the SAT oracle {solver!r} cannot be interrupted: choose one of {', '.join(INTERRUPTIBLE)}"
            )
        t0 = time.process_time()
        prob = self.prob
        best = None
        lower = None  # RC2's cost lower bound when the deadline stopped it
        incumbent: list = []  # the best plan of a finished stratification level, and its Λ

        def on_model(model: list[int]) -> None:
            plan = self._decode(model)
            ev = evaluate_plan(prob.mission, prob.level, plan)
            if ev.ok and (not incumbent or ev.lambda_ > incumbent[1]):
                incumbent[:] = [plan, ev.lambda_]

        if stratified and blo not in ("basic", "div", "cluster", "full"):
            raise OptionError(f"unknown stratification strategy {blo!r}; choose basic, div, cluster or full")
        options = {"blo": blo} if stratified else {}
        cls = _RC2Stratified if stratified else _RC2
        # an empty hard clause means no plan at all: RC2 fails on one when there is no soft clause
        if all(self.wcnf.hard):
            with cls(self.wcnf, solver=solver, adapt=adapt, exhaust=exhaust, minz=minz, trim=trim, **options) as rc2:
                rc2.timed = timeout is not None
                rc2.on_model = on_model if timeout is not None else None
                done = threading.Event()
                left = None if timeout is None else timeout - (time.monotonic() - (started or time.monotonic()))
                dog = None if left is None else _watchdog(rc2, max(left, 0.0), done)
                try:
                    model = rc2.compute(expect_interrupt=timeout is not None)
                except _Timeout:
                    model, lower = None, rc2.cost
                finally:
                    done.set()
                    if dog is not None:
                        dog.join()
                if model is not None:
                    best = (self._decode(model), self.positive - rc2.cost)
        solve_s = time.process_time() - t0
        extra: dict[str, object] = {"soft_clauses": len(self.wcnf.soft)}
        if lower is not None:
            extra["lambda_upper_bound"] = self.positive - lower
        stats = Stats(
            engine="maxsat",
            seconds=self.encode_seconds + solve_s,
            horizon=prob.horizon,
            bound=prob.horizon,
            bound_reason=prob.bound_reason,
            variables=self.pool.top,
            clauses=len(self.wcnf.hard) + len(self.wcnf.soft),
            encode_seconds=self.encode_seconds,
            solve_seconds=solve_s,
            peak_memory_bytes=peak_rss_bytes(),
            search=f"pysat {f'rc2 stratified ({blo})' if stratified else 'rc2'}, oracle {solver}",
            extra=extra,
        )
        if lower is not None:
            bound = self.positive - lower
            if not incumbent:
                return PlanResult(
                    Status.UNKNOWN,
                    "maxsat",
                    prob.level,
                    stats=stats,
                    reason=f"time limit of {timeout:g} s before RC2 found a plan; "
                    f"its cost lower bound proves lambda <= {bound} (a bound, not a plan)",
                )
            proven = incumbent[1] >= bound  # the bound meets the plan: optimal after all
            r = result_of(prob, tuple(incumbent), proven, stats, "maxsat")
            if proven:
                return r
            return replace(
                r,
                reason=f"time limit of {timeout:g} s: the best plan of a finished stratification level, "
                f"optimality not proven; RC2's cost lower bound proves lambda <= {bound}",
            )
        # RC2 is exact: a model is an optimum, no model is a proof of infeasibility
        return result_of(prob, best, True, stats, "maxsat")


def plan_maxsat(mission: Mission, level: int, *, timeout: float | None = None) -> PlanResult:
    """Plan ``mission`` with RC2, stopping after ``timeout`` seconds with status ``unknown``.

    The limit covers the whole run: the encoding checks a
    :class:`~gravitas_smt.deadline.Deadline` in its loops, except inside the
    energy budget's pseudo-Boolean encoding (one native call of PySAT).

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
    >>> r = plan_maxsat(m, 1)
    >>> r.status.value, r.lambda_
    ('optimal', 381)
    """
    started = time.monotonic()
    deadline = Deadline(timeout, started)
    prob = decision_problem(mission, level)
    try:
        deadline.check()
        encoding = MissionMaxSAT(prob, deadline=deadline)
        deadline.check()
    except TimeUp:
        seconds = time.monotonic() - started
        stats = Stats(engine="maxsat", seconds=seconds, encode_seconds=seconds,
                      peak_memory_bytes=peak_rss_bytes(), search="pysat rc2 (stopped while encoding)")
        return PlanResult(Status.UNKNOWN, "maxsat", level, stats=stats,
                          reason=f"time limit of {timeout:g} s reached while encoding, before any plan")
    return encoding.solve(timeout, started=started)
