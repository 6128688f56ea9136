"""The README's performance table: both mission families, every engine, CP-SAT and the exact oracles, in one run.

Cells: the survey family (``gravitas-survey/1``, seeded by ``bench_engines.instance_paths``) at
Level 1 with 8, 12, 16, 20 areas and Level 2 with 5, 8, 10, 12, 14 areas, planned by explicit, smt,
maxsat, labels (the survey's label-setting engine), the CP-SAT peer (``experiments/peers/cpsat_survey.py``,
one worker) and the test suite's exact
DP (``tests/oracle.py``); the pipeline-inspection GTN family (``examples/gtn/pipeline.py``) with 4 to
12 segments, planned by explicit, smt, maxsat and its exact oracle (``tests/gtn/pipeline_oracle.py``).
Every run is one seeded instance in a fresh Python process (the survey through
``gravitas_smt.bench.measure``, the pipeline through ``bench_gtn.run_one``); every plan was replayed
on the model in that process. Per cell the table gives the status counts, the median and worst CPU
seconds of the planning call (its child processes included), the peak resident set, the median and
worst per-instance ratio to CP-SAT's own solver time (survey: against the engine's own CPU, the
planning call less the replay, as CP-SAT's solver time leaves out its model) and to the oracle's CPU, and whether the
cell meets its target in issues 12 and 14 ("met": every seed proven optimal and the worst within the
target; "median only": the median is within it, the worst is not). The time limit is wall clock per
run: on a shared machine a run may be stopped with less CPU than the limit. Exact engines must agree
on Λ on every instance: a disagreement or a failed run is printed and the script exits 1.

An engine that leaves some instance of a size unproven is not run on the larger sizes of that family;
within a cell, after ``--give-up-after`` runs that ran out of time the remaining seeds are not run.

    python experiments/perf_table.py --quick                       # small cells, two seeds: a smoke test
    python experiments/perf_table.py --limit 60 --readme README.md # the README's table, rewritten in place
    python experiments/perf_table.py --families pipeline --sizes pipeline=8,10 --engines smt,oracle
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import statistics
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent)]  # bench_engines and bench_gtn beside us; the package of this checkout

import bench_engines  # noqa: E402
import bench_gtn  # noqa: E402

from gravitas_smt.bench.ratio import best_to_solver  # noqa: E402
from gravitas_smt.bench.table1 import machine  # noqa: E402
from gravitas_smt.errors import GravitasError  # noqa: E402
from gravitas_smt.io import atomic_write  # noqa: E402

FAMILIES = ("L1", "L2", "pipeline")
LABEL = {"L1": "survey L1", "L2": "survey L2", "pipeline": "pipeline"}
SIZES = {"L1": (8, 12, 16, 20), "L2": (5, 8, 10, 12, 14), "pipeline": (4, 6, 8, 10, 12)}
QUICK_SIZES = {"L1": (4,), "L2": (3,), "pipeline": (4,)}
#: references first, so that every row after them has its ratios
ENGINES = {"L1": ("cpsat", "oracle", "explicit", "smt", "maxsat", "labels"),
           "L2": ("cpsat", "oracle", "explicit", "smt", "maxsat", "labels"),
           "pipeline": ("oracle", "explicit", "smt", "maxsat")}
PROJECT = ("explicit", "smt", "maxsat", "labels")
PROVEN = ("optimal", "infeasible")
BEGIN, END = "<!-- perf_table:begin -->", "<!-- perf_table:end -->"


@dataclass(frozen=True, slots=True)
class Run:
    """One fresh-process planning run: its answer and what it cost (``cpu`` None: not measured)."""

    status: str  # optimal | infeasible | feasible | unknown | killed | error | not run
    lam: int | None = None
    cpu: float | None = None
    mb: float | None = None
    solver: float | None = None  # CP-SAT's own solver time
    engine: float | None = None  # a project engine's own CPU: the planning call less the replay
    error: str = ""

    @property
    def proven(self) -> bool:
        return self.status in PROVEN

    @property
    def out_of_time(self) -> bool:
        return self.status in ("feasible", "unknown", "killed", "error")


# ---------------------------------------------------------------- measuring

def survey_run(path: Path, level: int, engine: str, limit: float) -> Run:
    """``bench_engines._cell`` on one instance."""
    try:
        r = bench_engines._cell({0: path}, level, engine, 1, limit)[0]
    except GravitasError as e:  # the child failed: its stderr is in the message
        return Run("error", error=str(e)[-600:])
    mb = r["peak_rss_mb"] if r["status"] != "killed" else None  # a killed child reported nothing
    return Run(r["status"], r["lambda"], r["cpu_seconds"], mb, r["solver_seconds"], r.get("engine_seconds"))


def pipeline_run(n: int, seed: int, engine: str, limit: float) -> Run:
    """``bench_gtn.run_one`` on one instance."""
    r = bench_gtn.run_one(engine, n, seed, limit)
    if r["status"] == "error":
        return Run("error", error=r.get("err", ""))
    rss = r["rss"] / 2**20 if r["rss"] is not None else None
    return Run(r["status"], r["lambda"], r["cpu"] if r["cpu"] is not None else limit, rss)


# ---------------------------------------------------------------- figures and targets

def _ratios(runs: dict[int, Run], ref: dict[int, Run] | None) -> list[float]:
    """Per instance proven by both: this engine's CPU over the reference's."""
    out = []
    for seed, r in runs.items():
        q = (ref or {}).get(seed)
        if q is None or not (r.proven and q.proven) or r.cpu is None:
            continue
        if q.cpu:
            out.append(r.cpu / q.cpu)
    return out


def _to_solver(engines: dict[str, dict[int, Run]], cpsat: dict[int, Run] | None) -> tuple[list[float], int]:
    """Per instance, the best of ``engines``' own CPU (the planning call less the replay) over CP-SAT's solver
    CPU (:func:`~gravitas_smt.bench.ratio.best_to_solver`), and how many instances CP-SAT did not prove: there
    the time it spent stands in, an upper bound of the ratio."""
    cpsat = cpsat or {}
    mine = {e: {s: (c.engine if c.engine is not None else c.cpu) if c.proven else None for s, c in runs.items()}
            for e, runs in engines.items()}
    spent = {s: q.solver for s, q in cpsat.items() if not q.proven and q.solver is not None}
    best = best_to_solver(mine, {s: q.solver if q.proven else None for s, q in cpsat.items()}, spent)
    return list(best.values()), sum(s in spent for s in best)


def _mw(xs: Sequence[float], digits: int = 2, unit: str = "") -> str:
    if not xs:
        return "–"
    return f"{statistics.median(xs):.{digits}f}{unit} / {max(xs):.{digits}f}{unit}"


def _verdict(median: float | None, worst: float | None, bound: float) -> str:
    if worst is not None and worst <= bound:
        return "met"
    if median is not None and median <= bound:
        return "median only"
    return "NOT met"


def _all_proven(runs: dict[int, Run]) -> bool:
    return bool(runs) and all(r.proven for r in runs.values())


def targets(fam: str, n: int, engine: str, cells: dict[str, dict[int, Run]]) -> str:
    """The issue-12/14 targets of this cell, each with its verdict ('' where the issues set none)."""
    runs = cells[engine]
    cpu = [r.cpu for r in runs.values() if r.cpu is not None]
    med, worst = (statistics.median(cpu), max(cpu)) if cpu else (None, None)
    proven = sum(r.proven for r in runs.values())
    out: list[str] = []

    def time(bound: float) -> None:
        v = _verdict(med, worst, bound) if _all_proven(runs) else f"NOT met ({proven}/{len(runs)} proven)"
        out.append(f"≤ {bound:g} s: {v}")

    def ratio(ref: str, factor: float) -> None:
        spent = 0
        if ref == "cpsat":
            xs, spent = _to_solver({engine: runs}, cells.get(ref))
        else:
            xs = _ratios(runs, cells.get(ref))
        if not _all_proven(runs) or len(xs) < len(runs):
            out.append(f"≤ {factor:g}× {ref}: NOT met")
        else:
            out.append(f"≤ {factor:g}× {ref}: {_verdict(statistics.median(xs), max(xs), factor)}"
                       + (f" ({spent} not proven by CP-SAT: an upper bound)" if spent else ""))

    def memory(mb: float) -> None:
        peak = max((r.mb for r in runs.values() if r.mb is not None), default=None)
        out.append(f"≤ {mb:g} MB: " + ("not measured" if peak is None else "met" if peak <= mb else "NOT met"))

    if fam in ("L1", "L2"):
        level = int(fam[1])
        if engine == "explicit" and (level, n) in {(2, 10): 5, (2, 12): 30, (1, 16): 5}:
            time({(2, 10): 5, (2, 12): 30, (1, 16): 5}[level, n])  # issue 14
            ratio("oracle", 5)
        if engine in ("smt", "maxsat", "labels") and (level, n) in {(2, 5), (2, 8), (1, 12)}:
            time({(2, 5): 1, (2, 8): 30, (1, 12): 10}[level, n])  # issue 12, last round's targets
        if engine == "smt":
            ratio("cpsat", 3)
        if engine == "cpsat":  # issue 12: the best project engine at or below CP-SAT's solver time
            best, spent = _to_solver({e: cells[e] for e in PROJECT if e in cells}, runs)
            if len(best) < len(runs):
                out.append("best engine ≤ 1× solver: NOT met")
            else:
                out.append(f"best engine ≤ 1× solver: {_verdict(statistics.median(best), max(best), 1)}"
                           f" ({_mw(best, 1, '×')}"
                           + (f"; {spent} not proven by CP-SAT, there at the time it spent: an upper bound"
                              if spent else "")
                           + ")")
    else:
        if engine == "smt" and n in (6, 8, 12):
            time({6: 5, 8: 10, 12: 60}[n])  # issue 12
        if engine == "explicit" and n == 10:
            time(10)  # issue 14
        if engine == "maxsat" and "smt" in cells:  # issue 12: maxsat no slower than smt
            smt = [r.cpu for r in cells["smt"].values() if r.cpu is not None]
            # smt's runs cut by the limit count at their cut time: a lower bound on its time to prove
            if _all_proven(runs) and smt:
                ok = statistics.median(cpu) <= statistics.median(smt)
                out.append("no slower than smt: " + ("met" if ok else "NOT met"))
            else:
                out.append("no slower than smt: NOT met")
        if engine in PROJECT:
            memory(500)
    return "; ".join(out)


def row(fam: str, n: int, engine: str, cells: dict[str, dict[int, Run]], skipped: bool) -> list[str]:
    """One markdown row of the table."""
    if skipped:
        return [LABEL[fam], str(n), engine, "not run (a smaller size was not proven)", "", "", "", "", ""]
    runs = cells[engine]
    ran = {s: r for s, r in runs.items() if r.status != "not run"}
    count = {k: 0 for k in ("optimal", "feasible", "unknown")}
    for r in ran.values():
        count["optimal" if r.proven else "feasible" if r.status == "feasible" else "unknown"] += 1
    status = "/".join(str(v) for v in count.values())
    if len(ran) < len(runs):
        status += f" ({len(runs) - len(ran)} not run)"
    errors = sum(r.status == "error" for r in ran.values())
    if errors:
        status += f" ({errors} failed)"
    cpu = _mw([r.cpu for r in ran.values() if r.cpu is not None])
    solver = [r.solver for r in ran.values() if r.solver is not None]
    if solver:
        cpu += f" (solver {_mw(solver, 3)})"
    mb = max((r.mb for r in ran.values() if r.mb is not None), default=None)
    survey = fam in ("L1", "L2")
    x_cpsat = _mw(_to_solver({engine: ran}, cells.get("cpsat"))[0], 1, "×") if survey and engine != "cpsat" else "–"
    x_oracle = _mw(_ratios(ran, cells.get("oracle")), 1, "×") if engine != "oracle" else "–"
    return [LABEL[fam], str(n), engine, status, cpu, f"{mb:.0f}" if mb is not None else "–", x_cpsat, x_oracle,
            targets(fam, n, engine, cells)]


HEAD = ["family", "size", "engine", "optimal/feasible/unknown", "CPU s median / worst", "peak MB",
        "× CP-SAT solver median / worst", "× oracle median / worst", "target (issues 12, 14)"]


def markdown(rows: list[list[str]], preamble: str) -> str:
    lines = [preamble, "", "| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def replace_between_markers(text: str, table: str) -> str:
    """``text`` with what lies between :data:`BEGIN` and :data:`END` replaced by ``table``."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"--readme needs exactly one {BEGIN} … {END} pair in the file")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    return f"{head}{BEGIN}\n{table}{END}{tail}"


