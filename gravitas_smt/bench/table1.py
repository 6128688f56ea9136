"""The paper's Table 1, reproduced and extended: planning time and memory against survey areas.

For each level (1, 2) and each number of areas, one seeded instance from
:func:`~gravitas_smt.mission.generate.generate_mission` is planned by every
engine, ``runs`` times, each run in a fresh process
(:func:`~gravitas_smt.bench.measure.measure_plan`). A cell records the CPU
seconds of the planning call and the peak resident set of the process.

Every cell checks itself: each plan was replayed on the model inside
``planning.plan``; all engines that claim ``optimal`` must report the same Λ,
equal to the exact oracle's where it ran, and the heuristic's Λ may not
exceed it (its shortfall is the optimality gap). A disagreement raises
:class:`~gravitas_smt.errors.InternalError` after the cell is saved, so the
evidence stays on disk.

An engine that hits the per-cell time limit at ``n`` areas is not run for
larger ``n`` at that level (the table shows ``>limit``). Results are written
atomically after every run and a rerun resumes where it stopped.
"""

from __future__ import annotations

import json
import platform
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from ..errors import InternalError
from ..io import atomic_write, atomic_write_json
from ..result import Status
from .measure import measure_plan

#: PAT on the vehicle's computer (NVIDIA Jetson TX2), from the paper's Table 1:
#: Level 2, 2..5 areas, average CPU seconds; memory quoted for 2 and 5 areas only.
PAT_LEVEL2_SECONDS = {2: 0.14, 3: 3.20, 4: 40.26, 5: 290.70}
PAT_LEVEL2_MB = {2: 11.2, 5: 796.3}

#: "smt-cold" is the smt engine without the heuristic's incumbent (:data:`.cell.VARIANTS`); "cpsat" the
#: benchmarks' CP-SAT peer (``experiments/peers/cpsat_survey.py``, ortools: the optional ``bench`` extra)
ENGINES = ("smt", "smt-cold", "maxsat", "explicit", "heuristic", "oracle", "cpsat")


def default_engines() -> tuple[str, ...]:
    """:data:`ENGINES`, without the CP-SAT peer where ortools is not installed."""
    import importlib.util

    return tuple(e for e in ENGINES if e != "cpsat" or importlib.util.find_spec("ortools") is not None)


@dataclass(frozen=True)
class Table1Config:
    out_dir: Path
    levels: tuple[int, ...] = (1, 2)
    areas: tuple[int, ...] = tuple(range(2, 13))
    engines: tuple[str, ...] = field(default_factory=default_engines)
    runs: int = 5
    seed: int = 1
    cell_limit: float = 60.0  # seconds a single run may take before the engine is dropped for larger n
    explicit_limit: float = 20.0  # the explicit engine is the slow reference: its own, smaller limit
    instance_options: dict[str, Any] = field(default_factory=dict)

    def limit(self, engine: str) -> float:
        return self.explicit_limit if engine in ("explicit", "oracle") else self.cell_limit


def _key(level: int, n: int, engine: str) -> str:
    return f"L{level}/n{n}/{engine}"


def machine() -> dict[str, Any]:
    """What the figures were measured on, with the solver versions."""
    import os

    versions = {}
    for pkg in ("z3-solver", "python-sat", "lark", "gravitas_smt"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "versions": versions,
    }


def instance_path(cfg: Table1Config, n: int) -> Path:
    """The seeded instance with ``n`` areas, written once into the results folder."""
    from ..mission.generate import generate_mission

    path = cfg.out_dir / "missions" / f"areas-{n}-seed-{cfg.seed}.json"
    if not path.exists():
        mission = generate_mission(n, seed=cfg.seed + n, **cfg.instance_options)
        atomic_write_json(path, mission.to_dict())
    return path


