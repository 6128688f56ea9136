"""Pure-pursuit path following: the desired heading that keeps the vehicle on a path.

The follower keeps a monotone progress index along the dense points of a
smoothed :class:`~gravitas_smt.sim.bezier.Path`: each update moves it to the
nearest point within a window ahead, then steers toward the first point at
least ``lookahead`` metres away (the IvP Helm's waypoint behaviour steers to a
lead point the same way). ``passed(mark)`` says whether a waypoint's mark has
been reached, which is how the GRAVITAS application learns that a lane,
a survey or a transit leg has ended.

>>> import numpy as np
>>> from gravitas_smt.sim.bezier import smooth
>>> f = Follower(smooth([(0, 0), (0, 100)], kappa=0.1))
>>> f.update(0.0, 0.0)
0.0
>>> f.update(0.0, 99.5), f.done
(0.0, True)
"""

from __future__ import annotations

import math

import numpy as np

from .bezier import Path


def compass(dx: float, dy: float) -> float:
    """The compass heading (degrees, 0 north, clockwise) of a direction."""
    return math.degrees(math.atan2(dx, dy)) % 360.0


class Follower:
    """Follows one path; ``done`` once within ``capture`` metres of its end."""

    def __init__(self, path: Path, lookahead: float = 8.0, capture: float = 3.0, window: int = 60):
        self.path = path
        self.lookahead = lookahead
        self.capture = capture
        self.window = window
        self.index = 0
        self.done = len(path.points) <= 1

    def passed(self, mark: int) -> bool:
        return self.done or self.index >= mark

    def update(self, x: float, y: float) -> float:
        """Advance the progress from the position ``(x, y)`` and return the desired heading."""
        pts = self.path.points
        last = len(pts) - 1
        hi = min(last, self.index + self.window)
        seg = pts[self.index : hi + 1]
        d = np.hypot(seg[:, 0] - x, seg[:, 1] - y)
        self.index += int(np.argmin(d))
        end = pts[last]
        if math.hypot(end[0] - x, end[1] - y) <= self.capture and self.index >= last - self.window:
            self.index = last
            self.done = True
        j = self.index
        while j < last and math.hypot(pts[j][0] - x, pts[j][1] - y) < self.lookahead:
            j += 1
        tx, ty = pts[j]
        if abs(tx - x) < 1e-9 and abs(ty - y) < 1e-9:
            if last == 0:
                return 0.0
            a, b = pts[max(0, last - 1)], pts[last]
            return compass(b[0] - a[0], b[1] - a[1])
        return compass(tx - x, ty - y)
