"""World files: a mission file plus what the simulated sea holds.

A world file is a ``gravitas-survey/1`` mission file (read by
:func:`gravitas_smt.mission.spec.mission_from_dict`, which ignores fields it
does not know) with these optional top-level fields, all checked here and
reported with :class:`~gravitas_smt.errors.MissionError` naming the field:

- ``objects``: objects of interest on the sea floor, ``{"name", "position": [x, y]}``.
- ``vessels``: surface vessels, ``{"name", "side": "friendly"|"hostile",
  "position": [x, y], "velocity": [vx, vy]}`` (m/s, default still).
- ``currents``: ``{"ambient": [vx, vy], "strong": {"chance", "factor", "period",
  "duration": [lo, hi], "drift": [vx, vy]}, "scripted": [{"start", "duration"}]}``.
  At the start of each ``period`` seconds a strong current begins with
  probability ``chance`` (the paper's 20 %) at a random moment of the period,
  lasts a random time in ``duration`` and multiplies consumption by ``factor``
  (the paper's doubling); ``scripted`` currents happen whatever the seed.
- ``reporting``: ``{"acoustic_range", "surface_margin"}`` metres. Hostiles keep
  the mission's ``hostile_radius`` (the paper's 3 units) from a surfacing vehicle.
- ``simulation``: ``{"time_step", "max_time", "level", "engine", "planner_timeout",
  "depth", "heading", "sonar_range", "coverage_cell", "coverage_complete"}``;
  ``max_time`` is at most 10^7 s and, with strong currents, at most 10^6 of their periods.
- ``new_goals``: areas that appear during the mission, ``{"time", "area": {...}}``
  with an area object as in ``areas``.

Any other top-level field than these and the mission's (and ``description``, free text) is an error, as is a
sonar grid past :data:`MAX_COVERAGE_CELLS` cells or a swath past :data:`MAX_SWATH_SAMPLES` samples.

>>> w = world_from_dict({"format": "gravitas-survey/1", "start": [0, 0], "final": [0, 0],
...     "energy": 10,
...     "areas": [{"name": "A", "origin": [0, 0], "width": 5, "height": 5, "reward": 1}],
...     "currents": {"strong": {"chance": 0.5}}})
>>> w.currents.chance, w.currents.factor, w.simulation.time_step
(0.5, 2.0, 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import MissionError
from ..mission.spec import Area, FieldReader, Mission, mission_from_dict

XY = tuple[float, float]

#: longest simulated mission, seconds (116 days; the default is 200,000 s): the sea is drawn up to it
MAX_SIM_TIME = 1e7
#: most periods of strong currents drawn up front (simulation.max_time / currents.strong.period)
MAX_CURRENT_PERIODS = 1_000_000
#: most cells of the sonar's coverage grid (one byte each; the case study's has 264,000): a far area or a tiny
#: ``coverage_cell`` had asked numpy for terabytes
MAX_COVERAGE_CELLS = 50_000_000
#: most samples across one sonar swath (``4 * sonar_range / coverage_cell``; the default 12)
MAX_SWATH_SAMPLES = 100_000
#: the top-level fields of a world file: a mission's (``mission.spec``) and the sea's; any other is an error
MISSION_FIELDS = frozenset({
    "format", "name", "description", "start", "final", "energy", "energy_per_meter", "consumption_scale_percent",
    "r_energy", "e_energy", "reward_rendezvous", "rendezvous", "lane_spacing", "areas", "obstacles", "hostiles",
    "obstacle_clearance", "hostile_radius", "report"})
WORLD_FIELDS = frozenset({"objects", "vessels", "currents", "reporting", "simulation", "new_goals"})


@dataclass(frozen=True, slots=True)
class WorldObject:
    name: str
    position: XY


@dataclass(frozen=True, slots=True)
class Vessel:
    name: str
    side: str  # "friendly" or "hostile"
    position: XY
    velocity: XY = (0.0, 0.0)

    def at(self, t: float) -> XY:
        return (self.position[0] + self.velocity[0] * t, self.position[1] + self.velocity[1] * t)


@dataclass(frozen=True, slots=True)
class Currents:
    ambient: XY = (0.0, 0.0)
    chance: float = 0.2
    factor: float = 2.0
    period: float = 1800.0
    duration: tuple[float, float] = (900.0, 5400.0)
    drift: XY = (0.0, 0.0)
    scripted: tuple[tuple[float, float], ...] = ()  # (start, duration)


@dataclass(frozen=True, slots=True)
class Reporting:
    acoustic_range: float = 1000.0
    surface_margin: float = 20.0


@dataclass(frozen=True, slots=True)
class Simulation:
    time_step: float = 1.0
    max_time: float = 200000.0
    level: int = 2
    engine: str = "explicit"
    planner_timeout: float = 5.0
    depth: float = 5.0
    heading: float = 0.0
    sonar_range: float = 15.0
    coverage_cell: float = 5.0
    coverage_complete: float = 0.99


@dataclass(frozen=True, slots=True)
class NewGoal:
    time: float
    area: Area


@dataclass(frozen=True, slots=True)
class World:
    """A mission and its sea: objects, vessels, currents, reporting and run settings."""

    mission: Mission
    objects: tuple[WorldObject, ...] = ()
    vessels: tuple[Vessel, ...] = ()
    currents: Currents = field(default_factory=Currents)
    reporting: Reporting = field(default_factory=Reporting)
    simulation: Simulation = field(default_factory=Simulation)
    new_goals: tuple[NewGoal, ...] = ()
    source: str = "<world>"


def load_world(path: str | Path) -> World:
    """Read and check a world file."""
    from ..io import read_json  # limits on size and depth, a BOM allowed

    return world_from_dict(read_json(path), str(path))


def world_from_dict(data: Any, source: str = "<world>") -> World:
    """Check a decoded world object; the mission part is checked by the mission loader."""
    mission = mission_from_dict(data, source)
    c = FieldReader(source)
    c.keys(data, set(MISSION_FIELDS | WORLD_FIELDS), "")  # a misspelt "simulaton" had been run with the defaults
    objects: list[WorldObject] = []
    for i, o in enumerate(c.lst(data.get("objects", []), "objects")):
        o = c.obj(o, f"objects[{i}]")
        objects.append(
            WorldObject(c.name(o, f"objects[{i}]"), c.pair(o, "position", f"objects[{i}]"))
        )
    vessels: list[Vessel] = []
    for i, v in enumerate(c.lst(data.get("vessels", []), "vessels")):
        where = f"vessels[{i}]"
        v = c.obj(v, where)
        side = v.get("side")
        if side not in ("friendly", "hostile"):
            raise c.fail(f"{where}.side", f"expected 'friendly' or 'hostile', got {side!r}")
        vessels.append(
            Vessel(
                c.name(v, where),
                side,
                c.pair(v, "position", where),
                c.pair(v, "velocity", where, (0.0, 0.0)),
            )
        )
    for what, items in (("objects", objects), ("vessels", vessels)):
        names = [x.name for x in items]
        if len(set(names)) != len(names):
            raise c.fail(what, "names must be unique")

    cur = c.obj(data.get("currents", {}), "currents")
    c.keys(cur, {"ambient", "strong", "scripted"}, "currents")
    strong = c.obj(cur.get("strong", {}), "currents.strong")
    c.keys(strong, {"chance", "factor", "period", "duration", "drift"}, "currents.strong")
    d = Currents()
    lo_hi = c.pair(strong, "duration", "currents.strong", d.duration)
    if not 0 < lo_hi[0] <= lo_hi[1]:
        raise c.fail("currents.strong.duration", "expected 0 < lo <= hi")
    scripted = []
    for i, s in enumerate(c.lst(cur.get("scripted", []), "currents.scripted")):
        s = c.obj(s, f"currents.scripted[{i}]")
        start = c.real(s, "start", -1.0, lo=0.0, where=f"currents.scripted[{i}]")
        length = c.real(s, "duration", -1.0, lo=0.0, where=f"currents.scripted[{i}]")
        if start < 0 or length <= 0:
            raise c.fail(f"currents.scripted[{i}]", "needs a start >= 0 and a duration > 0")
        scripted.append((start, length))
    currents = Currents(
        ambient=c.pair(cur, "ambient", "currents", d.ambient),
        chance=c.real(strong, "chance", d.chance, 0.0, 1.0, where="currents.strong"),
        factor=c.real(strong, "factor", d.factor, 1.0, where="currents.strong"),
        period=c.real(strong, "period", d.period, 1.0, where="currents.strong"),
        duration=lo_hi,
        drift=c.pair(strong, "drift", "currents.strong", d.drift),
        scripted=tuple(scripted),
    )

    rep = c.obj(data.get("reporting", {}), "reporting")
    c.keys(rep, {"acoustic_range", "surface_margin"}, "reporting")
    r = Reporting()
    reporting = Reporting(
        c.real(rep, "acoustic_range", r.acoustic_range, 0.0, where="reporting"),
        c.real(rep, "surface_margin", r.surface_margin, 0.0, where="reporting"),
    )

    sim = c.obj(data.get("simulation", {}), "simulation")
    s0 = Simulation()
    c.keys(sim, set(Simulation.__slots__), "simulation")
    level = sim.get("level", s0.level)
    if level not in (1, 2) or isinstance(level, bool):
        raise c.fail("simulation.level", f"expected 1 or 2, got {level!r}")
    engine = sim.get("engine", s0.engine)
    if not isinstance(engine, str):
        raise c.fail("simulation.engine", "expected an engine name")
    simulation = Simulation(
        time_step=c.real(sim, "time_step", s0.time_step, 0.05, 10.0, where="simulation"),
        max_time=c.real(sim, "max_time", s0.max_time, 1.0, MAX_SIM_TIME, where="simulation"),
        level=level,
        engine=engine,
        planner_timeout=c.real(sim, "planner_timeout", s0.planner_timeout, 0.001, where="simulation"),
        depth=c.real(sim, "depth", s0.depth, 0.0, 100.0, where="simulation"),
        heading=c.real(sim, "heading", s0.heading, 0.0, 360.0, where="simulation"),
        sonar_range=c.real(sim, "sonar_range", s0.sonar_range, 1.0, where="simulation"),
        coverage_cell=c.real(sim, "coverage_cell", s0.coverage_cell, 0.5, where="simulation"),
        coverage_complete=c.real(sim, "coverage_complete", s0.coverage_complete, 0.5, 1.0, where="simulation"),
    )

    if currents.chance > 0 and simulation.max_time / currents.period > MAX_CURRENT_PERIODS:
        raise c.fail("currents.strong.period", f"{currents.period:g} s gives more than {MAX_CURRENT_PERIODS:,} "
                     f"periods of strong currents to draw within simulation.max_time {simulation.max_time:g} s")

    goals: list[NewGoal] = []
    names = {a.name for a in mission.areas}
    for i, gdata in enumerate(c.lst(data.get("new_goals", []), "new_goals")):
        where = f"new_goals[{i}]"
        gdata = c.obj(gdata, where)
        t = c.real(gdata, "time", -1.0, lo=0.0, where=where)
        if t < 0:
            raise c.fail(f"{where}.time", "required field is missing")
        probe = dict(data)
        probe["areas"] = [c.obj(gdata.get("area"), f"{where}.area")]
        try:
            area = mission_from_dict(probe, source).areas[0]
        except MissionError as exc:
            raise c.fail(f"{where}.area{exc.field.removeprefix('areas[0]')}", exc.problem) from None
        if area.name in names:
            raise c.fail(f"{where}.area.name", f"duplicate area name {area.name!r}")
        names.add(area.name)
        goals.append(NewGoal(t, area))
    from .sonar import grid_of, swath_samples  # (sonar imports this module)

    _, _, nx, ny = grid_of([*mission.areas, *(g.area for g in goals)], simulation.coverage_cell)
    if nx * ny > MAX_COVERAGE_CELLS:
        raise c.fail("simulation.coverage_cell", f"cells of {simulation.coverage_cell:g} m give a coverage grid of "
                     f"{nx:,} x {ny:,} over the areas, more than {MAX_COVERAGE_CELLS:,} cells")
    if swath_samples(simulation.sonar_range, simulation.coverage_cell) > MAX_SWATH_SAMPLES:
        raise c.fail("simulation.sonar_range", f"{simulation.sonar_range:g} m each side takes more than "
                     f"{MAX_SWATH_SAMPLES:,} samples across the swath at coverage_cell {simulation.coverage_cell:g} m")
    return World(
        mission,
        tuple(objects),
        tuple(vessels),
        currents,
        reporting,
        simulation,
        tuple(goals),
        source,
    )


def world_to_dict(world: World) -> dict[str, Any]:
    """The world as a world file's JSON object: ``world_from_dict`` reads it back to an equal world.

    A run folder keeps it (``world.json``) so that the viewer can draw the sea
    the run was simulated in, whatever became of the file it came from.
    """
    c, r, s = world.currents, world.reporting, world.simulation

    def area(a: Area) -> dict[str, Any]:
        return {"name": a.name, "origin": list(a.origin), "width": a.width, "height": a.height,
                "reward": a.reward, "critical": a.critical}

    return {
        **world.mission.to_dict(),
        "objects": [{"name": o.name, "position": list(o.position)} for o in world.objects],
        "vessels": [{"name": v.name, "side": v.side, "position": list(v.position),
                     "velocity": list(v.velocity)} for v in world.vessels],
        "currents": {
            "ambient": list(c.ambient),
            "strong": {"chance": c.chance, "factor": c.factor, "period": c.period,
                       "duration": list(c.duration), "drift": list(c.drift)},
            "scripted": [{"start": a, "duration": b} for a, b in c.scripted],
        },
        "reporting": {"acoustic_range": r.acoustic_range, "surface_margin": r.surface_margin},
        "simulation": {k: getattr(s, k) for k in Simulation.__slots__},
        "new_goals": [{"time": ng.time, "area": area(ng.area)} for ng in world.new_goals],
    }
