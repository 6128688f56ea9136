"""The three lemmas: proven two ways on the bundled missions, broken by removing their guard."""

from __future__ import annotations

import math

import pytest
from conftest import EXAMPLES

from gravitas_smt.lang.interp import evaluate
from gravitas_smt.mission import load_mission
from gravitas_smt.mission.validate import model_system
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.verify.lemmas import LEMMAS, lemma, model_mission
from gravitas_smt.verify.verifier import verify

from .missions import energy_trap, hostile_trap, obstacle_trap, single_area_mutants

BUNDLED = sorted(p.stem for p in (EXAMPLES / "missions").glob("*.json"))


#: Level 2 of the three largest bundled missions takes 1-3 s each; tiny's Level 2 stays fast
SLOW_BUNDLED = {("hazards", 2), ("case-study", 2), ("two-areas-tight", 2)}


def _cases():
    for name in BUNDLED:
        for level in (1, 2):
            marks = [pytest.mark.slow] if (name, level) in SLOW_BUNDLED else []
            yield pytest.param(name, level, id=f"{name}-L{level}", marks=marks)


@pytest.mark.parametrize("name,level", list(_cases()))
def test_bundled_missions_are_proven_safe_by_both_methods(name, level):
    m = load_mission(EXAMPLES / "missions" / f"{name}.json")
    results = verify(m, level, method="both")
    assert [r.lemma for r in results] == [lem.name for lem in LEMMAS]
    for r in results:
        assert r.verdict is Verdict.VALID, (r.lemma, r.reason)
        assert r.details["explicit"]["verdict"] == r.details["induction"]["verdict"] == "VALID"


MUTANTS = [("energy", energy_trap), ("clearance", obstacle_trap), ("hostile", hostile_trap)]


ONE = single_area_mutants()
MUTANTS += [(f"{g}-one-area", lambda g=g: ONE[g]) for g in sorted(ONE)]


def _mutant_cases():
    for guard, make in MUTANTS:
        for level in (1, 2):
            # three areas at level 2: ~15 s each, one area 1-2 s: the clearance one stays fast for Level 2
            slow = level == 2 and guard != "clearance-one-area"
            yield pytest.param(
                guard.split("-")[0],
                make,
                level,
                id=f"{guard}-L{level}",
                marks=[pytest.mark.slow] if slow else [],
            )


@pytest.mark.parametrize("guard,make,level", list(_mutant_cases()))
def test_dropping_a_guard_is_caught_by_both_methods_with_a_replaying_trace(guard, make, level):
    m = make()
    lem = next(x for x in LEMMAS if x.guard == guard)
    assert verify(m, level, lem.name)[0].verdict is Verdict.VALID  # the intact model is safe
    (r,) = verify(m, level, lem.name, drop_guards={guard})
    assert r.verdict is Verdict.NOT_VALID
    ex, ind = r.details["explicit"], r.details["induction"]
    assert ex["verdict"] == ind["verdict"] == "NOT VALID"
    cex = tuple(ind["counterexample"])
    assert len(cex) == len(r.trace)  # both are shortest counterexamples
    _, mutated, _ = model_system(model_mission(m, lem), level, frozenset({guard}))
    for trace in (r.trace, cex):  # each replays on the mutated model and ends where the lemma fails
        out = replay(mutated, trace)
        assert out.ok and not all(evaluate(lem.prop, mutated.env, s[1]) for s in out.states)
    _, intact, _ = model_system(model_mission(m, lem), level, frozenset())
    assert not replay(intact, r.trace).ok  # and the guard is what stops it on the real model


def test_method_choice_runs_only_that_method():
    (r,) = verify(energy_trap(), 1, "energy", method="explicit", drop_guards={"energy"})
    assert r.verdict is Verdict.NOT_VALID and "induction" not in r.details
    (r,) = verify(energy_trap(), 1, "energy", method="induction")
    assert r.verdict is Verdict.VALID and "explicit" not in r.details


def test_lemma_aliases_and_csp_text():
    assert lemma("obstacle").name == "dontRunIntoObstacle"
    assert lemma("hostile").csp() == (
        "#define noSurfaceNearHostile !((surfaced == 1) && (near[pos] == 1));\n"
        "#assert main() |= [] noSurfaceNearHostile;"
    )


from hypothesis import example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@pytest.mark.slow
@settings(max_examples=10, deadline=None)
@given(
    st.integers(1, 2),
    st.integers(0, 10_000),
    st.floats(0.2, 1.0),
    st.integers(0, 2),
    st.integers(0, 2),
    st.sets(st.sampled_from(["energy", "clearance", "hostile"]), max_size=2),
)
@example(2, 438, 0.2, 2, 0, set())  # the start lies within the clearance of an obstacle
def test_methods_agree_on_random_missions_and_mutants(n, seed, frac, obst, host, drop):
    """verify() raises if the explicit and the inductive verdicts differ; both must decide."""
    from gravitas_smt.mission import generate_mission

    m = generate_mission(n, seed, energy_fraction=frac, obstacles=obst, hostiles=host)
    m = m.replace(report="optional", obstacle_clearance=200 if obst else 0, hostile_radius=400)
    level = 1 if n == 2 else 2
    # the vehicle is launched where it is: a start within the clearance of an obstacle breaks
    # dontRunIntoObstacle in the initial state, and no guard can prevent that (regression:
    # n=2, seed=438, two obstacles, the start 183 m from one with a 200 m clearance)
    start_blocked = any(math.hypot(o[0] - m.start[0], o[1] - m.start[1]) < m.obstacle_clearance
                        for o in m.obstacles)
    for r in verify(m, level, drop_guards=drop):
        assert r.verdict is not Verdict.INCONCLUSIVE
        lem = lemma(r.lemma)
        if lem.guard in drop:
            continue
        if r.lemma == "dontRunIntoObstacle" and start_blocked:
            assert r.verdict is Verdict.NOT_VALID and r.trace == ()  # violated before any step
        else:
            assert r.verdict is Verdict.VALID  # an intact guard keeps its lemma, whatever else is dropped
