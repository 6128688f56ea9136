"""The application base class: what a MOOS ``CMOOSApp`` offers, on a simulated clock.

A subclass overrides ``on_startup`` (register for mail), ``on_new_mail`` (read
it) and ``iterate`` (do one step of work and post results with ``notify``).
``app_tick`` and ``comms_tick`` are in Hz, as in a MOOS mission file.

>>> class Counter(App):
...     def iterate(self, now): self.notify("COUNT", now)
>>> Counter("c", app_tick=2).app_tick
2.0
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import InternalError

if TYPE_CHECKING:
    from .community import Community, Value, Variable


class App:
    """One application of a community; ``name`` is its MOOS process name."""

    def __init__(self, name: str, app_tick: float = 1.0, comms_tick: float | None = None) -> None:
        if app_tick <= 0 or (comms_tick is not None and comms_tick <= 0):
            raise InternalError(f"{name}: ticks must be positive")
        self.name = name
        self.app_tick = float(app_tick)
        self.comms_tick = float(comms_tick if comms_tick is not None else app_tick)
        self.outbox: list[tuple[str, Value]] = []
        self.inbox: list[Variable] = []
        self.community: Community | None = None
        self._last: dict[str, Value] = {}

    def attach(self, community: Community) -> None:
        self.community = community

    # -- the MOOS client interface ------------------------------------------------
    def register(self, *names: str) -> None:
        """Subscribe to variables; their mail arrives at the next comms events."""
        if self.community is None:
            raise InternalError(f"{self.name} registered before joining a community")
        for name in names:
            self.community.subscribe(self, name)

    def notify(self, name: str, value: Value) -> None:
        """Post a variable; it reaches the database at this application's next comms event."""
        self.outbox.append((name, value))

    def notify_changed(self, name: str, value: Value, digits: int = 3) -> None:
        """Post ``value`` (doubles rounded to ``digits`` decimals) unless it was posted last.

        MOOS applications commonly post on change; it keeps the database and
        the log small on long straight legs.
        """
        if not isinstance(value, str):
            value = round(float(value), digits)
        if self._last.get(name) != value:
            self._last[name] = value
            self.outbox.append((name, value))

    @property
    def now(self) -> float:
        return 0.0 if self.community is None else self.community.time

    # -- overridden by applications ---------------------------------------------
    def on_startup(self) -> None:
        """Called once when the application joins the community."""

    def on_new_mail(self, mail: list[Variable]) -> None:
        """Called at a comms event with the mail received since the last one."""

    def iterate(self, now: float) -> None:
        """Called at each AppTick with the simulated time in seconds."""
