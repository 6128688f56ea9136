"""A test helper: follow one smoothed path with the real PID and vehicle applications."""

from __future__ import annotations

import math

import numpy as np

from gravitas_smt.sim.app import App
from gravitas_smt.sim.bezier import smooth
from gravitas_smt.sim.community import Community
from gravitas_smt.sim.follow import Follower
from gravitas_smt.sim.pid import MarinePID
from gravitas_smt.sim.vehicle import SimMarine, VehicleParams


class Drive(App):
    def __init__(self, path, dt):
        super().__init__("drive", 1.0 / dt)
        self.follower = Follower(path)
        self.pos = None
        self.nav = {}
        self.errors = []
        self.headings = []

    def on_startup(self):
        self.register("NAV_X", "NAV_Y", "NAV_HEADING")

    def on_new_mail(self, mail):
        for m in mail:
            self.nav[m.name] = m.value

    def iterate(self, now):
        if "NAV_X" not in self.nav:
            return
        x, y = self.nav["NAV_X"], self.nav["NAV_Y"]
        self.headings.append(self.nav["NAV_HEADING"])
        heading = self.follower.update(x, y)
        pts = self.follower.path.points
        self.errors.append(float(np.hypot(pts[:, 0] - x, pts[:, 1] - y).min()))
        self.notify("DESIRED_HEADING", heading)
        self.notify("DESIRED_SPEED", 0.0 if self.follower.done else 1.5)
        self.notify("DESIRED_DEPTH", 5.0)
        if self.follower.done:
            self.community.stop()


def drive(waypoints, start, heading, dt=1.0, limit=20000.0):
    params = VehicleParams()
    path = smooth(waypoints, 0.75 * params.max_curvature)
    db = Community()
    d = db.add(Drive(path, dt))
    db.add(MarinePID(1.0 / dt))
    v = db.add(SimMarine(start, heading, params, 1.0 / dt))
    db.run_until(limit)
    return d, v, db


def final_error(v, point):
    return math.hypot(v.state.x - point[0], v.state.y - point[1])
