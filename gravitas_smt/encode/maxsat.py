"""The PySAT backend: a mission's decisions as weighted partial MaxSAT, solved by RC2.

The same decision problem as :mod:`.mission_smt` (one step per survey
decision, the mission tables for every number, the same complete bound), as
CNF:

- ``x[j][m]``: step ``j`` takes option ``m`` (at most one per step; an unused
  step stays unused; each area at most once over all steps; critical areas at
  least once);
- ``at[j][p]``: the vehicle may be at point ``p`` after step ``j``. Only the
  forcing direction is encoded (a step's option puts the vehicle at its exit;
  an unused step keeps it where it was): every other clause uses ``at``
  negatively, so a spurious ``at`` can only forbid or cost more, never help;
- ``y[j][p][m]``: the leg from ``p`` into option ``m`` at step ``j``
  (``at[j-1][p] & x[j][m] -> y``), and a leg the clearance or energy forbids is
  a clause ``-at | -x``;
- Λ is a sum of per-decision terms, so it is the objective directly: a term
  ``+w·l`` is the soft clause ``[l]`` of weight ``w``, a term ``-w·l`` the soft
  clause ``[-l]``; RC2 minimises the falsified weight ``cost``, and
  ``Λ = (sum of the positive terms) - cost``;
- the energy budget is one pseudo-Boolean constraint ``Σ consumed·lit <= E``,
  encoded exactly by :mod:`pysat.pb` (it needs the ``pindakaas`` package:
  ``pip install 'python-sat[pb]'``); no scaling, no approximation.
"""

from __future__ import annotations

import time

from pysat.card import CardEnc, EncType
from pysat.examples.rc2 import RC2
from pysat.formula import WCNF, IDPool

from ..errors import UnsupportedError
from ..mission.spec import Mission
from ..mission.tables import FINAL, START
from ..result import Stats
from .mission_smt import DecisionProblem, _peak_rss, _result, decision_problem, plan_of


def _pb_atmost(lits: list[int], weights: list[int], bound: int, pool: IDPool) -> list[list[int]]:
    try:
        from pysat.pb import EncType, PBEnc

        return PBEnc.atmost(
            lits=lits, weights=weights, bound=bound, top_id=pool.top, encoding=EncType.adder
        ).clauses
    except (ImportError, AssertionError) as exc:  # pysat asserts when its pb back end is missing
        raise UnsupportedError(
            f"the maxsat engine's energy constraint needs python-sat[pb] ({exc})"
        ) from None


def _most_energy(prob: DecisionProblem) -> int:
    """A sound upper bound on any plan's energy: per area its dearest option and way in, plus the way home."""
    worst: dict[int, int] = {}
    for o in prob.options:
        into = max(prob.leg_cons[p][o.entry] for p in range(len(prob.near)))
        worst[o.area] = max(worst.get(o.area, 0), o.cons + into)
    home = max(prob.leg_cons[p][FINAL] for p in range(len(prob.near)))
    return sum(worst.values()) + home


