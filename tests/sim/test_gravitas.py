"""The GRAVITAS loop in scripted worlds: triggers, learning, determinism, valid plans only."""

from __future__ import annotations

import math

import pytest

from gravitas_smt.mission.plan import plan_from_json
from gravitas_smt.mission.spec import mission_from_dict
from gravitas_smt.mission.validate import validate
from gravitas_smt.sim.log import digest, read_log, strip_wall
from gravitas_smt.sim.run import simulate, without_wall_clock

from .worlds import world

CURRENT_ON_A = {
    "strong": {"chance": 0.0, "factor": 2.0},
    "scripted": [{"start": 60, "duration": 100}],
}
RANDOM = {"strong": {"chance": 0.5, "factor": 2.0, "period": 200, "duration": [100, 400]}}


def decisions(out):
    return [r for r in read_log(out / "log.jsonl") if "decision" in r]


def enacted(out):
    return [r for r in decisions(out) if r["decision"] in ("plan", "replan") and "plan" in r]


def test_calm_sea_follows_the_initial_plan_to_the_end(tmp_path):
    s = simulate(world(), 0, tmp_path, pictures=False)
    planned = [p["area"] for p in s.initial_plan]
    assert planned == ["A", "B", "rendezvous"]
    assert list(s.areas_surveyed) + ["rendezvous"] == planned
    assert s.rendezvous and s.outcome == "rendezvous reached"
    # it re-planned at the end of each area (as the paper does) and kept the plan each time
    assert [r["reason"] for r in s.replans] == ["end of survey area A", "end of survey area B"]
    assert all(r["outcome"] == "kept the current plan" for r in enacted(tmp_path)[1:])
    # calm water: the learned scale stays near 100 % (smoothed corners are a little shorter)
    assert all(90 <= k <= 101 for k in s.scales)
    assert s.objects_found == () and s.energy_left > 0


def test_end_of_area_learning_uses_the_rule_on_measured_energy(tmp_path):
    simulate(world(currents=CURRENT_ON_A, energy=1150), 0, tmp_path, pictures=False)
    learned = [r for r in decisions(tmp_path) if r["decision"] == "learn"]
    assert learned and all(r["full_survey"] for r in learned)
    for r in learned:
        assert r["scale"] == math.ceil(100 * r["actual"] / r["expected_unscaled"] - 1e-9)
    assert learned[0]["scale"] > 120  # the current doubled part of survey A


def test_an_invalidated_plan_triggers_a_replan_that_drops_an_area(tmp_path):
    s = simulate(world(currents=CURRENT_ON_A, energy=1150), 0, tmp_path, pictures=False)
    reasons = [r["reason"] for r in s.replans]
    assert any(r.startswith("plan no longer validates (A lane") for r in reasons)
    assert s.areas_surveyed == ("A",) and s.rendezvous


def test_area_found_covered_before_its_last_lane_triggers_a_replan(tmp_path):
    areas = [
        {"name": "A", "origin": [60, 80], "width": 120, "height": 60, "reward": 9000},
        {"name": "B", "origin": [260, 80], "width": 90, "height": 60, "reward": 7000},
    ]
    s = simulate(world(lane_spacing=6, energy=9000, areas=areas), 0, tmp_path, pictures=False)
    early = [r for r in s.replans if "fully covered before its last lane" in r["reason"]]
    assert [r["reason"].split()[0] for r in early] == ["A", "B"]
    learned = [r for r in decisions(tmp_path) if r["decision"] == "learn"]
    assert not any(r["full_survey"] for r in learned)
    assert all(r["coverage"] >= 0.99 for r in learned)
    assert s.rendezvous


def test_a_new_goal_triggers_a_replan_and_is_pursued(tmp_path):
    goal = {
        "time": 60,
        "area": {"name": "N", "origin": [200, -150], "width": 60, "height": 40, "reward": 800},
    }
    s = simulate(world(new_goals=[goal]), 0, tmp_path, pictures=False)
    assert s.replans[0]["reason"] == "new goal: N"
    assert "N" in s.areas_surveyed and s.rendezvous


def test_the_same_seed_gives_an_identical_log(tmp_path):
    w = world(currents=RANDOM, energy=2000)
    a = simulate(w, 4, tmp_path / "a", pictures=False)
    b = simulate(w, 4, tmp_path / "b", pictures=False)
    la, lb = read_log(tmp_path / "a" / "log.jsonl"), read_log(tmp_path / "b" / "log.jsonl")
    assert [strip_wall(r) for r in la] == [strip_wall(r) for r in lb]
    assert a.log_digest == b.log_digest == digest(tmp_path / "a" / "log.jsonl")
    assert without_wall_clock(a.as_dict()) == without_wall_clock(b.as_dict())

    c = simulate(w, 5, None, pictures=False)
    assert c.log_digest != a.log_digest and c.strong_currents != a.strong_currents


