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
before their case split: ``certificate.SPLIT_STEP`` false), ``percase`` (``once`` with the bound's cases on the
unspecialised relation and every group of R by its own query, as before :mod:`gravitas_smt.encode.cert_edges`:
``cert_cases.EDGE_CASES`` and ``SIMULATION`` false), ``before`` (``once`` with the certificate's search,
its bounds and its faults' check as before ``docs/decisions/2026-12-17-certificate-search.md``:
``certificate.FAST_SEARCH``, ``POTENTIAL``, ``cert_cases.BY_LOCATION`` false, ``potential.ROUTE`` true), ``norows``
(``once`` with every bound case of an edge by its query with ``P``, as before :mod:`gravitas_smt.encode.cert_rows`:
``certificate.EDGE_ROWS`` false). Each
check runs in a fresh process (no
shared Z3 state or template cache), under ``--timeout`` seconds. ``NAME@DIR`` runs variant ``NAME`` of the code
in the tree ``DIR`` (``git archive COMMIT | tar -x -C DIR``): the code of before exactly, beside this tree's.

    python experiments/bench_blocks.py [--timeout 60] [--pipeline 4,6,8] [--seeds 0,1,2] [--only NAME]
                                       [--compare deep,once]   (one variant: ``--compare once``)
                                       [--survey 2/5,2/8,1/8,1/12 [--survey-seeds 1,2,3,4,5] [--gtn]]

``--survey L/N,...``: random survey missions of N areas at Level L (``generate_mission(N, seed * 1000 + N)``,
as ``experiments/bench_engines.py`` builds them) through ``gravitas mission to-csp``, summarised per cell
like the pipeline; with ``--gtn``, also ``gravitas plan MISSION --level L --engine gtn-smt`` on each (the
engine's CPU seconds, as ``plan`` reports them), beside ``check``, with the certificate's options of each
variant compared.

``--ranking``: as ``--construct``, but the child derives the large-block system and times
``encode.bounds.ranking_bound`` on it (CPU seconds; the bound and its argument of every run are compared
between the trees, "same" or "DIFFERENT"):

    python experiments/bench_blocks.py --ranking --compare base@/tmp/base,new --runs 3
    python experiments/bench_blocks.py --ranking --compare new,few4:FEW_EDGES=4 --runs 3  # a constant swept

``--construct``: instead of the checks, the large-block construction (``encode.blocks.derive``, the Z3 proofs
of exhaustive guards included, as the engines call it) and the encoding of one step of its unrolling
(``Unrolling(system).trans(0)``), CPU seconds, on every ``reaches`` of the bundled models and of the corpus
models that have PAT output (``../shared/corpus/pat``, those whose process compiles), each in a fresh process of
``NAME@DIR``'s tree (only the tree matters: ``--compare base@/tmp/base,new`` runs the old code beside this
one), ``--runs`` times interleaved, median and worst per model and the ratio of the medians (B/A):

    python experiments/bench_blocks.py --construct --compare base@/tmp/hblocks8/base,new --runs 3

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
            "mono": {"blocks": True, "at_once": True},
            "percase": {"blocks": True, "at_once": True},
            "before": {"blocks": True, "at_once": True},
            "norows": {"blocks": True, "at_once": True}}
#: variant -> module options of encode/certificate (``"cert_cases.NAME"``: of encode/cert_cases) set in the child
CERT_OPTIONS = {"mono": {"SPLIT_STEP": False},
                "percase": {"cert_cases.EDGE_CASES": False, "cert_cases.SIMULATION": False},
                "norows": {"EDGE_ROWS": False},
                "before": {"FAST_SEARCH": False, "POTENTIAL": False, "cert_cases.BY_LOCATION": False,
                           "potential.ROUTE": True}}


def _set_options(variant: str) -> None:
    """Set the module options of ``variant`` (CERT_OPTIONS) in this process."""
    from gravitas_smt.encode import cert_cases, certificate, potential

    modules = {"cert_cases": cert_cases, "potential": potential, "": certificate}
    for name, value in CERT_OPTIONS.get(variant, {}).items():
        module, _, attr = name.rpartition(".")
        setattr(modules[module], attr, value)


#: the child of ``--construct`` (run with ``-c`` in the tree compared, so that an old tree needs no option of it):
#: the large-block construction, then one step's encoding, each line printed as it is done
_CONSTRUCT = """
import json, sys, time
from gravitas_smt.api import load_model
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode.query import compile_query
from gravitas_smt.encode.unroll import Unrolling
m = load_model(sys.argv[1])
q = compile_query(m, m.assertions[int(sys.argv[2])])
t = time.process_time()
bs = derive(q.ts, [q.goal, q.objective], blocks=True)
out = {"locations": len(q.ts.locations), "edges": len(q.ts.edges), "blocks": len(bs.edges),
       "eliminated": len(getattr(bs, "eliminated", ())), "derive": time.process_time() - t}
print(json.dumps(out), flush=True)
t = time.process_time()
Unrolling(bs).trans(0)
print(json.dumps({"step": time.process_time() - t}), flush=True)
"""


