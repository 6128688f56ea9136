"""Survey missions: the ``gravitas-survey/1`` file format, loaded and checked.

:func:`load_mission` reads a file, :func:`mission_from_dict` checks a decoded
JSON object; both return a frozen :class:`Mission` or raise
:class:`~gravitas_smt.errors.MissionError` naming the field at fault. Nothing
is half-loaded: every field is checked before the mission is built.

The format is ../shared/spec/survey-mission.md. Optional fields this project
adds (documented extensions; a file without them means exactly what the spec
says):

- ``obstacle_clearance`` (metres, default 0): a transit leg is allowed only if
  its segment keeps at least this distance from every obstacle, and a survey
  only if the area's rectangle does. With the default 0 every leg is clear, so
  planning ignores obstacles exactly as the spec says.
- ``hostile_radius`` (metres, the unit of every coordinate, default 3: the
  paper's "within 3 units"): surfacing is forbidden where a hostile is closer
  than or at this distance.
- ``report`` (``"none"`` default, ``"optional"``, ``"required"``): a reporting
  task between the surveys and the rendezvous that surfaces (where no hostile
  is within ``hostile_radius``) and dives again.

Unknown fields are ignored (world files of the simulator extend mission files).
Every number, coordinates included, is at most :data:`MAX_MAGNITUDE` (10^12)
in absolute value: far above any mission, and small enough that sums and
squares stay exact in the float arithmetic the spec prescribes. A BOM before
the JSON is allowed; size and nesting limits are :func:`gravitas_smt.io.read_json`'s.

>>> m = mission_from_dict({"format": "gravitas-survey/1", "start": [0, 0], "final": [10, 0],
...     "energy": 100, "areas": [{"name": "A", "origin": [0, 0], "width": 5, "height": 5,
...     "reward": 7}]})
>>> m.areas[0].name, m.energy, m.rendezvous, m.lane_spacing
('A', 100, 'optional', 30)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from ..errors import MissionError

FORMAT = "gravitas-survey/1"
RENDEZVOUS_MODES = ("optional", "required")
REPORT_MODES = ("none", "optional", "required")
#: names a plan uses for its own steps, so no area may take them
RESERVED_NAMES = frozenset({"rendezvous"})

Point = tuple[int, int]


@dataclass(frozen=True, slots=True)
class Area:
    """An axis-aligned survey rectangle; ``origin`` is its south-west corner."""

    name: str
    origin: Point
    width: int
    height: int
    reward: int
    critical: bool = False


@dataclass(frozen=True, slots=True)
class Mission:
    """A survey mission as the spec defines it (plus this project's optional fields)."""

    start: Point
    final: Point
    energy: int
    areas: tuple[Area, ...]
    name: str = ""
    energy_per_meter: int = 1
    consumption_scale_percent: int = 100
    r_energy: float = 1.0
    e_energy: float = 1.0
    reward_rendezvous: int = 0
    rendezvous: str = "optional"
    lane_spacing: int = 30
    obstacles: tuple[Point, ...] = ()
    hostiles: tuple[Point, ...] = ()
    obstacle_clearance: int = 0
    hostile_radius: int = 3
    report: str = "none"
    source: str = ""

    def __post_init__(self) -> None:
        # the same checks as a file, so a mission built in Python is as sound as a loaded one
        _check_mission(self)

    def area_index(self, name: str) -> int:
        """Index of the area called ``name``; KeyError when there is none."""
        for i, a in enumerate(self.areas):
            if a.name == name:
                return i
        raise KeyError(name)

    @property
    def critical(self) -> tuple[int, ...]:
        return tuple(i for i, a in enumerate(self.areas) if a.critical)

    def gtn(self, level: int, **options: Any):
        """The mission's Goal Task Network at ``level`` (see :mod:`.build`)."""
        from .build import mission_gtn

        return mission_gtn(self, level, **options)

    def replace(self, **changes: Any) -> Mission:
        """A copy with some fields changed (checked again), e.g. for re-planning."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The mission as a ``gravitas-survey/1`` JSON object (optional fields included)."""
        out: dict[str, Any] = {"format": FORMAT}
        for f in fields(self):
            if f.name == "source":
                continue
            v = getattr(self, f.name)
            if f.name == "areas":
                v = [
                    {"name": a.name, "origin": list(a.origin), "width": a.width, "height": a.height,
                     "reward": a.reward, "critical": a.critical}
                    for a in v
                ]
            elif f.name in ("start", "final"):
                v = list(v)
            elif f.name in ("obstacles", "hostiles"):
                v = [list(p) for p in v]
            out[f.name] = v
        return out


# ---------------------------------------------------------------- loading


def load_mission(path: str | Path) -> Mission:
    """Read and check a mission file; :class:`MissionError` names the field at fault."""
    from ..io import read_json  # limits on size and depth, a BOM allowed

    return mission_from_dict(read_json(path), str(path))


def mission_from_dict(data: Any, source: str = "<mission>") -> Mission:
    """Check a decoded JSON object and build the :class:`Mission` it describes."""
    r = FieldReader(source)
    if not isinstance(data, Mapping):
        raise MissionError(source, "<file>", f"expected a JSON object, got {_kind(data)}")
    fmt = r.required(data, "format", str)
    if fmt != FORMAT:
        raise MissionError(source, "format", f"expected {FORMAT!r}, got {fmt!r}")
    areas_raw = r.required(data, "areas", list)
    if not areas_raw:
        raise MissionError(source, "areas", "at least one area is required")
    areas: list[Area] = []
    seen: set[str] = set()
    for i, a in enumerate(areas_raw):
        where = f"areas[{i}]"
        if not isinstance(a, Mapping):
            raise MissionError(source, where, f"expected an object, got {_kind(a)}")
        name = r.required(a, "name", str, where)
        if not name:
            raise MissionError(source, f"{where}.name", "must not be empty")
        if name in seen:
            raise MissionError(source, f"{where}.name", f"duplicate area name {name!r}")
        if name in RESERVED_NAMES:
            raise MissionError(source, f"{where}.name", f"{name!r} is reserved for the plan's own step")
        seen.add(name)
        areas.append(
            Area(
                name=name,
                origin=r.point(a, "origin", where),
                width=r.integer(a, "width", where, lo=1),
                height=r.integer(a, "height", where, lo=1),
                reward=r.integer(a, "reward", where),
                critical=r.optional(a, "critical", bool, False, where),
            )
        )
    name = r.optional(data, "name", str, "")
    rendezvous = r.optional(data, "rendezvous", str, "optional")
    if rendezvous not in RENDEZVOUS_MODES:
        raise MissionError(source, "rendezvous", f"unknown mode {rendezvous!r}; expected one of {RENDEZVOUS_MODES}")
    report = r.optional(data, "report", str, "none")
    if report not in REPORT_MODES:
        raise MissionError(source, "report", f"unknown mode {report!r}; expected one of {REPORT_MODES}")
    kwargs = dict(
        name=name,
        start=r.point(data, "start"),
        final=r.point(data, "final"),
        energy=r.integer(data, "energy", lo=0),
        energy_per_meter=r.integer(data, "energy_per_meter", lo=0, default=1),
        consumption_scale_percent=r.integer(data, "consumption_scale_percent", lo=0, default=100),
        r_energy=r.real(data, "r_energy", 1.0),
        e_energy=r.real(data, "e_energy", 1.0, lo=0.0),
        reward_rendezvous=r.integer(data, "reward_rendezvous", default=0),
        rendezvous=rendezvous,
        lane_spacing=r.integer(data, "lane_spacing", lo=1, default=30),
        areas=tuple(areas),
        obstacles=r.points(data, "obstacles"),
        hostiles=r.points(data, "hostiles"),
        obstacle_clearance=r.integer(data, "obstacle_clearance", lo=0, default=0),
        hostile_radius=r.integer(data, "hostile_radius", lo=0, default=3),
        report=report,
        source=source,
    )
    return Mission(**kwargs)


#: largest absolute value of any number in a mission or world file
MAX_MAGNITUDE = 10**12


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, int):
        return "an integer"
    if isinstance(v, float):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, Mapping):
        return "an object"
    return "null" if v is None else type(v).__name__


