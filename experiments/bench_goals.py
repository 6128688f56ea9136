"""CPU time of ``gravitas goals`` per target, this tree against another, side by side.

``python experiments/bench_goals.py --base /tmp/base --runs 3`` runs every cell in a fresh
process with ``PYTHONPATH`` set to each tree, alternating (new, base, new, base, ...), and prints
the median and worst child CPU seconds per cell and tree, their ratio, and whether both trees
printed the same minimal conflict. Cells: the pipeline family at 4 and 6 segments over seeds
(``--seeds``), with five inspection goals and the transmission (``--method core``), and the
goal examples ``examples/goals/*.csp``. ``--quick``: 4 segments, two seeds, one run.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def cells(sizes: list[int], seeds: list[int]) -> list[tuple[str, list[str]]]:
    out = []
    for n in sizes:
        ks = [1, 2, n - 1, n] if n > 4 else [1, 2, 3, 4]
        goals = ",".join(f"inspected[{k}] == 1" for k in ks) + ",sent == 1"
        for s in seeds:
            out.append((f"pipeline{n} s{s} core", [f"examples/gtn/pipeline.py:pipeline({n}, {s})",
                                                    "--goals", goals, "--method", "core"]))
    report = "examples/goals/report.csp"
    out.append(("report core", [report, "--goals", "goalCompleteSurvey,hvContact == 0", "--method", "core"]))
    out.append(("report avoiding both", [report, "--goals", "goalCompleteSurvey,hvContact == 0",
                                         "--process", "auvReportAvoiding"]))
    out.append(("paper_report h6", ["examples/goals/paper_report.csp", "--goals", "successfulSurvey",
                                    "--method", "minimise", "--horizon", "6"]))
    return out


def run(tree: Path, argv: list[str], timeout: float) -> tuple[float, str]:
    """Child CPU seconds and the conflicts the run printed (``timeout`` on a limit)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        p = subprocess.run([sys.executable, "-m", "gravitas_smt.cli", "goals", *argv, "--format", "json"],
                           cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
        try:
            answer = json.dumps(json.loads(p.stdout)["conflicts"], sort_keys=True)
        except (ValueError, KeyError):
            answer = f"exit {p.returncode}: {p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ''}"
    except subprocess.TimeoutExpired:
        answer = "timeout"
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, answer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, required=True, help="the other tree (e.g. git archive of the start commit)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="4,6")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    sizes = [4] if args.quick else [int(x) for x in args.sizes.split(",")]
    seeds = [0, 1] if args.quick else [int(x) for x in args.seeds.split(",")]
    runs = 1 if args.quick else args.runs
    trees = {"new": REPO, "base": args.base.resolve()}
    t0 = time.time()
    print(f"{'cell':28} {'new med':>8} {'worst':>7} {'base med':>9} {'worst':>7} {'ratio':>6}  same answer")
    for name, cell in cells(sizes, seeds):
        times: dict[str, list[float]] = {"new": [], "base": []}
        answers: dict[str, set[str]] = {"new": set(), "base": set()}
        for _ in range(runs):
            for tree in ("new", "base"):  # alternating, so that the load falls on both alike
                cpu, answer = run(trees[tree], cell, args.timeout)
                times[tree].append(cpu)
                answers[tree].add(answer)
        med = {t: statistics.median(v) for t, v in times.items()}
        same = answers["new"] == answers["base"] and len(answers["new"]) == 1
        print(f"{name:28} {med['new']:8.2f} {max(times['new']):7.2f} {med['base']:9.2f} {max(times['base']):7.2f}"
              f" {med['new'] / med['base']:6.2f}  {'yes' if same else answers}", flush=True)
    print(f"({runs} runs per cell and tree, child CPU seconds; {time.time() - t0:.0f} s wall)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
