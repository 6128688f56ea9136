"""GRAVITAS's Control step: a plan step becomes a smoothed path with marks to watch.

A survey step is a transit leg from the vehicle's position to the pattern's
entry corner followed by the pattern's lanes (:mod:`.lanes`); a rendezvous or
an evasive move is one leg to a point. The waypoints are smoothed under the
curvature bound (:mod:`.bezier`) and followed by pure pursuit
(:mod:`.follow`); a :class:`Leg` also remembers where on the path the entry
corner and each lane's end are, and the energy and odometry when it began, so
that the application can tell lanes, surveys and legs apart and learn from them.

Level 1 plans name areas without patterns: the vehicle flies a pattern with
the Level 1 internal distance, entering at the corner nearest to it.

>>> from gravitas_smt.mission.plan import survey
>>> from gravitas_smt.mission.spec import Area
>>> area = Area("A", (0, 50), 100, 60, 1)
>>> leg = area_leg(survey("A", 0, "EW"), area, (0.0, 0.0), 30, 0.13, 0.0, 0.0)
>>> leg.kind, leg.lanes.lanes, len(leg.marks)
('area', 3, 4)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..mission import geometry as g
from ..mission.plan import PlanStep
from ..mission.spec import Area
from .bezier import smooth
from .follow import Follower
from .lanes import SurveyLanes, survey_lanes

XY = tuple[float, float]


@dataclass
class Leg:
    """What the vehicle is doing now: one plan step (or a reporting manoeuvre)."""

    kind: str  # "area", "rendezvous", "evade", "surface"
    step: PlanStep | None = None
    follower: Follower | None = None
    lanes: SurveyLanes | None = None
    marks: tuple[int, ...] = ()  # path indices: entry, then each lane's end
    lane: int = -1  # lanes finished (-1: still in transit)
    start_energy: float = 0.0
    start_odometry: float = 0.0
    arc: np.ndarray | None = None  # arc length at each path point


def level1_pattern(area: Area, lane_spacing: int, here: XY) -> tuple[int, str]:
    """For a Level 1 plan: the pattern with the Level 1 internal distance whose entry is nearest.

    >>> level1_pattern(Area("A", (0, 0), 100, 30, 1), 30, (200.0, 40.0))
    (2, 'EW')
    """
    shortest = g.level1_internal(area, lane_spacing)
    corner = g.corners(area)
    best = min(
        (math.hypot(corner[p.entry][0] - here[0], corner[p.entry][1] - here[1]), p.index)
        for p in g.patterns(area, lane_spacing)
        if p.internal == shortest
    )
    p = g.patterns(area, lane_spacing)[best[1]]
    return p.entry, p.label


def follow(points: list[XY], kappa: float) -> tuple[Follower, tuple[int, ...], np.ndarray]:
    """A follower on the smoothed path through ``points``, the waypoints' marks, the arc lengths."""
    path = smooth(points, kappa)
    steps = np.hypot(*np.diff(path.points, axis=0).T) if len(path.points) > 1 else np.zeros(0)
    return Follower(path), path.marks, np.concatenate([[0.0], np.cumsum(steps)])


def area_leg(
    step: PlanStep,
    area: Area,
    here: XY,
    lane_spacing: int,
    kappa: float,
    energy_used: float,
    odometry: float,
) -> Leg:
    """The leg of a survey step: transit to the entry corner, then the lanes."""
    entry, orientation = step.entry, step.orientation
    if entry is None or orientation is None:
        entry, orientation = level1_pattern(area, lane_spacing, here)
    lanes = survey_lanes(area, entry, orientation, lane_spacing)
    follower, marks, arc = follow([here, *lanes.waypoints], kappa)
    lane_marks = (marks[1],) + tuple(marks[2 + 2 * k] for k in range(lanes.lanes))
    return Leg("area", step, follower, lanes, lane_marks, -1, energy_used, odometry, arc)


def path_leg(
    kind: str, points: list[XY], kappa: float, energy_used: float, step: PlanStep | None = None
) -> Leg:
    """A leg along ``points`` (a rendezvous transit or an evasive move)."""
    follower, _, arc = follow(points, kappa)
    return Leg(kind, step, follower, start_energy=energy_used, arc=arc)
