"""A thin adapter that runs one of this package's applications against a real MOOSDB.

**Untested here**: this project's machines have no MOOSDB and no ``pymoos``
(the optional extra ``gravitas_smt[moos]``); the adapter is written against
pymoos's documented ``comms`` API (``set_on_connect_callback``,
``set_on_mail_callback``, ``register``, ``notify``, ``fetch``, ``run``,
``time``) and kept small so that it is easy to check by hand. Because the
simulated community uses MOOS-IvP's own variable names (``NAV_X``, ``NAV_Y``,
``NAV_HEADING``, ``DESIRED_HEADING``, ...), the same application objects can
run in either.

Usage (e.g. the GRAVITAS application next to a real uSimMarine/pMarinePID)::

    bridge = MoosBridge(Gravitas(world, log, kappa), host="localhost", port=9000)
    bridge.run(duration=3600)

The application's ``register`` calls become MOOS registrations on connect;
mail from ``fetch()`` is handed to ``on_new_mail`` as
:class:`~gravitas_smt.sim.community.Variable` objects; ``iterate`` runs at the
application's AppTick on MOOS time and its posts go out with ``notify``.
"""

from __future__ import annotations

import importlib
import time as _time
from typing import Any

from ..errors import UnsupportedError
from .app import App
from .community import Variable


def _pymoos() -> Any:
    try:
        return importlib.import_module("pymoos")
    except ModuleNotFoundError:
        raise UnsupportedError(
            "the MOOS bridge needs pymoos: pip install 'gravitas_smt[moos]'"
        ) from None


class _Registry:
    """What an application sees as its community when it runs under a real MOOSDB."""

    def __init__(self, bridge: MoosBridge) -> None:
        self.bridge = bridge
        self.names: list[str] = []

    @property
    def time(self) -> float:
        return self.bridge.moos_time() - self.bridge.t0

    def subscribe(self, app: App, name: str) -> None:
        if name not in self.names:
            self.names.append(name)
            if self.bridge.connected:
                self.bridge.comms.register(name, 0)

    def stop(self) -> None:
        self.bridge.stopped = True


class MoosBridge:
    """Connects ``app`` to the MOOSDB at ``host:port`` under the app's name (or ``name``)."""

    def __init__(
        self, app: App, host: str = "localhost", port: int = 9000, name: str | None = None
    ) -> None:
        pymoos = _pymoos()
        self.app = app
        self.comms = pymoos.comms()
        self.connected = False
        self.stopped = False
        self.registry = _Registry(self)
        self.t0 = 0.0
        app.community = self.registry  # type: ignore[assignment]
        self.comms.set_on_connect_callback(self._on_connect)
        self.comms.set_on_mail_callback(self._on_mail)
        self.host, self.port, self.name = host, port, name or app.name

    def moos_time(self) -> float:
        return float(_pymoos().time())

    def _on_connect(self) -> bool:
        self.connected = True
        for name in self.registry.names:
            self.comms.register(name, 0)
        return True

    def _on_mail(self) -> bool:
        mail = []
        for msg in self.comms.fetch():
            value = msg.string() if msg.is_string() else msg.double()
            mail.append(Variable(msg.key(), value, msg.source(), msg.time() - self.t0))
        if mail:
            self.app.on_new_mail(mail)
        return True

    def _flush(self) -> None:
        outbox, self.app.outbox = self.app.outbox, []
        for name, value in outbox:
            self.comms.notify(name, value, self.moos_time())

    def run(self, duration: float | None = None) -> None:
        """Run the application until ``duration`` seconds of MOOS time pass or it stops itself."""
        self.t0 = self.moos_time()
        self.app.on_startup()
        self.comms.run(self.host, self.port, self.name)
        period = 1.0 / self.app.app_tick
        while not self.stopped and (duration is None or self.registry.time < duration):
            start = self.moos_time()
            self.app.iterate(self.registry.time)
            self._flush()
            _time.sleep(max(0.0, period - (self.moos_time() - start)))
        self._flush()
