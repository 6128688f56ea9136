"""Benchmark the planning engines side by side on seeded Level 1 and Level 2 missions.

Each cell (level, number of areas, engine) is planned on every seeded instance
(``--seeds``, one mission per seed and size), each run in a fresh Python process
(:func:`gravitas_smt.bench.measure.measure_plan`). The script prints, per cell,
the median and worst CPU seconds of the planning call over the seeds, the peak
resident set, how many instances were proven, and the ratio to the CP-SAT peer
(``experiments/peers/cpsat_survey.py``, one worker) as median and worst of the
per-instance ratios. CP-SAT's own solver time is printed in its row. Exact
engines must agree on Λ on every instance; a disagreement is printed and makes
the script exit 1. Once an engine fails to prove some instance of a size it is
not run on larger sizes of that level.

Two more columns compare like with like, as issue 12's target is stated:
``engine s`` is a project engine's own CPU (the planning call less the
replay of its plan on the model, which every answer gets and the peer's
too: ``engine_cpu_seconds`` of :func:`gravitas_smt.planning.plan`), and
``x solver`` its median and worst per-instance ratio to CP-SAT's solver
CPU (its search, one worker), over the instances both proved. A ``best engine``
line per size gives the target's own figure: per instance the fastest project
engine that proved it, over CP-SAT's solver CPU
(:func:`gravitas_smt.bench.ratio.best_to_solver`, which the README's table uses too).

``gtn-smt`` is the task-level path (the mission's GTN through
:func:`gravitas_smt.gtn_plan.plan_gtn`, the survey's analysis as providers:
:mod:`gravitas_smt.survey.task_level`); ``gtn-smt-bare`` the same without
the providers (the generic analysis alone). A row's ``x smt``/``x maxsat`` columns are the
median and worst per-instance ratio to the survey's own encoding of that kind.

    python experiments/bench_engines.py --quick                    # small sizes, two seeds
    python experiments/bench_engines.py --levels 2 --sizes 5,8     # five seeds each
    python experiments/bench_engines.py --levels 2 --sizes 5 --engines smt,maxsat,gtn-smt
    python experiments/bench_engines.py --levels 1,2 --sizes 8,12 --engines cpsat,labels,maxsat
    git archive COMMIT | tar -x -C /tmp/before    # an older commit's engine beside this one's, in one run:
    python experiments/bench_engines.py --levels 1 --sizes 16 --engines cpsat,labels,labels@base --base /tmp/before \
        --runs 3 --interleave                       # the runs of the engines in turn, per seed

Before it measures, the script compiles the source trees it runs (``python -m compileall`` of ``gravitas_smt``,
``experiments`` and ``tests`` of this package's tree and of ``--base``): a process that imports a module
inside a timed call (an engine's lazy imports) would otherwise compile it there when no bytecode exists,
as on a machine with ``PYTHONDONTWRITEBYTECODE=1`` and a fresh ``git archive`` tree. That is the state of an
installed package, and what the header line says was measured; ``--no-compile`` measures the trees as they
are (bytecode wherever it already exists, else compiled in the run).
"""

from __future__ import annotations

import argparse
import compileall
import contextlib
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

from gravitas_smt.bench.measure import measure_plan
from gravitas_smt.bench.ratio import best_to_solver, median_worst
from gravitas_smt.mission.generate import generate_mission

PROVEN = ("optimal", "infeasible")


def _cell(paths: dict[int, Path], level: int, engine: str, runs: int, limit: float,
          base: Path | None = None) -> dict[int, dict]:
    """Per seed: median CPU over ``runs`` runs, peak RSS, status and Λ. ``ENGINE@base`` is ``ENGINE`` run from the
    source tree ``base`` (another commit's code beside this one's in the same run)."""
    return {seed: _summary(_runs(path, level, engine, runs, limit, base)) for seed, path in paths.items()}


def _runs(path: Path, level: int, engine: str, runs: int, limit: float, base: Path | None) -> list:
    """``runs`` fresh-process measurements of ``engine`` (``ENGINE@base``: from the tree ``base``) on one mission."""
    name, _, tree = engine.partition("@")
    with _source(base if tree == "base" else None):
        return [measure_plan(str(path), level, name, limit) for _ in range(runs)]


def _interleaved(paths: dict[int, Path], level: int, engines: list[str], runs: int, limit: float,
                 base: Path | None) -> dict[str, dict[int, dict]]:
    """:func:`_cell` of every engine, the runs taken in turn (per seed: run 1 of each engine, run 2 of each, ...),
    so that a shared machine's load drifts over all engines alike."""
    got: dict[str, dict[int, list]] = {e: {s: [] for s in paths} for e in engines}
    for seed, path in paths.items():
        for _ in range(runs):
            for engine in engines:
                got[engine][seed] += _runs(path, level, engine, 1, limit, base)
    return {e: {s: _summary(ms) for s, ms in by_seed.items()} for e, by_seed in got.items()}


