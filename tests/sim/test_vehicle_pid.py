"""Kinematics and the PID loops: legs arrive within tolerance, turn and depth limits hold."""

from __future__ import annotations

import math

import pytest

from gravitas_smt.sim.pid import Pid, heading_error
from gravitas_smt.sim.vehicle import VehicleParams, VehicleState, step

from .drive import drive, final_error


def test_straight_leg_arrives_within_tolerance_at_cruise_speed():
    d, v, db = drive([(0, 0), (0, 600)], start=(0, 0), heading=0.0)
    assert d.follower.done
    assert final_error(v, (0, 600)) <= 5.0
    assert max(d.errors) < 1.0  # never leaves the line
    assert db.time == pytest.approx(600 / 1.5, rel=0.03)
    assert v.state.depth == pytest.approx(5.0, abs=0.2)


def test_leg_starting_off_heading_turns_within_the_turn_rate_and_arrives():
    d, v, _ = drive([(0, 0), (400, 300)], start=(0, 0), heading=200.0)
    assert d.follower.done and final_error(v, (400, 300)) <= 5.0
    rates = [abs(heading_error(a, b)) for a, b in zip(d.headings, d.headings[1:], strict=False)]
    assert max(rates) <= VehicleParams().max_turn_rate + 1e-9


def test_lawnmower_lanes_are_tracked_closely():
    wps = []
    for k in range(7):
        xs = (0, 300) if k % 2 == 0 else (300, 0)
        wps += [(xs[0], 27 * k), (xs[1], 27 * k)]
    d, v, _ = drive(wps, start=(0, 0), heading=90.0)
    assert d.follower.done
    assert max(d.errors) < 3.0


def test_kinematics_clamp_turn_rate_speed_and_depth():
    p = VehicleParams()
    s = step(
        VehicleState(0, 0, 0.0, 1.5, 99.9),
        p,
        rudder=500,
        thrust=1000,
        elevator=100,
        drift=(0, 0),
        dt=1.0,
    )
    assert s.heading == pytest.approx(p.max_turn_rate)
    assert s.speed <= p.max_speed and s.depth == p.max_depth
    up = step(VehicleState(0, 0, 0.0, 0.0, 0.2), p, 0, 0, -100, (0, 0), 1.0)
    assert up.depth == 0.0


def test_drift_moves_the_vehicle_but_not_its_odometry():
    s = step(VehicleState(0, 0, 0.0, 0.0), VehicleParams(), 0, 0, 0, (0.5, -0.25), 2.0)
    assert (s.x, s.y, s.odometry) == (pytest.approx(1.0), pytest.approx(-0.5), 0.0)


def test_heading_error_wraps_and_pid_limits():
    assert heading_error(10.0, 350.0) == -20.0
    assert heading_error(0.0, 180.0) == 180.0
    pid = Pid(kp=1.0, ki=1.0, kd=0.0, limit=5.0, integral_limit=2.0)
    assert pid.update(100.0, 1.0) == 5.0
    assert pid.integral == 2.0
    assert math.isclose(Pid(kp=0.0, ki=0.0, kd=2.0, limit=100).update(3.0, 1.0), 0.0)
