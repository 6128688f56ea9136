"""CPU time of ``gravitas goals`` per target, this tree against another, side by side.

``python experiments/bench_goals.py --base /tmp/base --runs 3`` runs every cell in a fresh
process with ``PYTHONPATH`` set to each tree, alternating (new, base, new, base, ...), and prints
the median and worst child CPU seconds per cell and tree, their ratio, and whether both trees
printed the same minimal conflict. Cells: the pipeline family at 4 and 6 segments over seeds
(``--seeds``), with five inspection goals and the transmission (``--method core``), and the
goal examples ``examples/goals/*.csp``. ``--quick``: 4 segments, two seeds, one run.

``--set explicit`` measures the explicit checker instead (``--method minimise``, whose oracle and
goal selection are the explicit search): the pipeline family at ``--sizes`` over the seeds, the
bundled goal examples, GTNs and missions (both levels). Its answers compared are the conflicts,
the witness, the selection (goals, Λ, plan) and the qualifier.

``--limits 1,3,10`` measures ``goals --timeout T`` instead (no ``--base``): for each run of the slow cells
(:func:`limit_cells`, every method) at each ``T``, the wall seconds of ``main`` (the command, after Python's
start and the command line's imports, which the limit does not count: it starts with the command, as
``check``'s and ``plan``'s do) and of the whole process, its exit code and JSON ``status``.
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


def explicit_cells(sizes: list[int], seeds: list[int]) -> list[tuple[str, list[str]]]:
    """The explicit checker's cells: ``--method minimise`` (the explicit oracle and selection)."""
    out = [(name.replace(" core", " min"), [*argv[:-2], "--method", "minimise"])
           for name, argv in cells(sizes, seeds) if name.startswith("pipeline")]
    out.append(("report min", ["examples/goals/report.csp", "--goals", "goalCompleteSurvey,hvContact == 0",
                               "--method", "minimise"]))
    out.append(("report avoiding min", ["examples/goals/report.csp", "--goals", "goalCompleteSurvey,hvContact == 0",
                                        "--process", "auvReportAvoiding", "--method", "minimise"]))
    out.append(("auv_survey.csp min", ["examples/gtn/auv_survey.csp", "--goals", "goal", "--method", "minimise"]))
    for gtn in ("harbour.toml", "two_tasks.toml"):
        out.append((f"{gtn} min", [f"examples/gtn/{gtn}", "--method", "minimise"]))
    for mission in ("tiny", "two-areas-tight", "hazards", "case-study"):
        for level in (1, 2):
            out.append((f"{mission} L{level}", [f"examples/missions/{mission}.json", "--level", str(level)]))
    return out


def limit_cells() -> list[tuple[str, list[str]]]:
    """Models whose default ``goals`` run takes 20 s of wall and more on the shared machine, each method."""
    corpus = REPO.parent / "shared" / "corpus" / "pat" / "omar-thompson+3806ICT_Final_Assignment" / "pat"
    models = [("pipeline(12, 1)", ["examples/gtn/pipeline.py:pipeline(12, 1)"]),
              ("pipeline(14, 1)", ["examples/gtn/pipeline.py:pipeline(14, 1)"]),
              ("collect_survivors", [str(corpus / "collect_survivors.csp"), "--goals", "goal"])]
    return [(f"{name} {m}", [*argv, "--method", m]) for name, argv in models for m in ("both", "minimise", "core")]


#: a child that times ``main`` alone: Python's start and the command line's imports (the parser's every
#: subcommand) come before the clock starts, as they come before ``--timeout``'s
TIMED_MAIN = ("import sys, time\n"
              "from gravitas_smt.cli import main, make_parser\n"
              "make_parser()\n"
              "t = time.perf_counter()\n"
              "code = main(sys.argv[1:])\n"
              "print(f'@main {time.perf_counter() - t:.3f}', file=sys.stderr)\n"
              "raise SystemExit(code)\n")


