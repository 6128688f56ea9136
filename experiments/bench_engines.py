"""Benchmark the planning engines side by side on seeded Level 1 and Level 2 missions.

Each cell (level, number of areas, engine) is planned ``--runs`` times, each
run in a fresh Python process (:func:`gravitas_smt.bench.measure.measure_plan`),
and the script prints the median CPU seconds of the planning call, the peak
resident set, the status and Λ, and the ratio to the explicit engine where
the explicit engine finished within the per-cell limit. Once an engine runs
out of time at some size it is not run on larger sizes of that level.

    python experiments/bench_engines.py --quick          # small sizes, one run
    python experiments/bench_engines.py --limit 60       # 2..12 areas, 5 runs

Targets (issue 4): Level 2 with 5 areas optimal < 1 s, Level 2 with 8 areas
< 30 s, Level 1 with 12 areas < 10 s, peak memory < 300 MB.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from pathlib import Path

from gravitas_smt.bench.measure import measure_plan
from gravitas_smt.mission.generate import generate_mission


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sizes 2..5, one run")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--limit", type=float, default=60.0, help="per-run time limit (seconds)")
    ap.add_argument("--engines", default="explicit,smt,maxsat")
    ap.add_argument("--levels", default="1,2")
    ap.add_argument(
        "--sizes", default=None, help="comma-separated numbers of areas (default 2..12)"
    )
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = ap.parse_args(argv)
    runs = 1 if args.quick else args.runs
    sizes = (
        [int(s) for s in args.sizes.split(",")]
        if args.sizes
        else (list(range(2, 6)) if args.quick else list(range(2, 13)))
    )
    engines = args.engines.split(",")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for level in (int(x) for x in args.levels.split(",")):
            given_up: set[str] = set()
            print(f"\nLevel {level}  (median of {runs}, limit {args.limit:g} s per run)")
            print(
                f"{'areas':>5} {'engine':>8} {'status':>10} {'lambda':>9} {'cpu s':>9} {'rss MB':>7} {'x explicit':>10}"
            )
            for n in sizes:
                mission = generate_mission(n, args.seed + n)
                path = Path(tmp) / f"m{n}.json"
                path.write_text(json.dumps(mission.to_dict()))
                base = None
                for engine in engines:
                    if engine in given_up:
                        print(f"{n:>5} {engine:>8} {'skipped':>10}")
                        continue
                    ms = [measure_plan(str(path), level, engine, args.limit) for _ in range(runs)]
                    cpu = statistics.median(m.cpu_seconds for m in ms)
                    rss = max(m.peak_rss_mb for m in ms)
                    status = ms[-1].status if not any(m.timed_out for m in ms) else "killed"
                    value = ms[-1].value
                    finished = status in ("optimal", "infeasible")
                    if not finished:
                        given_up.add(engine)
                    if engine == "explicit" and finished:
                        base = cpu
                    ratio = (
                        f"{cpu / base:10.3f}"
                        if base and engine != "explicit" and finished
                        else f"{'':>10}"
                    )
                    print(
                        f"{n:>5} {engine:>8} {status:>10} {str(value):>9} {cpu:9.3f} {rss:7.1f} {ratio}",
                        flush=True,
                    )
                    rows.append(
                        {
                            "level": level,
                            "areas": n,
                            "engine": engine,
                            "status": status,
                            "lambda": value,
                            "cpu_seconds": cpu,
                            "peak_rss_mb": rss,
                            "runs": runs,
                        }
                    )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