# ---------------------------------------------------------------- the run

def measure_family(fam: str, sizes: Sequence[int], engines: Sequence[str], seeds: Sequence[int], limit: float,
                   give_up_after: int, folder: Path, log: Callable[[str], None]) -> tuple[list[list[str]], list[str]]:
    """The rows of one family, and its disagreements and failed runs."""
    rows, bad = [], []
    given_up: set[str] = set()
    for n in sizes:
        paths = bench_engines.instance_paths(folder, n, list(seeds)) if fam != "pipeline" else {}
        cells: dict[str, dict[int, Run]] = {}
        skipped = set(given_up)
        for engine in engines:
            if engine in skipped:
                continue
            runs: dict[int, Run] = {}
            for seed in seeds:
                if give_up_after and sum(r.out_of_time for r in runs.values()) >= give_up_after:
                    runs[seed] = Run("not run")
                    continue
                if fam == "pipeline":
                    r = pipeline_run(n, seed, engine, limit)
                else:
                    r = survey_run(paths[seed], int(fam[1]), engine, limit)
                runs[seed] = r
                log(f"{LABEL[fam]} {n} {engine} seed {seed}: {r.status} Λ={r.lam}"
                    f" cpu={r.cpu and round(r.cpu, 3)} MB={r.mb and round(r.mb)}"
                    + (f"\n  {r.error}" if r.error else ""))
                if r.status == "error":
                    bad.append(f"{LABEL[fam]}, size {n}, {engine}, seed {seed}: the run failed")
            cells[engine] = runs
            if not _all_proven(runs):
                given_up.add(engine)
        for seed in seeds:
            values = {e: c[seed].lam for e, c in cells.items() if c[seed].proven}
            if len(set(values.values())) > 1:
                bad.append(f"DISAGREEMENT on {LABEL[fam]}, size {n}, seed {seed}: {values}")
                log(bad[-1])
        rows += [row(fam, n, e, cells, skipped=e in skipped) for e in engines]
    return rows, bad


