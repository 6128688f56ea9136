"""The un-trusted heuristic on its own: admissibility, disabled prefixes, seeding, local search."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.heuristic.nominal import problem_of
from gravitas_smt.heuristic.search import (
    RENDEZVOUS,
    REPORT,
    DisabledSet,
    Option,
    Problem,
    Visit,
    estimate,
    improve,
    is_admissible,
    propose,
    split,
    tails,
)
from gravitas_smt.mission.spec import Area, Mission
from tests._twins import slow_twin


def _problem(n: int, seed: int, level2: bool = True, **kw) -> Problem:
    rng = random.Random(seed)
    opts = []
    for i in range(n):
        x, y = rng.randrange(0, 500), rng.randrange(0, 500)
        pats = [(c, o) for c in range(4) for o in range(2)] if level2 else [()]
        opts.append(
            tuple(
                Option(
                    i,
                    p,
                    (x + 10.0 * (p[0] % 2 if p else 0), float(y)),
                    (float(x), y + 20.0),
                    40.0 + 5 * k,
                )
                for k, p in enumerate(pats)
            )
        )
    rewards = tuple(rng.randrange(100, 2000) for _ in range(n))
    return Problem((0.0, 0.0), (250.0, 0.0), kw.pop("budget", 1500.0), tuple(opts), rewards, **kw)


def test_tails_follow_the_modes():
    p = _problem(1, 0, rendezvous_required=True, report="optional")
    assert tails(p) == [(RENDEZVOUS,), (REPORT, RENDEZVOUS)]
    assert tails(_problem(1, 0)) == [(), (RENDEZVOUS,)]


def test_split_separates_surveys_from_the_ending():
    plan = (Visit(2, (0, 1)), Visit(0, (1, 0)), REPORT, RENDEZVOUS)
    assert split(plan) == ([Visit(2, (0, 1)), Visit(0, (1, 0))], (REPORT, RENDEZVOUS))


def test_greedy_prefers_reward_per_energy_and_respects_the_budget():
    near = Option(0, (), (10.0, 0.0), (10.0, 0.0), 5.0)
    far = Option(1, (), (0.0, 400.0), (0.0, 400.0), 5.0)
    p = Problem(
        (0.0, 0.0), (0.0, 0.0), 100.0, ((near,), (far,)), (50, 5000), rendezvous_required=True
    )
    plan = propose(p, DisabledSet())
    assert plan == (Visit(0), RENDEZVOUS)  # the rich far area does not fit the budget
    assert estimate(p, plan).energy <= p.budget


def test_critical_areas_are_always_in_the_plan():
    p = _problem(5, 3, critical=frozenset({4}), budget=2500.0)
    plan = propose(p, DisabledSet(), seed=1)
    assert plan is not None and 4 in {v.area for v in plan}


@settings(max_examples=16, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 5), st.data())
def test_propose_never_returns_a_disabled_or_inadmissible_plan(seed, n, data):
    p = _problem(
        n, seed, level2=data.draw(st.booleans()), rendezvous_required=data.draw(st.booleans())
    )
    disabled = DisabledSet()
    for _ in range(data.draw(st.integers(0, 6))):
        plan = propose(p, disabled, seed=seed, restarts=2)
        if plan is None:
            break
        assert is_admissible(p, plan, disabled) and not disabled.blocks(plan)
        cut = data.draw(st.integers(1, max(1, len(plan))))
        if plan:
            disabled.add(plan[:cut])
            assert disabled.blocks(plan)


test_propose_never_returns_a_disabled_or_inadmissible_plan_many = slow_twin(
    test_propose_never_returns_a_disabled_or_inadmissible_plan, max_examples=40
)


def test_seeded_and_deterministic():
    p = _problem(6, 9)
    assert propose(p, DisabledSet(), seed=5) == propose(p, DisabledSet(), seed=5)


def test_local_search_never_worsens_the_estimate():
    p = _problem(6, 11)
    start = (Visit(3, (0, 0)), Visit(1, (2, 1)), RENDEZVOUS)
    assert is_admissible(p, start, DisabledSet())
    better = improve(p, start, DisabledSet(), random.Random(0))
    assert estimate(p, better).value >= estimate(p, start).value and is_admissible(
        p, better, DisabledSet()
    )


def test_the_heuristic_sees_nominal_geometry_only():
    three = tuple(Area(n, (100 * k, 50), 30, 30, 1000) for k, n in enumerate("ABC"))
    m = Mission((0, 0), (0, 0), 1200, three, rendezvous="required", consumption_scale_percent=162)
    p = problem_of(m, 1)
    assert p.energy_per_meter == m.energy_per_meter and m.consumption_scale_percent == 162
    h = Mission((0, 0), (0, 0), 5000, three, report="required", hostiles=((100, 50),), hostile_radius=20)
    assert problem_of(h, 2).report == "required"
    assert not hasattr(problem_of(h, 2), "hostiles")