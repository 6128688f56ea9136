"""The paper's goal-consistency scene: how the vehicle reports at the end of its survey.

When a friendly vessel is within acoustic range the vehicle reports through
the acoustic modem and stays submerged. Otherwise it must surface to reach a
satellite, but never within the hostile radius (the paper's 3 units) of a
hostile vessel: it first moves away, to ``radius + margin`` from the nearest
hostile, and decides again from there.

>>> decide((0, 0), {"alpha": (500, 0)}, [], acoustic_range=1000, hostile_radius=3, margin=20)
Decision(action='acoustic', friendly='alpha', target=None)
>>> decide((0, 0), {}, [(10, 0)], acoustic_range=1000, hostile_radius=30, margin=20)
Decision(action='evade', friendly=None, target=(-40.0, 0.0))
>>> decide((0, 0), {}, [(100, 0)], acoustic_range=1000, hostile_radius=30, margin=20).action
'surface'
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

XY = tuple[float, float]


@dataclass(frozen=True, slots=True)
class Decision:
    """``acoustic`` (to ``friendly``), ``surface``, or ``evade`` (go to ``target`` first)."""

    action: str
    friendly: str | None = None
    target: XY | None = None


def _d(p: XY, q: XY) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


def too_close(p: XY, hostiles: Sequence[XY], radius: float) -> bool:
    """Whether ``p`` is within (or at) ``radius`` of a hostile."""
    return any(_d(p, h) <= radius for h in hostiles)


def decide(
    position: XY,
    friendlies: Mapping[str, XY],
    hostiles: Sequence[XY],
    acoustic_range: float,
    hostile_radius: float,
    margin: float,
) -> Decision:
    """What to do now to deliver the report (see the module docstring)."""
    in_range = sorted(
        (_d(position, p), name)
        for name, p in friendlies.items()
        if _d(position, p) <= acoustic_range
    )
    if in_range:
        return Decision("acoustic", friendly=in_range[0][1])
    if not too_close(position, hostiles, hostile_radius):
        return Decision("surface")
    p = (float(position[0]), float(position[1]))
    for _ in range(16):
        near = [h for h in hostiles if _d(p, h) < hostile_radius + margin]
        if not near:
            break
        h = min(near, key=lambda q: _d(p, q))
        dx, dy = p[0] - h[0], p[1] - h[1]
        n = math.hypot(dx, dy)
        ux, uy = (1.0, 0.0) if n < 1e-9 else (dx / n, dy / n)
        p = (h[0] + ux * (hostile_radius + margin), h[1] + uy * (hostile_radius + margin))
    return Decision("evade", target=p)
