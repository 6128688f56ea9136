"""``--engine heuristic``: the loop on the verified model, through the planning front door."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES

from gravitas_smt.cli import main
from gravitas_smt.heuristic.nominal import problem_of, to_plan_steps
from gravitas_smt.heuristic.search import DisabledSet, propose
from gravitas_smt.mission import load_mission
from gravitas_smt.mission.plan import REPORT_STEP
from gravitas_smt.mission.validate import validate
from gravitas_smt.planning import engine_names, plan
from gravitas_smt.result import Status
from gravitas_smt.verify.heuristic_engine import loop_of
from tests._twins import slow_twin

from .missions import brute_optimum, energy_trap, hostile_trap, obstacle_trap

TRAPS = {"energy": energy_trap, "clearance": obstacle_trap, "hostile": hostile_trap}


def test_registered_as_an_engine():
    assert "heuristic" in engine_names()


@pytest.mark.parametrize(
    ("guard", "level"),
    [pytest.param(g, lv, id=f"{lv}-{g}", marks=[pytest.mark.slow] if (g, lv) == ("energy", 2) else [])
     for lv in (1, 2) for g in sorted(TRAPS)],
)
def test_model_rejects_the_first_plan_and_accepts_one_that_validates(guard, level):
    m = TRAPS[guard]()
    first = to_plan_steps(m, level, propose(problem_of(m, level), DisabledSet()))
    v = validate(m, level, first)
    assert not v.ok and v.guard == guard  # the verified model names the broken guard
    loop = loop_of(m, level)  # replays on the model (mission.validate)
    assert loop.rejected >= 1 and loop.rejections[0].reason.startswith(guard)
    accepted = validate(m, level, to_plan_steps(m, level, loop.accepted))
    assert accepted.ok and accepted.lambda_ == loop.replay.value
    proposals = [r.plan for r in loop.rejections] + [loop.accepted]
    assert len(set(proposals)) == len(proposals)


@pytest.mark.parametrize("guard", sorted(TRAPS))
def test_front_door_feasible_never_optimal_with_gap(guard):
    m = TRAPS[guard]()
    r = plan(
        m, 1, engine="heuristic", reference="explicit"
    )  # plan() replays and cross-checks the answer
    assert r.status is Status.FEASIBLE and r.extra["rejected"] >= 1
    assert (
        r.extra["optimum"] == brute_optimum(m, 1)
        and r.extra["gap"] == r.extra["optimum"] - r.lambda_ >= 0
    )
    if guard == "hostile":
        assert REPORT_STEP in r.plan


def test_unknown_when_no_plan_can_be_accepted():
    m = energy_trap().replace(
        energy=300
    )  # far too little for any required rendezvous after a survey
    m = m.replace(
        areas=tuple(
            a.__class__(a.name, a.origin, a.width, a.height, a.reward, critical=True)
            for a in m.areas
        )
    )
    r = plan(m, 1, engine="heuristic", max_rounds=50)
    assert r.status is Status.UNKNOWN and r.plan is None and "no plan accepted" in r.reason


def test_bundled_case_study_cli_json():
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(
            [
                "plan",
                str(EXAMPLES / "missions" / "case-study.json"),
                "--level",
                "2",
                "--engine",
                "heuristic",
                "--format",
                "json",
            ]
        )
    out = json.loads(buf.getvalue())
    assert rc == 0 and out["status"] == "feasible" and out["engine"] == "heuristic"
    m = load_mission(EXAMPLES / "missions" / "case-study.json")
    from gravitas_smt.mission.plan import plan_from_json

    assert validate(m, 2, plan_from_json(out, m, 2)).lambda_ == out["lambda"]


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

#: missions of 1-3 areas: (areas, seed, level, rendezvous, energy fraction, obstacles, hostiles, report)
_MISSIONS = (
    st.integers(1, 3),
    st.integers(0, 10_000),
    st.sampled_from([1, 2]),
    st.sampled_from(["optional", "required"]),
    st.floats(0.3, 1.2),
    st.integers(0, 2),
    st.integers(0, 2),
    st.sampled_from(["none", "optional", "required"]),
)


@settings(max_examples=6, deadline=None)
@given(*_MISSIONS)
def test_accepted_plans_always_validate_and_never_beat_the_optimum(
    n, seed, level, rdv, frac, obst, host, report
):
    from gravitas_smt.mission import generate_mission

    m = generate_mission(
        n, seed, energy_fraction=frac, rendezvous=rdv, obstacles=obst, hostiles=host
    )
    m = m.replace(report=report, obstacle_clearance=150 if obst else 0, hostile_radius=300)
    r = plan(m, level, engine="heuristic", reference="explicit", max_rounds=300)
    assert r.status in (Status.FEASIBLE, Status.UNKNOWN)
    if r.status is Status.FEASIBLE:
        assert validate(m, level, r.plan).ok  # (plan() has replayed it too)
        if "optimum" in r.extra:
            assert r.lambda_ <= r.extra["optimum"]


test_accepted_plans_always_validate_and_never_beat_the_optimum_many = slow_twin(
    test_accepted_plans_always_validate_and_never_beat_the_optimum, max_examples=12
)


def _visit_plans(m, level):
    """Every structurally possible plan, as heuristic plans (for exhaustive soundness checks)."""
    from itertools import permutations, product

    from gravitas_smt.heuristic.search import Visit, split, tails

    p = problem_of(m, level)
    for k in range(len(m.areas) + 1):
        for order in permutations(range(len(m.areas)), k):
            for opts in product(*(p.options[i] for i in order)):
                body = tuple(Visit(o.area, o.pattern) for o in opts)
                for t in tails(p):
                    assert split(body + t)[1] == t
                    yield body + t


@pytest.mark.parametrize(
    "make,level",
    [
        (energy_trap, 1),
        (obstacle_trap, 1),
        (hostile_trap, 1),
        (hostile_trap, 2),
        pytest.param(obstacle_trap, 2, marks=pytest.mark.slow),
    ],
    ids=["energy-1", "clearance-1", "hostile-1", "hostile-2", "clearance-2"],
)
def test_generalised_rejections_are_sound(make, level):
    """Everything the final disabled set blocks really fails on the model (no good plan is lost)."""
    m = make()
    loop = loop_of(m, level)
    assert loop.accepted is not None
    scopes = {r.scope for r in loop.rejections}
    if make is not energy_trap:
        assert scopes & {"position", "anywhere"}  # clearance and hostile failures generalise
    else:
        assert scopes == {"prefix"}  # an energy failure depends on the whole prefix
    blocked = 0
    plans = list(_visit_plans(m, level))
    if level == 2 and len(m.areas) == 3:
        plans = plans[::7]  # a deterministic sample of the 8^3 pattern combinations
    for candidate in plans:
        if loop.disabled.blocks(candidate):
            blocked += 1
            assert not validate(m, level, to_plan_steps(m, level, candidate)).ok, candidate
    assert blocked >= 1
