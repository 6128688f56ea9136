"""New goals that appear during a mission (``uSimGoals``).

At each new goal's time the application posts ``GRAVITAS_NEW_GOAL``, the new
area as a JSON object in the mission file's area format; the GRAVITAS
application adds it to its goals and re-plans.

>>> from gravitas_smt.mission.spec import Area
>>> area_json(Area("N", (1, 2), 3, 4, 5))
'{"name": "N", "origin": [1, 2], "width": 3, "height": 4, "reward": 5, "critical": false}'
"""

from __future__ import annotations

import json

from ..mission.spec import Area
from .app import App
from .world import NewGoal


def area_json(area: Area) -> str:
    return json.dumps(
        {
            "name": area.name,
            "origin": list(area.origin),
            "width": area.width,
            "height": area.height,
            "reward": area.reward,
            "critical": area.critical,
        }
    )


class NewGoals(App):
    """Posts each new goal once its time has come."""

    def __init__(self, goals: tuple[NewGoal, ...], app_tick: float = 1.0, name: str = "uSimGoals"):
        super().__init__(name, app_tick)
        self.todo = sorted(goals, key=lambda g: g.time)

    def iterate(self, now: float) -> None:
        while self.todo and self.todo[0].time <= now:
            self.notify("GRAVITAS_NEW_GOAL", area_json(self.todo.pop(0).area))