_MISSING = object()


class FieldReader:
    """Field access that raises :class:`MissionError` with the full field path.

    The one checker of JSON fields for mission files and the world files that extend them
    (:mod:`gravitas_smt.sim.world`): integer points and counts for the spec's fields, finite
    reals and real pairs for the simulation's.
    """

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, field: str, problem: str) -> MissionError:
        return MissionError(self.source, field, problem)

    @staticmethod
    def path(where: str, key: str) -> str:
        return f"{where}.{key}" if where else key

    def required(self, obj: Mapping, key: str, typ: type, where: str = "") -> Any:
        if key not in obj:
            raise self.fail(self.path(where, key), "required field is missing")
        return self._typed(obj[key], typ, self.path(where, key))

    def optional(self, obj: Mapping, key: str, typ: type, default: Any, where: str = "") -> Any:
        if key not in obj:
            return default
        return self._typed(obj[key], typ, self.path(where, key))

    def _typed(self, v: Any, typ: type, field: str) -> Any:
        ok = isinstance(v, typ) and not (typ is not bool and isinstance(v, bool))
        if not ok:
            want = {str: "a string", bool: "a boolean", list: "a list", int: "an integer"}.get(typ, typ.__name__)
            raise self.fail(field, f"expected {want}, got {_kind(v)}")
        return v

    def integer(self, obj: Mapping, key: str, where: str = "", lo: int | None = None,
                default: Any = _MISSING) -> int:
        field = self.path(where, key)
        if key not in obj:
            if default is _MISSING:
                raise self.fail(field, "required field is missing")
            return default
        v = obj[key]
        if isinstance(v, float) and v.is_integer():
            v = int(v)  # 3.0 is the integer 3 in JSON
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(field, f"expected an integer, got {_kind(v)}")
        self.small(v, field)
        if lo is not None and v < lo:
            raise self.fail(field, f"must be >= {lo}, got {v}")
        return v

    def real(self, obj: Mapping, key: str, default: float, lo: float | None = None,
             hi: float | None = None, where: str = "") -> float:
        field = self.path(where, key)
        if key not in obj:
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(field, f"expected a number, got {_kind(v)}")
        if isinstance(v, float) and not math.isfinite(v):
            raise self.fail(field, f"must be finite, got {v}")
        self.small(v, field)
        v = float(v)
        if not math.isfinite(v):
            raise self.fail(field, f"must be finite, got {v}")
        if lo is not None and v < lo:
            raise self.fail(field, f"must be >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.fail(field, f"must be <= {hi}, got {v}")
        return v

    def small(self, v: int | float, field: str) -> None:
        if abs(v) > MAX_MAGNITUDE:
            shown = f"{v:.3g}" if abs(v) < 10**300 else f"a number of {len(str(abs(int(v))))} digits"
            raise self.fail(field, f"must be at most 10^12 in absolute value, got {shown}")

    def obj(self, v: Any, where: str) -> Mapping:
        if not isinstance(v, Mapping):
            raise self.fail(where, f"expected an object, got {_kind(v)}")
        return v

    def lst(self, v: Any, where: str) -> list:
        if not isinstance(v, list):
            raise self.fail(where, f"expected a list, got {_kind(v)}")
        return v

    def pair(self, obj: Mapping, key: str, where: str, default: tuple[float, float] | None = None
             ) -> tuple[float, float]:
        """A point with real coordinates (positions in a world, unlike the spec's integer points)."""
        field = self.path(where, key)
        if key not in obj:
            if default is None:
                raise self.fail(field, "required field is missing")
            return default
        v = obj[key]
        if not isinstance(v, list) or len(v) != 2:
            got = f"a list of {len(v)}" if isinstance(v, list) else _kind(v)
            raise self.fail(field, f"expected a pair of numbers [x, y], got {got}")
        for c in v:
            if isinstance(c, bool) or not isinstance(c, int | float):
                raise self.fail(field, f"coordinates must be numbers, got {_kind(c)}")
            if isinstance(c, float) and not math.isfinite(c):
                raise self.fail(field, f"must be finite, got {c}")
            self.small(c, field)
        return (float(v[0]), float(v[1]))

    def name(self, obj: Mapping, where: str) -> str:
        v = obj.get("name")
        if not isinstance(v, str) or not v:
            raise self.fail(self.path(where, "name"), "expected a non-empty string")
        return v

    def keys(self, obj: Mapping, allowed: set[str], where: str) -> None:
        for k in obj:
            if k not in allowed:
                raise self.fail(self.path(where, k), f"unknown field; expected one of {sorted(allowed)}")

    def point(self, obj: Mapping, key: str, where: str = "") -> Point:
        field = self.path(where, key)
        if key not in obj:
            raise self.fail(field, "required field is missing")
        return self._point(obj[key], field)

    def _point(self, v: Any, field: str) -> Point:
        if not isinstance(v, list) or len(v) != 2:
            raise self.fail(field, f"expected a point [x, y], got {_kind(v) if not isinstance(v, list) else f'a list of {len(v)}'}")
        out = []
        for c in v:
            if isinstance(c, float) and c.is_integer():
                c = int(c)
            if isinstance(c, bool) or not isinstance(c, int):
                raise self.fail(field, f"coordinates must be integers, got {_kind(c)}")
            self.small(c, field)
            out.append(c)
        return (out[0], out[1])

    def points(self, obj: Mapping, key: str) -> tuple[Point, ...]:
        if key not in obj:
            return ()
        v = obj[key]
        if not isinstance(v, list):
            raise self.fail(key, f"expected a list of points, got {_kind(v)}")
        return tuple(self._point(p, f"{key}[{i}]") for i, p in enumerate(v))


def _check_mission(m: Mission) -> None:
    """Invariants of a Mission built directly in Python (files are checked field by field)."""
    src = m.source or "<mission>"
    if not m.areas:
        raise MissionError(src, "areas", "at least one area is required")
    names = [a.name for a in m.areas]
    if len(set(names)) != len(names):
        raise MissionError(src, "areas", "area names must be unique")
    for i, a in enumerate(m.areas):
        if a.width < 1 or a.height < 1:
            raise MissionError(src, f"areas[{i}]", "width and height must be >= 1")
        if a.name in RESERVED_NAMES:
            raise MissionError(src, f"areas[{i}].name", f"{a.name!r} is reserved")
    if m.rendezvous not in RENDEZVOUS_MODES:
        raise MissionError(src, "rendezvous", f"unknown mode {m.rendezvous!r}")
    if m.report not in REPORT_MODES:
        raise MissionError(src, "report", f"unknown mode {m.report!r}")
    for fname in ("energy", "energy_per_meter", "consumption_scale_percent", "obstacle_clearance",
                  "hostile_radius"):
        if getattr(m, fname) < 0:
            raise MissionError(src, fname, "must be >= 0")
    if m.lane_spacing < 1:
        raise MissionError(src, "lane_spacing", "must be >= 1")
    if m.e_energy < 0:
        raise MissionError(src, "e_energy", "must be >= 0")
    from .geometry import check_costs  # geometry imports this module

    check_costs(m)  # the currency costs the engines hold exactly
