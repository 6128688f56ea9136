"""Piecewise Bézier smoothing of a waypoint path under a curvature bound.

Following Choi, Curry and Elkaim (2010) and the continuous-curvature corner of
Yang and Sukkarieh (2010) that they build on, every corner ``W`` between two
straight legs is replaced by two cubic Bézier curves, symmetric about the
corner's bisector. The first starts on the incoming leg at distance ``d``
before ``W`` with its first three control points on that leg (so the
curvature is zero where it leaves the straight line), the second mirrors it on
the outgoing leg, and they meet on the bisector with a common tangent: the path
is curvature-continuous.

For a given turn angle the shape scales with ``d`` and its curvature with
``1/d``, so the ``d`` that meets a bound ``kappa`` is ``kappa_1 / kappa``
where ``kappa_1`` is the maximum curvature of the unit shape; it is computed
by sampling the analytic derivatives densely, with a small safety margin. When
a leg is too short for the ``d`` its corners need, ``d`` is shortened to fit
and the corner is reported as exceeding the bound (``Path.within_bound``).

>>> p = smooth([(0, 0), (100, 0), (100, 100)], kappa=0.1)
>>> p.within_bound, p.max_curvature() <= 0.1
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Yang and Sukkarieh's constants for the G2 corner (c1 = (c2 + 4)(c2 + 1) closes it)
C2 = 0.4 * (math.sqrt(6.0) - 1.0)
C1 = (C2 + 4.0) * (C2 + 1.0)
C3 = (C2 + 4.0) / (C1 + 6.0)
MARGIN = 1.02
SAMPLES = 400


def _cubic(ctrl: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points, first and second derivatives of a cubic Bézier at parameters ``t``."""
    p0, p1, p2, p3 = ctrl
    t = t[:, None]
    u = 1.0 - t
    pts = u**3 * p0 + 3 * u**2 * t * p1 + 3 * u * t**2 * p2 + t**3 * p3
    d1 = 3 * u**2 * (p1 - p0) + 6 * u * t * (p2 - p1) + 3 * t**2 * (p3 - p2)
    d2 = 6 * u * (p2 - 2 * p1 + p0) + 6 * t * (p3 - 2 * p2 + p1)
    return pts, d1, d2


