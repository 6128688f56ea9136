"""Mission campaigns: many seeded simulations of one world, and their outcome statistics.

Run ``i`` of a campaign with seed ``S`` simulates the world with seed
``S + i`` (:func:`gravitas_smt.sim.run.simulate`, a pure function of the world
and the seed), so a campaign's results are the same on every executor: serial,
a local Dask process cluster, or a remote Dask scheduler
(:mod:`gravitas_smt.bench.executors`).
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..io import atomic_write, atomic_write_json
from .executors import run_all


def one_run(world_path: str, seed: int, engine: str) -> dict[str, Any]:
    """One simulation of the world file with ``seed``: its summary as a plain dict (no files written)."""
    from ..sim.run import run_summary

    return run_summary(world_path, seed, engine)


def run_campaign(
    world_path: str,
    runs: int,
    seed: int,
    *,
    scheduler: str = "local",
    workers: int = 2,
    engine: str = "smt",
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Simulate ``runs`` seeds and return ``{"runs": [...], "statistics": {...}}``."""
    from ..sim.world import load_world

    load_world(world_path)  # a malformed world is reported once, here, not by every worker
    summaries = run_all(one_run, [(str(world_path), seed + i, engine) for i in range(runs)],
                        scheduler=scheduler, workers=workers, progress=progress)
    return {"world": str(world_path), "seed": seed, "engine": engine, "runs": summaries,
            "statistics": statistics_of(summaries)}


def _percentiles(xs: list[float]) -> dict[str, float | None]:
    if not xs:
        return {"p50": None, "p90": None, "p99": None, "max": None}
    s = sorted(xs)

    def pct(p: float) -> float:
        # nearest-rank percentile: always a value that occurred
        return s[max(0, math.ceil(p / 100 * len(s)) - 1)]

    return {"p50": pct(50), "p90": pct(90), "p99": pct(99), "max": s[-1]}


def statistics_of(summaries: list[dict[str, Any]]) -> dict[str, Any]:
    """Outcome statistics of a campaign (see the README's campaign section).

    ``planner_seconds`` covers every plan of every run, the initial one included.

    >>> s = statistics_of([
    ...     {"rendezvous": True, "lambda_achieved": 10, "areas_surveyed": ["A"], "energy_left": 5,
    ...      "replans": [{}], "planner_seconds": [0.2, 0.1]},
    ...     {"rendezvous": False, "lambda_achieved": 4, "areas_surveyed": [], "energy_left": 0,
    ...      "replans": [], "planner_seconds": [0.3]}])
    >>> s["rendezvous_rate"], s["lambda"]["mean"], s["areas_surveyed"], s["planner_seconds"]["max"]
    (0.5, 7.0, {'0': 1, '1': 1}, 0.3)
    """
    n = len(summaries)
    lams = [s["lambda_achieved"] for s in summaries]
    margins = [s["energy_left"] for s in summaries]
    replans = [len(s["replans"]) for s in summaries]
    times = [t for s in summaries for t in s["planner_seconds"]]
    areas = Counter(len(s["areas_surveyed"]) for s in summaries)
    return {
        "runs": n,
        "rendezvous_rate": sum(1 for s in summaries if s["rendezvous"]) / n if n else None,
        "lambda": {"mean": statistics.fmean(lams) if lams else None,
                   "median": statistics.median(lams) if lams else None,
                   "min": min(lams, default=None), "max": max(lams, default=None)},
        "areas_surveyed": {str(k): areas[k] for k in sorted(areas)},
        "energy_margin": {"mean": statistics.fmean(margins) if margins else None,
                          "min": min(margins, default=None)},
        "replans": {"mean": statistics.fmean(replans) if replans else None, "max": max(replans, default=None),
                    "total": sum(replans)},
        "planner_seconds": _percentiles(times),
    }


def text_report(report: dict[str, Any]) -> str:
    st = report["statistics"]
    ps, lam, em = st["planner_seconds"], st["lambda"], st["energy_margin"]

    def f(x: float | None, spec: str = ".3f") -> str:
        return "–" if x is None else format(x, spec)

    return "\n".join([
        f"campaign of {st['runs']} runs of {report['world']} (seeds {report['seed']}..{report['seed'] + st['runs'] - 1}, "
        f"engine {report['engine']})",
        f"  rendezvous rate   {f(st['rendezvous_rate'], '.1%')}",
        f"  Λ achieved        mean {f(lam['mean'], '.1f')}, median {f(lam['median'], '.1f')}, "
        f"min {f(lam['min'], 'g')}, max {f(lam['max'], 'g')}",  # integers; a mean or median may end in .5
        f"  areas surveyed    {', '.join(f'{k}: {v} runs' for k, v in st['areas_surveyed'].items())}",
        f"  energy margin     mean {f(em['mean'], '.1f')}, min {f(em['min'], '.1f')}",  # simulated: reals
        f"  re-plans          mean {f(st['replans']['mean'], '.2f')}, max {st['replans']['max']}",
        f"  planner seconds   p50 {f(ps['p50'])}, p90 {f(ps['p90'])}, p99 {f(ps['p99'])}, max {f(ps['max'])}",
    ])


def write_campaign(report: dict[str, Any], out_dir: Path) -> dict[str, Path]:
    """``campaign.json`` (every run's summary and the statistics) and ``campaign.png`` (histograms)."""
    paths = {"json": out_dir / "campaign.json", "png": out_dir / "campaign.png"}
    atomic_write_json(paths["json"], report)
    atomic_write(paths["png"], _histogram(report))
    return paths


def _histogram(report: dict[str, Any]) -> bytes:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = report["runs"]
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(11, 3.4))
    a1.hist([r["lambda_achieved"] for r in runs], bins=min(20, max(5, len(runs) // 5)), color="tab:blue")
    a1.set_title("Λ achieved")
    counts = Counter(len(r["areas_surveyed"]) for r in runs)
    a2.bar([str(k) for k in sorted(counts)], [counts[k] for k in sorted(counts)], color="tab:green")
    a2.set_title("areas surveyed")
    times = [t for r in runs for t in r["planner_seconds"]]
    a3.hist(times or [0.0], bins=20, color="tab:orange")
    a3.set_title("planner seconds per (re-)plan")
    for ax in (a1, a2, a3):
        ax.set_ylabel("runs" if ax is not a3 else "plans")
    fig.suptitle(f"{len(runs)} seeded runs of {Path(report['world']).name}", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()