def run_table1(cfg: Table1Config, progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Measure every cell (resuming from ``cfg.out_dir/table1.json``) and return the results."""
    results_path = cfg.out_dir / "table1.json"
    data: dict[str, Any] = json.loads(results_path.read_text()) if results_path.exists() else {}
    data.setdefault("cells", {})
    data["machine"] = machine()
    data["config"] = {
        "levels": list(cfg.levels), "areas": list(cfg.areas), "engines": list(cfg.engines),
        "runs": cfg.runs, "seed": cfg.seed, "cell_limit": cfg.cell_limit,
        "explicit_limit": cfg.explicit_limit, "instance_seeds": {n: cfg.seed + n for n in cfg.areas},
    }
    cells: dict[str, list[dict[str, Any]]] = data["cells"]
    for level in cfg.levels:
        dropped: set[str] = set()
        for n in cfg.areas:
            path = instance_path(cfg, n)
            for engine in cfg.engines:
                key = _key(level, n, engine)
                if engine in dropped:
                    continue
                runs = cells.setdefault(key, [])
                while len(runs) < cfg.runs and not any(r["timed_out"] for r in runs):
                    if progress:
                        progress(f"{key} run {len(runs) + 1}/{cfg.runs}")
                    m = measure_plan(str(path), level, engine, cfg.limit(engine))
                    row = m.as_dict()
                    # an exact engine that could not prove its answer within the limit has not finished
                    unproven = engine != "heuristic" and Status(m.status) not in Status.PROVEN
                    row["timed_out"] = m.timed_out or unproven or m.cpu_seconds > cfg.limit(engine)
                    runs.append(row)
                    atomic_write_json(results_path, data)
                if any(r["timed_out"] for r in runs):
                    dropped.add(engine)
            check_agreement(cells, level, n, cfg.engines)
    atomic_write_json(results_path, data)
    return data


def check_agreement(cells: dict[str, list[dict]], level: int, n: int, engines: Sequence[str]) -> None:
    """Every exact engine agrees on Λ and status; the heuristic never beats the optimum."""
    exact: dict[str, tuple[str, int | None]] = {}
    for engine in engines:
        for run in cells.get(_key(level, n, engine), []):
            if run["timed_out"]:
                continue
            if engine == "heuristic":
                continue
            if Status(run["status"]) in Status.PROVEN:
                exact.setdefault(engine, (run["status"], run["lambda"]))
                if exact[engine] != (run["status"], run["lambda"]):
                    raise InternalError(f"{_key(level, n, engine)}: runs disagree: {exact[engine]} vs "
                                        f"{(run['status'], run['lambda'])}")
    answers = set(exact.values())
    if len(answers) > 1:
        raise InternalError(f"level {level}, {n} areas: engines disagree on the optimum: {exact}")
    if answers:
        status, best = answers.pop()
        for run in cells.get(_key(level, n, "heuristic"), []):
            if run["lambda"] is not None and best is not None and run["lambda"] > best:
                raise InternalError(f"level {level}, {n} areas: heuristic Λ {run['lambda']} beats the "
                                    f"proven optimum {best}")


def summarise(data: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per (level, areas, engine): mean and median CPU seconds, peak MB, Λ, gap."""
    cfg = data["config"]
    rows = []
    for level in cfg["levels"]:
        for n in cfg["areas"]:
            best = None
            for engine in cfg["engines"]:
                for r in data["cells"].get(_key(level, n, engine), []):
                    if r["status"] == "optimal" and not r["timed_out"]:
                        best = r["lambda"]
            for engine in cfg["engines"]:
                runs = data["cells"].get(_key(level, n, engine), [])
                if not runs:
                    continue
                done = [r for r in runs if not r["timed_out"]]
                timed_out = len(done) < len(runs)
                secs = [r["cpu_seconds"] for r in done]
                mem = [r["peak_rss_mb"] for r in done]
                solver = [r["solver_seconds"] for r in done if r.get("solver_seconds") is not None]
                lam = done[0]["lambda"] if done else None
                rows.append({
                    "level": level, "areas": n, "engine": engine, "runs": len(done),
                    "timed_out": timed_out,
                    "mean_s": statistics.fmean(secs) if secs else None,
                    "median_s": statistics.median(secs) if secs else None,
                    "peak_mb": max(mem) if mem else None,
                    "solver_s": statistics.median(solver) if solver else None,  # the CP-SAT peer's own
                    "status": done[0]["status"] if done else "timeout",
                    "lambda": lam,
                    "gap": (best - lam) if engine == "heuristic" and best is not None and lam is not None
                    else None,
                })
    return rows


def _fmt(row: dict[str, Any] | None, limit: float) -> str:
    if row is None:
        return "–"
    if row["timed_out"] and row["median_s"] is None:
        return f">{limit:g} s"
    s = f"{row['median_s']:.2f} s / {row['peak_mb']:.0f} MB"
    if row.get("solver_s") is not None:
        s += f" (solver {row['solver_s']:.2f} s)"
    if row["gap"]:
        s += f" (gap {row['gap']})"
    return s


def markdown(data: dict[str, Any]) -> str:
    """A Markdown table like the paper's: one row per (level, areas), one column per engine."""
    cfg = data["config"]
    rows = {(r["level"], r["areas"], r["engine"]): r for r in summarise(data)}
    engines = cfg["engines"]
    head = ["level", "areas", *[f"{e} (median CPU / peak RSS)" for e in engines], "PAT, Jetson TX2 (paper)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for level in cfg["levels"]:
        for n in cfg["areas"]:
            cells = []
            for e in engines:
                lim = cfg["explicit_limit"] if e in ("explicit", "oracle") else cfg["cell_limit"]
                cells.append(_fmt(rows.get((level, n, e)), lim))
            pat = "–"
            if level == 2 and n in PAT_LEVEL2_SECONDS:
                pat = f"{PAT_LEVEL2_SECONDS[n]:.2f} s"
                if n in PAT_LEVEL2_MB:
                    pat += f" / {PAT_LEVEL2_MB[n]} MB"
            lines.append(f"| {level} | {n} | " + " | ".join(cells) + f" | {pat} |")
    return "\n".join(lines) + "\n"


def write_outputs(data: dict[str, Any], out_dir: Path) -> dict[str, Path]:
    """Markdown, CSV and the plot (log CPU time against areas, one line per engine and level)."""
    import csv
    import io

    rows = summarise(data)
    paths = {"markdown": out_dir / "table1.md", "csv": out_dir / "table1.csv", "png": out_dir / "table1.png"}
    atomic_write(paths["markdown"], markdown(data))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else ["level"])
    w.writeheader()
    w.writerows(rows)
    atomic_write(paths["csv"], buf.getvalue())
    atomic_write(paths["png"], _plot(rows))
    return paths


def _plot(rows: list[dict[str, Any]]) -> bytes:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    series: dict[tuple[str, int], list[tuple[int, float]]] = {}
    for r in rows:
        if r["median_s"] is not None:
            series.setdefault((r["engine"], r["level"]), []).append((r["areas"], max(r["median_s"], 1e-3)))
    colours = {e: f"C{i}" for i, e in enumerate(sorted({e for e, _ in series}))}
    for (engine, level), pts in sorted(series.items()):
        xs, ys = zip(*sorted(pts), strict=True)
        ax.plot(xs, ys, marker="o" if level == 2 else "^", linestyle="-" if level == 2 else "--",
                color=colours[engine], label=f"{engine}, level {level}")
    ax.plot(list(PAT_LEVEL2_SECONDS), list(PAT_LEVEL2_SECONDS.values()), marker="s", color="black",
            label="PAT level 2 (paper, Jetson TX2)")
    ax.set_yscale("log")
    ax.set_xlabel("survey areas")
    ax.set_ylabel("median CPU seconds (log)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    return buf.getvalue()