def _sizes(specs: list[str] | None, default: dict[str, tuple[int, ...]]) -> dict[str, tuple[int, ...]]:
    sizes = dict(default)
    for spec in specs or []:
        fam, _, nums = spec.partition("=")
        if fam not in FAMILIES or not nums:
            raise ValueError(f"--sizes takes FAMILY=N,N,... with FAMILY one of {FAMILIES}, got {spec!r}")
        try:
            sizes[fam] = tuple(int(x) for x in nums.split(","))
        except ValueError:
            raise ValueError(f"--sizes {spec!r}: sizes must be integers") from None
    return sizes


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the smallest cells (L1 4, L2 3, pipeline 4), two seeds")
    ap.add_argument("--limit", type=float, default=60.0, help="wall seconds per run (default 60)")
    ap.add_argument("--families", default="L1,L2,pipeline", help="comma-separated: L1, L2, pipeline, survey (=L1,L2)")
    ap.add_argument("--sizes", action="append", metavar="FAMILY=N,N", help="e.g. L2=5,8 (repeatable)")
    ap.add_argument("--engines", default=None, help="only these (default: all of a family's)")
    ap.add_argument("--seeds", default="1,2,3,4,5", help="one instance per seed and size (default 1..5)")
    ap.add_argument("--give-up-after", type=int, default=2,
                    help="runs out of time after which a cell's other seeds are not run (0: never)")
    ap.add_argument("--out", type=Path, default=None, help="write the markdown table here (atomically)")
    ap.add_argument("--readme", type=Path, default=None,
                    help=f"rewrite the table between {BEGIN} and {END} in this file (atomically)")
    ap.add_argument("--quiet", action="store_true", help="no per-run progress on stderr")
    args = ap.parse_args(argv)
    families = [f for x in args.families.split(",") for f in (("L1", "L2") if x == "survey" else (x,))]
    if not families or any(f not in FAMILIES for f in families):
        ap.error(f"--families takes {', '.join(FAMILIES)} or survey, got {args.families!r}")
    try:
        sizes = _sizes(args.sizes, QUICK_SIZES if args.quick else SIZES)
        seeds = [int(s) for s in args.seeds.split(",")]
        if args.readme is not None:
            replace_between_markers(args.readme.read_text(), "")  # refused now, not after an hour
    except (ValueError, OSError) as e:
        ap.error(str(e))
    limit = args.limit
    if args.quick:
        seeds, limit = seeds[:2], min(limit, 30.0)
    wanted = set(args.engines.split(",")) if args.engines else None
    if wanted is not None and not wanted <= {e for es in ENGINES.values() for e in es}:
        ap.error(f"unknown engine(s) {sorted(wanted - set(ENGINES['L1']))}")
    if (wanted is None or "cpsat" in wanted) and set(families) & {"L1", "L2"} \
            and importlib.util.find_spec("ortools") is None:
        ap.error("the CP-SAT peer needs ortools (pip install -e '.[bench]'), or leave it out with --engines")

    def log(msg: str) -> None:
        if not args.quiet:
            print(msg, file=sys.stderr, flush=True)

    rows, bad = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for fam in families:
            engines = [e for e in ENGINES[fam] if wanted is None or e in wanted]
            got, b = measure_family(fam, sizes[fam], engines, seeds, limit, args.give_up_after, Path(tmp), log)
            rows += got
            bad += b
    m = machine()
    command = "python experiments/perf_table.py " + " ".join(argv if argv is not None else sys.argv[1:])
    preamble = (f"Generated by `{command.strip()}` on {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC: "
                f"seeds {','.join(map(str, seeds))}, a fresh process per run, limit {limit:g} s (wall) per run, "
                f"{m['cpus']} CPUs shared with other jobs (Python {m['python']}, z3 {m['versions']['z3-solver']}, "
                f"python-sat {m['versions']['python-sat']}).")
    table = markdown(rows, preamble)
    if bad:  # said in the table itself, so that it cannot be pasted without it
        table += "\n" + "\n".join(f"- **{b}**" for b in bad) + "\n"
    print(table)
    if args.out is not None:
        atomic_write(args.out, table)
    if args.readme is not None:
        atomic_write(args.readme, replace_between_markers(args.readme.read_text(), table))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
