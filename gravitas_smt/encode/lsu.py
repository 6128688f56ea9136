"""Linear SAT-UNSAT search on the MaxSAT encoding: beat the best plan until the SAT solver says no.

The same weighted CNF as :mod:`.maxsat` (hard clauses, unit soft clauses
whose falsified weight is ``cost``, ``Λ = positive - cost``), solved as a
sequence of plain SAT problems rather than by RC2's cores: with ``best`` the
Λ of the best plan known (the heuristic's, scored exactly, or the last
model's), ask for a plan with ``Λ >= best + 1``, i.e. the pseudo-Boolean
constraint ``Σ w·[soft falsified] <= positive - best - 1`` (encoded exactly by
:mod:`pysat.pb`), and repeat on one incremental solver (a tighter bound
implies the earlier ones, so they stay). UNSAT proves ``best`` optimal: the
encoding keeps at least one optimal plan (its pruning rules are proven to),
so no plan of the encoding beating ``best`` means no plan at all does.

Why: Z3's arithmetic sees the bounds on Λ only through the decisions made so
far; the SAT solver propagates the adder network of the bound clause by
clause, which refutes the orders of the areas much faster. Measured (CPU
seconds, the proof that nothing beats the optimum, from the optimum):
Level 1 with 11 areas 0.2 s against Z3's 3.7 s; Level 1 with 12 areas 0.5 s
(seed 13) and 1.9 s (seed 112) against 6.3 s and 18.7 s; Level 2 with 8
areas 3.8 s against 14.5 s. Glucose 4 (``g4``) against CaDiCaL 1.5.3: 1.9 s
against 2.4 s, and 3.8 s against 14.7 s on those.

Time limits: each SAT call is ``solve_limited`` and a timer interrupts it at
the deadline; the answer is then ``feasible`` with the best plan (or
``unknown`` without one), never ``optimal``.
"""

from __future__ import annotations

import threading
import time

from pysat.pb import EncType as PBType
from pysat.pb import PBEnc
from pysat.solvers import Solver

from ..errors import InternalError
from ..result import Stats
from .maxsat import MissionMaxSAT
from .mission_smt import _peak_rss, _result, decision_problem, plan_of

#: the SAT solver (measured above)
ORACLE = "g4"


def decode(mm: MissionMaxSAT, model: list[int]):
    """The plan of a model of ``mm``'s hard clauses, and its Λ by the soft clauses."""
    prob = mm.prob
    true = {v for v in model if v > 0}
    chosen = []
    for j in range(prob.horizon):
        hit = [n for n, v in enumerate(mm.x[j]) if v in true]
        if not hit:
            break
        chosen.append(prob.options[hit[0]])
    plan = plan_of(prob, chosen, mm.rep in true, mm.rend in true)
    falsified = sum(w for cl, w in zip(mm.wcnf.soft, mm.wcnf.wght, strict=True) if cl[0] not in model)
    return plan, mm.positive - falsified


def solve_lsu(mm: MissionMaxSAT, timeout: float | None = None, incumbent=None):
    """Maximise Λ over ``mm`` by linear SAT-UNSAT search from ``incumbent`` (see the module docstring)."""
    t0 = time.process_time()
    deadline = None if timeout is None else time.monotonic() + timeout
    falsified = []
    weights = []
    for cl, w in zip(mm.wcnf.soft, mm.wcnf.wght, strict=True):
        if len(cl) != 1:
            raise InternalError(f"the mission's soft clauses are units, not {cl}")
        falsified.append(-cl[0])
        weights.append(w)
    best = incumbent
    proven = False
    calls = 0
    stopped = threading.Event()
    with Solver(name=ORACLE, bootstrap_with=mm.wcnf.hard) as sat:
        while True:
            if best is not None:
                if mm.positive - best[1] - 1 < 0:  # Λ <= positive for every plan: nothing can beat it
                    proven = True
                    break
                bound = PBEnc.atmost(
                    lits=falsified,
                    weights=weights,
                    bound=mm.positive - best[1] - 1,
                    top_id=mm.pool.top,
                    encoding=PBType.adder,
                )
                for cl in bound.clauses:
                    sat.add_clause(cl)
                mm.pool.top = max(mm.pool.top, bound.nv)
            timer = None
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                timer = threading.Timer(left, lambda: (stopped.set(), sat.interrupt()))
                timer.start()
            try:
                calls += 1
                r = sat.solve_limited(expect_interrupt=True)
            finally:
                if timer is not None:
                    timer.cancel()
            if r is None or stopped.is_set():
                break
            if r is False:
                proven = True
                break
            plan, lam = decode(mm, sat.get_model())
            if best is not None and lam <= best[1]:
                raise InternalError(f"lsu: a model with Λ {lam} under the bound Λ > {best[1]}")
            best = (plan, lam)
    solve_s = time.process_time() - t0
    stats = Stats(
        engine="maxsat",
        seconds=mm.encode_seconds + solve_s,
        horizon=mm.prob.horizon,
        bound=mm.prob.horizon,
        bound_reason=mm.prob.bound_reason,
        variables=mm.pool.top,
        clauses=len(mm.wcnf.hard) + len(mm.wcnf.soft),
        encode_seconds=mm.encode_seconds,
        solve_seconds=solve_s,
        peak_memory_bytes=_peak_rss(),
        search=f"pysat {ORACLE} linear sat-unsat search",
        extra={"sat_calls": calls},
    )
    return _result(mm.prob, best, proven, stats, "maxsat")


def plan_lsu(mission, level: int, *, timeout: float | None = None, warm_start: bool = True, **_: object):
    """Plan ``mission`` by linear SAT-UNSAT search, from the heuristic's plan when ``warm_start``.

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
    >>> r = plan_lsu(m, 1)
    >>> r.status.value, r.lambda_, [str(s) for s in r.plan]
    ('optimal', 381, ['A'])
    """
    start = time.monotonic()
    found = None
    if warm_start:
        from ..heuristic.nominal import incumbent

        found = incumbent(mission, level)
    if timeout is not None:
        timeout = max(0.001, timeout - (time.monotonic() - start))
    return solve_lsu(MissionMaxSAT(decision_problem(mission, level)), timeout, found)
