"""The case study: a current on the first survey, a re-plan to fewer areas, the rendezvous."""

from __future__ import annotations

import pytest

from gravitas_smt.sim.run import simulate
from gravitas_smt.sim.world import load_world
from tests.conftest import EXAMPLES

#: a seed whose strong current covers about half of the first survey (LL)
SEED = 12


@pytest.mark.slow
def test_case_study_current_on_the_first_survey_drops_an_area_and_ends_at_the_rendezvous(tmp_path):
    world = load_world(EXAMPLES / "worlds" / "case-study.json")
    s = simulate(world, SEED, tmp_path)
    initial = [p["area"] for p in s.initial_plan]
    assert initial == ["LL", "UR", "LR", "rendezvous"]
    first_survey = (s.sim_time, s.scales[0])
    assert s.scales[0] >= 140, first_survey  # the paper learned 162 % here
    a, b = s.strong_currents[0]
    assert a < 9000 and b > 2000  # the current overlaps the survey of LL
    assert s.replans[0]["reason"] == "end of survey area LL"
    assert len(s.areas_surveyed) < 3 and s.areas_surveyed[0] == "LL"
    assert s.rendezvous and s.outcome == "rendezvous reached"
    assert s.energy_left > 0
    # the planner times are reported for every call (the assertion on time belongs to a benchmark)
    assert len(s.planner_seconds) == 1 + len(s.replans)
    for name in ("log.jsonl", "summary.json", "mission.png"):
        assert (tmp_path / name).stat().st_size > 0