def _summary(ms: list) -> dict:
    """The runs of one engine on one mission: median CPU, peak RSS, status and Λ."""
    status = "killed" if any(m.timed_out for m in ms) else ms[-1].status
    solver = [m.solver_seconds for m in ms if m.solver_seconds is not None]
    return {
        "status": status,
        "lambda": ms[-1].value,
        "cpu_seconds": statistics.median(m.cpu_seconds for m in ms),
        "peak_rss_mb": max(m.peak_rss_mb for m in ms),
        "solver_seconds": statistics.median(solver) if solver else None,
        "engine_seconds": statistics.median(eng) if (eng := [m.engine_seconds for m in ms
                                                             if m.engine_seconds is not None]) else None,
    }


@contextlib.contextmanager
def _source(tree: Path | None):
    """The measurement processes started inside import ``gravitas_smt`` from ``tree`` (``None``: as they are)."""
    if tree is None:
        yield
        return
    if not (tree / "gravitas_smt").is_dir():
        sys.exit(f"bench_engines: --base {tree}: no gravitas_smt package there")
    before, cwd = os.environ.get("PYTHONPATH"), os.getcwd()
    os.environ["PYTHONPATH"] = str(tree.resolve())
    os.chdir(tree)  # ``python -m`` puts the working directory first on the path
    try:
        yield
    finally:
        os.chdir(cwd)
        if before is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = before


def _engine_seconds(cell: dict[int, dict]) -> dict[int, float | None]:
    """Per seed: the engine's own CPU where it proved its answer (``None`` elsewhere)."""
    return {s: c["engine_seconds"] if c["status"] in PROVEN else None for s, c in cell.items()}


def _solver_seconds(cells: dict[str, dict[int, dict]]) -> dict[int, float | None]:
    """Per seed: CP-SAT's solver CPU where it proved its answer (``None`` elsewhere; ``{}``: not run)."""
    return {s: c["solver_seconds"] if c["status"] in PROVEN else None for s, c in cells.get("cpsat", {}).items()}


def _own_engine(engine: str) -> str | None:
    """The survey's own encoding a task-level row is compared with (``gtn-smt*`` -> ``smt``)."""
    if engine.startswith("gtn-"):
        return engine[4:].split("-")[0]
    return None


#: the folders of a source tree :func:`compile_trees` compiles (those a measurement imports from)
COMPILED = ("gravitas_smt", "experiments", "tests")


def compile_trees(trees: list[Path]) -> list[Path]:
    """Compile every module of each tree's :data:`COMPILED` folders to bytecode (``python -m compileall``, quietly;
    written even under ``PYTHONDONTWRITEBYTECODE``); the folders compiled. A module that fails to compile is
    left to fail where it is imported, as it would."""
    done = []
    for tree in trees:
        for sub in COMPILED:
            folder = tree / sub
            if folder.is_dir():
                compileall.compile_dir(str(folder), quiet=2)
                done.append(folder)
    return done


def _tree_of_package() -> Path:
    """The source tree the measurement processes import ``gravitas_smt`` from when run without ``@base``."""
    import gravitas_smt

    return Path(gravitas_smt.__file__).resolve().parents[1]


