"""Replaying plans on the model: Λ and energy, the failing step and guard, agreement with the spec."""

from __future__ import annotations

import itertools

import pytest
from conftest import EXAMPLES

from gravitas_smt.mission import (
    RENDEZVOUS_STEP,
    REPORT_STEP,
    Area,
    Mission,
    evaluate_plan,
    load_mission,
    plan_from_trace,
    survey,
    trace_from_plan,
    validate,
)
from gravitas_smt.mission.geometry import ORIENTATIONS

from .random_missions import random_mission

CS = load_mission(EXAMPLES / "missions" / "case-study.json")


def test_case_study_plan_by_hand_level1():
    # start (1000,0) -> LL centre (500,600): 781; LL min internal: EW 21 lanes * 600 + 600 = 13200
    # LL -> LR centre (2470,600): 1970; LR: 21*540 + 600 = 11940; LR -> UR centre (2500,2360): 1760
    # UR: min(25*600+720, 21*720+600) = 15720; UR -> final (2000,0): 2412
    v = validate(CS, 1, (survey("LL"), survey("LR"), survey("UR"), RENDEZVOUS_STEP))
    used = 781 + 13200 + 1970 + 11940 + 1760 + 15720 + 2412
    assert v.ok and v.energy_used == used == 47783
    assert v.lambda_ == 22807 + 31313 + 51918 + 10000 - used


def test_failing_step_and_guard_are_named():
    # UR straight after LL crosses the obstacle at (1500, 1500) (clearance 50)
    v = validate(CS, 1, (survey("LL"), survey("UR"), RENDEZVOUS_STEP))
    assert not v.ok and (v.failed_step, v.guard) == (1, "clearance") and v.step == "UR"
    v = validate(CS.replace(energy=14000), 1, (survey("LL"), survey("LR"), RENDEZVOUS_STEP))
    assert (v.failed_step, v.guard) == (1, "energy") and "needs 1970 energy" in v.reason
    v = validate(CS, 1, (survey("LL"), survey("LL")))
    assert (v.failed_step, v.guard) == (1, "visited")
    v = validate(CS, 1, (survey("LL"),))
    assert (v.failed_step, v.guard) == (1, "goal") and "rendezvous is required" in v.reason
    v = validate(CS, 1, (RENDEZVOUS_STEP, survey("LL")))
    assert (v.failed_step, v.guard) == (1, "order")
    v = validate(CS, 1, (survey("LL", 0, "EW"),))
    assert (v.failed_step, v.guard) == (0, "mode")
    v = validate(CS.replace(report="none"), 1, (REPORT_STEP,))
    assert (v.failed_step, v.guard) == (0, "mode")
    v = validate(CS, 2, (survey("LL", 0, "EW"), survey("LR", 3, "EW"), REPORT_STEP, RENDEZVOUS_STEP))
    assert (v.failed_step, v.guard) == (2, "hostile") and "LR.SE" in v.reason


def test_report_and_hostiles():
    m = load_mission(EXAMPLES / "missions" / "hazards.json")
    # East's exit is within 50 of the hostile at (1100, 260): no surfacing there
    v = validate(m, 1, (survey("East"), REPORT_STEP, RENDEZVOUS_STEP))
    assert v.ok  # the centre (1000, 180) is 128 away
    v2 = validate(m, 2, (survey("East", 0, "EW"), REPORT_STEP, RENDEZVOUS_STEP))
    assert not v2.ok and (v2.failed_step, v2.guard) == (1, "hostile")
    v3 = validate(m, 1, (survey("East"), RENDEZVOUS_STEP))
    assert (v3.failed_step, v3.guard) == (2, "goal") and "report" in v3.reason


def all_plans(m, level, max_len=2):
    pats = [(None, None)] if level == 1 else [(c, o) for c in range(4) for o in ORIENTATIONS]
    names = [a.name for a in m.areas]
    for k in range(max_len + 1):
        for order in itertools.product(names, repeat=k):
            for choice in itertools.product(pats, repeat=k):
                body = tuple(survey(a, c, o) for a, (c, o) in zip(order, choice, strict=True))
                for tail in ((), (REPORT_STEP,), (RENDEZVOUS_STEP,), (REPORT_STEP, RENDEZVOUS_STEP),
                             (RENDEZVOUS_STEP, REPORT_STEP)):
                    yield body + tail


