"""What the large-block system and the complete horizon buy ``check --engine smt``: side by side.

For every ``reaches`` assertion of the bundled models (``examples/csp``,
``examples/gtn/auv_survey.csp``, ``examples/goals/report.csp``), a survey
mission at Level 1 and 2 through its CSP# text (``gravitas mission to-csp``)
and the pipeline-inspection family (``examples/gtn/pipeline.py``) at the
given sizes and seeds, it prints locations/edges of the transition system
and of its large-block system, the witness's steps (the model's events, and
block steps), the verdict and the CPU seconds of ``bmc_reaches`` in two
variants (``--compare A,B``) and the ratio B/A. The variants: ``off`` (no
large blocks, deepening), ``deep`` (large blocks, deepening horizon by
horizon), ``once`` (large blocks, a complete static horizon encoded at once:
the default of ``bmc_reaches``, window dominance included), ``nodom`` (``once``
without the window-dominance hook, :mod:`gravitas_smt.encode.block_dominance`), ``nobound``
(``once`` without the gains bound on every step, :class:`gravitas_smt.encode.potential.GainsBound`),
``loop`` (``once`` without the certificate of :mod:`gravitas_smt.encode.certificate`: the ``Λ > best``
loop over the unrolling, the default before it), ``arcs`` (``loop`` with the arc relaxation of
:mod:`gravitas_smt.encode.arcs`), ``mono`` (``once`` with the certificate's checks as one query each, as
before their case split: ``certificate.SPLIT_STEP`` false). Each check runs in a fresh process (no
shared Z3 state or template cache), under ``--timeout`` seconds.

    python experiments/bench_blocks.py [--timeout 60] [--pipeline 4,6,8] [--seeds 0,1,2] [--only NAME]
                                       [--compare deep,once]   (one variant: ``--compare once``)

Pipeline rows are summarised per size over the seeds: median and worst, and where the second
variant's CPU goes when it encodes the complete horizon at once (encoding, the window hooks in
it, the loop until its last better plan, the last check: the proof of optimality when proven).
``--timeout`` is wall clock (the engine's limit); on a loaded machine a run gets less CPU than that.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


#: variant -> bmc_reaches options
VARIANTS = {"off": {"blocks": False, "at_once": False}, "deep": {"blocks": True, "at_once": False},
            "once": {"blocks": True, "at_once": True},
            "nodom": {"blocks": True, "at_once": True, "dominance": False},
            "nobound": {"blocks": True, "at_once": True, "prune": False},
            "arcs": {"blocks": True, "at_once": True, "arcs": True, "certificate": False},
            "loop": {"blocks": True, "at_once": True, "certificate": False},
            "mono": {"blocks": True, "at_once": True}}
#: variant -> module options of encode/certificate set in the child
CERT_OPTIONS = {"mono": {"SPLIT_STEP": False}}


def _one(path: str, index: int, variant: str, timeout: float) -> dict:
    """Run one check in this process (the child side)."""
    import time

    from gravitas_smt.csp import load_model
    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.csp.semantics import resolve_conditions
    from gravitas_smt.encode import certificate
    from gravitas_smt.encode.blocks import derive
    from gravitas_smt.encode.bmc import bmc_reaches

    for name, value in CERT_OPTIONS.get(variant, {}).items():
        setattr(certificate, name, value)
    model = load_model(path)
    a = model.assertions[index]
    ts = build_system(model, a.process, compiled=True)
    goal = resolve_conditions(a.condition, model.conditions)
    obj = resolve_conditions(a.objective, model.conditions) if a.objective is not None else None
    bs = derive(ts, [goal, obj], blocks=True)
    t0 = time.process_time()
    r = bmc_reaches(ts, goal, obj, a.sense or ("max" if obj is not None else None), a.text,
                    timeout=timeout, **VARIANTS[variant])
    seconds = time.process_time() - t0
    steps = len(r.witness) if r.witness is not None else None
    cert = r.stats.extra.get("certificate")
    cert = cert if isinstance(cert, dict) else {}
    return {
        "locations": len(ts.locations), "edges": len(ts.edges),
        "block_locations": len(ts.locations) - len(getattr(bs, "eliminated", ())), "block_edges": len(bs.edges),
        "verdict": r.verdict.value, "value": r.value, "proven": r.reason is None and r.verdict.value != "INCONCLUSIVE",
        "steps": steps, "block_steps": _block_steps(bs, r.witness) if r.witness is not None else None,
        "horizon": r.stats.horizon, "seconds": seconds,
        # the at-once loop's profile (None when deepening): encoding, when the last better plan came, final check
        "encode": r.stats.encode_seconds, "hooks": r.stats.extra.get("hook_seconds"),
        "to_best": (r.stats.extra.get("improvements") or [(None, None)])[-1][1],
        "last_check": r.stats.extra.get("last_check_seconds"),
        # the certificate's profile when it proved the optimum: its search, its proof, the groups of R
        "cert_search": cert.get("search_seconds"), "cert_proof": cert.get("proof_seconds"),
        "cert_groups": cert.get("groups"),
    }


def _block_steps(bs, trace) -> int:
    """The fewest block steps whose events are ``trace`` (breadth first over (state, position))."""
    from gravitas_smt.ts.blocks import BlockSystem

    if not isinstance(bs, BlockSystem):
        return len(trace)
    frontier = {(bs.initial(), 0)}
    steps = 0
    while frontier:
        if any(pos == len(trace) for _, pos in frontier):
            return steps
        nxt = set()
        for state, pos in frontier:
            for i in bs.out[state[0]]:
                t = bs.edges[i].trace
                if tuple(trace[pos:pos + len(t)]) == t:
                    run = bs.expand(state, i)
                    if run:
                        nxt.add((run[-1][1], pos + len(t)))
        frontier = nxt
        steps += 1
    return -1


def _mw(rows: list[dict], key: str) -> str:
    """``median/worst`` of ``key`` over the rows that have it."""
    xs = [r[key] for r in rows if r.get(key) is not None]
    return f"{statistics.median(xs):.2f}/{max(xs):.2f}" if xs else "-"


def _fresh(path: str, index: int, variant: str, timeout: float) -> dict:
    cmd = [sys.executable, __file__, "--child", path, str(index), variant, str(timeout)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout * 3 + 60, cwd=ROOT,
                             env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    except subprocess.TimeoutExpired:
        return {"verdict": "KILLED", "seconds": float("nan")}
    if out.returncode != 0:
        return {"verdict": "ERROR " + out.stderr.strip().splitlines()[-1][:60], "seconds": float("nan")}
    return json.loads(out.stdout)


def _models(tmp: Path, sizes: list[int], seeds: list[int]):
    from gravitas_smt.csp import load_model

    files = sorted((ROOT / "examples" / "csp").glob("*.csp")) + [
        ROOT / "examples" / "gtn" / "auv_survey.csp", ROOT / "examples" / "goals" / "report.csp"]
    for level in (1, 2):
        out = tmp / f"case-study-L{level}.csp"
        subprocess.run([sys.executable, "-c", "import sys; from gravitas_smt.cli import main; sys.exit(main())",
                        "mission", "to-csp", str(ROOT / "examples/missions/case-study.json"),
                        "--level", str(level), "--out", str(out)], check=True, cwd=ROOT,
                       env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
        files.append(out)
    for path in files:
        for i, a in enumerate(load_model(path).assertions):
            if a.kind.value == "reaches":
                yield f"{path.stem}#{i}", None, str(path), i
    sys.path.insert(0, str(ROOT / "examples" / "gtn"))
    from pipeline import pipeline  # examples/gtn/pipeline.py

    from gravitas_smt.gtn import to_csp

    for n in sizes:
        for seed in seeds:
            out = tmp / f"pipeline_{n}_s{seed}.csp"
            out.write_text(to_csp(pipeline(n, seed)))
            yield f"pipeline{n}", seed, str(out), 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--pipeline", default="4,6,8", help="pipeline sizes (segments)")
    p.add_argument("--seeds", default="0,1,2", help="pipeline instance seeds")
    p.add_argument("--only", help="only the models whose name contains this")
    p.add_argument("--compare", default="deep,once", help="variants A,B (or one) of " + ", ".join(VARIANTS))
    p.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        path, index, variant, timeout = args.child
        print(json.dumps(_one(path, int(index), variant, float(timeout))))
        return 0
    names = args.compare.split(",")
    if not 1 <= len(names) <= 2 or any(n not in VARIANTS for n in names):
        p.error(f"--compare takes one or two of {', '.join(VARIANTS)}")
    va, vb = names[0], names[-1]  # one variant: run once, shown in both columns
    sizes = [int(x) for x in args.pipeline.split(",") if x]
    seeds = [int(x) for x in args.seeds.split(",") if x]
    head = (f"{'model':24} {'loc':>9} {'edges':>9} {'steps':>9} {'block steps':>11} "
            f"{va + ': verdict  s':>22} {vb + ': verdict  s':>22} {'ratio':>6}")
    print(head)
    print("-" * len(head))
    per_size: dict[str, list[tuple[float, float]]] = {}
    phases: dict[str, list[dict]] = {}
    phases_a: dict[str, list[dict]] = {}  # the same rows of the first variant
    with tempfile.TemporaryDirectory() as d:
        for name, seed, path, index in _models(Path(d), sizes, seeds):
            if args.only and args.only not in name:
                continue
            off = _fresh(path, index, va, args.timeout)
            on = _fresh(path, index, vb, args.timeout) if vb != va else off
            label = name if seed is None else f"{name} s{seed}"

            def cell(r):
                v = r["verdict"] + ("" if r.get("proven", True) else "~")
                return f"{v[:14]:>14} {r['seconds']:7.2f}"

            known = off["seconds"] and off["seconds"] == off["seconds"]  # not 0, not NaN
            ratio = on["seconds"] / off["seconds"] if known else float("nan")
            print(f"{label:24} {on.get('locations', '?'):>4}>{on.get('block_locations', '?'):<4} "
                  f"{on.get('edges', '?'):>4}>{on.get('block_edges', '?'):<4} "
                  f"{str(off.get('steps')):>4}>{str(on.get('steps')):<4} {str(on.get('block_steps')):>11} "
                  f"{cell(off):>22} {cell(on):>22} {ratio:6.2f}", flush=True)
            if seed is not None:
                per_size.setdefault(name, []).append(
                    (off["seconds"], on["seconds"], on.get("proven", False), off.get("proven", False)))
                phases.setdefault(name, []).append(on)
                phases_a.setdefault(name, []).append(off)
    if per_size:
        print("\npipeline, over seeds (CPU s; `~` = not proven within the timeout, counted at its time):")
        for name, rows in per_size.items():
            offs = [r[0] for r in rows]
            ons = [r[1] for r in rows]
            proven = sum(1 for r in rows if r[2])
            proven_a = sum(1 for r in rows if r[3])
            print(f"  {name:12} {va} median {statistics.median(offs):7.2f} worst {max(offs):7.2f}   "
                  f"{vb} median {statistics.median(ons):7.2f} worst {max(ons):7.2f}   "
                  f"proven {va}: {proven_a}/{len(rows)} {vb}: {proven}/{len(rows)}")
        print(f"\nwhere {vb}'s CPU goes (median / worst over seeds; at-once runs only): encoding (of it: hooks), "
              "the loop until the last better plan, the last check (the proof when proven)")
        for name, rows in phases.items():
            print(f"  {name:12} " + "   ".join(f"{key} {_mw(rows, key)}" for key in ("encode", "hooks", "to_best",
                                                                                     "last_check")))
        print("\nwhere the CPU goes when the certificate proved the optimum (median / worst over the seeds it "
              "proved): its search, its proof (the Z3 checks), the groups of R")
        for v, table in ((va, phases_a), (vb, phases)) if va != vb else ((vb, phases),):
            for name, rows in table.items():
                print(f"  {name:12} {v:6} " + "   ".join(f"{key} {_mw(rows, key)}"
                                                        for key in ("cert_search", "cert_proof", "cert_groups")))
    print(f"\nloc/edges: transition system > large-block system; steps: witness events {va} > {vb} "
          f"(the model's events); block steps: the {vb} witness in block steps; `~`: bounded answer only")
    return 0


if __name__ == "__main__":
    sys.exit(main())
