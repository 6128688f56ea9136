"""A pMarinePID-like controller: heading, speed and depth loops.

It reads ``DESIRED_HEADING``/``DESIRED_SPEED``/``DESIRED_DEPTH`` and
``NAV_HEADING``/``NAV_SPEED``/``NAV_DEPTH`` and posts ``DESIRED_RUDDER``,
``DESIRED_THRUST`` and ``DESIRED_ELEVATOR``, each clamped to ±100 % (thrust to
[0, 100]). The speed loop adds pMarinePID's feed-forward ``speed *
thrust_factor`` to its PID term. The heading error is wrapped to (-180, 180].

>>> pid = Pid(kp=2.0, ki=0.0, kd=0.0, limit=100.0)
>>> pid.update(10.0, 1.0)
20.0
>>> heading_error(350.0, 10.0)
20.0
"""

from __future__ import annotations

from dataclasses import dataclass

from .app import App
from .community import Variable


def heading_error(current: float, desired: float) -> float:
    """``desired - current`` in compass degrees, wrapped to (-180, 180]."""
    err = (desired - current) % 360.0
    return err - 360.0 if err > 180.0 else err


@dataclass(slots=True)
class Pid:
    """One PID loop with an integral limit and an output limit (symmetric)."""

    kp: float
    ki: float
    kd: float
    limit: float
    integral_limit: float = 50.0
    integral: float = 0.0
    previous: float | None = None

    def update(self, error: float, dt: float) -> float:
        self.integral = max(
            -self.integral_limit, min(self.integral_limit, self.integral + error * dt)
        )
        derivative = 0.0 if self.previous is None or dt <= 0 else (error - self.previous) / dt
        self.previous = error
        out = self.kp * error + self.ki * self.integral + self.kd * derivative
        return max(-self.limit, min(self.limit, out))


class MarinePID(App):
    """The controller application (``pMarinePID``)."""

    def __init__(
        self, app_tick: float = 1.0, thrust_factor: float = 20.0, name: str = "pMarinePID"
    ):
        super().__init__(name, app_tick)
        self.thrust_factor = thrust_factor
        self.heading = Pid(kp=2.0, ki=0.0, kd=0.0, limit=100.0)
        self.speed = Pid(kp=10.0, ki=1.0, kd=0.0, limit=100.0, integral_limit=10.0)
        self.depth = Pid(kp=40.0, ki=0.0, kd=0.0, limit=100.0)
        self.nav: dict[str, float] = {}
        self.desired: dict[str, float] = {}

    def on_startup(self) -> None:
        self.register(
            "NAV_HEADING",
            "NAV_SPEED",
            "NAV_DEPTH",
            "DESIRED_HEADING",
            "DESIRED_SPEED",
            "DESIRED_DEPTH",
        )

    def on_new_mail(self, mail: list[Variable]) -> None:
        for m in mail:
            target = self.nav if m.name.startswith("NAV_") else self.desired
            target[m.name.split("_", 1)[1]] = float(m.value)

    def iterate(self, now: float) -> None:
        if "SPEED" not in self.desired or "HEADING" not in self.nav:
            return
        dt = 1.0 / self.app_tick
        want_speed = self.desired["SPEED"]
        elevator = self.depth.update(
            self.desired.get("DEPTH", 0.0) - self.nav.get("DEPTH", 0.0), dt
        )
        self.notify_changed("DESIRED_ELEVATOR", elevator)
        if want_speed <= 0.0:  # all stop: hold the rudder, keep the depth loop
            self.notify_changed("DESIRED_RUDDER", 0.0)
            self.notify_changed("DESIRED_THRUST", 0.0)
            return
        rudder = self.heading.update(
            heading_error(self.nav["HEADING"], self.desired.get("HEADING", self.nav["HEADING"])), dt
        )
        thrust = want_speed * self.thrust_factor + self.speed.update(
            want_speed - self.nav.get("SPEED", 0.0), dt
        )
        self.notify_changed("DESIRED_RUDDER", rudder)
        self.notify_changed("DESIRED_THRUST", max(0.0, min(100.0, thrust)))