def _agrees_on_every_short_plan(seeds):
    # validate cross-checks itself against evaluate_plan (InternalError on any disagreement);
    # here every plan of up to 2 steps, valid or not, repeats included, goes through it
    outcomes = set()
    for seed in seeds:
        m = random_mission(seed, 2)
        for level in (1, 2):
            for p in all_plans(m, level, 2 if level == 1 else 1):
                v = validate(m, level, p)
                e = evaluate_plan(m, level, p)
                assert v.ok == e.ok and (v.lambda_ == e.lambda_ if v.ok else v.failed_step == e.failed_step)
                outcomes.add(v.guard)
    assert {None, "order", "visited", "mode", "goal", "energy"} <= outcomes


def test_validate_agrees_with_the_spec_on_every_short_plan():
    _agrees_on_every_short_plan(range(4))  # these four seeds already meet every outcome


@pytest.mark.slow
def test_validate_agrees_with_the_spec_on_every_short_plan_of_eight_missions():
    _agrees_on_every_short_plan(range(8))


def test_trace_round_trip():
    m = load_mission(EXAMPLES / "missions" / "hazards.json")
    p = (survey("Middle", 2, "NS"), survey("North", 0, "EW"), REPORT_STEP, RENDEZVOUS_STEP)
    t = trace_from_plan(m, 2, p)
    assert t == ("go.1.2", "survey.1.2.1", "go.0.0", "survey.0.0.0", "end_mission", "surface", "dive",
                 "end_report", "go_final", "rend")
    assert plan_from_trace(m, 2, t) == p
    assert plan_from_trace(m, 1, trace_from_plan(m, 1, (survey("East"),))) == (survey("East"),)


def test_dropped_energy_guard_lets_energy_go_negative():
    m = Mission((0, 0), (0, 0), 50, (Area("A", (10, 10), 40, 40, 99),))
    assert validate(m, 1, (survey("A"),)).guard == "energy"
    v = validate(m, 1, (survey("A"),), drop_guards=frozenset({"energy"}))
    assert v.ok and v.energy_left < 0


def _reference_after(system, state, label):
    """The replay's step as it was: every successor computed, then the label's kept."""
    return (n for lab, n in system.successors(state) if lab == label)


@pytest.mark.parametrize("seed", range(6))
def test_the_replay_evaluates_only_the_events_edges_and_answers_as_the_full_successors(monkeypatch, seed):
    """Regression of the 0.24 s replay of a Level 2/14 plan (every edge of the survey choice evaluated at
    every step): the replay that evaluates only the edges of the event it fires gives the same Validation
    (Λ, energy, trace, failing step, guard and reason) as all successors filtered, on plans that replay and
    plans that fail (orders shuffled, steps dropped, areas repeated), at both levels."""
    import importlib
    import random

    validate_module = importlib.import_module("gravitas_smt.mission.validate")
    rng = random.Random(seed)
    m = random_mission(seed, 3 + seed % 3)
    for level in (1, 2):
        steps = []
        for a in m.areas:
            if level == 1:
                steps.append(survey(a.name))
            else:
                steps.append(survey(a.name, rng.randrange(4), rng.choice(ORIENTATIONS)))
        plans = [(*steps, RENDEZVOUS_STEP), tuple(steps), (steps[0], steps[0], RENDEZVOUS_STEP)]
        for _ in range(4):
            p = list(steps)
            rng.shuffle(p)
            plans.append((*p[: rng.randrange(len(p) + 1)], RENDEZVOUS_STEP))
        for plan in plans:
            fast = validate(m, level, plan, cross_check=False)
            with monkeypatch.context() as mp:
                mp.setattr(validate_module, "_after", _reference_after)
                assert validate(m, level, plan, cross_check=False) == fast, (level, plan)
