"""The spec's geometry and arithmetic, rule by rule (../shared/spec/survey-mission.md).

Distances are integers (``dist``), the lawn-mowing patterns give lane counts,
internal distances and exit corners, and every move costs ``consumed(d)``
energy and ``floor(r_energy * consumed(d) ** e_energy)`` of the currency.
The clearance tests of this project's extensions (obstacles, hostiles) are
exact: squared distances in integers or fractions, never rounded floats.
:func:`check_costs` (run on every mission built, at load time) refuses a
mission whose plans' Λ could pass 2^53 (:data:`MAX_LAMBDA`): the engines'
float64/int64 tables hold no more exactly, and past it they disagreed.

>>> dist((0, 0), (3, 4))
5
>>> [pattern_exit(EW, 0, 3), pattern_exit(EW, 0, 4), pattern_exit(NS, 0, 3), pattern_exit(NS, 0, 4)]
[2, 3, 2, 1]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from ..errors import MissionError
from .spec import Area, Mission, Point

#: lane orientations, in pattern order: ``pattern = 2 * entry + orientation``
EW, NS = 0, 1
ORIENTATIONS = ("EW", "NS")
#: corner names, in the spec's numbering
CORNERS = ("SW", "SE", "NE", "NW")
#: (x side, y side) of each corner: 0 = west/south, 1 = east/north
_SIDES = ((0, 0), (1, 0), (1, 1), (0, 1))
_CORNER_OF = {s: c for c, s in enumerate(_SIDES)}


def dist(p: Point, q: Point) -> int:
    """``floor(hypot(dx, dy) + 0.5)``: the spec's integer distance.

    >>> dist((0, 0), (1, 1)), dist((200, 150), (1500, 300))
    (1, 1309)
    """
    return math.floor(math.hypot(p[0] - q[0], p[1] - q[1]) + 0.5)


def corners(area: Area) -> tuple[Point, Point, Point, Point]:
    """SW, SE, NE, NW.

    >>> corners(Area("A", (1, 2), 10, 20, 0))
    ((1, 2), (11, 2), (11, 22), (1, 22))
    """
    x, y = area.origin
    w, h = area.width, area.height
    return ((x, y), (x + w, y), (x + w, y + h), (x, y + h))


def centre(area: Area) -> Point:
    """The Level 1 position of an area: ``(x + w // 2, y + h // 2)``.

    >>> centre(Area("A", (0, 0), 5, 4, 0))
    (2, 2)
    """
    return (area.origin[0] + area.width // 2, area.origin[1] + area.height // 2)


def lanes(area: Area, orientation: int, lane_spacing: int) -> int:
    """Lane count: ``ceil(h / s) + 1`` for EW lanes, ``ceil(w / s) + 1`` for NS lanes.

    >>> lanes(Area("A", (0, 0), 100, 60, 0), EW, 30), lanes(Area("A", (0, 0), 100, 61, 0), EW, 30)
    (3, 4)
    """
    across = area.height if orientation == EW else area.width
    return -(-across // lane_spacing) + 1


def internal_distance(area: Area, orientation: int, lane_spacing: int) -> int:
    """``L*w + h`` (EW) or ``L*h + w`` (NS).

    >>> internal_distance(Area("A", (0, 0), 100, 60, 0), EW, 30)
    360
    """
    n = lanes(area, orientation, lane_spacing)
    if orientation == EW:
        return n * area.width + area.height
    return n * area.height + area.width


def pattern_exit(orientation: int, entry: int, lane_count: int) -> int:
    """The exit corner of a pattern entering at ``entry`` with ``lane_count`` lanes.

    EW: opposite y side; opposite x side when the lane count is odd, same when even.
    NS: opposite x side; opposite y side when odd, same when even.
    """
    xs, ys = _SIDES[entry]
    odd = lane_count % 2 == 1
    if orientation == EW:
        return _CORNER_OF[(1 - xs if odd else xs, 1 - ys)]
    return _CORNER_OF[(1 - xs, 1 - ys if odd else ys)]


@dataclass(frozen=True, slots=True)
class Pattern:
    """One of an area's 8 survey patterns."""

    entry: int
    orientation: int
    lanes: int
    internal: int
    exit: int

    @property
    def index(self) -> int:
        return 2 * self.entry + self.orientation

    @property
    def label(self) -> str:
        return ORIENTATIONS[self.orientation]


def patterns(area: Area, lane_spacing: int) -> tuple[Pattern, ...]:
    """The 8 patterns (entry corner x orientation), indexed ``2 * entry + orientation``."""
    out = []
    for entry in range(4):
        for o in (EW, NS):
            n = lanes(area, o, lane_spacing)
            out.append(Pattern(entry, o, n, internal_distance(area, o, lane_spacing), pattern_exit(o, entry, n)))
    return tuple(out)


def level1_internal(area: Area, lane_spacing: int) -> int:
    """Level 1 internal distance: the smaller of the EW and NS internal distances."""
    return min(internal_distance(area, EW, lane_spacing), internal_distance(area, NS, lane_spacing))


def consumed(mission: Mission, d: int) -> int:
    """Energy of a move of length ``d``: ``ceil(d * energy_per_meter * scale / 100)``, exactly.

    >>> from .spec import Mission
    >>> m = Mission((0, 0), (0, 0), 10, (Area("A", (0, 0), 1, 1, 0),), consumption_scale_percent=162)
    >>> consumed(m, 100), consumed(m, 101)
    (162, 164)
    """
    return -(-(d * mission.energy_per_meter * mission.consumption_scale_percent) // 100)


def cost(mission: Mission, consumed_energy: int) -> int:
    """Λ cost of a move: ``floor(r_energy * consumed ** e_energy)`` in Python floats, as written."""
    try:
        return math.floor(mission.r_energy * consumed_energy ** mission.e_energy)
    except (OverflowError, ValueError) as exc:
        raise MissionError(mission.source or "<mission>", "e_energy",
                           f"the currency cost of {consumed_energy} overflows: {exc}") from None


#: the largest |Λ| a plan may reach, its currency costs included: the engines' numpy tables and bounds (float64,
#: the LP) hold integers exactly up to 2^53 (int64 and Z3 further), so past it they and the exact Python
#: integers of the explicit engine disagree (the first audit's e_energy 50: infeasible against optimal)
MAX_LAMBDA = 2**53


def _hull(points: list[Point]) -> list[Point]:
    """The convex hull's vertices (scipy's Qhull; the coordinates, integers of at most 10^12, are exact in floats);
    for collinear points the two extremes, for fewer than three the points themselves."""
    from scipy.spatial import ConvexHull, QhullError

    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts
    try:
        return [pts[i] for i in ConvexHull(pts).vertices]
    except QhullError:  # all on one line: its farthest pair is its ends
        return [pts[0], pts[-1]]


#: most hull vertices whose pairs :func:`longest_move` measures one by one (2 million distances at most)
_HULL_PAIRS = 2000


def longest_move(mission: Mission) -> int:
    """The longest move of the mission at either level: a transit between two of start, final and the areas'
    corners (the longest segment between points of a set joins two vertices of its hull, and Level 1's centres
    lie inside it), or a survey in either orientation (Level 1 takes the smaller one). A hull of more than
    :data:`_HULL_PAIRS` vertices (areas laid on a circle) takes its bounding box's diagonal instead: an upper
    bound, so that loading stays fast."""
    pts = [mission.start, mission.final] + [c for a in mission.areas for c in corners(a)]
    hull = _hull(pts)
    if len(hull) <= _HULL_PAIRS:
        transit = max(dist(p, q) for i, p in enumerate(hull) for q in hull[i:])
    else:
        xs, ys = [p[0] for p in hull], [p[1] for p in hull]
        transit = dist((min(xs), min(ys)), (max(xs), max(ys)))
    survey = max(internal_distance(a, o, mission.lane_spacing) for a in mission.areas for o in (EW, NS))
    return max(transit, survey)


def lambda_span(mission: Mission) -> tuple[int, int, int]:
    """``(span, top, energy)``: a bound on any plan's |Λ| (every reward, and at most one survey and one transit
    per area, the final transit and the report's, each costing at most the longest move's ``top``: the cost
    grows with the move's energy), the longest move's cost and its energy."""
    c = consumed(mission, longest_move(mission))
    top = abs(cost(mission, c))
    rewards = sum(abs(a.reward) for a in mission.areas) + abs(mission.reward_rendezvous)
    return rewards + (2 * len(mission.areas) + 3) * top, top, c


def check_costs(mission: Mission) -> None:
    """Refuse (``MissionError``, at load time: every engine and command alike) a mission whose plans' Λ could
    pass :data:`MAX_LAMBDA`, naming ``e_energy``/``r_energy`` when the currency costs are what pass it."""
    span, top, c = lambda_span(mission)
    if span <= MAX_LAMBDA:
        return
    src, n = mission.source or "<mission>", len(mission.areas)
    if (2 * n + 3) * top < span / 2:
        raise MissionError(src, "areas", f"a plan's lambda could reach {span:.3g} (the rewards of {n} areas), past "
                           "the 2^53 the planners hold exactly")
    field = "e_energy" if mission.e_energy != 1 else "r_energy"
    raise MissionError(src, field, f"with r_energy {mission.r_energy:g} and e_energy {mission.e_energy:g} the "
                       f"longest move (energy {c}) costs floor({mission.r_energy:g} * {c} ** {mission.e_energy:g})"
                       f" = {top:.3g} of the currency, so a plan's lambda could reach {span:.3g}, past the 2^53 "
                       f"(about 9.0e15) the planners hold exactly: lower {field}")


# ---------------------------------------------------------------- clearance (extensions)


def _seg_dist2(p: Point, a: Point, b: Point) -> Fraction:
    """Squared distance from ``p`` to segment ``ab``, exactly."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    px, py = p[0] - ax, p[1] - ay
    ll = dx * dx + dy * dy
    if ll == 0:
        return Fraction(px * px + py * py)
    t = Fraction(px * dx + py * dy, ll)
    t = min(max(t, Fraction(0)), Fraction(1))
    ex, ey = px - t * dx, py - t * dy
    return ex * ex + ey * ey


def segment_clear(a: Point, b: Point, obstacles: tuple[Point, ...], clearance: int) -> bool:
    """True when the segment ``ab`` keeps at least ``clearance`` from every obstacle.

    >>> segment_clear((0, 0), (10, 0), ((5, 3),), 3), segment_clear((0, 0), (10, 0), ((5, 3),), 4)
    (True, False)
    """
    c2 = clearance * clearance
    return all(_seg_dist2(o, a, b) >= c2 for o in obstacles)


def rect_dist2(area: Area, p: Point) -> int:
    """Squared distance from ``p`` to the closed rectangle of ``area`` (0 inside)."""
    x0, y0 = area.origin
    x1, y1 = x0 + area.width, y0 + area.height
    dx = max(x0 - p[0], 0, p[0] - x1)
    dy = max(y0 - p[1], 0, p[1] - y1)
    return dx * dx + dy * dy


def area_clear(area: Area, obstacles: tuple[Point, ...], clearance: int) -> bool:
    """True when the area's rectangle keeps at least ``clearance`` from every obstacle.

    >>> area_clear(Area("A", (0, 0), 10, 10, 0), ((13, 14),), 5), area_clear(Area("A", (0, 0), 10, 10, 0), ((13, 14),), 6)
    (True, False)
    """
    c2 = clearance * clearance
    return all(rect_dist2(area, o) >= c2 for o in obstacles)


def hostile_near(p: Point, hostiles: tuple[Point, ...], radius: int) -> bool:
    """True when some hostile is within ``radius`` (inclusive) of ``p``.

    >>> hostile_near((0, 0), ((3, 0),), 3), hostile_near((0, 0), ((3, 1),), 3)
    (True, False)
    """
    r2 = radius * radius
    return any((h[0] - p[0]) ** 2 + (h[1] - p[1]) ** 2 <= r2 for h in hostiles)
