"""Interpret: the learning rule on the paper's numbers, the re-planning mission, reporting."""

from __future__ import annotations

import pytest

from gravitas_smt.mission.spec import Area, Mission
from gravitas_smt.sim.model import learn_scale, replanning_mission, unscaled_expected
from gravitas_smt.sim.reporting import decide, too_close


def test_learning_rule_on_the_papers_numbers():
    assert learn_scale(23284, 14400) == 162
    assert learn_scale(17411, 16800) == 104
    assert learn_scale(14400, 14400) == 100
    with pytest.raises(ValueError):
        learn_scale(1, 0)


def test_replanning_mission_starts_from_the_current_state():
    a, b = Area("A", (0, 0), 10, 10, 5), Area("B", (20, 0), 10, 10, 7, critical=True)
    m = Mission(
        (0, 0), (50, 0), 1000, (a, b), energy_per_meter=2, hostile_radius=9, rendezvous="required"
    )
    r = replanning_mission(m, (3, 4), 512.7, 162, (b,))
    assert (r.start, r.energy, r.consumption_scale_percent, r.areas) == ((3, 4), 512, 162, (b,))
    assert (r.final, r.energy_per_meter, r.hostile_radius, r.rendezvous) == (
        (50, 0),
        2,
        9,
        "required",
    )
    assert unscaled_expected(r, 101) == 202
    # no area left: a surveyed area stands in with no reward and no obligation
    none_left = replanning_mission(m, (3, 4), 10, 100, (), placeholder=b)
    assert none_left.areas[0].reward == 0 and not none_left.areas[0].critical


def test_reporting_prefers_acoustics_and_never_surfaces_near_a_hostile():
    assert decide((0, 0), {"f": (900, 0)}, [(1, 1)], 1000, 3, 10).action == "acoustic"
    d = decide((0, 0), {"f": (2000, 0)}, [(1, 1), (-2, 0)], 1000, 50, 10)
    assert d.action == "evade" and not too_close(d.target, [(1, 1), (-2, 0)], 50)
    assert decide(d.target, {}, [(1, 1), (-2, 0)], 1000, 50, 10).action == "surface"