def check_enacted_plans_validate(out, level: int = 2) -> int:
    """Every plan enacted validates on the model logged with it; returns how many were checked."""
    n = 0
    for r in enacted(out):
        mission = mission_from_dict(r["model"], "<logged model>")
        plan = plan_from_json(r["plan"], mission, level)
        v = validate(mission, level, plan)
        assert v.ok, (r["time"], r["reason"], v.describe())
        assert v.lambda_ == r["lambda_enacted"]
        n += 1
    return n


@pytest.mark.parametrize("seed", [pytest.param(0, marks=pytest.mark.slow), pytest.param(1, marks=pytest.mark.slow), 2])
def test_no_plan_is_enacted_that_does_not_validate(tmp_path, seed):
    simulate(world(currents=RANDOM, energy=1400), seed, tmp_path, pictures=False)
    assert check_enacted_plans_validate(tmp_path) >= 2


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3, 23))
def test_no_plan_is_enacted_that_does_not_validate_many_seeds(tmp_path, seed):
    simulate(world(currents=RANDOM, energy=1400), seed, tmp_path, pictures=False)
    assert check_enacted_plans_validate(tmp_path) >= 2


def test_reports_acoustically_when_a_friendly_vessel_is_in_range(tmp_path):
    vessels = [{"name": "tender", "side": "friendly", "position": [400, 150]}]
    simulate(world(vessels=vessels, reporting={"acoustic_range": 300}), 0, tmp_path, pictures=False)
    log = read_log(tmp_path / "log.jsonl")
    assert [r["action"] for r in log if r.get("decision") == "reporting"] == ["acoustic"]
    assert any(r.get("var") == "ACOMMS_REPORT" and r["val"].startswith("to=tender") for r in log)
    assert not any(r.get("var") == "SATCOM_REPORT" for r in log)


def test_never_surfaces_within_the_hostile_radius_it_moves_away_first(tmp_path):
    # B's exit corners are all within 120 m of the hostile: the vehicle must move away to surface
    vessels = [{"name": "patrol", "side": "hostile", "position": [300, 120]}]
    simulate(world(vessels=vessels, hostile_radius=120), 0, tmp_path, pictures=False)
    log = read_log(tmp_path / "log.jsonl")
    actions = [r["action"] for r in log if r.get("decision") == "reporting"]
    assert actions[0] == "evade" and actions[-1] == "surface"
    nav = {}
    surfaced = []
    for r in log:
        if r.get("var") in ("NAV_X", "NAV_Y", "NAV_DEPTH"):
            nav[r["var"]] = r["val"]
            if nav.get("NAV_DEPTH", 5.0) < 0.5 and "NAV_X" in nav:
                surfaced.append((nav["NAV_X"], nav["NAV_Y"]))
    assert surfaced
    assert all(math.hypot(x - 300, y - 120) > 120 for x, y in surfaced)
    assert any(r.get("var") == "SATCOM_REPORT" for r in log)


def test_energy_use_in_calm_water_matches_energy_per_meter():
    s = simulate(world(energy_per_meter=2), 0, None, pictures=False)
    log_free = s.energy_used
    assert s.rendezvous
    # the odometry is the track length through the water; calm water costs energy_per_meter a metre
    track = sum(
        math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(s.trail, s.trail[1:], strict=False)
    )
    assert log_free == pytest.approx(2 * track, rel=0.03)


def test_goals_are_relaxed_when_the_rendezvous_is_out_of_reach(tmp_path):
    # so much current on A that the rendezvous is out of reach at the learned scale
    cur = {"strong": {"chance": 0.0, "factor": 2.5}, "scripted": [{"start": 60, "duration": 300}]}
    s = simulate(world(currents=cur, energy=1700), 0, tmp_path, pictures=False)
    goals = [r for r in decisions(tmp_path) if r["decision"] == "goals"]
    assert goals and goals[0]["relaxed"] == ["rendezvous required -> optional"]
    # the Goals Manager names the obligation that cannot be met from there
    assert goals[0]["minimal_conflict"] == ["rendezvous"] and goals[0]["qualifier"] == "proven"
    assert s.outcome == "plan complete, goals relaxed" and not s.rendezvous
    assert check_enacted_plans_validate(tmp_path) >= 2