def instance_paths(folder: Path, n: int, seeds: list[int]) -> dict[int, Path]:
    """The seeded missions with ``n`` areas (one per seed, the same for every level), written into ``folder``."""
    paths = {}
    for seed in seeds:
        path = Path(folder) / f"m{n}-{seed}.json"
        path.write_text(json.dumps(generate_mission(n, seed * 1000 + n).to_dict()))
        paths[seed] = path
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sizes 2..5, two seeds")
    ap.add_argument("--runs", type=int, default=1, help="runs per instance (median)")
    ap.add_argument("--limit", type=float, default=60.0, help="per-run time limit (seconds)")
    ap.add_argument("--engines", default="cpsat,explicit,smt,maxsat")
    ap.add_argument("--levels", default="1,2")
    ap.add_argument("--sizes", default=None, help="comma-separated numbers of areas (default 2..12)")
    ap.add_argument("--seeds", default="1,2,3,4,5", help="one instance per seed and size")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    ap.add_argument("--interleave", action="store_true",
                    help="take the runs of the engines in turn per seed "
                         "(a shared machine's load drifts over all alike)")
    ap.add_argument("--base", type=Path, default=None,
                    help="a source tree (e.g. `git archive COMMIT | tar -x -C DIR`) for the engines named ENGINE@base")
    ap.add_argument("--no-compile", dest="compile", action="store_false",
                    help="do not compile the source trees first (modules without bytecode compile in the timed runs)")
    args = ap.parse_args(argv)
    trees = [_tree_of_package()] + ([args.base.resolve()] if args.base is not None else [])
    if args.compile:
        compile_trees(trees)
        print("bytecode: compiled first (python -m compileall) in " + ", ".join(map(str, trees)))
    else:
        print("bytecode: as found (--no-compile; PYTHONDONTWRITEBYTECODE="
              f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r}) in " + ", ".join(map(str, trees)))
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.quick:
        seeds = seeds[:2]
    sizes = (
        [int(s) for s in args.sizes.split(",")]
        if args.sizes
        else (list(range(2, 6)) if args.quick else list(range(2, 13)))
    )
    engines = args.engines.split(",")
    rows, disagreements = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for level in (int(x) for x in args.levels.split(",")):
            given_up: set[str] = set()
            print(f"\nLevel {level}  ({len(seeds)} seeds, {args.runs} run(s) each, limit {args.limit:g} s per run)")
            print(
                f"{'areas':>5} {'engine':>15} {'proven':>7} {'median s':>9} {'worst s':>9} {'rss MB':>7}"
                f" {'x cpsat':>8} {'worst x':>8} {'cp-sat solver s':>16} {'engine s':>17} {'x solver':>8}"
                f" {'worst x':>8} {'x own':>7} {'worst x':>8}"
            )
            for n in sizes:
                paths = instance_paths(Path(tmp), n, seeds)
                cells: dict[str, dict[int, dict]] = {}
                measured = (_interleaved(paths, level, [e for e in engines if e not in given_up], args.runs,
                                         args.limit, args.base) if args.interleave else {})
                for engine in engines:
                    if engine in given_up:
                        print(f"{n:>5} {engine:>15} {'skipped':>7}")
                        continue
                    cell = cells[engine] = (measured[engine] if args.interleave
                                            else _cell(paths, level, engine, args.runs, args.limit, args.base))
                    cpu = [c["cpu_seconds"] for c in cell.values()]
                    proven = sum(c["status"] in PROVEN for c in cell.values())
                    if proven < len(seeds):
                        given_up.add(engine)
                    ratios = [
                        c["cpu_seconds"] / cells["cpsat"][s]["cpu_seconds"]
                        for s, c in cell.items()
                        if "cpsat" in cells and engine != "cpsat" and cells["cpsat"][s]["cpu_seconds"] > 0
                    ]
                    solver = [c["solver_seconds"] for c in cell.values() if c["solver_seconds"] is not None]
                    mine = [c["engine_seconds"] for c in cell.values() if c["engine_seconds"] is not None]
                    to_solver = list(best_to_solver({engine: _engine_seconds(cell)}, _solver_seconds(cells)).values()
                                     ) if engine != "cpsat" else []
                    own = _own_engine(engine)
                    own_ratios = [
                        c["cpu_seconds"] / cells[own][s]["cpu_seconds"]
                        for s, c in cell.items()
                        if own in cells and cells[own][s]["cpu_seconds"] > 0
                    ]
                    print(
                        f"{n:>5} {engine:>15} {proven:>3}/{len(seeds):<3} {statistics.median(cpu):9.3f} {max(cpu):9.3f}"
                        f" {max(c['peak_rss_mb'] for c in cell.values()):7.1f}"
                        + (f" {statistics.median(ratios):8.2f} {max(ratios):8.2f}" if ratios else f" {'':>8} {'':>8}")
                        + (f" {statistics.median(solver):7.3f} / {max(solver):6.3f}" if solver else f" {'':>16}")
                        + (f" {statistics.median(mine):8.4f} / {max(mine):6.3f}" if mine else f" {'':>17}")
                        + (f" {statistics.median(to_solver):8.2f} {max(to_solver):8.2f}" if to_solver
                           else f" {'':>8} {'':>8}")
                        + (f" {statistics.median(own_ratios):7.2f} {max(own_ratios):8.2f}" if own_ratios else ""),
                        flush=True,
                    )
                    rows += [
                        {"level": level, "areas": n, "engine": engine, "seed": s, **c} for s, c in cell.items()
                    ]
                project = {e: _engine_seconds(c) for e, c in cells.items() if e != "cpsat"}
                if "cpsat" in cells and project:  # issue 12: the best project engine at or below CP-SAT's solver time
                    best = best_to_solver(project, _solver_seconds(cells))
                    mw = median_worst(best.values())
                    print(f"{n:>5} {'best engine':>15} x solver (CP-SAT's solver time) "
                          + (f"{mw[0]:.2f} median, {mw[1]:.2f} worst over {len(best)}/{len(seeds)} seeds" if mw
                             else "none proven by both"), flush=True)
                for seed in seeds:
                    values = {e: c[seed]["lambda"] for e, c in cells.items() if c[seed]["status"] in PROVEN}
                    if len(set(values.values())) > 1:
                        disagreements += 1
                        print(f"  DISAGREEMENT on level {level}, {n} areas, seed {seed}: {values}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
