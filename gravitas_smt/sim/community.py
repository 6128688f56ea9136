"""A MOOSDB-shaped publish/subscribe community run on a simulated clock.

MOOS-IvP applications never call one another: each posts variables to the
MOOSDB (``Notify``), subscribes to the ones it needs (``Register``), receives
them as mail (``OnNewMail``) and does its work in ``Iterate``. Each runs at
its own ``AppTick`` (iterations per second) and ``CommsTick`` (mail exchanges
per second). This module keeps those semantics and replaces wall-clock threads
by one deterministic event loop:

- A posted variable goes to the application's outbox; at the poster's next
  comms event the outbox is sent to the database, which stamps it (value,
  source, time), stores it and queues a copy in the inbox of every subscriber.
- At a comms event an application sends its outbox, then receives its inbox in
  posting order (``on_new_mail``); when several applications are due at one
  instant, all of them send before any of them receives. Registering for a variable that
  already exists delivers its current value at the next comms event, as the
  MOOSDB does.
- Events are ordered by (time, application order, comms before iterate), so the
  same community gives the same run, event for event.

>>> from gravitas_smt.sim.app import App
>>> class Echo(App):
...     def on_startup(self): self.register("PING")
...     def on_new_mail(self, mail): self.got = [m.value for m in mail]
>>> db = Community()
>>> echo = db.add(Echo("echo"))
>>> db.post("PING", 1.0, source="test")
>>> db.run_until(1.0)
>>> echo.got
[1.0]
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import InternalError

if TYPE_CHECKING:
    from .app import App

Value = float | str


@dataclass(frozen=True, slots=True)
class Variable:
    """One posted value of a MOOS variable: its value, who posted it and when."""

    name: str
    value: Value
    source: str
    time: float

    @property
    def kind(self) -> str:
        """``"double"`` or ``"string"``, as MOOS types a variable."""
        return "string" if isinstance(self.value, str) else "double"


#: an observer sees every variable the database accepts (the log uses it)
Observer = Callable[[Variable], None]


class Community:
    """The database and the scheduler of a set of applications.

    ``time`` is the simulated clock in seconds. ``add`` places applications in
    their scheduling order; ``run_until`` advances the clock.
    """

    def __init__(self) -> None:
        self.time = 0.0
        self.apps: list[App] = []
        self.vars: dict[str, Variable] = {}
        self._subscribers: dict[str, list[App]] = {}
        self._observers: list[Observer] = []
        self._queue: list[tuple[float, int, int, int]] = []
        self._seq = 0
        self.stopped = False

    # -- membership -------------------------------------------------------------
    def add(self, app: App) -> App:
        """Join ``app`` to the community; it starts up at the current time."""
        if any(a.name == app.name for a in self.apps):
            raise InternalError(f"two applications named {app.name!r} in one community")
        index = len(self.apps)
        self.apps.append(app)
        app.attach(self)
        app.on_startup()
        if app.comms_tick == app.app_tick:
            self._push(self.time, index, 2)  # comms and iterate at the same instants: one event
        else:
            self._push(self.time, index, 0)
            self._push(self.time, index, 1)
        return app

    def observe(self, observer: Observer) -> None:
        """Call ``observer`` with every variable the database accepts, in order."""
        self._observers.append(observer)

    # -- the database ---------------------------------------------------------
    def subscribe(self, app: App, name: str) -> None:
        subs = self._subscribers.setdefault(name, [])
        if app not in subs:
            subs.append(app)
            if name in self.vars:
                app.inbox.append(self.vars[name])

    def publish(self, name: str, value: Value, source: str, time: float | None = None) -> None:
        """Store a variable and queue it for its subscribers (the database's side of Notify)."""
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise InternalError(f"MOOS variables are doubles or strings, not {value!r} for {name}")
        if not isinstance(value, str):
            value = float(value)
            if not math.isfinite(value):
                raise InternalError(f"non-finite value posted to {name} by {source}")
        previous = self.vars.get(name)
        if previous is not None and previous.kind != (
            "string" if isinstance(value, str) else "double"
        ):
            raise InternalError(
                f"{source} posted a {type(value).__name__} to the {previous.kind} {name}"
            )
        var = Variable(name, value, source, self.time if time is None else time)
        self.vars[name] = var
        for observer in self._observers:
            observer(var)
        for app in self._subscribers.get(name, ()):
            app.inbox.append(var)

    def post(self, name: str, value: Value, source: str = "community") -> None:
        """Post directly into the database (for configuration and tests)."""
        self.publish(name, value, source)

    def get(self, name: str) -> Variable | None:
        """The current value of a variable, or ``None`` when nobody posted it yet."""
        return self.vars.get(name)

    # -- the scheduler --------------------------------------------------------
    def _push(self, when: float, index: int, kind: int) -> None:
        self._seq += 1
        heapq.heappush(self._queue, (round(when, 9), index, kind, self._seq))

    def stop(self) -> None:
        """Ask the loop to stop after the current event (an application's quit request)."""
        self.stopped = True

    def run_until(self, end: float, on_time: Callable[[float], None] | None = None) -> None:
        """Run every event with a time up to ``end`` (seconds).

        All events due at one instant run in three phases: every due
        application sends its outbox, then every due application receives its
        mail, then every due application iterates (in community order).
        """
        while self._queue and not self.stopped:
            when = self._queue[0][0]
            if when > end + 1e-9:
                break
            due: list[tuple[int, int]] = []
            while self._queue and self._queue[0][0] == when:
                _, index, kind, _ = heapq.heappop(self._queue)
                due.append((index, kind))
            if when > self.time and on_time is not None:
                on_time(when)
            self.time = max(self.time, when)
            comms = [self.apps[i] for i, k in due if k != 1]
            for app in comms:
                outbox, app.outbox = app.outbox, []
                for name, value in outbox:
                    self.publish(name, value, app.name)
            for app in comms:
                if app.inbox:
                    mail, app.inbox = app.inbox, []
                    app.on_new_mail(mail)
            for index, kind in due:
                app = self.apps[index]
                if kind != 0:
                    app.iterate(self.time)
                    self._push(when + 1.0 / app.app_tick, index, kind)
                else:
                    self._push(when + 1.0 / app.comms_tick, index, 0)
        if not self.stopped:
            self.time = max(self.time, end)

    def names(self) -> Iterable[str]:
        return sorted(self.vars)
