"""Strong currents at random, seeded: the schedule and the application that plays it.

:func:`current_schedule` draws, from ``numpy.random.default_rng(seed)``, for
each ``period`` of the run whether a strong current begins in it (probability
``chance``, the paper's 20 %), when, and for how long; scripted currents are
added whatever the seed. The schedule is a pure function of the world and the
seed, so the same seed gives the same currents.

The :class:`Currents` application posts ``DRIFT_X``/``DRIFT_Y`` (the ambient
current plus the strong current's drift while one is running: uSimMarine
applies them) and the simulator-side ``SIM_CURRENT_FACTOR`` (how much a metre
costs compared with calm water) and ``STRONG_CURRENT`` (``"true"``/``"false"``).
The GRAVITAS application never reads these two: it sees the current only
through its energy use, as the real vehicle would.

>>> from gravitas_smt.sim.world import Currents
>>> current_schedule(Currents(chance=0.0, scripted=((10.0, 5.0),)), 100.0, seed=1)
((10.0, 15.0),)
"""

from __future__ import annotations

import numpy as np

from .app import App
from .world import Currents as CurrentsSpec

Interval = tuple[float, float]


def current_schedule(spec: CurrentsSpec, horizon: float, seed: int) -> tuple[Interval, ...]:
    """The strong-current intervals ``(start, end)`` up to ``horizon`` seconds, sorted."""
    rng = np.random.default_rng(seed)
    out: list[Interval] = [(s, s + d) for s, d in spec.scripted]
    t = 0.0 if spec.chance > 0 else horizon  # no chance: nothing to draw (the generator is this call's own)
    while t < horizon:
        hit, offset, length = rng.random(), rng.random(), rng.random()
        if hit < spec.chance:
            start = t + offset * spec.period
            lo, hi = spec.duration
            out.append((round(start, 3), round(start + lo + length * (hi - lo), 3)))
        t += spec.period
    return tuple(sorted(out))


def active(schedule: tuple[Interval, ...], t: float) -> bool:
    """Whether a strong current is running at time ``t``."""
    return any(a <= t < b for a, b in schedule)


class Currents(App):
    """The environment application (``uSimCurrents``)."""

    def __init__(
        self,
        spec: CurrentsSpec,
        schedule: tuple[Interval, ...],
        app_tick: float = 1.0,
        name: str = "uSimCurrents",
    ) -> None:
        super().__init__(name, app_tick)
        self.spec = spec
        self.schedule = schedule
        self.state: bool | None = None

    def iterate(self, now: float) -> None:
        strong = active(self.schedule, now)
        if strong == self.state:
            return
        self.state = strong
        dx, dy = self.spec.ambient
        if strong:
            dx, dy = dx + self.spec.drift[0], dy + self.spec.drift[1]
        self.notify("DRIFT_X", dx)
        self.notify("DRIFT_Y", dy)
        self.notify("SIM_CURRENT_FACTOR", self.spec.factor if strong else 1.0)
        self.notify("STRONG_CURRENT", "true" if strong else "false")
