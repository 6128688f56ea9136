"""A side-scan sonar simulator: swath coverage and objects of interest.

The swath is the segment perpendicular to the heading through the vehicle,
``range`` metres each side (15 m: a 30 m swath, the mission's lane spacing).
Each step sweeps the band between the previous and the current swath: the
coverage grid (cells of ``cell`` metres, a cell counted when a sample of the
swath, every half cell, falls in it) and the objects within ``range`` of the
step's track are updated. The sonar is off
near the surface (depth below ``min_depth``).

The :class:`SideScanner` application (``pSideScanner``) posts
``SONAR_CONTACT`` (``"name=..,x=..,y=.."``) once per object found and
``SONAR_COVERAGE`` (``"LL=0.4812,UR=0,..."``: covered fraction of each area's
cells) whenever it changes by at least 0.1 %.

>>> from gravitas_smt.mission.spec import Area
>>> cov = Coverage([Area("A", (0, 0), 100, 30, 0)], cell=5.0)
>>> _ = cov.sweep((0, 15), (100, 15), 90.0, 15.0)
>>> cov.fraction("A")
1.0
"""

from __future__ import annotations

import math

import numpy as np

from ..mission.spec import Area
from .app import App
from .community import Variable
from .world import WorldObject

#: the margin of the coverage grid around the areas, metres
MARGIN = 30.0


def grid_of(areas, cell: float, margin: float = MARGIN) -> tuple[float, float, int, int]:
    """The coverage grid over ``areas`` plus ``margin``: its south-west corner and its cells ``nx`` by ``ny``."""
    xs = [a.origin[0] for a in areas] + [a.origin[0] + a.width for a in areas]
    ys = [a.origin[1] for a in areas] + [a.origin[1] + a.height for a in areas]
    x0, y0 = min(xs) - margin, min(ys) - margin
    return (x0, y0, max(1, math.ceil((max(xs) + margin - x0) / cell)),
            max(1, math.ceil((max(ys) + margin - y0) / cell)))


def swath_samples(rng: float, cell: float) -> int:
    """How many samples one swath of ``rng`` metres each side takes across (every half cell)."""
    return max(1, math.ceil(2 * rng / (cell / 2.0))) + 1


