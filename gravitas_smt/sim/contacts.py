"""Surface vessels of the world, reported as MOOS-IvP ``NODE_REPORT`` strings.

The :class:`Contacts` application (``uSimContacts``) moves each vessel at its
constant velocity and posts one ``NODE_REPORT`` per vessel at its AppTick, in
the comma-separated ``KEY=value`` form of MOOS-IvP (``NAME``, ``X``, ``Y``,
``SPD``, ``HDG``, ``TYPE``, ``GROUP``: the group is ``friendly`` or
``hostile``). :func:`parse_report` reads one back.

>>> parse_report("NAME=alpha,X=10,Y=-2.5,SPD=0,HDG=0,TYPE=ship,GROUP=hostile")
('alpha', 'hostile', (10.0, -2.5))
"""

from __future__ import annotations

import math

from .app import App
from .follow import compass
from .world import Vessel


def node_report(v: Vessel, t: float) -> str:
    x, y = v.at(t)
    spd = math.hypot(*v.velocity)
    hdg = compass(*v.velocity) if spd > 0 else 0.0
    return f"NAME={v.name},X={x:.2f},Y={y:.2f},SPD={spd:.2f},HDG={hdg:.1f},TYPE=ship,GROUP={v.side}"


def parse_report(text: str) -> tuple[str, str, tuple[float, float]]:
    """``(name, group, (x, y))`` of a ``NODE_REPORT``."""
    fields = dict(part.split("=", 1) for part in text.split(",") if "=" in part)
    return fields["NAME"], fields.get("GROUP", ""), (float(fields["X"]), float(fields["Y"]))


class Contacts(App):
    """Posts the vessels' node reports."""

    def __init__(
        self, vessels: tuple[Vessel, ...], app_tick: float = 0.1, name: str = "uSimContacts"
    ):
        super().__init__(name, app_tick)
        self.vessels = vessels

    def iterate(self, now: float) -> None:
        for v in self.vessels:
            self.notify("NODE_REPORT", node_report(v, now))
