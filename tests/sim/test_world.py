"""World files: checked like mission files, errors name the field."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import MissionError
from gravitas_smt.sim.world import load_world, world_from_dict
from tests.conftest import EXAMPLES

from .worlds import small


@pytest.mark.parametrize("name", ["case-study.json", "tiny.json"])
def test_bundled_worlds_load(name):
    w = load_world(EXAMPLES / "worlds" / name)
    assert w.mission.areas


def test_case_study_world_agrees_with_the_case_study_mission():
    from gravitas_smt.mission.spec import load_mission

    w = load_world(EXAMPLES / "worlds" / "case-study.json")
    m = load_mission(EXAMPLES / "missions" / "case-study.json")
    assert [(a.name, a.origin, a.width, a.height, a.reward) for a in w.mission.areas] == [
        (a.name, a.origin, a.width, a.height, a.reward) for a in m.areas
    ]
    assert (w.mission.start, w.mission.final, w.mission.energy) == (m.start, m.final, m.energy)
    assert [a.reward for a in m.areas] == [22807, 51918, 31313] and m.energy == 60000


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"vessels": [{"name": "v", "side": "neutral", "position": [0, 0]}]}, "vessels[0].side"),
        ({"vessels": [{"name": "v", "side": "hostile"}]}, "vessels[0].position"),
        ({"objects": [{"name": "", "position": [0, 0]}]}, "objects[0].name"),
        ({"objects": [{"name": "o", "position": [0, "x"]}]}, "objects[0].position"),
        ({"currents": {"strong": {"chance": 1.5}}}, "currents.strong.chance"),
        ({"currents": {"strong": {"duration": [10, 5]}}}, "currents.strong.duration"),
        ({"currents": {"tide": 1}}, "currents.tide"),
        ({"simulation": {"level": 3}}, "simulation.level"),
        ({"simulation": {"speed": 3}}, "simulation.speed"),
        ({"simulation": {"time_step": 0}}, "simulation.time_step"),
        (
            {
                "new_goals": [
                    {
                        "time": 5,
                        "area": {
                            "name": "N",
                            "origin": [0, 0],
                            "width": 0,
                            "height": 5,
                            "reward": 1,
                        },
                    }
                ]
            },
            "new_goals[0].area.width",
        ),
        (
            {
                "new_goals": [
                    {
                        "time": 5,
                        "area": {
                            "name": "A",
                            "origin": [0, 0],
                            "width": 5,
                            "height": 5,
                            "reward": 1,
                        },
                    }
                ]
            },
            "new_goals[0].area.name",
        ),
        ({"energy": -1}, "energy"),
    ],
)
def test_malformed_worlds_name_the_field(change, field):
    with pytest.raises(MissionError) as info:
        world_from_dict(small(**change), "w.json")
    assert info.value.field == field
    assert field in str(info.value)


def test_unreadable_world_is_an_input_error(tmp_path):
    p = tmp_path / "w.json"
    p.write_text("{not json")
    with pytest.raises(MissionError) as info:
        load_world(p)
    assert info.value.field == "<file>"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"simulation": {"max_time": 1e12}}, "simulation.max_time"),
        ({"simulation": {"max_time": 5e6}, "currents": {"strong": {"period": 1}}}, "currents.strong.period"),
    ],
)
def test_a_horizon_that_cannot_be_simulated_is_refused(change, field):
    """Audit 2: ``max_time: 1e12`` hung ``simulate`` drawing 5.6e8 current periods before the first step."""
    from tests._clock import timed

    with timed() as took, pytest.raises(MissionError) as info:
        world_from_dict(small(**change), "w.json")
    assert info.value.field == field and took.kept(0.0, allowance=1.0, cap=30.0), str(took)  # 1 s of work at most


def test_no_strong_currents_draw_no_periods():
    """A zero chance draws nothing, at any horizon (the schedule is only the scripted currents)."""
    from gravitas_smt.sim.environment import current_schedule
    from gravitas_smt.sim.world import Currents

    assert current_schedule(Currents(chance=0.0, period=1.0, scripted=((5.0, 2.0),)), 1e9, 0) == ((5.0, 7.0),)
