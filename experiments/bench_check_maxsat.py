"""``gravitas check MODEL.csp --engine maxsat`` beside ``--engine smt`` on the pipeline family's CSP# text.

For every size and seed, the GTN of ``examples/gtn/pipeline.py`` emitted as CSP# (``to_csp``), each engine run
in a fresh process (``python -m gravitas_smt.cli check ... --format json``), interleaved, ``--runs`` times; the
CPU seconds are the child's own and its children's (the MaxSAT solver runs in one: ``RUSAGE_CHILDREN``). Prints a
row per check and a summary per size: median and worst CPU per engine, and the ratio maxsat / smt.

    python experiments/bench_check_maxsat.py [--sizes 4,6,8] [--seeds 0,1,2,3,4] [--runs 1] [--timeout 60]

An engine written ``ENGINE@DIR`` (``--engines maxsat@/tmp/base,maxsat``) runs through the source tree DIR (e.g. ``git
archive REV | tar -x -C DIR``), so that old and new code run side by side, interleaved, in one run.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(path: str, engine: str, timeout: float) -> dict:
    label = engine
    engine, _, tree = engine.partition("@")
    env = {**os.environ, "PYTHONPATH": tree or str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "gravitas_smt.cli", "check", path, "--engine", engine,
                          "--timeout", str(timeout), "--format", "json"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=env, text=True, cwd=tree or str(ROOT))
    out, err = p.communicate()
    wall = time.monotonic() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    try:
        d = json.loads(out)
    except json.JSONDecodeError:
        return {"engine": label, "verdict": f"error: {err.strip().splitlines()[-1:]}", "value": None,
                "cpu": cpu, "wall": wall, "reason": None}
    return {"engine": label, "verdict": d["verdict"], "value": d["value"], "reason": d["reason"],
            "cpu": cpu, "wall": wall, "seconds": d["stats"].get("seconds"), "horizon": d["stats"].get("horizon")}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", default="4,6,8")
    p.add_argument("--seeds", default="0,1,2,3,4")
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--engines", default="smt,maxsat")
    args = p.parse_args(argv)
    sys.path[:0] = [str(ROOT), str(ROOT / "examples" / "gtn")]
    from pipeline import pipeline

    from gravitas_smt.gtn import to_csp

    engines = args.engines.split(",")
    rows: dict[tuple[int, str], list[dict]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(x) for x in args.sizes.split(",")):
            for seed in (int(x) for x in args.seeds.split(",")):
                path = Path(tmp) / f"pipeline_{n}_s{seed}.csp"
                path.write_text(to_csp(pipeline(n, seed)))
                for _ in range(args.runs):
                    got = {e: _run(str(path), e, args.timeout) for e in engines}  # interleaved
                    for e, r in got.items():
                        rows.setdefault((n, e), []).append(r)
                    line = "  ".join(f"{e} {r['verdict']} {r['value']} cpu {r['cpu']:.2f}s wall {r['wall']:.1f}s"
                                     + (f" ({r['reason']})" if r["reason"] else "") for e, r in got.items())
                    agree = len({r["value"] for r in got.values()}) == 1
                    print(f"pipeline {n} seed {seed}: {line}{'' if agree else '  DISAGREE'}", flush=True)
    print()
    print("| segments | " + " | ".join(f"{e} median / worst CPU s" for e in engines) + " | ratio median |")
    print("|---|" + "---|" * (len(engines) + 1))
    for n in sorted({n for n, _ in rows}):
        cells, meds = [], {}
        for e in engines:
            cpu = [r["cpu"] for r in rows[n, e]]
            meds[e] = statistics.median(cpu)
            cells.append(f"{meds[e]:.2f} / {max(cpu):.2f}")
        ratio = meds[engines[-1]] / meds[engines[0]] if meds[engines[0]] else float("nan")
        print(f"| {n} | " + " | ".join(cells) + f" | {ratio:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
