"""Linear SAT-UNSAT search: the oracle's optimum from any start, a false start caught, the time limit kept."""

from __future__ import annotations

import time

import pytest
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt.encode.lsu import plan_lsu, solve_lsu
from gravitas_smt.encode.maxsat import MissionMaxSAT
from gravitas_smt.encode.mission_smt import decision_problem
from gravitas_smt.errors import InternalError
from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.result import Status


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("warm", [True, False])
def test_lsu_agrees_with_the_oracle(seed, warm):
    level = 1 + seed % 2
    m = random_mission(600 + seed, 1 + seed % 3)
    status, value, _ = oracle(m, level)
    r = plan_lsu(m, level, warm_start=warm)
    assert r.status.value == status and r.lambda_ == value
    if r.plan is not None:
        assert evaluate_plan(m, level, r.plan).lambda_ == value
        assert r.stats.bound == r.stats.horizon and r.stats.bound_reason


def test_a_start_that_lies_about_its_lambda_is_an_internal_error():
    m = generate_mission(3, 41)
    _, value, plan = oracle(m, 1)
    with pytest.raises(InternalError, match="solver said lambda"):
        solve_lsu(MissionMaxSAT(decision_problem(m, 1)), incumbent=(plan, value + 5))


def test_the_time_limit_interrupts_the_sat_solver():
    m = generate_mission(12, 112)  # cold, the search takes tens of seconds
    t = time.monotonic()
    r = plan_lsu(m, 1, timeout=1.0, warm_start=False)
    assert time.monotonic() - t < 10
    assert r.status in (Status.FEASIBLE, Status.UNKNOWN) and "time limit" in r.reason
