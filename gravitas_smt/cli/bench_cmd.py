"""``gravitas bench table1`` and ``gravitas campaign``: the experiments of issue 8."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..errors import OptionError


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser("bench", help="reproduce the paper's experiments")
    which = bench.add_subparsers(dest="bench", required=True)
    t1 = which.add_parser("table1", help="planning time and memory against survey areas (the paper's Table 1)")
    add_table1_arguments(t1)
    t1.set_defaults(func=run_table1_command)

    camp = sub.add_parser("campaign", help="many seeded simulations of a world, on Dask")
    camp.add_argument("world", help="world file (JSON, extends a mission file)")
    camp.add_argument("--runs", type=int, default=20, help="number of simulations (default 20)")
    camp.add_argument("--seed", type=int, default=0, help="campaign seed; run i uses seed + i")
    camp.add_argument("--scheduler", default="local",
                      help="'local' (a local Dask process cluster, default), 'serial', or a Dask "
                           "scheduler address such as tcp://127.0.0.1:8786")
    camp.add_argument("--workers", type=int, default=2, help="workers of the local cluster (default 2)")
    camp.add_argument("--engine", default="smt", help="planning engine of every run (default smt)")
    camp.add_argument("--out", required=True,
                      help="folder for campaign.json (every run and the statistics) and campaign.png; "
                           "required, so that nothing is written into whatever folder you are in")
    camp.add_argument("--format", choices=("text", "json"), default="text")
    camp.add_argument("--quiet", action="store_true", help="no progress bar")
    camp.set_defaults(func=run_campaign_command)


#: the most runs a campaign takes: each run is a simulation (200 took about 14 minutes on two workers), and the
#: campaign holds every run's record; 10^8 filled 1.8 GB in 25 s before the first run
MAX_RUNS = 100_000
#: the most workers of a local cluster (each is a process): a few per core
MAX_WORKERS = max(64, 4 * (os.cpu_count() or 1))

#: where ``bench table1`` writes by default (relative to the current folder: run it from the checkout)
FULL_RESULTS = "experiments/results"
QUICK_RESULTS = "experiments/results/quick"


def add_table1_arguments(p: argparse.ArgumentParser) -> None:
    from ..bench.table1 import default_engines

    p.add_argument("--quick", action="store_true",
                   help="2 to 5 areas, one run per cell, short limits: a few minutes")
    p.add_argument("--out", default=None,
                   help=f"results folder, resumed if present (default {FULL_RESULTS}, with --quick {QUICK_RESULTS}, "
                        "so that a quick run never overwrites the full results)")
    p.add_argument("--levels", default="1,2", help="comma-separated levels (default 1,2)")
    p.add_argument("--min-areas", type=int, default=2)
    p.add_argument("--max-areas", type=int, default=12)
    p.add_argument("--runs", type=int, default=5, help="fresh-process runs per cell (default 5)")
    p.add_argument("--engines", default=",".join(default_engines()),
                   help=f"comma-separated (default {','.join(default_engines())})")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--cell-limit", type=float, default=60.0, help="seconds per run before an engine is dropped")
    p.add_argument("--explicit-limit", type=float, default=20.0,
                   help="seconds per run for the explicit engine and the oracle")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _ints(text: str, what: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise OptionError(f"{what} must be comma-separated integers, got {text!r}") from None


def run_table1_command(args: argparse.Namespace) -> int:
    from ..bench.table1 import ENGINES, Table1Config, markdown, run_table1, write_outputs

    levels = _ints(args.levels, "--levels")
    if not levels or any(lv not in (1, 2) for lv in levels):
        raise OptionError(f"--levels must name levels 1 and/or 2, got {args.levels!r}")
    engines = tuple(e.strip() for e in args.engines.split(",") if e.strip())
    unknown = [e for e in engines if e not in ENGINES]
    if unknown or not engines:
        raise OptionError(f"unknown engine(s) {unknown}; choose from {', '.join(ENGINES)}")
    lo, hi, runs = args.min_areas, args.max_areas, args.runs
    cell_limit, explicit_limit = args.cell_limit, args.explicit_limit
    if args.quick:
        hi, runs, cell_limit, explicit_limit = min(hi, 5), 1, min(cell_limit, 30.0), min(explicit_limit, 10.0)
    if not 1 <= lo <= hi:
        raise OptionError(f"need 1 <= --min-areas <= --max-areas, got {lo} and {hi}")
    from .limits import at_least, seconds

    at_least("--runs", runs, 1)
    if seconds("--cell-limit", cell_limit) is None or seconds("--explicit-limit", explicit_limit) is None:
        raise OptionError("--cell-limit and --explicit-limit must be finite: an engine that misses one is dropped")
    out = args.out if args.out is not None else QUICK_RESULTS if args.quick else FULL_RESULTS
    cfg = Table1Config(out_dir=Path(out), levels=levels, areas=tuple(range(lo, hi + 1)),
                       engines=engines, runs=runs, seed=args.seed, cell_limit=cell_limit,
                       explicit_limit=explicit_limit)
    total = len(levels) * len(cfg.areas) * len(engines) * runs
    bar = None
    if not args.quiet and sys.stderr.isatty():  # a redirected stderr gets no bar
        from tqdm import tqdm

        bar = tqdm(total=total, unit="run", file=sys.stderr)

    def progress(label: str) -> None:
        if bar is not None:
            bar.set_description(label)
            bar.update(1)

    try:
        data = run_table1(cfg, progress)
    finally:
        if bar is not None:
            bar.close()
    paths = write_outputs(data, cfg.out_dir)
    print(markdown(data))
    print(f"written: {', '.join(str(p) for p in (cfg.out_dir / 'table1.json', *paths.values()))}")
    return 0


def _check_scheduler(scheduler: str) -> None:
    """'local', 'serial' or an address Dask can parse (``tcp://HOST:PORT``), before any run starts."""
    if scheduler in ("local", "serial"):
        return
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        parse_host_port(parse_address(scheduler)[1])
    except (ValueError, TypeError) as exc:
        raise OptionError(
            f"--scheduler {scheduler}: not 'local', 'serial' or a Dask scheduler address such as "
            f"tcp://127.0.0.1:8786 ({exc})"
        ) from None


def _check_out_folder(out: Path) -> None:
    """``--out`` must be a folder that can be made and written, known before the campaign's runs."""
    if out.exists() and not out.is_dir():
        raise OptionError(f"--out {out}: not a folder")
    parent = out
    while not parent.exists():  # the nearest folder that exists is where the new ones are made
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise OptionError(f"--out {out}: cannot write there ({parent} is not a writable folder)")


def run_campaign_command(args: argparse.Namespace) -> int:
    from ..bench.campaign import run_campaign, text_report, write_campaign
    from ..errors import OptionRangeError
    from .limits import at_least

    at_least("--runs", args.runs, 1)
    at_least("--workers", args.workers, 1)
    at_least("--seed", args.seed, 0)  # run i's seed + i seeds numpy's generator: never negative
    if args.runs > MAX_RUNS:
        raise OptionRangeError("--runs", args.runs, f"at most {MAX_RUNS:,} (a campaign keeps every run's record)")
    if args.workers > MAX_WORKERS:  # each one a process of the local cluster
        raise OptionRangeError("--workers", args.workers, f"at most {MAX_WORKERS} (each is a process)")
    _check_scheduler(args.scheduler)
    _check_out_folder(Path(args.out))
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=args.runs, unit="run", file=sys.stderr)
    report = run_campaign(args.world, args.runs, args.seed, scheduler=args.scheduler,
                          workers=args.workers, engine=args.engine,
                          progress=(lambda n: bar.update(1)) if bar is not None else None)
    if bar is not None:
        bar.close()
    paths = write_campaign(report, Path(args.out))
    if args.format == "json":
        print(json.dumps(report["statistics"], indent=2))
    else:
        print(text_report(report))
        print(f"written: {', '.join(str(p) for p in paths.values())}")
    return 0
