"""The explicit engine's optimum equals the exact oracle on many random seeded instances."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES
from oracle import oracle, oracle_dp, oracle_enumerate

from gravitas_smt.mission import evaluate_plan, load_mission, validate
from gravitas_smt.planning import plan

from .random_missions import random_mission

CASES_L1 = [(seed, n) for seed in range(40) for n in (1, 2, 3, 4) if (seed + n) % 2 == 0]
CASES_L2 = [(seed, n) for seed in range(100, 124) for n in (1, 2, 3) if (seed + n) % 3 != 0 and not (n == 3 and seed % 4)]


def _fast(cases):
    """Every fourth case of each number of areas: the fast tier's share (the test below checks that it covers
    every feature); the rest run in the slow tier."""
    return {c for n in {n for _, n in cases} for c in [c for c in cases if c[1] == n][::4]}


FAST_L1, FAST_L2 = _fast(CASES_L1), _fast(CASES_L2)


def _tiered(cases, fast):
    return [pytest.param(*c, marks=[] if c in fast else [pytest.mark.slow]) for c in cases]


def agree(m, level):
    want = oracle(m, level)
    got = plan(m, level, engine="explicit")
    assert got.status.value == want[0], (m, got.reason)
    if want[0] == "optimal":
        assert got.lambda_ == want[1]
        # both plans are optimal and valid, by the spec's arithmetic and by the model
        assert evaluate_plan(m, level, want[2]).lambda_ == want[1]
        assert validate(m, level, want[2]).lambda_ == want[1]
        assert validate(m, level, got.plan).ok
    return want[0]


@pytest.mark.parametrize("seed,n", _tiered(CASES_L1, FAST_L1))
def test_explicit_equals_oracle_level1(seed, n):
    agree(random_mission(seed, n), 1)


@pytest.mark.parametrize("seed,n", _tiered(CASES_L2, FAST_L2))
def test_explicit_equals_oracle_level2(seed, n):
    agree(random_mission(seed, n), 2)


def test_the_random_instances_cover_every_feature():
    ms = [random_mission(s, n) for s, n in sorted(FAST_L1 | FAST_L2)]  # the fast tier's alone
    assert {m.rendezvous for m in ms} == {"optional", "required"}
    assert {m.report for m in ms} == {"none", "optional", "required"}
    assert any(any(a.critical for a in m.areas) for m in ms)
    assert any(m.obstacle_clearance > 0 for m in ms)
    assert any(m.energy < 1500 for m in ms) and any(m.energy >= 3000 for m in ms)  # tight and loose
    assert {m.consumption_scale_percent for m in ms} >= {100, 162} and any(m.e_energy != 1.0 for m in ms)
    statuses = {oracle(m, 1)[0] for m in ms}
    assert statuses == {"optimal", "infeasible"}


@pytest.mark.parametrize(
    ("name", "level"),
    [pytest.param(n, lv, id=f"{lv}-{n}", marks=[pytest.mark.slow] if (n, lv) == ("hazards", 2) else [])
     for lv in (1, 2) for n in ("case-study", "tiny", "two-areas-tight", "hazards")],
)
def test_bundled_missions_explicit_equals_oracle(name, level):
    agree(load_mission(EXAMPLES / "missions" / f"{name}.json"), level)


@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.slow) if s == 1 else s for s in range(12)])
def test_oracle_methods_agree(seed):
    m = random_mission(seed, 3 + seed % 2)
    for level in (1, 2):
        a, b = oracle_enumerate(m, level), oracle_dp(m, level)
        assert a[:2] == b[:2]


def test_tight_energy_infeasible_with_a_critical_area():
    m = random_mission(3, 2)
    crit = m.replace(areas=tuple(a.__class__(a.name, a.origin, a.width, a.height, a.reward, True)
                                 for a in m.areas), energy=10, rendezvous="required")
    assert oracle(crit, 1)[0] == "infeasible"
    assert plan(crit, 1).status.value == "infeasible"


@pytest.mark.parametrize(
    "seed", [pytest.param(s, marks=pytest.mark.slow) if s in (201, 209) else s for s in range(200, 210)]
)
def test_explicit_equals_oracle_level1_larger(seed):
    agree(random_mission(seed, 5 + seed % 2), 1)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(305, 308))
def test_explicit_equals_oracle_level2_four_areas_loose(seed):
    # about a million states each: the explicit engine's exhaustive search, seconds per instance
    agree(random_mission(seed, 4, tight=False), 2)
