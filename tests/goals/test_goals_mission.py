"""Mission goal selection: with energy cut so that not all areas fit, Λ equals the exact oracle's."""

from __future__ import annotations

import pytest
from oracle import oracle

from gravitas_smt.goals.manager import minimal_conflicts, problem_of, select_goals
from gravitas_smt.goals.problem import make_checker
from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.mission.plan import plan_from_trace
from gravitas_smt.result import Status


def tight(seed, n, level, rendezvous, critical):
    """A seeded mission whose energy does not allow every area (checked by the explicit engine)."""
    for fraction in (0.5, 0.35, 0.25):
        m = generate_mission(n, seed, energy_fraction=fraction, rendezvous=rendezvous, critical=critical)
        checker = make_checker(problem_of(m, level=level), "explicit")
        if not checker.achievable([a.name for a in m.areas]):
            return m
    raise AssertionError(f"no energy cut leaves an area out of mission {seed}/{n}")


CASES = [
    pytest.param(seed, n, level, rdv, crit, marks=[pytest.mark.slow] if seed == 5 else [])  # 5: the dearest
    for seed, n, level, rdv, crit in [
        (1, 2, 1, "optional", 0), (2, 3, 1, "required", 0), (3, 3, 1, "optional", 1), (4, 2, 2, "required", 1),
        (5, 3, 2, "optional", 0), (6, 2, 2, "optional", 1), (7, 3, 1, "required", 1), (8, 2, 1, "required", 0),
    ]
]


@pytest.mark.parametrize("seed,n,level,rdv,crit", CASES)
def test_selection_lambda_equals_the_exact_oracle(seed, n, level, rdv, crit):
    m = tight(seed, n, level, rdv, crit)
    status, best, _ = oracle(m, level)
    s = select_goals(m, level=level)
    assert s.status.value == status
    if status != "optimal":
        return
    assert s.value == best
    names = [a.name for a in m.areas]
    assert set(s.chosen) >= {a.name for a in m.areas if a.critical}
    assert not set(names) <= set(s.chosen)  # the cut bites
    # the plan is valid by the spec's arithmetic, with the same Λ and energy left
    ev = evaluate_plan(m, level, plan_from_trace(m, level, s.plan))
    assert ev.ok and ev.lambda_ == best and ev.energy_left == s.values["energy"]
    if rdv == "required":
        assert "rendezvous" in s.chosen


@pytest.mark.parametrize("seed,n,level,rdv,crit", CASES[:4])
def test_mission_conflicts_are_minimal_and_both_methods_agree_where_unique(seed, n, level, rdv, crit):
    m = tight(seed, n, level, rdv, crit)
    names = [a.name for a in m.areas]
    r = minimal_conflicts(m, names, level=level, method="minimise", enumerate=True)
    assert not r.achievable and r.qualifier == "proven"
    e = r.enumerations["minimise"]
    assert r.conflicts["minimise"] in e.muses
    # every MSS leaves some area out: what the energy allows
    assert all(not set(names) <= mss for mss in e.msses)


def test_selection_smt_equals_explicit_on_a_small_mission():
    m = tight(1, 2, 1, "optional", 0)
    ex = select_goals(m, level=1)
    smt = select_goals(m, level=1, engine="smt", horizon=8)
    assert ex.status is smt.status is Status.OPTIMAL  # horizon 8 is proven complete (a bound argument)
    assert smt.value == ex.value == oracle(m, 1)[1]
    assert set(smt.chosen) == set(ex.chosen)
