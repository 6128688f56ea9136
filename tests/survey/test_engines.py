"""SMT, MaxSAT, explicit and the exact oracle agree on random small missions; every plan validates."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt import planning
from gravitas_smt.errors import OptionError
from gravitas_smt.mission import load_mission
from gravitas_smt.mission.spec import Area, Mission
from gravitas_smt.mission.validate import validate
from gravitas_smt.result import Status
from gravitas_smt.survey.smt import METHODS, plan_smt

#: the SMT engine without the heuristic's incumbent: the search finds the optimum itself
COLD = ("smt", {"warm_start": False})


def _agree(m: Mission, level: int, engines: tuple) -> None:
    status, value, _ = oracle(m, level)
    for spec in engines:
        e, options = (spec, {}) if isinstance(spec, str) else spec
        r = planning.plan(m, level, engine=e, **options)  # replays the plan on the model (or raises)
        assert r.status.value == status, (e, m.name, level)
        assert r.lambda_ == value, (e, m.name, level)
        if r.plan is not None:
            assert validate(m, level, r.plan).ok
            if e in ("smt", "maxsat"):
                assert r.stats.bound == r.stats.horizon and r.stats.bound_reason


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.slow) if s in (2, 3, 7) else s for s in range(14)])
def test_level1_smt_maxsat_explicit_oracle_agree(seed):
    _agree(random_mission(seed, 1 + seed % 4), 1, ("smt", COLD, "maxsat", "explicit"))


@pytest.mark.parametrize(
    "seed", [pytest.param(s, marks=pytest.mark.slow) if s in (100, 104, 109) else s for s in range(100, 110)]
)
def test_level2_smt_explicit_oracle_agree(seed):
    _agree(random_mission(seed, 1 + seed % 3), 2, ("smt", COLD, "explicit"))


@pytest.mark.parametrize("seed", range(200, 205))
def test_level2_maxsat_agrees_on_two_areas(seed):
    _agree(random_mission(seed, 1 + seed % 2), 2, ("maxsat", "smt"))


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.slow) if s == 703 else s for s in range(700, 708)])
def test_level2_maxsat_agrees_on_three_areas(seed):
    m = random_mission(seed, 3, tight=seed % 2 == 0)
    if seed % 4 < 2:
        m = m.replace(rendezvous="required")  # the maxsat out-shift applies only then
    _agree(m, 2, ("maxsat",))


@pytest.mark.parametrize("method", METHODS)
def test_every_objective_method_proves_the_same_optimum(method):
    m = load_mission(EXAMPLES / "missions" / "case-study.json")
    m2 = random_mission(104, 2)
    for warm in (True, False):
        r = plan_smt(m, 1, method=method, warm_start=warm)
        assert r.status is Status.OPTIMAL and r.lambda_ == oracle(m, 1)[1]
        r2 = plan_smt(m2, 2, method=method, warm_start=warm)
        assert r2.status.value == oracle(m2, 2)[0] and r2.lambda_ == oracle(m2, 2)[1]


def test_unreachable_goal_is_infeasible_by_the_bound():
    # the critical area costs more energy than the vehicle has
    m = Mission((0, 0), (10, 0), 100, (Area("A", (500, 500), 50, 50, 99, critical=True),))
    for engine in ("smt", "maxsat"):
        r = planning.plan(m, 2, engine=engine)
        assert r.status is Status.INFEASIBLE and r.plan is None
        assert "at most" in r.reason


def test_tight_energy_required_rendezvous():
    for seed in range(300, 306):
        m = random_mission(seed, 3, tight=True).replace(rendezvous="required")
        _agree(m, 1, ("smt", COLD, "maxsat"))


def test_unknown_method_is_an_option_error():
    with pytest.raises(OptionError):
        plan_smt(random_mission(1, 1), 1, method="psychic")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(400, 410))
def test_level2_three_areas_slow(seed):
    _agree(random_mission(seed, 3), 2, ("smt", COLD, "explicit"))


@pytest.mark.parametrize(
    "seed", [pytest.param(s, marks=pytest.mark.slow) if s in (501, 503) else s for s in range(500, 506)]
)
def test_nearest_predecessor_bounds_keep_the_optimum(seed):
    from gravitas_smt.survey.decisions import decision_problem
    from gravitas_smt.survey.smt import MissionSMT

    m = random_mission(seed, 3)
    for level in (1, 2):
        r = MissionSMT(decision_problem(m, level), nearest=True).solve()
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2]
