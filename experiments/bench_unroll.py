"""Benchmark the encoding choices of the generic BMC unrolling (edge choice per step, table reads).

Each workload is run under each variant ``CHOICE-TABLES`` of
:class:`gravitas_smt.encode.unroll.Unrolling` (``choice`` in
``int|onehot``, ``tables`` in ``ite|tree|array|lambda``), ``--runs`` times,
every run in a fresh Python process so that no Z3 state carries over; the
child measures the CPU seconds (``time.process_time``) of the call alone,
imports and parsing excluded. The script prints the median per variant and
workload, the ratio to the first variant, and checks that every variant gave
the same answer (verdict, value, witness length).

Workloads: the bundled examples' ``reaches`` assertions
(``gravitas check --engine smt``), a few PAT users' models from the corpus
(a robot maze whose goal reads a 2-D table, the maze generator's 50x50 and
100x100 mazes), and seeded survey missions at Level 1 and 2 with 2 to 4
areas under the goals manager's first question (are all goals jointly
achievable? ``consistent(mission, engine="smt")``: the completeness bound,
the checker's unrolling to it and one query).

    python experiments/bench_unroll.py                        # every variant, 3 runs
    python experiments/bench_unroll.py --variants int-ite,onehot-lambda --runs 5
    python experiments/bench_unroll.py --workloads mission --limit 120

A benchmark, not a timed test: the machine is shared, so read the medians
with their noise in mind.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CORPUS = REPO.parent / "shared" / "corpus" / "pat"

#: the baseline first, then one axis changed at a time, then combinations
DEFAULT_VARIANTS = [
    "int-ite-encode", "onehot-ite-encode", "int-tree-encode", "int-array-encode", "int-lambda-encode",
    "int-ite-substitute", "onehot-ite-substitute", "onehot-array-substitute", "onehot-lambda-substitute",
]


def workloads() -> dict[str, tuple]:
    """Name -> (kind, arguments); see the module docstring."""
    out: dict[str, tuple] = {}
    for path in sorted((REPO / "examples" / "csp").glob("*.csp")):
        text = path.read_text()
        if "reaches" in text:
            out[f"example:{path.stem}"] = ("csp", str(path), None)
    maze = CORPUS / "GamerNato+2022-3806ICT-Group-Assignment"
    out["corpus:Part2#0"] = ("csp", str(maze / "Code" / "Part2.csp"), 0)
    out["corpus:maze50x50_0"] = ("csp", str(maze / "mazes" / "50x50_0.csp"), 0)
    out["corpus:maze100x100_0"] = ("csp", str(maze / "mazes" / "100x100_0.csp"), 0)
    for level in (1, 2):
        for n in (2, 3, 4):
            out[f"mission:L{level}-{n}areas"] = ("mission", n, level)
    return out


def _timed_build() -> list[float]:
    """Count the CPU seconds spent building steps and properties of every unrolling (a one-cell list)."""
    from gravitas_smt.encode.unroll import Unrolling

    spent = [0.0]

    def timed(f):
        def g(*a, **k):
            t = time.process_time()
            try:
                return f(*a, **k)
            finally:
                spent[0] += time.process_time() - t

        return g

    # the outermost call only: _step calls itself on the template, prop the encoder
    depth = [0]

    def outer(f):
        inner = timed(f)

        def g(*a, **k):
            depth[0] += 1
            try:
                return inner(*a, **k) if depth[0] == 1 else f(*a, **k)
            finally:
                depth[0] -= 1

        return g

    Unrolling._step = outer(Unrolling._step)
    Unrolling.prop = outer(Unrolling.prop)
    return spent


def run_one(name: str, variant: str, seed: int = 0) -> dict:
    """Run one workload under one variant in this process; the answer, its CPU seconds and the build's share.

    ``seed`` is Z3's random seed: identical formulas built in another order
    already take the solver down another path, so runs vary the seed and
    the median is over the solver's luck as well as the machine's noise.
    """
    import z3

    from gravitas_smt.encode.unroll import encoding

    z3.set_param("smt.random_seed", seed)
    z3.set_param("sat.random_seed", seed)
    build_cpu = _timed_build()

    kind, a, b = workloads()[name]
    choice, tables, build = (variant.split("-") + ["encode"])[:3]
    if kind == "csp":
        from gravitas_smt.api import check, load_model

        model = load_model(a)
        indices = [i for i, x in enumerate(model.assertions) if x.kind.value == "reaches"] if b is None else [b]
        t0 = time.process_time()
        with encoding(choice, tables, build):
            results = [check(model, i, engine="smt", timeout=600) for i in indices]
        cpu = time.process_time() - t0
        answer = [(r.verdict.value, r.value, len(r.witness or ())) for r in results]
    else:
        from gravitas_smt.goals.manager import consistent
        from gravitas_smt.mission.generate import generate_mission

        mission = generate_mission(a, 1 + a)
        t0 = time.process_time()
        with encoding(choice, tables, build):
            r = consistent(mission, engine="smt", level=b)
        cpu = time.process_time() - t0
        answer = [r.achievable, r.qualifier]
    return {"cpu": cpu, "build": build_cpu[0], "answer": answer}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", default=",".join(DEFAULT_VARIANTS), help="comma-separated CHOICE-TABLES[-BUILD]")
    ap.add_argument("--workloads", default="", help="comma-separated substrings of workload names (default all)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--limit", type=float, default=300.0, help="wall seconds per run before it counts as timed out")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    ap.add_argument("--one", nargs=3, metavar=("WORKLOAD", "VARIANT", "SEED"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        name, variant, seed = args.one
        print(json.dumps(run_one(name, variant, int(seed))))
        return 0
    variants = args.variants.split(",")
    keys = [k for k in workloads() if not args.workloads or any(w in k for w in args.workloads.split(","))]
    rows = []
    print(
        f"median CPU seconds of {args.runs} runs (fresh process each, Z3 seeds 0..{args.runs - 1}), "
        f"(of which building steps and properties); x = ratio to {variants[0]}"
    )
    print(f"{'workload':<24}" + "".join(f"{v:>26}" for v in variants) + "  answer")
    for name in keys:
        cells, answers = [], {}
        for v in variants:
            times, builds = [], []
            for seed in range(args.runs):
                try:
                    p = subprocess.run(
                        [sys.executable, __file__, "--one", name, v, str(seed)],
                        capture_output=True, text=True, timeout=args.limit, check=False,
                    )
                except subprocess.TimeoutExpired:
                    times = None
                    break
                if p.returncode != 0:
                    print(f"{name} {v} failed:\n{p.stderr[-2000:]}", file=sys.stderr)
                    times = None
                    break
                res = json.loads(p.stdout.strip().splitlines()[-1])
                times.append(res["cpu"])
                builds.append(res["build"])
                answers[v] = res["answer"]
            med = statistics.median(times) if times else None
            cells.append((med, statistics.median(builds) if times else None))
            rows.append(
                {"workload": name, "variant": v, "cpu": times, "build": builds, "median": med, "answer": answers.get(v)}
            )
        base = cells[0][0]
        shown = []
        for med, build in cells:
            if med is None:
                shown.append(f"{'timeout/fail':>26}")
            else:
                ratio = f" x{med / base:4.2f}" if base else ""
                shown.append(f"{f'{med:.2f} ({build:.2f}){ratio}':>26}")
        distinct = {json.dumps(a) for a in answers.values()}
        agree = "same" if len(distinct) <= 1 else "DISAGREE " + " / ".join(sorted(distinct))
        print(f"{name:<24}" + "".join(shown) + f"  {agree}: {next(iter(distinct), '')}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