def test_level_1_plans_are_flown_with_a_shortest_pattern(tmp_path):
    s = simulate(world(simulation={"level": 1}), 0, tmp_path, pictures=False)
    assert s.initial_plan[0] == {"area": "A"}
    assert s.rendezvous and s.areas_surveyed == ("A", "B")
    assert check_enacted_plans_validate(tmp_path, level=1) >= 1


def test_worlds_and_summaries_pickle_for_distributed_campaigns():
    import pickle

    w = world(currents=RANDOM)
    assert pickle.loads(pickle.dumps(w)) == w
    from gravitas_smt.sim.run import run_summary

    d = run_summary(pickle.loads(pickle.dumps(w)), 1)
    assert d["seed"] == 1 and pickle.loads(pickle.dumps(d)) == d


def _deadline_engine(answer):
    """An engine whose deadline passed: the explicit plan as ``feasible``, or no plan."""
    from dataclasses import replace

    from gravitas_smt import planning
    from gravitas_smt.result import Status

    def engine(mission, level, *, timeout=None, **options):
        best = planning.ENGINES["explicit"](mission, level, timeout=None)
        if answer == "feasible":
            return replace(
                best, status=Status.FEASIBLE, engine="deadline", reason="deadline passed"
            )
        return replace(
            best,
            status=Status.UNKNOWN,
            engine="deadline",
            plan=None,
            lambda_=None,
            trace=(),
            reason="deadline passed before any plan",
        )

    return engine


def test_a_passed_deadline_enacts_the_best_proven_valid_plan_and_says_so(tmp_path, monkeypatch):
    from gravitas_smt import planning

    planning.engine_names()
    monkeypatch.setitem(planning.ENGINES, "deadline", _deadline_engine("feasible"))
    s = simulate(world(), 0, tmp_path, engine="deadline", pictures=False)
    plans = enacted(tmp_path)
    assert plans and all(r["status"] == "feasible" for r in plans)
    assert all("best proven-valid plan so far" in r["note"] for r in plans)
    assert s.rendezvous
    assert check_enacted_plans_validate(tmp_path) == len(plans)


def test_no_answer_before_the_deadline_and_no_plan_to_keep_aborts(tmp_path, monkeypatch):
    from gravitas_smt import planning

    planning.engine_names()
    monkeypatch.setitem(planning.ENGINES, "deadline", _deadline_engine("unknown"))
    s = simulate(world(), 0, tmp_path, engine="deadline", pictures=False)
    assert s.outcome == "aborted: no valid plan" and s.areas_surveyed == () and not s.rendezvous
    assert enacted(tmp_path) == []


@pytest.mark.slow
def test_runs_agree_across_processes_with_different_hash_seeds():
    import os
    import subprocess
    import sys

    from tests.conftest import EXAMPLES, REPO

    code = (
        "from gravitas_smt.sim.run import simulate; import sys; "
        "print(simulate(sys.argv[1], 3, None, pictures=False).log_digest)"
    )
    digests = set()
    for h in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": h}
        out = subprocess.run(
            [sys.executable, "-c", code, str(EXAMPLES / "worlds" / "tiny.json")],
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
            check=True,
            timeout=300,
        )
        digests.add(out.stdout.strip())
    assert len(digests) == 1 and len(digests.pop()) == 64


def test_goals_manager_names_the_conflict_between_a_critical_area_and_the_rendezvous(tmp_path):
    areas = [
        {"name": "A", "origin": [60, 80], "width": 120, "height": 60, "reward": 900},
        {
            "name": "B",
            "origin": [260, 80],
            "width": 90,
            "height": 60,
            "reward": 700,
            "critical": True,
        },
    ]
    s = simulate(world(areas=areas, energy=700), 0, tmp_path, pictures=False)
    goals = [r for r in decisions(tmp_path) if r["decision"] == "goals"]
    assert goals[0]["time"] == 0.0 and goals[0]["obligations"] == ["rendezvous", "B"]
    assert goals[0]["minimal_conflict"] == ["B", "rendezvous"]
    assert goals[0]["relaxed"] == ["rendezvous required -> optional", "B no longer critical"]
    # relaxed, the best Λ still reachable is area A alone
    assert [p["area"] for p in s.initial_plan] == ["A"]
    assert s.outcome == "plan complete, goals relaxed" and s.areas_surveyed == ("A",)
    assert check_enacted_plans_validate(tmp_path) >= 1
