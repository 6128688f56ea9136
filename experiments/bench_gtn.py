"""Benchmark the GTN engines on the pipeline-inspection family, side by side, over seeds.

For every size (segments) and engine, each seeded instance is planned in a fresh Python process;
the script prints the median and worst CPU seconds of the planning call (``time.process_time``
in the child plus its own children's CPU: encoding, solving and replay; the time limit is wall
clock, on a shared machine it may stop a run whose CPU is well below it) and of the peak
resident set, the status counts, and the ratio of each engine's median to the oracle's and to smt's. Every engine's Λ is compared
with the oracle's (``tests/gtn/pipeline_oracle.py``, the exact DP written from the family's
definition) on every instance both finish; a disagreement is printed and the script exits 1.
An engine that misses the per-run limit on some instance of a size is not run on larger sizes.

    python experiments/bench_gtn.py --quick                  # 4 and 6 segments, 2 seeds
    python experiments/bench_gtn.py                          # 4..12 segments, 5 seeds, 60 s limit
    python experiments/bench_gtn.py --sizes 6,8 --engines smt,smt-nowindow,oracle   # window dominance off/on
    python experiments/bench_gtn.py --sizes 6,8 --engines smt,smt-nocert,oracle --limit 120   # certificate on/off

``smt-nocert`` is the smt engine without the certificate (``certificate=False``: the task-level
loop alone, the path before 2026-12-17, docs/decisions/2026-12-17-gtn-smt-certificate.md); the
column "by the certificate" counts the runs the certificate answered. ``smt-nowindow`` is the
smt engine with ``window=False`` (no window dominance,
:mod:`gravitas_smt.encode.window_dominance`), for the side-by-side ratio; ``smt-lia`` the smt
engine on Z3's default (simplex) solver instead of the finite-domain one (``solver="lia"``);
``smt-arcs`` and ``smt-lia-arcs`` add the arc relaxation's rows (``arcs=True``,
:mod:`gravitas_smt.encode.step_arcs`). The variants of 2026-12-17 (``smt-cubes``, ``smt-relax``,
``smt-lp``) were removed with the options they measured (docs/decisions/2026-12-17-task-arcs.md).

Targets (issue 12): smt proven optimal at 6 segments <= 5 s, 8 <= 10 s, 12 <= 60 s; maxsat no
slower; peak memory <= 500 MB.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

#: engine variants measured beside the engines: name -> (engine, plan_gtn options)
VARIANTS = {"smt-nocert": ("smt", {"certificate": False}), "smt-nowindow": ("smt", {"window": False}),
            "smt-lia": ("smt", {"solver": "lia"}), "smt-arcs": ("smt", {"arcs": True}),
            "smt-lia-arcs": ("smt", {"solver": "lia", "arcs": True})}
#: maxsat variants (TaskMaxSAT options; the reweightings measured beside them were removed:
#: docs/decisions/2026-12-17-maxsat-arcs.md)
VARIANTS.update({f"maxsat-{k}": ("maxsat", {"encoding": v}) for k, v in {
    "g4": {"method": "rc2", "rc2": {"solver": "g4"}}, "false": {"method": "rc2", "phases": "false"},
    "false-g4": {"method": "rc2", "phases": "false", "rc2": {"solver": "g4"}},
    # RC2 (the default until the linear search, docs/decisions/2026-12-17-maxsat-lsu.md) and the
    # linear search's solver and PB encoding
    "rc2": {"method": "rc2"}, "lsu-cd15": {"lsu": {"solver": "cd15"}}, "lsu-g4": {"lsu": {"solver": "g4"}},
    "lsu-totalizer": {"lsu": {"pb": "totalizer"}}, "lsu-adder": {"lsu": {"pb": "adder"}},
    # without the leaf-level window dominance (docs/decisions/2026-12-17-maxsat-vs-smt.md)
    "nodom": {"dominance": False}, "lsu-cd195": {"lsu": {"solver": "cd195"}},
}.items()})

#: the maxsat engine's first stage (docs/decisions/2026-12-17-maxsat-certificate.md): ``maxsat-lsu`` without the
#: certificate's search (the linear search from its own models, the default before), ``maxsat-satcert`` with the
#: SAT certificate (the search's invariant checked by PySAT over one task step) before the linear search
VARIANTS.update({"maxsat-lsu": ("maxsat", {"search": False}), "maxsat-satcert": ("maxsat", {"certificate": True})})
#: the maxsat engine without the SAT certificate case by case (docs/decisions/2026-12-17-maxsat-cases.md): the
#: search's plan proven by the linear search's unsat call, the default before
VARIANTS.update({"maxsat-incumbent": ("maxsat", {"cases": False})})
#: the case-by-case certificate with one SAT query per row of R (the default before
#: docs/decisions/2026-12-17-maxsat-pipeline-10.md, which checks the rows concretely from the task outcomes)
VARIANTS.update({"maxsat-rowsat": ("maxsat", {"concrete": False})})

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {repo!r})
VARIANTS = {variants!r}
engine, n, seed, limit = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
from tests.gtn.pipeline_oracle import family, optimum
t0 = time.process_time()
r = None
if engine == "oracle":
    lam, status = optimum(family.instance(n, seed))[0], "optimal"
else:
    from gravitas_smt.gtn_plan import plan_gtn
    name, opts = VARIANTS.get(engine, (engine, {{}}))
    r = plan_gtn(family.pipeline(n, seed), name, timeout=limit, **opts)
    lam, status = r.lambda_, r.status.value
ch = resource.getrusage(resource.RUSAGE_CHILDREN)  # maxsat's RC2 runs in a child process
cpu = time.process_time() - t0 + ch.ru_utime + ch.ru_stime
rss = max(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, ch.ru_maxrss) * 1024
# after the timer and the peak: the explicit engine loads neither Z3 nor PySAT, the report's column must not charge it them
from gravitas_smt.encode.certificate import SEARCH
from gravitas_smt.encode.maxsat_cert import SEARCH as SAT_SEARCH
cert = r is not None and r.stats is not None and r.stats.search in (SEARCH, SAT_SEARCH)
print(json.dumps({{"cpu": cpu, "rss": rss, "lambda": lam, "status": status, "certificate": cert}}))
"""