#: the child of ``--ranking``: the large-block system as ``check --engine smt`` derives it, then
#: ``bounds.ranking_bound`` on it (CPU and wall seconds, the bound and its argument)
_RANKING = """
import json, sys, time
from gravitas_smt.api import load_model
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode import bounds
from gravitas_smt.encode.bounds import ranking_bound
from gravitas_smt.encode.query import compile_query
for kv in filter(None, sys.argv[3].split(":")):  # the variant's settings of encode.bounds, NAME=INT
    setattr(bounds, kv.partition("=")[0], int(kv.partition("=")[2]))
m = load_model(sys.argv[1])
q = compile_query(m, m.assertions[int(sys.argv[2])])
bs = derive(q.ts, [q.goal, q.objective], blocks=True)
print(json.dumps({"locations": len(q.ts.locations), "edges": len(q.ts.edges), "blocks": len(bs.edges)}), flush=True)
t, w = time.process_time(), time.monotonic()
b = ranking_bound(bs)
print(json.dumps({"rank": time.process_time() - t, "rank_wall": time.monotonic() - w,
                  "bound": None if b is None else list(b)}), flush=True)
"""


def _constructed(path: str, index: int, tree: Path, timeout: float, child: str = _CONSTRUCT,
                 settings: str = "") -> dict:
    """The ``--construct`` (or ``--ranking``: ``child``, with ``settings`` of ``encode.bounds``) figures of one
    assertion in a fresh process of ``tree`` (a figure None: cut off)."""
    cmd = [sys.executable, "-c", child, path, str(index), settings]
    env = {"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"}
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=tree, env=env).stdout
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
    r: dict = {"derive": None, "step": None, "rank": None}
    for line in out.splitlines():
        r.update(json.loads(line))
    return r


def _corpus_models():
    """``(name, path, index)`` of every ``reaches`` of the corpus models that have PAT output and compile."""
    from gravitas_smt.csp import load_model
    from gravitas_smt.encode.query import compile_query
    from gravitas_smt.errors import GravitasError

    corpus = ROOT.parent / "shared" / "corpus" / "pat"
    outputs = ("pat_output.txt", "out.txt", "Results.txt", "traces.txt")
    for folder in sorted({p.parent for name in outputs for p in corpus.rglob(name)}):
        for path in sorted(folder.rglob("*.csp")):
            try:
                model = load_model(path)
            except GravitasError:
                continue
            for i, a in enumerate(model.assertions):
                if a.kind.value != "reaches":
                    continue
                try:
                    compile_query(model, a)
                except GravitasError:
                    continue
                yield f"{path.relative_to(corpus).parts[0].split('+')[0]}/{path.stem}#{i}", str(path), i