def run_limited(argv: list[str], limit: float, timeout: float) -> tuple[float, float, int, str]:
    """Wall seconds of the process and of ``main`` in it, exit code and JSON ``status`` of
    ``goals ARGV --timeout LIMIT`` in a fresh process."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    t = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-c", TIMED_MAIN, "goals", *argv, "--format", "json",
                            "--timeout", str(limit)], cwd=REPO, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return time.perf_counter() - t, float("nan"), -1, "killed"
    wall = time.perf_counter() - t
    inside = next((float(line.split()[1]) for line in p.stderr.splitlines() if line.startswith("@main ")),
                  float("nan"))
    try:
        status = json.loads(p.stdout)["status"]
    except (ValueError, KeyError):
        status = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else "?"
    return wall, inside, p.returncode, status


def limits_table(limits: list[float], runs: int, timeout: float) -> int:
    print(f"{'cell':28} {'T':>5} {'main med':>9} {'worst':>7} {'process med':>12} {'worst':>7}  exit/status")
    for name, cell in limit_cells():
        for limit in limits:
            walls, insides, seen = [], [], set()
            for _ in range(runs):
                wall, inside, code, status = run_limited(cell, limit, timeout)
                walls.append(wall)
                insides.append(inside)
                seen.add(f"{code}/{status}")
            print(f"{name:28} {limit:5g} {statistics.median(insides):9.2f} {max(insides):7.2f} "
                  f"{statistics.median(walls):12.2f} {max(walls):7.2f}  {', '.join(sorted(seen))}", flush=True)
    return 0


ANSWER_KEYS = {"core": ("conflicts",), "explicit": ("conflicts", "witness", "selection", "qualifier")}


def run(tree: Path, argv: list[str], timeout: float, keys: tuple[str, ...] = ("conflicts",)) -> tuple[float, str]:
    """Child CPU seconds and the answer the run printed, its ``keys`` (``timeout`` on a limit)."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        p = subprocess.run([sys.executable, "-m", "gravitas_smt.cli", "goals", *argv, "--format", "json"],
                           cwd=tree, env=env, capture_output=True, text=True, timeout=timeout)
        try:
            out = json.loads(p.stdout)
            answer = json.dumps({k: out[k] for k in keys}, sort_keys=True)
        except (ValueError, KeyError):
            answer = f"exit {p.returncode}: {p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ''}"
    except subprocess.TimeoutExpired:
        answer = "timeout"
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, answer


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", type=Path, help="the other tree (e.g. git archive of the start commit)")
    ap.add_argument("--limits", help="comma-separated --timeout values: measure goals --timeout (no --base)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--sizes", default="4,6")
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--set", choices=tuple(ANSWER_KEYS), default="core",
                    help="core: the unsat-core cells (default); explicit: the explicit checker's cells")
    args = ap.parse_args(argv)
    if args.limits:
        return limits_table([float(x) for x in args.limits.split(",")], args.runs, args.timeout)
    if args.base is None:
        ap.error("--base is required (unless --limits)")
    sizes = [4] if args.quick else [int(x) for x in args.sizes.split(",")]
    seeds = [0, 1] if args.quick else [int(x) for x in args.seeds.split(",")]
    runs = 1 if args.quick else args.runs
    trees = {"new": REPO, "base": args.base.resolve()}
    t0 = time.time()
    print(f"{'cell':28} {'new med':>8} {'worst':>7} {'base med':>9} {'worst':>7} {'ratio':>6}  same answer")
    chosen = cells(sizes, seeds) if args.set == "core" else explicit_cells(sizes, seeds)
    keys = ANSWER_KEYS[args.set]
    for name, cell in chosen:
        times: dict[str, list[float]] = {"new": [], "base": []}
        answers: dict[str, set[str]] = {"new": set(), "base": set()}
        for _ in range(runs):
            for tree in ("new", "base"):  # alternating, so that the load falls on both alike
                cpu, answer = run(trees[tree], cell, args.timeout, keys)
                times[tree].append(cpu)
                answers[tree].add(answer)
        med = {t: statistics.median(v) for t, v in times.items()}
        same = answers["new"] == answers["base"] and len(answers["new"]) == 1
        print(f"{name:28} {med['new']:8.2f} {max(times['new']):7.2f} {med['base']:9.2f} {max(times['base']):7.2f}"
              f" {med['new'] / med['base']:6.2f}  {'yes' if same else _differ(answers, args.set)}", flush=True)
    print(f"({runs} runs per cell and tree, child CPU seconds; {time.time() - t0:.0f} s wall)")
    return 0


def _differ(answers: dict[str, set[str]], which: str) -> str:
    """What differs: the answers themselves for the core cells, else how many distinct ones each tree gave
    (and, on stderr, the first of each)."""
    if which == "core":
        return str(answers)
    for tree, seen in answers.items():
        print(f"  {tree}: {sorted(seen)[0]}", file=sys.stderr)
    return f"NO ({len(answers['new'])} new / {len(answers['base'])} base distinct answers)"


if __name__ == "__main__":
    raise SystemExit(main())
