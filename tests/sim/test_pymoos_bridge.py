"""The pymoos bridge against a stand-in pymoos module (no real MOOSDB here)."""

from __future__ import annotations

import sys
import types

import pytest

from gravitas_smt.errors import UnsupportedError
from gravitas_smt.sim.app import App


class FakeMsg:
    def __init__(self, key, value, source, t):
        self._k, self._v, self._s, self._t = key, value, source, t

    def key(self):
        return self._k

    def is_string(self):
        return isinstance(self._v, str)

    def string(self):
        return self._v

    def double(self):
        return self._v

    def source(self):
        return self._s

    def time(self):
        return self._t


class FakeComms:
    def __init__(self):
        self.registered, self.posted, self.inbox = [], [], []

    def set_on_connect_callback(self, f):
        self.on_connect = f

    def set_on_mail_callback(self, f):
        self.on_mail = f

    def register(self, name, interval):
        self.registered.append(name)

    def notify(self, name, value, t):
        self.posted.append((name, value))

    def fetch(self):
        out, self.inbox = self.inbox, []
        return out

    def run(self, host, port, name):
        self.on_connect()
        self.inbox.append(FakeMsg("NAV_X", 12.5, "uSimMarine", 100.0))
        self.on_mail()


class Echo(App):
    def on_startup(self):
        self.register("NAV_X")

    def on_new_mail(self, mail):
        self.x = mail[-1].value

    def iterate(self, now):
        self.notify("DESIRED_HEADING", self.x * 2)
        self.community.stop()


def test_bridge_registers_delivers_mail_and_posts(monkeypatch):
    clock = iter(range(100, 10_000))
    fake = types.SimpleNamespace(comms=FakeComms, time=lambda: float(next(clock)))
    monkeypatch.setitem(sys.modules, "pymoos", fake)
    from gravitas_smt.sim.pymoos_bridge import MoosBridge

    bridge = MoosBridge(Echo("echo", app_tick=100.0))
    bridge.run(duration=5)
    assert bridge.comms.registered == ["NAV_X"]
    assert bridge.comms.posted == [("DESIRED_HEADING", 25.0)]


def test_bridge_without_pymoos_is_an_unsupported_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymoos", None)
    from gravitas_smt.sim.pymoos_bridge import MoosBridge

    with pytest.raises(UnsupportedError):
        MoosBridge(Echo("echo"))