def _construct(names: list[str], runs: int, timeout: float, only: str | None, ranking: bool = False) -> None:
    """``--construct`` (module docstring); ``ranking``: ``--ranking`` instead."""
    from gravitas_smt.csp import load_model

    trees = [Path(n.partition("@")[2] or ROOT).resolve() for n in names]
    # --ranking: a variant's name may set constants of encode.bounds, "few4:FEW_EDGES=4:DRAW_CELLS=16@DIR"
    settings = [":".join(kv for kv in n.partition("@")[0].split(":") if "=" in kv) for n in names]
    files = sorted((ROOT / "examples" / "csp").glob("*.csp")) + [
        ROOT / "examples" / "gtn" / "auv_survey.csp", ROOT / "examples" / "goals" / "report.csp"]
    models = [(f"{p.stem}#{i}", str(p), i) for p in files
              for i, a in enumerate(load_model(p).assertions) if a.kind.value == "reaches"]
    models += list(_corpus_models())
    va, vb = (n.partition("@")[0].split(":")[0] for n in (names[0], names[-1]))
    keys = ("rank",) if ranking else ("derive", "step")
    if ranking:
        print(f"{'model':32} {'loc':>5} {'edges':>6} {'blocks':>6}  {'rank ' + va:>18} {'rank ' + vb:>18} "
              f"{'ratio':>6}  bound {va} / {vb}   (CPU s, median/worst of {runs})")
    else:
        print(f"{'model':32} {'loc':>5} {'edges':>6} {'blocks':>6}  {'derive ' + va:>18} {'derive ' + vb:>18} "
              f"{'ratio':>6}  {'step ' + va:>16} {'step ' + vb:>16} {'ratio':>6}   (CPU s, median/worst of {runs})")
    ratios: dict[str, list[float]] = {k: [] for k in keys}
    for name, path, index in models:
        if only and not any(o in name for o in only.split(",")):
            continue
        rows: list[list[dict]] = [[] for _ in trees]
        for _ in range(runs):  # interleaved: every tree once per round
            for j, tree in enumerate(trees):
                rows[j].append(_constructed(path, index, tree, timeout, _RANKING if ranking else _CONSTRUCT,
                                            settings[j]))
        cells, meds = [], {}
        for key in keys:
            for j in (0, len(trees) - 1):  # one tree: its figures in both columns
                xs = [r[key] for r in rows[j] if r.get(key) is not None]
                med = statistics.median(xs) if len(xs) == runs else None
                meds[(key, j)] = med
                cells.append(f"{med:8.3f}/{max(xs):8.3f}" if med is not None else f"{'> ' + str(timeout):>17}")
            a, b = meds[(key, 0)], meds[(key, len(trees) - 1)]
            ok = a is not None and b is not None and a > 0
            cells.append(f"{b / a:6.2f}" if ok else f"{'-':>6}")
            if ok:
                ratios[key].append(b / a)
        first = rows[-1][0]
        if ranking:
            bounds = [[json.dumps(r.get("bound")) for r in rows[j]] for j in (0, len(trees) - 1)]
            same = "same" if len(set(bounds[0] + bounds[1])) == 1 else "DIFFERENT"
            print(f"{name[:32]:32} {first.get('locations', '?'):>5} {first.get('edges', '?'):>6} "
                  f"{first.get('blocks', '?'):>6}  {cells[0]:>18} {cells[1]:>18} {cells[2]:>6}  {same}: "
                  f"{bounds[-1][0][:90]}", flush=True)
            if same != "same":
                print(f"{'':32}   {va}: {sorted(set(bounds[0]))}\n{'':32}   {vb}: {sorted(set(bounds[1]))}")
            continue
        print(f"{name[:32]:32} {first.get('locations', '?'):>5} {first.get('edges', '?'):>6} "
              f"{first.get('blocks', '?'):>6}  {cells[0]:>18} {cells[1]:>18} {cells[2]:>6}  "
              f"{cells[3]:>16} {cells[4]:>16} {cells[5]:>6}", flush=True)
    for key, xs in ratios.items():
        if xs:
            print(f"{key}: ratio {vb}/{va} over {len(xs)} models: median {statistics.median(xs):.2f}, "
                  f"least {min(xs):.2f}, largest {max(xs):.2f}")


def _one(path: str, index: int, variant: str, timeout: float) -> dict:
    """Run one check in this process (the child side)."""
    import time

    from gravitas_smt.csp import load_model
    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.csp.semantics import resolve_conditions
    from gravitas_smt.encode.blocks import derive
    from gravitas_smt.encode.bmc import bmc_reaches

    _set_options(variant)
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


