"""``gravitas simulate``: one seeded simulated survey mission of a world file.

``gravitas simulate WORLD.json --seed S --out DIR [--engine NAME] [--quiet]``
runs the GRAVITAS loop in the simulated community and writes ``DIR/log.jsonl``
(every variable and decision), ``DIR/summary.json`` and ``DIR/mission.png``
(the paper's panels). A progress bar runs on stderr unless ``--quiet``.
Exit codes: 0 the mission ended as planned (rendezvous reached, or the plan
completed when the rendezvous is optional), 1 it did not (aborted, energy
depleted, time limit), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys


def register(sub) -> None:
    s = sub.add_parser("simulate", help="simulate a survey mission with GRAVITAS re-planning")
    s.add_argument(
        "world",
        help="a world file: a gravitas-survey/1 mission plus the sea (see gravitas_smt.sim.world)",
    )
    s.add_argument("--seed", type=int, default=0, help="seed of the random currents (default 0)")
    s.add_argument(
        "--out", required=True, help="folder for log.jsonl, summary.json and mission.png"
    )
    s.add_argument(
        "--engine", default=None, help="planning engine (default: the world's, else explicit)"
    )
    s.add_argument("--quiet", action="store_true", help="no progress bar, no summary on stdout")
    s.add_argument(
        "--format", choices=("text", "json"), default="text", help="how the summary is printed"
    )
    s.add_argument("--no-pictures", action="store_true", help="skip mission.png")
    s.set_defaults(func=cmd_simulate)


def _text(d: dict) -> str:
    times = d["planner_seconds"]
    lines = [
        f"{d['world']} seed {d['seed']}: {d['outcome']} at t={d['sim_time']:.0f} s (simulated)",
        f"  areas surveyed: {', '.join(d['areas_surveyed']) or 'none'}; objects found: "
        f"{', '.join(d['objects_found']) or 'none'}",
        f"  lambda achieved {d['lambda_achieved']} (initial plan expected {d['lambda_expected']}); "
        f"energy used {d['energy_used']:.0f}, left {d['energy_left']:.0f}; "
        f"learned scales {d['scales']}",
        f"  planner calls: {len(times)}, seconds: "
        f"{', '.join(f'{t:.3f}' for t in times)} ({d['engine']})",
    ]
    for r in d["replans"]:
        lines.append(
            f"  re-plan at t={r['time']:.0f} s ({r['seconds']:.3f} s, {r['status']}): {r['reason']}"
        )
    return "\n".join(lines)


def cmd_simulate(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from ..errors import OptionError
    from ..planning import engine_names
    from ..sim.run import simulate
    from ..sim.world import load_world
    from .limits import at_least

    at_least("--seed", args.seed, 0)  # numpy's generators take no negative seed
    from ..gtn.load import is_gtn_target

    if is_gtn_target(args.world):
        raise OptionError(f"{args.world}: a GTN: `gravitas simulate` flies a survey mission or world file "
                          "(gravitas-survey/1); `gravitas plan` plans a GTN")
    world = load_world(args.world)
    if args.engine is not None and args.engine not in engine_names():
        raise OptionError(
            f"unknown engine {args.engine!r}; choose one of {', '.join(engine_names())}"
        )
    engine = args.engine or world.simulation.engine
    if engine not in engine_names():
        raise OptionError(
            f"{args.world}: simulation.engine {engine!r} is not one of {', '.join(engine_names())}"
        )
    world = replace(world, simulation=replace(world.simulation, engine=engine))
    bar = None
    progress = None
    if not args.quiet and sys.stderr.isatty():  # a redirected stderr gets no bar (as check and plan)
        from tqdm import tqdm

        m = world.mission
        estimate = min(world.simulation.max_time, m.energy / max(m.energy_per_meter, 1) / 1.5)
        bar = tqdm(
            total=round(estimate), unit=" sim s", file=sys.stderr, leave=False, dynamic_ncols=True
        )

        def progress(t: float, _end: float) -> None:
            bar.n = min(round(t), bar.total)
            bar.refresh()

    try:
        summary = simulate(
            world,
            args.seed,
            args.out,
            engine=engine,
            progress=progress,
            pictures=not args.no_pictures,
        )
    finally:
        if bar is not None:
            bar.close()
    d = summary.as_dict()
    if not args.quiet:
        print(json.dumps(d, indent=2) if args.format == "json" else _text(d))
    ok = summary.rendezvous or (
        summary.outcome == "plan complete" and world.mission.rendezvous != "required"
    )
    return 0 if ok else 1