class Coverage:
    """A boolean grid over the survey areas (plus a margin) and each area's cells."""

    def __init__(
        self, areas: list[Area] | tuple[Area, ...], cell: float = 5.0, margin: float = MARGIN
    ):
        self.cell = cell
        self.areas: dict[str, Area] = {}
        self.x0, self.y0, self.nx, self.ny = grid_of(areas, cell, margin)
        self.grid = np.zeros((self.ny, self.nx), dtype=bool)
        self._across: dict[float, np.ndarray] = {}
        self._masks: dict[str, tuple[slice, slice, np.ndarray]] = {}
        for a in areas:
            self.add_area(a)

    def add_area(self, area: Area) -> None:
        """Track one more area; it must lie within the grid (build the grid with every area)."""
        self.areas[area.name] = area
        cx = self.x0 + (np.arange(self.nx) + 0.5) * self.cell
        cy = self.y0 + (np.arange(self.ny) + 0.5) * self.cell
        ix = np.nonzero((cx >= area.origin[0]) & (cx <= area.origin[0] + area.width))[0]
        iy = np.nonzero((cy >= area.origin[1]) & (cy <= area.origin[1] + area.height))[0]
        if len(ix) == 0 or len(iy) == 0:
            # an area thinner than a cell: take the cell holding its centre line
            ix = (
                ix
                if len(ix)
                else np.array(
                    [
                        min(
                            self.nx - 1,
                            max(0, int((area.origin[0] + area.width / 2 - self.x0) // self.cell)),
                        )
                    ]
                )
            )
            iy = (
                iy
                if len(iy)
                else np.array(
                    [
                        min(
                            self.ny - 1,
                            max(0, int((area.origin[1] + area.height / 2 - self.y0) // self.cell)),
                        )
                    ]
                )
            )
        self._masks[area.name] = (slice(iy[0], iy[-1] + 1), slice(ix[0], ix[-1] + 1), np.array(0))

    def sweep(
        self, p0, p1, h0: float, rng: float, h1: float | None = None
    ) -> tuple[float, float, float, float]:
        """Mark the cells swept from pose ``(p0, h0)`` to ``(p1, h1)``; return the box swept.

        The swath is sampled every half cell across and along the track (poses
        interpolated in between), so a sweep leaves no gap whatever the step.
        """
        h1 = h0 if h1 is None else h1
        step = self.cell / 2.0
        n = max(1, math.ceil(math.hypot(p1[0] - p0[0], p1[1] - p0[1]) / step))
        t = np.arange(n + 1) / n
        turn = ((h1 - h0 + 180.0) % 360.0) - 180.0
        hx = np.radians(h0 + turn * t)
        cx = p0[0] + (p1[0] - p0[0]) * t
        cy = p0[1] + (p1[1] - p0[1]) * t
        across = self._across.get(rng)
        if across is None:
            k = swath_samples(rng, self.cell) - 1
            across = self._across[rng] = -rng + (2 * rng / k) * np.arange(k + 1)
        xs = (cx[:, None] + across[None, :] * np.cos(hx)[:, None]).ravel()
        ys = (cy[:, None] - across[None, :] * np.sin(hx)[:, None]).ravel()
        ix = np.floor((xs - self.x0) / self.cell).astype(np.int64)
        iy = np.floor((ys - self.y0) / self.cell).astype(np.int64)
        ok = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        self.grid[iy[ok], ix[ok]] = True
        return (float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max()))

    def touches(self, name: str, box: tuple[float, float, float, float]) -> bool:
        """Whether a swept bounding box meets area ``name``."""
        a = self.areas[name]
        return not (
            box[2] < a.origin[0]
            or box[0] > a.origin[0] + a.width
            or box[3] < a.origin[1]
            or box[1] > a.origin[1] + a.height
        )

    def fraction(self, name: str) -> float:
        """The covered fraction of area ``name``'s cells."""
        sy, sx, _ = self._masks[name]
        block = self.grid[sy, sx]
        return float(block.mean()) if block.size else 0.0


class SideScanner(App):
    """The side-scan sonar application."""

    def __init__(
        self,
        areas,
        objects: tuple[WorldObject, ...],
        rng: float = 15.0,
        cell: float = 5.0,
        app_tick: float = 1.0,
        min_depth: float = 1.0,
        name: str = "pSideScanner",
    ) -> None:
        super().__init__(name, app_tick)
        self.range = rng
        self.min_depth = min_depth
        self.coverage = Coverage(list(areas), cell)
        self.objects = list(objects)
        self.found: list[str] = []
        self.nav: dict[str, float] = {}
        self.last: tuple[float, float, float] | None = None
        self.posted: dict[str, float] = {}

    def on_startup(self) -> None:
        self.register("NAV_X", "NAV_Y", "NAV_HEADING", "NAV_DEPTH")

    def on_new_mail(self, mail: list[Variable]) -> None:
        for m in mail:
            self.nav[m.name] = float(m.value)

    def add_area(self, area: Area) -> None:
        self.coverage.add_area(area)

    def iterate(self, now: float) -> None:
        if not {"NAV_X", "NAV_Y", "NAV_HEADING"} <= self.nav.keys():
            return
        pose = (self.nav["NAV_X"], self.nav["NAV_Y"], self.nav["NAV_HEADING"])
        if self.nav.get("NAV_DEPTH", 0.0) < self.min_depth:
            self.last = None
            return
        prev = self.last or pose
        self.last = pose
        box = self.coverage.sweep(prev[:2], pose[:2], prev[2], self.range, pose[2])
        if self.objects:
            for o in list(self.objects):
                if _swept(o.position, prev, pose, self.range):
                    self.objects.remove(o)
                    self.found.append(o.name)
                    self.notify(
                        "SONAR_CONTACT", f"name={o.name},x={o.position[0]:g},y={o.position[1]:g}"
                    )
        changed = False
        for n in self.coverage.areas:
            if self.coverage.touches(n, box):
                f = self.coverage.fraction(n)
                if abs(f - self.posted.get(n, 0.0)) >= 0.001 or (
                    f == 1.0 and self.posted.get(n) != 1.0
                ):
                    self.posted[n] = f
                    changed = True
        if changed:
            self.notify(
                "SONAR_COVERAGE",
                ",".join(
                    f"{n}={self.posted.get(n, 0.0):.4f}".rstrip("0").rstrip(".")
                    for n in self.coverage.areas
                ),
            )


def _swept(p, prev, pose, rng: float) -> bool:
    """Whether point ``p`` lies in the swath swept from pose ``prev`` to ``pose``."""
    (x0, y0, _), (x1, y1, h) = prev, pose
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    if length < 1e-9:
        ux, uy = math.sin(math.radians(h)), math.cos(math.radians(h))
        length = 0.0
    else:
        ux, uy = dx / length, dy / length
    along = (p[0] - x0) * ux + (p[1] - y0) * uy
    cross = abs(-(p[0] - x0) * uy + (p[1] - y0) * ux)
    return -1e-9 <= along <= length + 1e-9 and cross <= rng
