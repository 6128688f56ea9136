"""Where the survey's time goes on the task-level path: each phase of ``gtn-smt`` timed apart.

Per seeded instance (the missions of ``experiments/bench_engines.py``): building the task
problem (automaton, generic bound, the survey's horizon), the Z3 encoding, the generic fault
check (every attempt within the horizon), and the search for a best plan with and without the
survey's constraints (:mod:`gravitas_smt.survey.task_level`), and proving alone (no plan beats
the survey smt's optimum: "BEATEN" would be a disagreement), each with its own time limit
and CPU seconds, beside the survey's own ``smt`` engine. A diagnostic: the search runs even
when the fault check is undecided, and its answers are not reported as plans; the engine
(``gravitas plan --engine gtn-smt``) never skips the check.

    python experiments/survey_task_phases.py --level 2 --areas 5 --limit 30
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import z3

from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import ModelError
from gravitas_smt.mission.build import mission_gtn
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.planning import plan
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.task_level import survey_constraints, survey_horizon, survey_pruning


def _search(enc: TaskSMT, extra: list, limit: float) -> tuple[str, int | None, float]:
    t0 = time.process_time()
    saved = enc.base
    enc.base = [*saved, *extra]
    try:
        best, proven, _ = enc.solve("loop", limit, None)
    finally:
        enc.base = saved
    status = ("optimal" if best else "infeasible") if proven else ("feasible" if best else "unknown")
    return status, best[1] if best else None, time.process_time() - t0


def _proof(r: tuple) -> str:
    return {"infeasible": "proven", "feasible": "BEATEN", "optimal": "BEATEN"}.get(r[0], r[0])


def phases(level: int, n: int, seed: int, limit: float) -> dict:
    m = generate_mission(n, seed * 1000 + n)
    t0 = time.process_time()
    own = plan(m, level, engine="smt", timeout=limit)
    row = {"seed": seed, "own": own.status.value, "own_lambda": own.lambda_, "own_s": time.process_time() - t0}
    t0 = time.process_time()
    d = decision_problem(m, level)
    h = survey_horizon(d)[0]
    tp = survey_pruning(d)(task_problem(mission_gtn(m, level), h))
    row.update(horizon=tp.horizon, problem_s=time.process_time() - t0)
    t0 = time.process_time()
    enc = TaskSMT(tp)
    row["encode_s"] = time.process_time() - t0
    t0 = time.process_time()
    try:
        enc.check_faults(limit)
        row["faults"] = "none"
    except ModelError as exc:
        row["faults"] = "undecided" if not exc.trace else "FAULT"
    row["faults_s"] = time.process_time() - t0
    t0 = time.process_time()
    extra = survey_constraints(d)(enc)
    row["constraints"] = len(extra)
    row["constraints_s"] = time.process_time() - t0
    row["with"] = _search(enc, extra, limit)
    row["without"] = _search(enc, [], limit)
    # proving alone: no plan beats the survey smt's optimum ("infeasible" = proven)
    row["prove"] = _search(enc, [*extra, enc.lam > own.lambda_], limit) if own.lambda_ is not None else ("-", None, 0.0)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", type=int, default=2)
    ap.add_argument("--areas", type=int, default=5)
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--limit", type=float, default=30.0, help="per phase (seconds)")
    args = ap.parse_args(argv)
    print(f"level {args.level}, {args.areas} areas, limit {args.limit:g} s per phase, z3 {z3.get_version_string()}")
    print(f"{'seed':>4} {'own smt':>16} {'H':>3} {'problem':>8} {'encode':>7} {'fault check':>17}"
          f" {'search + survey':>26} {'search, generic':>26} {'prove optimum':>22}")
    rows = []
    for seed in (int(s) for s in args.seeds.split(",")):
        r = phases(args.level, args.areas, seed, args.limit)
        rows.append(r)
        w, wo = r["with"], r["without"]
        print(f"{r['seed']:>4} {r['own']:>8} {r['own_s']:6.2f}s {r['horizon']:>3} {r['problem_s']:7.2f}s"
              f" {r['encode_s']:6.2f}s {r['faults']:>9} {r['faults_s']:6.2f}s"
              f" {w[0]:>9} {str(w[1]):>7} {w[2]:7.2f}s {wo[0]:>9} {str(wo[1]):>7} {wo[2]:7.2f}s"
              f" {_proof(r['prove']):>13} {r['prove'][2]:7.2f}s", flush=True)
        if r["prove"][0] in ("feasible", "optimal"):
            print(f"  DISAGREEMENT on seed {seed}: a plan beats the survey smt's optimum {r['own_lambda']}")
            return 1
        for v in (w, wo):
            if v[0] == "optimal" and r["own"] == "optimal" and v[1] != r["own_lambda"]:
                print(f"  DISAGREEMENT on seed {seed}: {v[1]} vs the survey smt's {r['own_lambda']}")
                return 1
    for key, label in (("faults_s", "fault check"), ("with", "search + survey"), ("without", "search, generic"),
                       ("prove", "prove optimum")):
        xs = [r[key][2] if isinstance(r[key], tuple) else r[key] for r in rows]
        print(f"{label}: median {statistics.median(xs):.2f} s, worst {max(xs):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