def run_one(engine: str, n: int, seed: int, limit: float) -> dict:
    code = CHILD.format(repo=str(REPO), variants=VARIANTS)
    try:
        p = subprocess.run([sys.executable, "-c", code, engine, str(n), str(seed), str(limit)],
                           capture_output=True, text=True, timeout=limit * 1.5 + 30, cwd=REPO)
    except subprocess.TimeoutExpired:
        return {"status": "killed", "cpu": None, "rss": None, "lambda": None}
    if p.returncode != 0:
        return {"status": "error", "cpu": None, "rss": None, "lambda": None, "err": p.stderr[-400:]}
    return json.loads(p.stdout.strip().splitlines()[-1])


def fmt(xs: list[float], unit: str) -> str:
    if not xs:
        return "-"
    if unit == "MB":
        return f"{statistics.median(xs) / 2**20:.0f}/{max(xs) / 2**20:.0f} MB"
    return f"{statistics.median(xs):.2f}/{max(xs):.2f} s"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="4 and 6 segments, 2 seeds, 30 s limit")
    ap.add_argument("--sizes", default="4,6,8,10,12")
    ap.add_argument("--seeds", default="5", help="a count (seeds 0..N-1) or a comma-separated list of seeds")
    ap.add_argument("--engines", default="smt,maxsat,explicit,oracle",
                    help=f"comma-separated; engines of plan_gtn, 'oracle', or a variant: {', '.join(VARIANTS)}")
    ap.add_argument("--limit", type=float, default=60.0, help="per-run limit (seconds)")
    args = ap.parse_args(argv)
    sizes = [4, 6] if args.quick else [int(s) for s in args.sizes.split(",")]
    seeds = list(range(2)) if args.quick else (
        [int(x) for x in args.seeds.split(",")] if "," in args.seeds else list(range(int(args.seeds))))
    limit = 30.0 if args.quick else args.limit
    engines = args.engines.split(",")
    stopped: set[str] = set()
    bad = 0
    rows = []
    for n in sizes:
        cells: dict[str, list[dict]] = {}
        for e in engines:
            if e in stopped:
                continue
            cells[e] = [run_one(e, n, s, limit) for s in seeds]
            if any(r["status"] not in ("optimal",) for r in cells[e]):
                stopped.add(e)
        oracle = cells.get("oracle")
        for e, runs in cells.items():
            for s, r in zip(seeds, runs, strict=True):
                if oracle and r["lambda"] is not None and r["status"] == "optimal" and \
                        oracle[seeds.index(s)]["lambda"] != r["lambda"]:
                    print(f"DISAGREEMENT: {e}, {n} segments, seed {s}: {r['lambda']} vs oracle "
                          f"{oracle[seeds.index(s)]['lambda']}")
                    bad += 1
        med = {e: statistics.median([r["cpu"] for r in runs]) for e, runs in cells.items()
               if all(r["cpu"] is not None and r["status"] == "optimal" for r in runs)}
        for e, runs in cells.items():
            cpu = [r["cpu"] for r in runs if r["cpu"] is not None]
            rss = [r["rss"] for r in runs if r["rss"] is not None]
            statuses = ",".join(f"{k}:{v}" for k, v in sorted(
                {st: sum(1 for r in runs if r["status"] == st) for st in {r["status"] for r in runs}}.items()))
            ratio_o = f"{med[e] / med['oracle']:.1f}x" if e in med and "oracle" in med and med["oracle"] else "-"
            ratio_s = f"{med[e] / med['smt']:.2f}x" if e in med and "smt" in med and med["smt"] else "-"
            certified = sum(1 for r in runs if r.get("certificate"))
            rows.append((n, e, fmt(cpu, "s"), fmt(rss, "MB"), statuses, certified, ratio_o, ratio_s))
    head = ("segments", "engine", "CPU median/worst", "peak RSS median/worst", "statuses", "by the certificate",
            "vs oracle", "vs smt")
    print(f"seeds {seeds}, per-run limit {limit:.0f} s, each run in a fresh process")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(str(x) for x in r) + " |")
    skipped = [e for e in engines if e in stopped]
    if skipped:
        print(f"not run past the first size where a run was not proven optimal: {', '.join(skipped)}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
