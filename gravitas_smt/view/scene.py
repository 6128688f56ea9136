"""What a viewer page shows, read from a target: a run folder, a mission file (and plan), a campaign.

:func:`load_scene` decides what ``target`` is and reads it into a
:class:`Scene`: the world to draw and, for a run, the track, the energy, every
plan in force with its expected energy curve and smoothed path, and every
planning decision with its trigger and the planner's answer; for a mission
with a plan, the plan replayed on the model (:func:`~gravitas_smt.mission.validate.validate`:
nothing is shown as a plan that was not); for a campaign, its runs and
statistics. Anything else is an :class:`~gravitas_smt.errors.InputError`
naming the target and what was expected of it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError, OptionError
from ..mission.plan import plan_from_json, plan_to_json
from ..mission.spec import mission_from_dict
from ..mission.validate import validate
from ..result import claimed_mismatch
from ..sim.log import read_log
from ..sim.planned import planned_energy, planned_path
from ..sim.vehicle import VehicleParams
from ..sim.world import World, load_world, world_from_dict

#: a run's track keeps a point every this many metres (the log has one per time step)
TRACK_STEP_M = 5.0
#: and its energy a sample every this many seconds
ENERGY_STEP_S = 20.0
#: at most this many track points on a page (a long run's track is thinned evenly)
TRACK_MAX = 6000

#: trigger categories of a planning decision, in legend order: (key, words on the page)
TRIGGERS = (
    ("initial", "initial plan"),
    ("area", "end of an area"),
    ("energy", "energy deviation: the plan no longer validates"),
    ("invalid", "the plan no longer validates"),
    ("goal", "new goal"),
    ("hostile", "a hostile: the plan no longer validates near it"),
    ("goals", "the Goals Manager relaxed the goals (no valid plan)"),
    ("other", "other"),
)


def trigger_of(reason: str) -> str:
    """The category of a decision's reason, as the GRAVITAS loop words it.

    >>> trigger_of("end of survey area LL"), trigger_of("new goal: N1")
    ('area', 'goal')
    >>> trigger_of("plan no longer validates (UR lane 20): transit to final needs 3555 energy, 3334 left")
    'energy'
    """
    if reason.startswith("initial plan"):
        return "initial"
    if reason.startswith("end of survey area") or "fully covered" in reason:
        return "area"
    if "hostile" in reason:
        return "hostile"
    if "no longer validates" in reason:
        return "energy" if "energy" in reason.split(":", 1)[-1] else "invalid"
    if reason.startswith("new goal"):
        return "goal"
    return "other"


@dataclass(frozen=True, slots=True)
class Decision:
    """One call of the planner (or of the Goals Manager) during a run, and what came of it."""

    time: float
    position: tuple[float, float]
    kind: str  # "plan", "replan" or "goals"
    reason: str
    trigger: str
    engine: str
    status: str
    lambda_expected: int | None
    lambda_enacted: int | None
    seconds: float | None
    outcome: str
    plan_index: int | None  # the plan in force it started, None when no plan came of it


@dataclass(frozen=True, slots=True)
class PlanInForce:
    """A plan enacted or kept at ``time``, in force until the next one (or the end)."""

    time: float
    steps: tuple[dict[str, Any], ...]
    committed: dict[str, Any] | None
    lambda_: int | None
    outcome: str
    scale: int
    planned: tuple[tuple[float, float], ...]  # (time, energy left) it expects
    path: tuple[tuple[float, float], ...]  # the smoothed path it asks for


@dataclass(frozen=True, slots=True)
class Run:
    summary: dict[str, Any]
    track: tuple[tuple[float, float, float], ...]  # (time, x, y)
    energy: tuple[tuple[float, float], ...]  # (time, energy left)
    plans: tuple[PlanInForce, ...]
    decisions: tuple[Decision, ...]
    learned: tuple[tuple[float, int, str], ...]  # (time, scale %, area)
    found: tuple[tuple[float, str], ...]  # (time, object)
    end: float


@dataclass(frozen=True, slots=True)
class Scene:
    """Everything one page shows."""

    kind: str  # "run", "mission" or "campaign"
    title: str
    source: str
    world: World | None
    level: int = 2
    run: Run | None = None
    plan: PlanInForce | None = None  # a mission's plan, replayed
    plan_note: str = ""
    campaign: dict[str, Any] | None = None
    notes: tuple[str, ...] = field(default=())


def load_scene(
    target: str | Path, plan: str | Path | None = None, world: str | Path | None = None,
    level: int | None = None,
) -> Scene:
    """Read ``target`` (a run folder, a campaign folder or file, a mission or world file)."""
    p = Path(target)
    if p.is_dir() and (plan is not None or level is not None):
        raise OptionError("--plan and --level go with a mission file, not with a folder")
    if p.is_dir():
        if (p / "summary.json").is_file() and (p / "log.jsonl").is_file():
            return _run_scene(p, world)
        if (p / "campaign.json").is_file():
            return _campaign_scene(p / "campaign.json", world)
        raise InputError(
            f"{p}: not a simulation folder (summary.json and log.jsonl, as `gravitas simulate "
            "--out` writes) nor a campaign folder (campaign.json)"
        )
    if not p.is_file():
        what = "not a regular file (a device or a pipe)" if p.exists() else "no such file or folder"
        raise InputError(f"{p}: {what}")
    gtn = f"{p}: a GTN: `gravitas view` draws survey missions and worlds (a map), runs and campaigns; " \
          "`gravitas plan` plans a GTN"
    if p.suffix in (".toml", ".py"):
        raise InputError(gtn)
    if p.suffix.lower() == ".csp":
        raise InputError(f"{p}: a CSP# model: `gravitas view` draws survey missions and worlds (a map), runs and "
                         "campaigns; `gravitas check` checks a model")
    data = _json(p)
    if isinstance(data, dict) and str(data.get("format", "")).startswith("gravitas-gtn/"):
        raise InputError(gtn)
    if isinstance(data, dict) and "runs" in data and "statistics" in data:
        return _campaign_scene(p, world)
    if isinstance(data, dict) and "format" in data:
        if world is not None:
            raise OptionError("--world goes with a run or campaign folder, not with a mission file")
        if level is not None and plan is None:
            raise OptionError("--level goes with --plan")
        return _mission_scene(p, data, plan, level)
    raise InputError(
        f"{p}: not a mission or world file (a JSON object with \"format\": \"gravitas-survey/1\"), "
        "a campaign.json, a simulation folder or a campaign folder"
    )


def _json(p: Path) -> Any:
    from ..io import read_json  # limits on size and depth, a BOM allowed

    return read_json(p)


# ---------------------------------------------------------------- a mission file


def _mission_scene(p: Path, data: dict[str, Any], plan: str | Path | None, level: int | None) -> Scene:
    w = world_from_dict(data, str(p))
    title = w.mission.name or p.stem
    if plan is None:
        return Scene("mission", title, str(p), w, level or w.simulation.level)
    pdata = _json(Path(plan))
    lv = level or (pdata.get("level") if isinstance(pdata, dict) else None) or w.simulation.level
    if lv not in (1, 2):
        raise InputError(f"{plan}: level must be 1 or 2, got {lv!r}")
    steps = plan_from_json(pdata, w.mission, lv, str(plan))
    v = validate(w.mission, lv, steps)
    claim = claimed_mismatch(pdata, {"lambda": v.lambda_, "energy_used": v.energy_used}) if v.ok else None
    if v.ok and claim is None:
        note = f"replayed on the level {lv} model: valid, Λ {v.lambda_}"
    else:
        note = f"replayed on the level {lv} model: NOT VALID, {claim or v.reason}"
    speed = VehicleParams().cruise_speed
    js = plan_to_json(steps)
    pif = PlanInForce(
        0.0,
        tuple(js),
        None,
        v.lambda_ if v.ok else None,
        "valid" if v.ok and claim is None else "not valid",
        w.mission.consumption_scale_percent,
        tuple(planned_energy(w.mission, lv, steps, 0.0, speed)) if v.ok else (),
        _path(w, w.mission.start, js),
    )
    return Scene("mission", title, str(p), w, lv, plan=pif, plan_note=note)


def _path(w: World, position, steps) -> tuple[tuple[float, float], ...]:
    pts = planned_path(w, position, steps)
    return tuple((round(float(x), 1), round(float(y), 1)) for x, y in pts)


# ---------------------------------------------------------------- a run folder


def _world_of(folder: Path, world: str | Path | None) -> World:
    if world is not None:
        return load_world(world)
    wp = folder / "world.json"
    if not wp.is_file():
        raise InputError(
            f"{folder}: no world.json (runs written before the viewer existed lack it); "
            "name the world file with --world FILE"
        )
    return world_from_dict(_json(wp), str(wp))


def _run_scene(folder: Path, world: str | Path | None) -> Scene:
    w = _world_of(folder, world)
    summary = _json(folder / "summary.json")
    if not isinstance(summary, dict) or "sim_time" not in summary:
        raise InputError(f"{folder / 'summary.json'}: not a run summary (no sim_time)")
    try:
        records = read_log(folder / "log.jsonl")
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{folder / 'log.jsonl'}: not a run log: {exc}") from None
    speed = VehicleParams().cruise_speed
    track: list[tuple[float, float, float]] = []
    energy: list[tuple[float, float]] = []
    found: list[tuple[float, str]] = []
    x = y = None
    last_e = -math.inf
    final_e: tuple[float, float] | None = None
    plans: list[PlanInForce] = []
    decisions: list[Decision] = []
    learned: list[tuple[float, int, str]] = []
    n = 0
    try:
        for r in records:
            n += 1
            var = r.get("var")
            if var is not None:
                t = r["t"]
                if var == "NAV_X":
                    x = r["val"]
                elif var == "NAV_Y" and x is not None:
                    y = r["val"]
                    if not track or math.hypot(x - track[-1][1], y - track[-1][2]) >= TRACK_STEP_M:
                        track.append((t, round(x, 1), round(y, 1)))
                elif var == "ENERGY_LEFT":
                    final_e = (t, round(r["val"], 1))
                    if t - last_e >= ENERGY_STEP_S:
                        energy.append(final_e)
                        last_e = t
                elif var == "SONAR_CONTACT":
                    name = dict(p.split("=", 1) for p in str(r["val"]).split(",")).get("name")
                    if name:
                        found.append((t, name))
                continue
            kind = r.get("decision")
            here = (track[-1][1], track[-1][2]) if track else tuple(map(float, w.mission.start))
            if kind == "learn":
                learned.append((r["time"], r["scale"], r["area"]))
            elif kind in ("plan", "replan"):
                index = None
                if r.get("plan") is not None:
                    steps = ([r["committed"]] if r.get("committed") else []) + list(r["plan"])
                    if r.get("committed"):  # mid-survey: on to the area's exit, then the plan
                        exit_corner = tuple(r["model"]["start"])
                        path = ((round(here[0], 1), round(here[1], 1)),) + _path(w, exit_corner, r["plan"])
                    else:
                        path = _path(w, here, steps)
                    plans.append(
                        PlanInForce(
                            r["time"],
                            tuple(steps),
                            r.get("committed"),
                            r.get("lambda_enacted"),
                            r.get("outcome", ""),
                            r.get("scale", 100),
                            tuple(tuple(p) for p in r.get("planned_energy") or _replanned(r, w, speed)),
                            path,
                        )
                    )
                    index = len(plans) - 1
                decisions.append(
                    Decision(
                        r["time"], here, kind, r.get("reason", ""), trigger_of(r.get("reason", "")),
                        r.get("engine", ""), r.get("status", ""), r.get("lambda_expected"),
                        r.get("lambda_enacted"), r.get("wall", {}).get("planner_seconds"),
                        r.get("outcome", ""), index,
                    )
                )
            elif kind == "goals":
                relaxed = "; ".join(r.get("relaxed") or [])
                conflict = ", ".join(r.get("minimal_conflict") or []) or "none found"
                decisions.append(
                    Decision(
                        r["time"], here, "goals", r.get("reason", ""), "goals", "goals manager",
                        "", None, None, r.get("wall", {}).get("goals_seconds"),
                        f"minimal conflict: {conflict}; relaxed: {relaxed}", None,
                    )
                )
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        raise InputError(
            f"{folder / 'log.jsonl'}: line {n} is not what gravitas simulate writes "
            f"({type(exc).__name__}: {exc})"
        ) from None
    if final_e is not None and energy[-1] != final_e:
        energy.append(final_e)
    if not track:
        raise InputError(f"{folder / 'log.jsonl'}: the log holds no navigation (NAV_X, NAV_Y)")
    end = float(summary["sim_time"])
    track = [p for p in track if p[0] <= end] or track[:1]  # the last posts come after the mission ended
    if len(track) > TRACK_MAX:
        step = math.ceil(len(track) / TRACK_MAX)
        track = track[::step] + ([track[-1]] if (len(track) - 1) % step else [])
    run = Run(summary, tuple(track), tuple(energy), tuple(plans), tuple(decisions),
              tuple(learned), tuple(found), end)
    title = f"{summary.get('world', folder.name)}, seed {summary.get('seed')}"
    return Scene("run", title, str(folder), w, w.simulation.level, run=run)


def _replanned(r: dict[str, Any], w: World, speed: float) -> list[tuple[float, float]]:
    """The planned curve of a log written before runs recorded it: recomputed from the model."""
    mission = mission_from_dict(r["model"])
    steps = plan_from_json(r["plan"], mission, w.simulation.level)
    now = r.get("energy_left") if r.get("committed") else None
    return planned_energy(mission, w.simulation.level, steps, r["time"], speed, now)


# ---------------------------------------------------------------- a campaign


def _campaign_scene(p: Path, world: str | Path | None) -> Scene:
    data = _json(p)
    if not isinstance(data, dict) or not isinstance(data.get("runs"), list) or "statistics" not in data:
        raise InputError(f"{p}: not a campaign file (no runs and statistics)")
    notes: list[str] = []
    w: World | None = None
    wpath = world or data.get("world")
    if wpath is not None:
        try:
            w = load_world(wpath)
        except InputError as exc:
            notes.append(f"the map is missing: the campaign's world file could not be read ({exc})")
    title = f"campaign of {len(data['runs'])} runs of {Path(str(data.get('world', p))).name}"
    return Scene("campaign", title, str(p), w, w.simulation.level if w else 2, campaign=data,
                 notes=tuple(notes))
