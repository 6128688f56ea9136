"""``gravitas goals`` on the report example and a mission; bad input is exit 2 without a traceback."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES

from gravitas_smt.cli import main

REPORT = str(EXAMPLES / "goals" / "report.csp")
MISSION = str(EXAMPLES / "missions" / "two-areas-tight.json")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_report_conflict_text(capsys):
    code, out, _ = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey,hvContact == 0", "--enumerate")
    assert code == 1
    assert "jointly achievable: no (proven)" in out
    assert "minimal conflict (core, smt): {goalCompleteSurvey, hvContact == 0}  [4 checker calls]" in out
    assert "minimal conflict (minimise, explicit): {goalCompleteSurvey, hvContact == 0}  [4 checker calls]" in out
    assert "maximal achievable (MSS):      {goalCompleteSurvey}, {hvContact == 0}" in out


def test_report_avoiding_json(capsys):
    code, out, _ = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey, hvContact == 0",
                       "--process", "auvReportAvoiding", "--reward", "goalCompleteSurvey=5",
                       "--critical", "hvContact == 0", "--format", "json")
    assert code == 0
    data = json.loads(out)
    assert data["achievable"] and data["conflicts"] == {"core": None, "minimise": None}
    w = data["witness"]
    assert w.index("moveAway") < w.index("surface")
    sel = data["selection"]
    assert sel["status"] == "optimal" and sel["lambda"] == 5
    assert sel["chosen"] == ["goalCompleteSurvey", "hvContact == 0"]


def test_bounded_answer_says_so(capsys):
    """A horizon counts block steps: surface, satCom, dive and the end are one, so 0 steps do not report."""
    code, out, _ = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--process", "auvReportAvoiding",
                       "--method", "core", "--horizon", "0", "--format", "json")
    data = json.loads(out)
    assert code == 1 and not data["achievable"]
    assert data["qualifier"] == "within 0 steps" and data["bound_reason"] is None


def test_mission(capsys):
    code, out, _ = run(capsys, "goals", MISSION, "--level", "2", "--format", "json", "--enumerate")
    data = json.loads(out)
    assert code == 1
    assert data["conflicts"] == {"minimise": ["West", "East"]}  # missions default to Algorithm 1, explicit
    assert data["enumeration"]["minimise"]["mcses"] == [["East"], ["West"]]
    sel = data["selection"]
    assert sel["status"] == "optimal" and "West" in sel["chosen"] and sel["energy_left"] >= 0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["goals", "nope.csp", "--goals", "a"], "no such file"),
        (["goals", REPORT, "--goals", "noSuchGoal"], "undeclared name"),
        (["goals", REPORT, "--goals", "reported == "], "error"),
        (["goals", REPORT, "--goals", "goalCompleteSurvey", "--reward", "goalCompleteSurvey=x"], "not an integer"),
        (["goals", REPORT, "--goals", "goalCompleteSurvey", "--critical", "other"], "undeclared name"),
        (["goals", REPORT, "--goals", "goalCompleteSurvey", "--reward", "other=3"], "not among the goals"),
        (["goals", REPORT, "--goals", "goalCompleteSurvey", "--objective", "nope + 1"], "undeclared name"),
        (["goals", MISSION, "--objective", "Lambda"], "are for CSP# models"),
        (["goals", REPORT, "--goals", "goalCompleteSurvey", "--process", "nope"], "unknown process"),
        (["goals", REPORT, "--goals", "a,,b"], "empty goal"),
        (["goals", REPORT], "--goals (or --critical) is required"),
        (["goals", MISSION, "--goals", "Nowhere"], "unknown goal"),
        (["goals", MISSION, "--reward", "West=3"], "are for CSP# models"),
    ],
)
def test_bad_input_is_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2, (out, err)
    assert message in err and "Traceback" not in err


PAPER = str(EXAMPLES / "goals" / "paper_report.csp")


def test_a_growing_term_is_undecided_without_a_horizon_and_answered_within_one(capsys):
    """The paper's listing grows without bound: the exhaustive explicit oracle cannot finish
    (exit 1, undecided, never exit 3), while a horizon bounds the search and answers."""
    code, out, err = run(capsys, "goals", PAPER, "--goals", "successfulSurvey", "--method", "minimise")
    assert code == 1 and "undecided" in err and "--horizon" in err and "Traceback" not in err
    code, out, err = run(
        capsys, "goals", PAPER, "--goals", "successfulSurvey", "--method", "minimise", "--horizon", "6",
        "--format", "json",
    )
    data = json.loads(out)
    assert code == 0 and data["achievable"] and data["witness"][-1] == "satCom"
    assert data["qualifier"] == "within 6 steps"


# ---------------------------------------------------------------- GTN targets, as `gravitas plan` takes them
TWO = str(EXAMPLES / "gtn" / "two_tasks.toml")
PIPELINE = str(EXAMPLES / "gtn" / "pipeline.py") + ":mission"


def _gtn_doc(tmp_path, **change):
    doc = {
        "format": "gravitas-gtn/1", "root": "main",
        "variables": [{"name": "done", "init": [0, 0], "lo": 0, "hi": 1}],
        "resources": [{"name": "energy", "initial": 10, "conversion": {"kind": "linear", "params": [1]}}],
        "tasks": [
            {"name": "a(0)", "guard": "done[0] == 0", "effect": "done[0] = 1;", "consumes": {"energy": 4},
             "reward": 9},
            {"name": "a(1)", "guard": "done[1] == 0", "effect": "done[1] = 1;", "consumes": {"energy": 7},
             "reward": 14},
            {"name": "main", "subtasks": ["a(0)", "a(1)"]},
        ],
        "goals": {"got0": "done[0] == 1", "got1": "done[1] == 1"},
        **change,
    }
    p = tmp_path / "g.json"
    p.write_text(json.dumps(doc))
    return str(p)


def test_a_gtn_target_uses_its_goals_critical_goals_and_lambda(capsys):
    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn_plan import plan_gtn, replay_gtn

    code, out, _ = run(capsys, "goals", PIPELINE, "--format", "json")
    data = json.loads(out)
    assert code == 0 and data["achievable"]
    assert [g["name"] for g in data["goals"]] == ["recovered_ok"] and data["goals"][0]["critical"]
    gtn = load_gtn(PIPELINE)
    sel = data["selection"]
    assert sel["status"] == "optimal"  # the GTN's own Λ, not the goals' rewards:
    assert sel["lambda"] == plan_gtn(gtn, "smt").lambda_ == plan_gtn(gtn, "maxsat").lambda_
    replayed = replay_gtn(gtn, tuple(sel["tasks"]))
    assert replayed.ok and replayed.lambda_ == sel["lambda"]
    assert sel["energy_left"] == replayed.resources["energy"] and sel["time_left"] == replayed.resources["time"]
    assert replay_gtn(gtn, tuple(data["witness_tasks"])).ok


def test_a_gtn_conflict_and_its_selection(tmp_path, capsys):
    path = _gtn_doc(tmp_path)
    code, out, _ = run(capsys, "goals", path, "--format", "json")
    data = json.loads(out)
    assert code == 1 and not data["achievable"]  # 4 + 7 energy of 10: one of the two
    assert data["conflicts"] == {"core": ["got0", "got1"], "minimise": ["got0", "got1"]}
    sel = data["selection"]
    assert sel["chosen"] == ["got1"] and sel["dropped"] == ["got0"] and sel["lambda"] == 7
    assert sel["tasks"] == ["a(1)"] and sel["energy_left"] == 3
    code, out, _ = run(capsys, "goals", path, "--critical", "got0")  # --critical alone adds to the GTN's goals
    assert code == 1 and "pursue: {got0}   drop: {got1}" in out and "Λ = 5" in out and "tasks: a(0)" in out


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--process", "main"], "--process is for CSP# models"),
        (["--goals", "nope"], "undeclared name"),
    ],
)
def test_bad_gtn_goal_options_are_exit_2(tmp_path, capsys, extra, message):
    code, out, err = run(capsys, "goals", _gtn_doc(tmp_path), *extra)
    assert code == 2 and message in err and "Traceback" not in err


def test_a_goal_that_does_not_parse_is_named(tmp_path, capsys):
    """The error names the goal at fault (of --goals or --critical), not an anonymous <input>:1:1."""
    code, _, err = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey,noSuchGoal == 1")
    assert code == 2 and "goal 'noSuchGoal == 1': 1:1: undeclared name noSuchGoal" in err and "<input>" not in err
    code, _, err = run(capsys, "goals", _gtn_doc(tmp_path), "--critical", "ghost")
    assert code == 2 and "critical goal 'ghost': 1:1: undeclared name ghost" in err
    assert "(a goal is a #define condition of the model or a condition over its variables)" in err


def test_a_gtn_without_goals_needs_them_named(tmp_path, capsys):
    code, _, err = run(capsys, "goals", _gtn_doc(tmp_path, goals={}))
    assert code == 2 and "the GTN names no goals" in err
    code, out, _ = run(capsys, "goals", _gtn_doc(tmp_path, goals={}), "--goals", "done[0] == 1")
    assert code == 0 and "tasks: a(0)" in out
    code, _, err = run(capsys, "goals", TWO, "--allow-import", "math")
    assert code == 2 and "--allow-import is for CSP# models" in err


PIPE6 = str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(6, 0)"
PIPE6_GOALS = "inspected[1] == 1,inspected[2] == 1,inspected[5] == 1,inspected[6] == 1,sent == 1"


def test_method_both_answers_where_minimise_does(capsys):
    """Issue 12 item 5: the default --method both answers within seconds of minimise; the core method's
    Z3 queries get --core-timeout and are reported as not decided (0.1 s: the core queries take ~2 s
    here since the goals' slice and finite-domain solver, ~70 s before)."""
    from tests._clock import timed

    with timed() as took:
        code, out, _ = run(capsys, "goals", PIPE6, "--goals", PIPE6_GOALS, "--core-timeout", "0.1", "--format", "json")
    assert took.kept(0.0, allowance=40.0, cap=300.0), str(took)  # 40 s of work at most (40 s wall quiet)
    d = json.loads(out)
    assert code == 1 and d["conflicts"]["minimise"] == ["inspected[6] == 1"]
    assert "core" not in d["conflicts"] and "not decided within 0.1" in d["undecided"]["core"]
    assert d["selection"]["status"] == "optimal" and d["selection"]["lambda"] == 280
    code, out, _ = run(capsys, "goals", PIPE6, "--goals", PIPE6_GOALS, "--core-timeout", "0.1")
    assert "minimal conflict (core, smt): not decided within 0.1" in out
    assert "minimal conflict (minimise, explicit): {inspected[6] == 1}" in out


def test_core_timeout_is_checked(capsys):
    code, _, err = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--core-timeout", "0")
    assert code == 2 and "--core-timeout" in err
    for bad in ("nan", "-1"):
        code, _, err = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--core-timeout", bad)
        assert code == 2 and "--core-timeout" in err and "Traceback" not in err
    code, out, _ = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--core-timeout", "inf")
    assert code in (0, 1) and "minimal conflict (core" in out  # inf: no limit (it was an OverflowError)
    code, _, err = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--method", "minimise",
                       "--core-timeout", "3")
    assert code == 2 and "--core-timeout" in err
