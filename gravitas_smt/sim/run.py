"""One simulated mission: ``simulate(world, seed) -> Summary``.

The community is built from the world (currents, vehicle, battery, sonar,
vessels, new goals, GRAVITAS, PID), run on the simulated clock until GRAVITAS
finishes the mission (or ``simulation.max_time``), and summarised. The
outcome is a pure function of the world and the seed (the planner's wall-clock
times aside), which is what the campaigns of many seeded runs rely on:
:func:`run_summary` returns the summary as a plain dict.

With ``out_dir`` the run writes ``log.jsonl`` (every variable and decision,
:mod:`.log`; each plan enacted or kept with its expected energy against time,
:mod:`.planned`), ``world.json`` (the world it ran in, for the viewer),
``summary.json`` and ``mission.png`` (the paper's panels and the energy,
:mod:`.plots`). The whole run is written into a hidden folder beside
``out_dir`` and switched into place at the end (:func:`_switch_in`), so a run
killed half-way never leaves a folder that mixes it with an earlier complete
run: the folder holds the old run or the new one. A folder that holds files
other than a run's is refused, as the switch replaces the folder.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import OptionError
from ..io import atomic_write_json, make_folder
from ..mission import geometry as g
from ..mission.plan import plan_from_json
from ..mission.spec import mission_from_dict
from .community import Community, Variable
from .contacts import Contacts
from .energy import Battery
from .environment import Currents, current_schedule
from .gravitas_app import Gravitas
from .log import RunLog
from .pid import MarinePID
from .planned import planned_energy
from .scenario import NewGoals
from .sonar import SideScanner
from .vehicle import SimMarine, VehicleParams
from .world import World, load_world, world_to_dict

#: fraction of the vehicle's tightest curvature the smoothed paths may use
CURVATURE_USE = 0.75
#: simulated seconds per chunk of the event loop (progress callbacks come between chunks)
CHUNK = 600.0
#: simulated seconds between the energy samples the pictures draw
ENERGY_EVERY = 20.0


@dataclass(frozen=True, slots=True)
class Snapshot:
    """The state at one decision: for the pictures."""

    time: float
    title: str
    position: tuple[float, float]
    plan: tuple[dict[str, Any], ...]
    model_areas: tuple[str, ...]
    trail_length: int
    coverage: Any  # a copy of the sonar grid
    found: tuple[str, ...] = ()
    done: tuple[str, ...] = ()
    planned: tuple[tuple[float, float], ...] = ()  # the energy left the plan expects, against time


@dataclass(frozen=True, slots=True)
class Summary:
    """What one run achieved; :meth:`as_dict` is its JSON form."""

    world: str
    seed: int
    engine: str
    outcome: str
    rendezvous: bool
    areas_surveyed: tuple[str, ...]
    lambda_achieved: int
    lambda_expected: int | None
    initial_plan: tuple[dict[str, Any], ...]
    energy_used: float
    energy_left: float
    scales: tuple[int, ...]
    replans: tuple[dict[str, Any], ...]
    planner_seconds: tuple[float, ...]
    objects_found: tuple[str, ...]
    strong_currents: tuple[tuple[float, float], ...]
    sim_time: float
    log_lines: int
    log_digest: str
    snapshots: tuple[Snapshot, ...] = field(default=(), compare=False, repr=False)
    trail: tuple[tuple[float, float], ...] = field(default=(), compare=False, repr=False)
    #: (time, energy left) every ``ENERGY_EVERY`` seconds, and (time, scale %) at each area's end
    energy_trace: tuple[tuple[float, float], ...] = field(default=(), compare=False, repr=False)
    learned: tuple[tuple[float, int], ...] = field(default=(), compare=False, repr=False)

    def as_dict(self) -> dict[str, Any]:
        return {
            "world": self.world,
            "seed": self.seed,
            "engine": self.engine,
            "outcome": self.outcome,
            "rendezvous": self.rendezvous,
            "areas_surveyed": list(self.areas_surveyed),
            "lambda_achieved": self.lambda_achieved,
            "lambda_expected": self.lambda_expected,
            "initial_plan": list(self.initial_plan),
            "energy_used": round(self.energy_used, 3),
            "energy_left": round(self.energy_left, 3),
            "scales": list(self.scales),
            "replans": list(self.replans),
            "planner_seconds": list(self.planner_seconds),
            "objects_found": list(self.objects_found),
            "strong_currents": [list(c) for c in self.strong_currents],
            "sim_time": round(self.sim_time, 3),
            "log_lines": self.log_lines,
            "log_digest": self.log_digest,
        }


def simulate(
    world: World | str | os.PathLike,
    seed: int = 0,
    out_dir: str | os.PathLike | None = None,
    *,
    engine: str | None = None,
    progress: Callable[[float, float], None] | None = None,
    pictures: bool = True,
) -> Summary:
    """Run one seeded mission of ``world``; write its log and pictures to ``out_dir`` if given.

    ``progress(sim_time, max_time)`` is called between chunks of simulated time.

    >>> import pathlib
    >>> s = simulate(pathlib.Path(__file__).parents[2] / "examples/worlds/tiny.json", seed=1)
    >>> s.outcome, s.areas_surveyed, s.rendezvous
    ('rendezvous reached', ('A',), True)
    """
    if not isinstance(world, World):
        world = load_world(world)
    if out_dir is None:
        return _simulate(world, seed, None, engine, progress, pictures)
    final = Path(out_dir)
    _check_run_folder(final)
    make_folder(final.parent, final)
    try:
        stage = Path(tempfile.mkdtemp(dir=final.parent, prefix=f".{final.name}.new-"))
    except OSError as exc:  # name the folder asked for, not the staging folder's made-up name
        raise OSError(exc.errno, exc.strerror, str(final)) from None
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(stage, 0o777 & ~mask)  # mkdtemp makes 0700; the folder gets the usual permissions
    try:
        summary = _simulate(world, seed, stage, engine, progress, pictures)
        _switch_in(stage, final)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return summary


#: the files a run writes into its folder, and ``view.html``, the page ``gravitas view DIR`` writes there by default:
#: a new run replaces it with the rest (it drew the old run), so the README's ``simulate ... --out run12 && gravitas
#: view run12`` runs again (the page had made the folder "hold files that are not a run's")
RUN_FILES = frozenset({"log.jsonl", "world.json", "summary.json", "mission.png", "view.html"})


def _check_run_folder(final: Path) -> None:
    if final.exists() and not final.is_dir():
        raise OptionError(f"--out {final}: not a folder")
    if final.is_dir():
        other = sorted(p.name for p in final.iterdir() if p.name not in RUN_FILES)
        if other:
            raise OptionError(
                f"--out {final}: holds files that are not a run's ({', '.join(other[:5])}); "
                "a run replaces its folder as a whole: choose a new or empty folder"
            )


def _switch_in(stage: Path, final: Path) -> None:
    """Put the finished run in ``stage`` at ``final``: two renames, the old run removed after."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        final.rename(old)
    stage.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _simulate(world: World, seed: int, out_dir: Path | None, engine, progress, pictures) -> Summary:
    sim = world.simulation
    mission = world.mission
    dt = sim.time_step
    params = VehicleParams()
    out = Path(out_dir) if out_dir is not None else None
    log = RunLog(out / "log.jsonl" if out is not None else None)
    complete = False
    try:
        db = Community()
        db.observe(log.variable)
        trail: list[tuple[float, float]] = []
        snapshots: list[Snapshot] = []
        schedule = current_schedule(world.currents, sim.max_time, seed)
        all_areas = list(mission.areas) + [ng.area for ng in world.new_goals]
        sonar = SideScanner(all_areas, world.objects, sim.sonar_range, sim.coverage_cell, 0.5 / dt)

        def decision(record: dict[str, Any]) -> None:
            if record.get("plan") is not None and "model" in record:
                record["planned_energy"] = _planned(record, sim.level, params.cruise_speed)
            log.decision(record)
            if record.get("plan") is not None and record["decision"] in ("plan", "replan"):
                title = (
                    "initial plan"
                    if record["decision"] == "plan"
                    else f"re-plan at t={record['time']:.0f} s"
                )
                if (
                    record.get("outcome") == "kept the current plan"
                    and record["decision"] == "replan"
                ):
                    title += " (plan kept)"
                snap = _snap(record["time"], title, app, record, trail, sonar)
                planned = tuple(map(tuple, record.get("planned_energy", ())))
                snapshots.append(replace(snap, planned=planned))

        app = Gravitas(
            world,
            decision,
            CURVATURE_USE * params.max_curvature,
            engine,
            1.0 / dt,
            speed=params.cruise_speed,
        )
        nav: dict[str, float] = {}

        energy: list[tuple[float, float]] = []

        def track(var: Variable) -> None:
            if var.name == "ENERGY_LEFT" and (not energy or var.time - energy[-1][0] >= ENERGY_EVERY):
                energy.append((var.time, float(var.value)))
            elif var.name in ("NAV_X", "NAV_Y"):
                nav[var.name] = float(var.value)
                if var.name == "NAV_Y" and (
                    not trail
                    or math.hypot(nav["NAV_X"] - trail[-1][0], nav["NAV_Y"] - trail[-1][1]) >= 5.0
                ):
                    trail.append((nav["NAV_X"], nav["NAV_Y"]))

        db.observe(track)
        battery = Battery(mission.energy, mission.energy_per_meter, 0.5 / dt)
        for member in (
            Currents(world.currents, schedule, 0.5 / dt),
            SimMarine(mission.start, sim.heading, params, 1.0 / dt),
            battery,
            sonar,
            Contacts(world.vessels, 0.1),
            NewGoals(world.new_goals, 0.5 / dt),
            app,
            MarinePID(1.0 / dt, params.thrust_factor),
        ):
            db.add(member)
        while not app.finished and db.time < sim.max_time:
            db.run_until(min(sim.max_time, db.time + CHUNK))
            if progress is not None:
                progress(db.time, sim.max_time)
        if not app.finished:
            app._finish("time limit")
        db.run_until(db.time + 2 * dt)  # deliver the last posts
        end_title = f"mission end at t={app.finish_time:.0f} s: {app.outcome}"
        snapshots.append(_snap(db.time, end_title, app, {"plan": []}, trail, sonar))
        lam = app.rewards - sum(
            g.cost(mission, math.ceil(max(0.0, e) - 1e-9)) for e in app.move_energies
        )
        planner = tuple(
            r["wall"]["planner_seconds"]
            for r in log.decisions
            if "planner_seconds" in r.get("wall", {})
        )
        summary = Summary(
            world=mission.name or str(world.source),
            seed=seed,
            engine=app.engine,
            outcome=app.outcome,
            rendezvous=app.rendezvous_reached,
            areas_surveyed=tuple(app.done),
            lambda_achieved=lam,
            lambda_expected=app.initial["lambda"] if app.initial else None,
            initial_plan=tuple(app.initial["plan"]) if app.initial else (),
            energy_used=battery.used,
            energy_left=battery.left,
            scales=tuple(app.scales),
            replans=tuple(app.replans),
            planner_seconds=planner,
            objects_found=tuple(sonar.found),
            strong_currents=schedule,
            sim_time=app.finish_time if app.finish_time is not None else db.time,
            log_lines=log.lines,
            log_digest=log.hexdigest(),
            snapshots=tuple(snapshots),
            trail=tuple(trail),
            energy_trace=tuple(energy) + ((db.time, battery.left),),
            learned=tuple((r["time"], r["scale"]) for r in log.decisions if r["decision"] == "learn"),
        )
        complete = True
    finally:
        log.close(keep=complete)
    if out is not None:
        atomic_write_json(out / "world.json", world_to_dict(world))
        atomic_write_json(out / "summary.json", summary.as_dict())
        if pictures:
            from .plots import draw_panels

            draw_panels(world, summary, out / "mission.png")
    return summary


