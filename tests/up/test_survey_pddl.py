"""The survey as PDDL (experiments/peers/up_survey.py) has the mission's optimum, through the framework.

The benchmark's PDDL form is what ENHSP and this engine are measured on, so it
must be the mission: on random Level 1 missions (optional rendezvous, critical
areas, little energy) the ``gravitas`` engine's plan of both PDDL forms replays
on the mission model to the exact oracle's Λ, and infeasible missions stay
infeasible.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from unified_planning.engines import PlanGenerationResultStatus as Status
from unified_planning.shortcuts import OneshotPlanner, get_environment

from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.mission.validate import validate
from gravitas_smt.up import register
from gravitas_smt.up.pddl import integer_problem, read_pddl
from tests.oracle import oracle

_PATH = Path(__file__).resolve().parents[2] / "experiments" / "peers" / "up_survey.py"
_spec = importlib.util.spec_from_file_location("up_survey", _PATH)
bench = sys.modules["up_survey"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)

get_environment().credits_stream = None
register()

CASES = [pytest.param(n, seed, variant, marks=[pytest.mark.slow] if n > 2 else [])
         for n, seed in ((1, 3), (2, 8), (3, 1), (4, 21))
         for variant in ("plain", "optional", "critical", "tight")]


def _mission(n, seed, variant):
    if variant == "optional":
        return generate_mission(n, seed, rendezvous="optional")
    if variant == "critical":
        return generate_mission(n, seed, critical=min(2, n))
    if variant == "tight":
        return generate_mission(n, seed, energy_fraction=0.25, critical=1)
    return generate_mission(n, seed)


@pytest.mark.parametrize(("n", "seed", "variant"), CASES)
@pytest.mark.parametrize("form", ["reward", "cost"])
def test_survey_pddl_has_the_oracle_optimum(tmp_path, n, seed, variant, form):
    mission = _mission(n, seed, variant)
    status, value, _ = oracle(mission, 1)
    domain, problem = bench.survey_pddl(mission, form)
    (tmp_path / "d.pddl").write_text(domain, encoding="utf-8")
    (tmp_path / "p.pddl").write_text(problem, encoding="utf-8")
    pb = integer_problem(read_pddl(tmp_path / "d.pddl", tmp_path / "p.pddl"))
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(pb)
    if status == "infeasible":
        assert r.status is Status.UNSOLVABLE_PROVEN
        return
    assert r.status is Status.SOLVED_OPTIMALLY
    v = validate(mission, 1, bench.mission_plan(mission, r.plan.actions))
    assert v.ok, v.reason
    assert v.lambda_ == value
    total = sum(a.reward for a in mission.areas) + mission.reward_rendezvous
    expected = value if form == "reward" else total - value
    assert int(r.metrics["value"]) == expected
