"""The vehicle's energy use, consistent with the mission's ``energy_per_meter``.

In calm water a metre through the water costs ``energy_per_meter`` (the
mission model's ``energyRequiredByMeter``), so a leg of length ``d`` costs
what the model's ``consumed(d)`` predicts at a scale of 100 %; in a strong
current each metre costs ``SIM_CURRENT_FACTOR`` times as much (the paper's
doubling). The :class:`Battery` application (``uSimBattery``) integrates
``ODOMETRY_DIST`` and posts ``ENERGY_USED`` and ``ENERGY_LEFT``, and
``ENERGY_DEPLETED = "true"`` once the energy is gone.

>>> leg_energy(100.0, energy_per_meter=1, factor=2.0)
200.0
"""

from __future__ import annotations

from .app import App
from .community import Variable


def leg_energy(metres: float, energy_per_meter: int, factor: float = 1.0) -> float:
    """Energy of ``metres`` through the water at a consumption ``factor``."""
    return metres * energy_per_meter * factor


class Battery(App):
    """The energy simulator application."""

    def __init__(
        self, energy: float, energy_per_meter: int, app_tick: float = 1.0, name: str = "uSimBattery"
    ) -> None:
        super().__init__(name, app_tick)
        self.capacity = float(energy)
        self.energy_per_meter = energy_per_meter
        self.used = 0.0
        self.factor = 1.0
        self.odometry: float | None = None
        self.depleted = False
        self._posted = 0.0

    @property
    def left(self) -> float:
        return self.capacity - self.used

    def on_startup(self) -> None:
        self.register("ODOMETRY_DIST", "SIM_CURRENT_FACTOR")
        self.notify("ENERGY_USED", 0.0)
        self.notify("ENERGY_LEFT", self.capacity)

    def on_new_mail(self, mail: list[Variable]) -> None:
        for m in mail:
            if m.name == "SIM_CURRENT_FACTOR":
                self.factor = float(m.value)
            elif m.name == "ODOMETRY_DIST":
                odo = float(m.value)
                if self.odometry is not None and odo > self.odometry:
                    self.used += leg_energy(odo - self.odometry, self.energy_per_meter, self.factor)
                self.odometry = odo

    def iterate(self, now: float) -> None:
        if self.used == self._posted:
            return
        self._posted = self.used
        self.notify_changed("ENERGY_USED", self.used)
        self.notify_changed("ENERGY_LEFT", self.left)
        if self.left <= 0 and not self.depleted:
            self.depleted = True
            self.notify("ENERGY_DEPLETED", "true")