def _planned(record: dict[str, Any], level: int, speed: float) -> list[list[float]]:
    """The plan's expected energy left against time (:mod:`.planned`), for the viewers."""
    mission = mission_from_dict(record["model"])
    steps = plan_from_json(record["plan"], mission, level)
    now = record.get("energy_left") if record.get("committed") else None  # mid-survey: finish it
    pts = planned_energy(mission, level, steps, record["time"], speed, now)
    return [[t, e] for t, e in pts]


def _snap(
    t: float, title: str, app: Gravitas, record: dict[str, Any], trail: list, sonar: SideScanner
) -> Snapshot:
    pos = app.position if "NAV_X" in app.nav else tuple(map(float, app.base.start))
    areas = tuple(a["name"] for a in record.get("model", {}).get("areas", []))
    return Snapshot(
        t,
        title,
        pos,
        tuple(record.get("plan") or ()),
        areas,
        len(trail),
        sonar.coverage.grid.copy(),
        tuple(sonar.found),
        tuple(app.done),
    )


def without_wall_clock(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary dict without its wall-clock measurements (planner seconds).

    What remains is a pure function of (world, seed, engine): two runs, on any
    executor, give equal dicts. Compare campaign results this way.

    >>> d = {"seed": 1, "planner_seconds": [0.2], "replans": [{"time": 5, "seconds": 0.1}]}
    >>> without_wall_clock(d)
    {'seed': 1, 'replans': [{'time': 5}]}
    """
    out = {k: v for k, v in summary.items() if k != "planner_seconds"}
    if "replans" in out:
        out["replans"] = [{k: v for k, v in r.items() if k != "seconds"} for r in out["replans"]]
    return out


def run_summary(
    world: World | str | os.PathLike, seed: int, engine: str | None = None
) -> dict[str, Any]:
    """``simulate(world, seed).as_dict()``: a pure function of (world, seed) for campaigns.

    Nothing is written; the summary holds the log's digest.
    """
    return simulate(world, seed, None, engine=engine, pictures=False).as_dict()