def curvature(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """Unsigned curvature from first and second derivatives."""
    cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    speed = np.hypot(d1[:, 0], d1[:, 1])
    return cross / np.maximum(speed, 1e-12) ** 3


def corner_controls(
    w: np.ndarray, u1: np.ndarray, u2: np.ndarray, d: float
) -> tuple[np.ndarray, np.ndarray]:
    """The control points of the two cubics smoothing corner ``w`` at distance ``d``."""
    g, h = C2 * C3 * d, C3 * d
    b0 = w - d * u1
    b1 = b0 + g * u1
    b2 = b1 + h * u1
    e0 = w + d * u2
    e1 = e0 - g * u2
    e2 = e1 - h * u2
    mid = (b2 + e2) / 2.0
    return np.array([b0, b1, b2, mid]), np.array([mid, e2, e1, e0])


@lru_cache(maxsize=4096)
def unit_curvature(turn: float) -> float:
    """Maximum curvature of the corner shape with ``d = 1`` for a turn of ``turn`` radians."""
    u1 = np.array([1.0, 0.0])
    u2 = np.array([math.cos(turn), math.sin(turn)])
    t = np.linspace(0.0, 1.0, SAMPLES)
    best = 0.0
    for ctrl in corner_controls(np.zeros(2), u1, u2, 1.0):
        _, d1, d2 = _cubic(ctrl, t)
        best = max(best, float(curvature(d1, d2).max()))
    return best


def corner_distance(turn: float, kappa: float) -> float:
    """How far before (and after) a corner its smoothing must start to keep ``kappa``."""
    if turn < 1e-9:
        return 0.0
    return MARGIN * unit_curvature(round(turn, 6)) / kappa


@dataclass(frozen=True, slots=True)
class Path:
    """A smoothed path: dense points, the sample index where each waypoint is passed.

    ``marks[i]`` is the index in ``points`` of the point standing for waypoint
    ``i`` (the waypoint itself on a straight joint, the middle of its corner
    curve otherwise). ``curvatures`` holds the curvature at each point.
    """

    points: np.ndarray
    curvatures: np.ndarray
    marks: tuple[int, ...]
    within_bound: bool
    kappa: float
    curves: tuple[np.ndarray, ...] = ()

    def max_curvature(self) -> float:
        return float(self.curvatures.max()) if len(self.curvatures) else 0.0

    def length(self) -> float:
        if len(self.points) < 2:
            return 0.0
        return float(np.hypot(*np.diff(self.points, axis=0).T).sum())


def smooth(waypoints, kappa: float, step: float = 2.0) -> Path:
    """Smooth a polyline of waypoints; sample it every ``step`` metres or finer.

    Repeated consecutive waypoints are merged (their marks coincide).
    """
    raw = [np.asarray(p, dtype=float) for p in waypoints]
    keep: list[np.ndarray] = []
    owner: list[int] = []
    for p in raw:
        if not keep or np.hypot(*(p - keep[-1])) > 1e-9:
            keep.append(p)
        owner.append(len(keep) - 1)
    n = len(keep)
    if n == 1:
        pts = keep[0][None, :]
        return Path(pts, np.zeros(1), tuple(0 for _ in raw), True, kappa, ())
    legs = [keep[i + 1] - keep[i] for i in range(n - 1)]
    lengths = [float(np.hypot(*v)) for v in legs]
    units = [v / ln for v, ln in zip(legs, lengths, strict=True)]
    want = [0.0] * n
    for i in range(1, n - 1):
        cos = max(-1.0, min(1.0, float(units[i - 1] @ units[i])))
        want[i] = corner_distance(math.acos(cos), kappa)
    got = list(want)
    ok = True
    for i in range(1, n - 1):
        room_in = (
            lengths[i - 1]
            if i == 1
            else lengths[i - 1] * want[i] / max(want[i] + want[i - 1], 1e-12)
        )
        room_out = (
            lengths[i] if i == n - 2 else lengths[i] * want[i] / max(want[i] + want[i + 1], 1e-12)
        )
        room = min(room_in, room_out)
        if want[i] > room + 1e-9:
            got[i] = room
            ok = False
    curves: list[np.ndarray] = []
    pieces: list[np.ndarray] = []
    kappas: list[np.ndarray] = []
    marks_kept = [0] * n
    count = 0

    def line(a: np.ndarray, b: np.ndarray) -> None:
        nonlocal count
        seg = float(np.hypot(*(b - a)))
        k = max(1, math.ceil(seg / step))
        t = np.linspace(0.0, 1.0, k + 1)[:-1, None]
        pieces.append(a + t * (b - a))
        kappas.append(np.zeros(k))
        count += k

    cursor = keep[0]
    for i in range(1, n - 1):
        d = got[i]
        if d <= 1e-9:
            line(cursor, keep[i])
            marks_kept[i] = count
            cursor = keep[i]
            continue
        first, second = corner_controls(keep[i], units[i - 1], units[i], d)
        line(cursor, first[0])
        for j, ctrl in enumerate((first, second)):
            arc = d * 1.2
            k = max(8, math.ceil(arc / step) * 2)
            t = np.linspace(0.0, 1.0, k + 1)[:-1]
            pts, d1, d2 = _cubic(ctrl, t)
            if j == 1:
                marks_kept[i] = count
            curves.append(ctrl)
            pieces.append(pts)
            kappas.append(curvature(d1, d2))
            count += k
        cursor = second[3]
    line(cursor, keep[-1])
    pieces.append(keep[-1][None, :])
    kappas.append(np.zeros(1))
    marks_kept[n - 1] = count
    points = np.vstack(pieces)
    return Path(
        points,
        np.concatenate(kappas),
        tuple(marks_kept[o] for o in owner),
        ok,
        kappa,
        tuple(curves),
    )