def _plan(path: str, level: int, timeout: float, variant: str = "once") -> dict:
    """``plan MISSION --level L --engine gtn-smt`` in this process (the child side), with the certificate's
    options of ``variant``: status, Λ, CPU seconds."""
    import time

    from gravitas_smt.mission.spec import load_mission
    from gravitas_smt.planning import plan

    _set_options(variant)

    t0 = time.process_time()
    r = plan(load_mission(path), level, engine="gtn-smt", timeout=timeout)
    return {"verdict": r.status.value, "value": r.lambda_, "proven": r.status.value == "optimal",
            "seconds": time.process_time() - t0, "search": r.stats.search}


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
    """One check (``variant``: a key of VARIANTS) or, ``variant == "plan"``, one gtn-smt plan of the mission
    ``path`` at Level ``index``, in a fresh process."""
    root = ROOT
    if "@" in variant:  # NAME@DIR: the variant NAME of the code in the tree DIR (a ``git worktree`` or archive)
        variant, _, tree = variant.partition("@")
        root = Path(tree).resolve()
    cmd = [sys.executable, str(root / "experiments" / "bench_blocks.py"), "--child", path, str(index), variant,
           str(timeout)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout * 3 + 60, cwd=root,
                             env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"})
    except subprocess.TimeoutExpired:
        return {"verdict": "KILLED", "seconds": float("nan")}
    if out.returncode != 0:
        return {"verdict": "ERROR " + out.stderr.strip().splitlines()[-1][:60], "seconds": float("nan")}
    return json.loads(out.stdout)


def _surveys(tmp: Path, cells: list[tuple[int, int]], seeds: list[int]):
    """``(name, seed, CSP# path, mission path, level)`` of the survey cells (module docstring)."""
    from gravitas_smt.gtn import to_csp
    from gravitas_smt.mission import mission_gtn
    from gravitas_smt.mission.generate import generate_mission

    for level, n in cells:
        for seed in seeds:
            m = generate_mission(n, seed * 1000 + n)
            mpath = tmp / f"survey_{n}_s{seed}.json"
            mpath.write_text(json.dumps(m.to_dict(), indent=2) + "\n")
            out = tmp / f"survey_{n}_s{seed}_L{level}.csp"
            out.write_text(to_csp(mission_gtn(m, level)))
            yield f"surveyL{level}/{n}", seed, str(out), str(mpath), level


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
    p.add_argument("--only", help="only the models whose name contains this (--construct/--ranking: any of these, "
                   "comma-separated)")
    p.add_argument("--compare", default="deep,once", help="variants A,B (or one) of " + ", ".join(VARIANTS)
                   + "; NAME@DIR runs variant NAME of the code in the tree DIR (e.g. a git archive of a commit)")
    p.add_argument("--survey", default="", help="survey cells LEVEL/AREAS, e.g. 2/5,1/12 (module docstring)")
    p.add_argument("--survey-seeds", default="1,2,3,4,5", help="survey instance seeds")
    p.add_argument("--gtn", action="store_true", help="also plan each survey mission with --engine gtn-smt")
    p.add_argument("--construct", action="store_true",
                   help="time the large-block construction and one step's encoding instead (module docstring)")
    p.add_argument("--ranking", action="store_true",
                   help="time bounds.ranking_bound on the large-block system instead, and compare its bounds")
    p.add_argument("--runs", type=int, default=3, help="--construct/--ranking: runs per model and tree, interleaved")
    p.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.construct or args.ranking:
        _construct(args.compare.split(",") if args.compare != "deep,once" else ["new"], args.runs, args.timeout,
                   args.only, args.ranking)
        return 0
    if args.child:
        path, index, variant, timeout = args.child
        if variant.startswith("plan"):
            print(json.dumps(_plan(path, int(index), float(timeout), variant.partition(":")[2] or "once")))
        else:
            print(json.dumps(_one(path, int(index), variant, float(timeout))))
        return 0
    names = args.compare.split(",")
    if not 1 <= len(names) <= 2 or any(n.partition("@")[0] not in VARIANTS for n in names):
        p.error(f"--compare takes one or two of {', '.join(VARIANTS)}")
    va, vb = names[0], names[-1]  # one variant: run once, shown in both columns
    sizes = [int(x) for x in args.pipeline.split(",") if x]
    seeds = [int(x) for x in args.seeds.split(",") if x]
    cells = [tuple(int(v) for v in c.split("/")) for c in args.survey.split(",") if c]
    survey_seeds = [int(x) for x in args.survey_seeds.split(",") if x]
    head = (f"{'model':24} {'loc':>9} {'edges':>9} {'steps':>9} {'block steps':>11} "
            f"{va + ': verdict  s':>22} {vb + ': verdict  s':>22} {'ratio':>6}")
    print(head)
    print("-" * len(head))
    per_size: dict[str, list[tuple[float, float]]] = {}
    phases: dict[str, list[dict]] = {}
    phases_a: dict[str, list[dict]] = {}  # the same rows of the first variant
    plans: dict[str, list[dict]] = {}
    with tempfile.TemporaryDirectory() as d:
        surveys = list(_surveys(Path(d), cells, survey_seeds))
        models = [(name, seed, path, 0) for name, seed, path, _, _ in surveys] + list(_models(Path(d), sizes, seeds))
        for name, seed, path, index in models:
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
        surveys = [x for x in surveys if not args.only or args.only in x[0]]
        if args.gtn:
            print(f"\n{'survey mission':24} {'plan --engine gtn-smt: status':>32} {'Λ':>8} {'CPU s':>8}   search")
            for name, seed, _, mpath, level in surveys:
                for v in dict.fromkeys((va, vb)):
                    r = _fresh(mpath, level, f"plan:{v}", args.timeout)
                    plans.setdefault((name, v), []).append(r)
                    print(f"{name + f' s{seed} {v}':24} {r['verdict'][:32]:>32} {str(r.get('value')):>8} "
                          f"{r['seconds']:8.2f}   {str(r.get('search'))[:70]}", flush=True)
    if per_size:
        print("\nover seeds (CPU s; `~` = not proven within the timeout, counted at its time):")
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
    for (name, v), rows in plans.items():
        xs = [r["seconds"] for r in rows]
        print(f"  {name:12} {v:7} plan gtn-smt median {statistics.median(xs):7.2f} worst {max(xs):7.2f}   "
              f"optimal {sum(1 for r in rows if r.get('proven'))}/{len(rows)}")
    print(f"\nloc/edges: transition system > large-block system; steps: witness events {va} > {vb} "
          f"(the model's events); block steps: the {vb} witness in block steps; `~`: bounded answer only")
    return 0


if __name__ == "__main__":
    sys.exit(main())
