"""Do the planning engines keep ``--timeout`` for the whole run, model build, encoding and replay included?

Run: ``python experiments/bench_limits.py [--missions 14 case-study] [--timeouts 0.05 0.5 2]
[--seeds 1 2 3] [--engines smt maxsat explicit heuristic labels gtn-smt] [--thread main|worker|both]
[--base DIR]``. For each mission (a number A: the Level 2 mission of ``gravitas mission generate
--areas A --seed S`` for every seed; ``pipelineN``: the GTN ``pipeline(N, S)`` of ``examples/gtn/pipeline.py``,
planned by :func:`gravitas_smt.gtn_plan.plan_gtn`, with the status and Λ printed per run under ``--verbose``;
a name: ``examples/missions/NAME.json``, run once per seed), limit,
engine and thread, it runs :func:`gravitas_smt.planning.plan` with the limit in a fresh Python process
(so no cache of an earlier run helps), timing the call from inside that process (start-up and imports
aside, as the contract says), in the main thread or in a worker thread (a ``threading.Thread``: no
signal reaches it). With ``--base DIR`` (another tree, e.g. ``git archive REV | tar -x -C DIR``) the
same runs go through DIR's code too, alternating per run. It prints per cell the statuses and the
median and worst overshoot past the limit (the target: at most 1 s, and well under the limit's size).
A benchmark, not a test: figures vary with the machine's load.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, threading, time
from gravitas_smt.mission import generate_mission, load_mission
from gravitas_smt.planning import plan
what, seed, engine, timeout, thread = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4]), sys.argv[5]
gtn = what.startswith("pipeline")
if gtn:
    sys.path.insert(0, "examples/gtn")
    from pipeline import pipeline
    from gravitas_smt.gtn_plan import plan_gtn
    m = pipeline(int(what[len("pipeline"):]), seed)
else:
    m = generate_mission(int(what), seed) if what.isdigit() else load_mission(what)
out = {}
def run():
    t = time.monotonic()
    r = plan_gtn(m, engine, timeout=timeout) if gtn else plan(m, 2, engine=engine, timeout=timeout)
    out.update(status=r.status.value, wall=time.monotonic() - t, reason=r.reason or "",
               value=getattr(r, "lambda_", None))
if thread == "worker":
    th = threading.Thread(target=run)
    th.start()
    th.join()
else:
    run()
print(json.dumps(out))
"""


def one(tree: Path, mission: str, seed: int, engine: str, timeout: float, thread: str) -> dict:
    what = mission if mission.isdigit() or mission.startswith("pipeline") else \
        str(ROOT / "examples" / "missions" / f"{mission}.json")
    try:
        done = subprocess.run(
            [sys.executable, "-c", CHILD, what, str(seed), engine, str(timeout), thread],
            capture_output=True, text=True, cwd=tree, env={"PYTHONPATH": str(tree), "PATH": ""},
            timeout=timeout * 20 + 120,
        )
    except subprocess.TimeoutExpired:
        return {"status": "killed", "wall": float("nan")}
    if done.returncode != 0:
        return {"status": f"exit {done.returncode}: {done.stderr.strip().splitlines()[-1:]}", "wall": float("nan")}
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missions", nargs="+", default=["14"],
                    help="area counts (generated Level 2 missions), pipelineN (the GTN pipeline(N, seed)) or "
                         "names under examples/missions")
    ap.add_argument("--areas", type=int, help="the same as --missions A (kept for old command lines)")
    ap.add_argument("--timeouts", type=float, nargs="+", default=[2.0])
    ap.add_argument("--timeout", type=float, help="the same as --timeouts T")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--engines", nargs="+", default=["smt", "maxsat", "explicit", "heuristic"])
    ap.add_argument("--thread", choices=["main", "worker", "both"], default="main")
    ap.add_argument("--base", type=Path, help="a source tree to run beside this one")
    ap.add_argument("--verbose", action="store_true", help="one line per run")
    args = ap.parse_args(argv)
    missions = [str(args.areas)] if args.areas else args.missions
    timeouts = [args.timeout] if args.timeout else args.timeouts
    threads = ["main", "worker"] if args.thread == "both" else [args.thread]
    trees = {"new": ROOT} | ({"base": args.base.resolve()} if args.base else {})
    print("Level 2; wall of plan() in a fresh process; overshoot = wall - limit (s)")
    print(f"{'mission':>10} {'limit':>6} {'engine':>9} {'thread':>6} {'tree':>4}  "
          f"{'over median':>11} {'worst':>7}  statuses")
    worst_all: dict[str, tuple[float, str]] = {}
    for mission in missions:
        for timeout in timeouts:
            for engine in args.engines:
                for thread in threads:
                    rows: dict[str, list[dict]] = {t: [] for t in trees}
                    for seed in args.seeds:
                        for name, tree in trees.items():  # alternating: a drifting load falls on both alike
                            r = one(tree, mission, seed, engine, timeout, thread)
                            rows[name].append(r)
                            if args.verbose:
                                print(f"  {mission} {timeout:g} {engine} {thread} {name} seed {seed}: "
                                      f"{r['status']} {r['wall']:.3f} s"
                                      + (f" Λ {r['value']}" if r.get("value") is not None else "")
                                      + f" {r.get('reason', '')[:90]}")
                    for name, rs in rows.items():
                        overs = [r["wall"] - timeout for r in rs]
                        ok = [o for o in overs if o == o]
                        med = statistics.median(ok) if ok else float("nan")
                        worst = max(ok) if len(ok) == len(overs) else float("nan")
                        statuses = ", ".join(f"{s} {n}" for s, n in Counter(r["status"] for r in rs).items())
                        print(f"{mission:>10} {timeout:>6g} {engine:>9} {thread:>6} {name:>4}  "
                              f"{med:+11.3f} {worst:+7.3f}  {statuses}", flush=True)
                        cell = f"{mission} {timeout:g} {engine} {thread}"
                        if name not in worst_all or not worst <= worst_all[name][0]:
                            worst_all[name] = (worst, cell)
    for name, (worst, cell) in worst_all.items():
        print(f"{name}: worst overshoot of any cell {worst:+.3f} s ({cell}) (target: at most +1 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
