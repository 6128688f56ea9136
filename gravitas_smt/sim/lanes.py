"""Lawn-mowing lanes of a survey pattern, exactly as the spec's patterns define them.

The lane count, the corners and the exit corner come from
:mod:`gravitas_smt.mission.geometry` (never recomputed here): ``L`` lanes run
along x (``EW``) or y (``NS``), evenly spaced from the entry corner's side to
the opposite side (so the spacing is ``h / (L - 1)`` for EW, at most the lane
spacing), alternating direction, starting at the entry corner. The path length
is the spec's internal distance ``L*w + h`` (EW) or ``L*h + w`` (NS), and the
last waypoint is the pattern's exit corner; both are checked.

>>> from gravitas_smt.mission.spec import Area
>>> s = survey_lanes(Area("A", (0, 0), 100, 60, 0), entry=0, orientation="EW", lane_spacing=30)
>>> s.waypoints
((0.0, 0.0), (100.0, 0.0), (100.0, 30.0), (0.0, 30.0), (0.0, 60.0), (100.0, 60.0))
>>> s.exit, s.internal
(2, 360)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InternalError
from ..mission import geometry as g
from ..mission.spec import Area

XY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class SurveyLanes:
    """The waypoints of one area's pattern: lane ``k`` runs from ``2k`` to ``2k + 1``."""

    area: str
    entry: int
    orientation: str
    lanes: int
    exit: int
    internal: int
    waypoints: tuple[XY, ...]

    @property
    def gap(self) -> float:
        """The distance between neighbouring lanes."""
        a, b = self.waypoints[1], self.waypoints[2]
        return math.hypot(a[0] - b[0], a[1] - b[1])

    def length(self) -> float:
        w = self.waypoints
        return sum(
            math.hypot(w[i + 1][0] - w[i][0], w[i + 1][1] - w[i][1]) for i in range(len(w) - 1)
        )


def survey_lanes(area: Area, entry: int, orientation: str, lane_spacing: int) -> SurveyLanes:
    """The lane waypoints of ``area`` entered at corner ``entry`` with lanes ``orientation``."""
    o = g.ORIENTATIONS.index(orientation)
    n = g.lanes(area, o, lane_spacing)
    corner = g.corners(area)
    x0, y0 = area.origin
    w, h = area.width, area.height
    ex, ey = corner[entry]
    pts: list[XY] = []
    if o == g.EW:
        ys = [ey + (h if ey == y0 else -h) * k / (n - 1) for k in range(n)]
        xs = (ex, x0 + w if ex == x0 else x0)
        for k, y in enumerate(ys):
            a, b = (xs[0], xs[1]) if k % 2 == 0 else (xs[1], xs[0])
            pts += [(float(a), float(y)), (float(b), float(y))]
    else:
        xs = [ex + (w if ex == x0 else -w) * k / (n - 1) for k in range(n)]
        ys2 = (ey, y0 + h if ey == y0 else y0)
        for k, x in enumerate(xs):
            a, b = (ys2[0], ys2[1]) if k % 2 == 0 else (ys2[1], ys2[0])
            pts += [(float(x), float(a)), (float(x), float(b))]
    exit_corner = g.pattern_exit(o, entry, n)
    internal = g.internal_distance(area, o, lane_spacing)
    lanes = SurveyLanes(area.name, entry, orientation, n, exit_corner, internal, tuple(pts))
    last = pts[-1]
    if (round(last[0]), round(last[1])) != corner[exit_corner]:
        raise InternalError(
            f"{area.name}: lanes end at {last}, the spec's exit corner is {corner[exit_corner]}"
        )
    if abs(lanes.length() - internal) > 1e-6 * max(1, internal):
        raise InternalError(
            f"{area.name}: lanes are {lanes.length()} long, the spec says {internal}"
        )
    return lanes
