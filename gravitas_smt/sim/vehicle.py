"""A uSimMarine-like vehicle simulator: REMUS-100 kinematics with drift.

It reads the actuator commands pMarinePID posts (``DESIRED_RUDDER`` and
``DESIRED_THRUST`` in percent, ``DESIRED_ELEVATOR`` in percent of the dive
rate) and the water current (``DRIFT_X``, ``DRIFT_Y`` in m/s, as uSimMarine
does), integrates one step per AppTick and posts ``NAV_X``, ``NAV_Y``,
``NAV_DEPTH``, ``NAV_HEADING`` (compass degrees: 0 north, clockwise),
``NAV_SPEED`` (through the water) and ``ODOMETRY_DIST`` (metres through the
water, as pOdometry would), each rounded to 3 decimals and posted when it
changes.

The yaw rate is proportional to the rudder and never exceeds
``max_turn_rate``; speed follows thrust (``speed = thrust / thrust_factor``,
uSimMarine's rule) with a first-order lag and a maximum; depth changes at most
``max_depth_rate`` and stays within ``[0, max_depth]``.

>>> p = VehicleParams()
>>> p.cruise_speed, round(p.max_curvature, 4)
(1.5, 0.1745)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .app import App
from .community import Variable


@dataclass(frozen=True, slots=True)
class VehicleParams:
    """REMUS-100-like figures: cruise 1.5 m/s, 15 deg/s turns, 100 m depth rating."""

    cruise_speed: float = 1.5
    max_speed: float = 2.5
    max_turn_rate: float = 15.0  # deg/s
    thrust_factor: float = 20.0  # speed (m/s) = thrust (%) / thrust_factor
    speed_lag: float = 2.0  # s, first-order time constant of the speed response
    max_depth: float = 100.0
    max_depth_rate: float = 0.5  # m/s

    @property
    def max_curvature(self) -> float:
        """The tightest curvature (1/m) the turn rate can follow at cruise speed."""
        return math.radians(self.max_turn_rate) / self.cruise_speed


@dataclass(slots=True)
class VehicleState:
    x: float
    y: float
    heading: float  # compass degrees
    speed: float = 0.0
    depth: float = 0.0
    odometry: float = 0.0


def step(
    state: VehicleState,
    params: VehicleParams,
    rudder: float,
    thrust: float,
    elevator: float,
    drift: tuple[float, float],
    dt: float,
) -> VehicleState:
    """Advance the kinematics by ``dt`` seconds (a pure function of its inputs).

    >>> s = step(VehicleState(0, 0, 90.0, 1.5), VehicleParams(), 0, 30, 0, (0, 0), 2.0)
    >>> round(s.x, 6), round(s.y, 6), s.odometry
    (3.0, 0.0, 3.0)
    """
    rate = max(
        -params.max_turn_rate, min(params.max_turn_rate, rudder / 100.0 * params.max_turn_rate)
    )
    target = max(0.0, min(params.max_speed, thrust / params.thrust_factor))
    speed = state.speed + (target - state.speed) * min(1.0, dt / params.speed_lag)
    mid = math.radians(state.heading + rate * dt / 2.0)
    mean_speed = (state.speed + speed) / 2.0
    x = state.x + (mean_speed * math.sin(mid) + drift[0]) * dt
    y = state.y + (mean_speed * math.cos(mid) + drift[1]) * dt
    dz = max(
        -params.max_depth_rate, min(params.max_depth_rate, elevator / 100.0 * params.max_depth_rate)
    )
    depth = max(0.0, min(params.max_depth, state.depth + dz * dt))
    heading = (state.heading + rate * dt) % 360.0
    return VehicleState(x, y, heading, speed, depth, state.odometry + mean_speed * dt)


class SimMarine(App):
    """The vehicle simulator application (``uSimMarine``)."""

    def __init__(
        self,
        start: tuple[float, float],
        heading: float = 0.0,
        params: VehicleParams | None = None,
        app_tick: float = 1.0,
        name: str = "uSimMarine",
    ) -> None:
        super().__init__(name, app_tick)
        self.params = params or VehicleParams()
        self.state = VehicleState(float(start[0]), float(start[1]), heading % 360.0)
        self.rudder = self.thrust = self.elevator = 0.0
        self.drift = (0.0, 0.0)

    def on_startup(self) -> None:
        self.register("DESIRED_RUDDER", "DESIRED_THRUST", "DESIRED_ELEVATOR", "DRIFT_X", "DRIFT_Y")
        self._post()

    def on_new_mail(self, mail: list[Variable]) -> None:
        for m in mail:
            if m.name == "DESIRED_RUDDER":
                self.rudder = float(m.value)
            elif m.name == "DESIRED_THRUST":
                self.thrust = float(m.value)
            elif m.name == "DESIRED_ELEVATOR":
                self.elevator = float(m.value)
            elif m.name == "DRIFT_X":
                self.drift = (float(m.value), self.drift[1])
            elif m.name == "DRIFT_Y":
                self.drift = (self.drift[0], float(m.value))

    def iterate(self, now: float) -> None:
        self.state = step(
            self.state,
            self.params,
            self.rudder,
            self.thrust,
            self.elevator,
            self.drift,
            1.0 / self.app_tick,
        )
        self._post()

    def _post(self) -> None:
        s = self.state
        self.notify_changed("NAV_X", s.x)
        self.notify_changed("NAV_Y", s.y)
        self.notify_changed("NAV_DEPTH", s.depth)
        self.notify_changed("NAV_HEADING", s.heading)
        self.notify_changed("NAV_SPEED", s.speed)
        self.notify_changed("ODOMETRY_DIST", s.odometry)