class MissionMaxSAT:
    """The weighted CNF of one decision problem; build once, then :meth:`solve`."""

    def __init__(self, prob: DecisionProblem) -> None:
        t0 = time.process_time()
        self.prob = prob
        m = prob.mission
        H, opts = prob.horizon, prob.options
        pool = self.pool = IDPool()
        w = self.wcnf = WCNF()
        x = self.x = [[pool.id(("x", j, n)) for n in range(len(opts))] for j in range(H)]
        used = [pool.id(("used", j)) for j in range(H)]
        self.rep, self.rend = pool.id("report"), pool.id("rendezvous")
        energy: list[tuple[int, int]] = []
        self.positive = 0  # sum of the positive objective terms

        def gain(lit: int, v: int) -> None:  # Λ += v * lit
            if v > 0:
                w.append([lit], weight=v)
                self.positive += v
            elif v < 0:
                w.append([-lit], weight=-v)

        def card(lits: list[int], k: int) -> None:
            if len(lits) > k:
                enc = CardEnc.atmost(
                    lits=lits, bound=k, top_id=pool.top, encoding=EncType.seqcounter
                )
                for c in enc.clauses:
                    w.append(c)
                pool.top = max(pool.top, enc.nv)

        prev = {START: None}  # point -> literal (None: certainly there)
        for j in range(H):
            w.append([-used[j], *x[j]])
            for v in x[j]:
                w.append([-v, used[j]])
            card(x[j], 1)
            if j > 0:
                w.append([-used[j], used[j - 1]])
            nxt: dict[int, int] = {}
            for n, o in enumerate(opts):
                for p, at in prev.items():
                    pre = [] if at is None else [-at]
                    if not prob.leg_ok(p, o.entry):
                        w.append([*pre, -x[j][n]])
                        continue
                    y = pool.id(("y", j, p, n))
                    w.append([*pre, -x[j][n], y])
                    gain(y, -prob.leg_cost[p][o.entry])
                    energy.append((y, prob.leg_cons[p][o.entry]))
                q = nxt.setdefault(o.exit, pool.id(("at", j, o.exit)))
                w.append([-x[j][n], q])
            for p, at in prev.items():
                q = nxt.setdefault(p, pool.id(("at", j, p)))
                w.append([*([] if at is None else [-at]), used[j], q])
            prev = nxt
        # per option: chosen at some step (its reward and survey cost, its survey energy)
        for n, o in enumerate(opts):
            c = pool.id(("c", n))
            lits = [x[j][n] for j in range(H)]
            w.append([-c, *lits])
            for v in lits:
                w.append([-v, c])
            gain(c, o.gain)
            energy.append((c, o.cons))
        for i in range(len(m.areas)):
            lits = [x[j][n] for j in range(H) for n, o in enumerate(opts) if o.area == i]
            if i in m.critical:
                w.append(lits)  # empty clause when it cannot be surveyed: infeasible
            card(lits, 1)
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
            w.append([*pre, -self.rend, yr])
            gain(yr, -prob.leg_cost[p][FINAL])
            energy.append((yr, prob.leg_cons[p][FINAL]))
        gain(self.rend, m.reward_rendezvous)
        if m.rendezvous == "required":
            w.append([self.rend])
        energy = [(lit, c) for lit, c in energy if c > 0]
        if _most_energy(prob) > m.energy:  # else no plan can exceed the budget: no PB constraint
            for cl in _pb_atmost(
                [lit for lit, _ in energy], [c for _, c in energy], m.energy, pool
            ):
                w.append(cl)
                top = max(abs(v) for v in cl)
                pool.top = max(pool.top, top)
        self.encode_seconds = time.process_time() - t0

    def solve(self) -> object:
        t0 = time.process_time()
        prob = self.prob
        best = None
        with RC2(self.wcnf, solver="g4", adapt=True, exhaust=True, minz=True) as rc2:
            model = rc2.compute()
            if model is not None:
                true = {v for v in model if v > 0}
                chosen = []
                for j in range(prob.horizon):
                    hit = [n for n, v in enumerate(self.x[j]) if v in true]
                    if not hit:
                        break
                    chosen.append(prob.options[hit[0]])
                plan = plan_of(prob, chosen, self.rep in true, self.rend in true)
                best = (plan, self.positive - rc2.cost)
        solve_s = time.process_time() - t0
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
            peak_memory_bytes=_peak_rss(),
            search="pysat rc2",
            extra={"soft_clauses": len(self.wcnf.soft)},
        )
        # RC2 is exact: a model is an optimum, no model is a proof of infeasibility
        return _result(prob, best, True, stats, "maxsat")


def plan_maxsat(mission: Mission, level: int, *, timeout: float | None = None, **_: object):
    """Plan ``mission`` with RC2 (the time limit is not enforced: RC2 has no interrupt).

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
    >>> r = plan_maxsat(m, 1)
    >>> r.status.value, r.lambda_
    ('optimal', 381)
    """
    return MissionMaxSAT(decision_problem(mission, level)).solve()
