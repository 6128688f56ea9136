"""The precomputed integer tables a mission model is made of.

Every engine sees the mission as finite integer data: positions are indices
into :attr:`Tables.points` (Level 1: start, final, one centre per area;
Level 2: start, final, four corners per area), and every per-leg or per-survey
quantity is computed here once, with the spec's exact arithmetic
(:mod:`.geometry`), and looked up by the model. Engines only do integer
lookups and additions.

>>> from .spec import Area, Mission
>>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 10), 20, 20, 5),))
>>> t = mission_tables(m, 2)
>>> t.names[2:], t.leg_cons[START][t.corner(0, 0)]
(('A.SW', 'A.SE', 'A.NE', 'A.NW'), 14)
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError
from . import geometry as g
from .spec import Mission, Point

START, FINAL = 0, 1
LEVELS = (1, 2)

Table = tuple[tuple[int, ...], ...]


@dataclass(frozen=True, slots=True)
class Tables:
    """Positions and constant tables of one mission at one level.

    ``leg_cons[p][q]``/``leg_cost[p][q]``: energy and Λ cost of the transit
    ``p -> q``; ``clear[p][q]``: 1 when that leg is allowed by the obstacle
    clearance (on the diagonal of an area's own positions: the area's
    rectangle is clear; on start/final's diagonal: the point is clear);
    ``near[p]``: 1 when a hostile is within ``hostile_radius`` of ``p``.
    ``survey_cons[i][k]``/``survey_cost[i][k]``/``survey_exit[i][k]``: the
    internal survey of area ``i`` with pattern ``k`` (Level 2: ``k = 2*entry +
    orientation``; Level 1: only ``k = 0``, the smaller internal distance, and
    the exit is the centre); ``area_clear[i]``: 1 when the rectangle is clear.
    """

    level: int
    points: tuple[Point, ...]
    names: tuple[str, ...]
    leg_cons: Table
    leg_cost: Table
    clear: Table
    near: tuple[int, ...]
    survey_cons: Table
    survey_cost: Table
    survey_exit: Table
    survey_entry: Table
    area_clear: tuple[int, ...]

    @property
    def size(self) -> int:
        return len(self.points)

    def centre(self, i: int) -> int:
        """Position index of area ``i``'s centre (Level 1)."""
        return 2 + i

    def corner(self, i: int, c: int) -> int:
        """Position index of area ``i``'s corner ``c`` (Level 2)."""
        return 2 + 4 * i + c


def mission_tables(mission: Mission, level: int) -> Tables:
    """Compute every table of ``mission`` at ``level`` (1 or 2)."""
    if level not in LEVELS:
        raise OptionError(f"level must be 1 or 2, got {level!r}")
    areas = mission.areas
    points: list[Point] = [mission.start, mission.final]
    names = ["start", "final"]
    owner: list[int | None] = [None, None]  # which area a position belongs to
    for i, a in enumerate(areas):
        if level == 1:
            points.append(g.centre(a))
            names.append(a.name)
            owner.append(i)
        else:
            for c, p in enumerate(g.corners(a)):
                points.append(p)
                names.append(f"{a.name}.{g.CORNERS[c]}")
                owner.append(i)
    obstacles, clearance = mission.obstacles, mission.obstacle_clearance
    area_clear = tuple(int(g.area_clear(a, obstacles, clearance)) for a in areas)
    cons_rows, cost_rows, clear_rows = [], [], []
    cost_of: dict[int, int] = {}

    def cost(c: int) -> int:
        if c not in cost_of:
            cost_of[c] = g.cost(mission, c)
        return cost_of[c]

    for p, pp in enumerate(points):
        cons_row, cost_row, clear_row = [], [], []
        for q, qq in enumerate(points):
            c = g.consumed(mission, g.dist(pp, qq))
            cons_row.append(c)
            cost_row.append(cost(c))
            if owner[p] is not None and owner[p] == owner[q]:
                # inside one area: the survey of its rectangle (never a transit of the model)
                clear_row.append(area_clear[owner[p]])
            else:
                clear_row.append(int(g.segment_clear(pp, qq, obstacles, clearance)))
        cons_rows.append(tuple(cons_row))
        cost_rows.append(tuple(cost_row))
        clear_rows.append(tuple(clear_row))
    near = tuple(int(g.hostile_near(p, mission.hostiles, mission.hostile_radius)) for p in points)
    s_cons, s_cost, s_exit, s_entry = [], [], [], []
    for i, a in enumerate(areas):
        if level == 1:
            c = g.consumed(mission, g.level1_internal(a, mission.lane_spacing))
            s_cons.append((c,))
            s_cost.append((cost(c),))
            s_exit.append((2 + i,))
            s_entry.append((2 + i,))
        else:
            pats = g.patterns(a, mission.lane_spacing)
            cs = tuple(g.consumed(mission, pt.internal) for pt in pats)
            s_cons.append(cs)
            s_cost.append(tuple(cost(c) for c in cs))
            s_exit.append(tuple(2 + 4 * i + pt.exit for pt in pats))
            s_entry.append(tuple(2 + 4 * i + pt.entry for pt in pats))
    return Tables(
        level=level,
        points=tuple(points),
        names=tuple(names),
        leg_cons=tuple(cons_rows),
        leg_cost=tuple(cost_rows),
        clear=tuple(clear_rows),
        near=near,
        survey_cons=tuple(s_cons),
        survey_cost=tuple(s_cost),
        survey_exit=tuple(s_exit),
        survey_entry=tuple(s_entry),
        area_clear=area_clear,
    )
