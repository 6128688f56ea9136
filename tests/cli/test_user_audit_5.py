"""Regressions of the fifth user audit (docs/decisions/2026-12-18-user-audit-5.md), one test per defect."""

from __future__ import annotations

import json
import time

import pytest

from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

TWO = str(EXAMPLES / "gtn" / "two_tasks.toml")


def test_goals_horizon_is_refused_as_every_other_count(capsys):
    # before: "--horizon must be at least 0" where plan, check and the others say "... an integer of ..., got -2"
    code, _, err = run(capsys, "goals", TWO, "--horizon", "-2")
    assert code == 2 and "--horizon must be an integer of at least 0, got -2" in err


def test_goals_json_names_the_gtn_file_as_its_model(capsys):
    # before: "model": "main()", the root's process, for a GTN file
    code, out, _ = run(capsys, "goals", TWO, "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["model"] == TWO and d["process"] == "main()"
    code, out, _ = run(capsys, "goals", TWO)
    assert out.startswith(f"goals over {TWO} (main()): ")


def test_goals_of_a_json_without_format_says_what_it_was_read_as(capsys, tmp_path):
    # before: "field 'format': required field is missing", without plan's note on GTN files
    f = tmp_path / "empty.json"
    f.write_text("{}")
    code, _, err = run(capsys, "goals", str(f))
    assert code == 2 and "read as a survey mission" in err and "gravitas-gtn/1" in err


def test_goals_refuses_level_where_it_means_nothing(capsys):
    # before: `goals G.toml --level 1` and `goals M.csp --level 1` ran, the flag silently ignored
    code, _, err = run(capsys, "goals", TWO, "--level", "1")
    assert code == 2 and "--level is an option for survey missions, not for a GTN" in err
    csp = str(EXAMPLES / "goals" / "report.csp")
    code, _, err = run(capsys, "goals", csp, "--goals", "goalCompleteSurvey", "--level", "2")
    assert code == 2 and "--level is an option for survey missions, not for a CSP# model" in err


def test_a_python_gtn_that_exits_is_bad_input(capsys, tmp_path):
    # before: `raise SystemExit(3)` in the file ended gravitas with exit 3 and no word; sys.exit("bye") with exit 1
    for body, said in (("raise SystemExit(3)\n", "sys.exit(3)"), ("import sys\nsys.exit('bye')\n", "sys.exit('bye')")):
        f = tmp_path / "g.py"
        f.write_text(body)
        code, _, err = run(capsys, "plan", str(f))
        assert code == 2 and f"{f}: <file>: running it failed: it called {said}" in err
    f.write_text("import sys\ndef mission():\n    sys.exit()\n")
    code, _, err = run(capsys, "plan", str(f))
    assert code == 2 and "mission: calling it failed: it called sys.exit()" in err


def test_a_csp_model_given_to_a_survey_command_says_which_commands_take_it(capsys, tmp_path):
    # before: "field '<file>': not JSON: Expecting value at line 1 column 1"
    csp = str(EXAMPLES / "csp" / "coins.csp")
    for argv in (("plan", csp), ("verify", csp, "--level", "1"), ("mission", "to-csp", csp, "--level", "1"),
                 ("view", csp, "--out", str(tmp_path / "v.html"))):
        code, _, err = run(capsys, *argv)
        assert code == 2 and "a CSP# model" in err and "`gravitas check`" in err, argv
    assert not (tmp_path / "v.html").exists()


def test_mission_generate_checks_every_count_and_its_output(capsys, tmp_path):
    # before: --seed -5 gave seed 5's mission, --energy-fraction inf and --critical -1 a traceback (exit 3),
    # --energy-fraction 1e300 a file no command reads, --obstacles -1 and --critical 99 were taken as 0 and 3
    base = ("mission", "generate", "--areas", "3")
    for extra, said in ((("--seed", "-5"), "--seed must be an integer of at least 0, got -5"),
                        (("--seed", "1", "--energy-fraction", "inf"), "--energy-fraction must be a positive finite"),
                        (("--seed", "1", "--energy-fraction", "1e300"), "field 'energy': must be at most 10^12"),
                        (("--seed", "1", "--critical", "-1"), "--critical must be an integer of at least 0"),
                        (("--seed", "1", "--critical", "4"), "--critical must be at most --areas (3), got 4"),
                        (("--seed", "1", "--obstacles", "-1"), "--obstacles must be an integer of at least 0"),
                        (("--seed", "1", "--hostiles", "-1"), "--hostiles must be an integer of at least 0")):
        out = tmp_path / "m.json"
        code, _, err = run(capsys, *base, *extra, "--out", str(out))
        assert code == 2 and said in err and "Traceback" not in err, extra
        assert not out.exists()
    code, out, _ = run(capsys, *base, "--seed", "1", "--critical", "3", "--obstacles", "2")
    assert code == 0 and json.loads(out)["format"] == "gravitas-survey/1"


#: a task whose first execution writes score below its range: a fault one step from the start
OBJ2 = {"format": "gravitas-gtn/1", "root": "main", "objective": "score",
        "variables": [{"name": "n", "init": 0, "lo": 0, "hi": 5}, {"name": "score", "init": 0, "lo": 0, "hi": 10}],
        "tasks": [{"name": "a", "guard": "n < 3", "effect": "n += 1; score = score - 3;"},
                  {"name": "main", "subtasks": ["a"]}],
        "goal": "n >= 0"}


def _fault_of(capsys, tmp_path, doc: dict, what: str, engine: str, steps: list):
    """``(exit code, stderr, file)`` of ``plan FILE --engine ENGINE`` (``what`` not "validate") or of
    ``validate FILE PLAN`` with the plan ``steps``, FILE holding the GTN ``doc``."""
    g = tmp_path / "g.json"
    g.write_text(json.dumps(doc))
    if what == "validate":
        (tmp_path / "p.json").write_text(json.dumps(steps))
        code, _, err = run(capsys, "validate", str(g), str(tmp_path / "p.json"))
    else:
        code, _, err = run(capsys, "plan", str(g), "--engine", engine)
    return code, err, g


@pytest.mark.parametrize("what", ["plan", "validate"])
def test_a_fault_beside_a_replayed_plan_names_the_gtn_field(capsys, tmp_path, what):
    # before: "error: <input>:8:1: score = -3 is outside its range {0..10}", no trace
    # validate replays only the plan's own steps (ts/replay evaluates the edges of each step's event): the plan
    # that faults is ["a"]; the empty plan is valid, its one successor's fault is not on it
    code, err, g = _fault_of(capsys, tmp_path, OBJ2, what, "smt", ["a"])
    assert code == 2 and "<input>" not in err
    assert f"{g}: tasks[0].effect: 1:9: score = -3 is outside its range {{0..10}}" in err and "<init -> a>" in err
    if what == "validate":
        assert _fault_of(capsys, tmp_path, OBJ2, what, "smt", [])[0] == 0


#: the same update text at two places: a fault in the second is the second's
TWICE = """var s:{0..1} = 0;
P() = a{s = s + 1;} -> Q();
Q() = b{s = s + 1;} -> Skip;
#assert P() reaches s == 5;
"""


def test_the_explicit_engine_names_the_place_of_the_update_that_faults(capsys, tmp_path):
    # before: explicit "M.csp:2:9" (a's update, which ran fine), smt and maxsat "M.csp:3:9" (b's)
    f = tmp_path / "M.csp"
    f.write_text(TWICE)
    for engine in ("explicit", "smt"):
        code, _, err = run(capsys, "check", str(f), "--engine", engine)
        assert code == 2 and f"{f}:3:9: s = 2 is outside its range {{0..1}}" in err, engine


def test_smt_keeps_the_time_limit_while_the_process_compiles(capsys, corpus_dir):
    # before: `check eventDeadlock.csp --engine smt --timeout 5` compiled for 21 s of CPU (78 s wall), then said
    # "the smt engine needs a process that compiles to a finite transition system", exit 2
    model = corpus_dir / "binhnguyennus+cs4211-nus" / "eventDeadlock.csp"
    t0 = time.process_time()
    code, out, _ = run(capsys, "check", str(model), "--engine", "smt", "--timeout", "1", "--assert", "1",
                       "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["verdict"] == "INCONCLUSIVE"
    assert d["reason"] == "time limit: timeout of 1.0 s reached while compiling the process to a transition system"
    assert time.process_time() - t0 < 6


def test_a_gtn_file_whose_path_has_a_colon_is_that_file(capsys, tmp_path):
    # before: `plan runs/10:30.toml` was read as FILE:NAME: "runs/10: <file>: no such Python file"
    g = tmp_path / "10:30.toml"
    g.write_text((EXAMPLES / "gtn" / "two_tasks.toml").read_text())
    code, out, _ = run(capsys, "plan", str(g))
    assert code == 0 and out.startswith("GTN two, engine explicit: optimal")
    j = tmp_path / "o:2.json"
    j.write_text(json.dumps(OBJ2))
    code, _, err = run(capsys, "plan", str(j))  # a fault names the file's field, as for any declarative file
    assert code == 2 and f"{j}: tasks[0].effect: 1:9: score = -3" in err


#: a task t(1) (event t.1) that may run twice, its second run past s's range
TWICE_GTN = {"format": "gravitas-gtn/1", "root": "main", "variables": [{"name": "s", "init": 0, "lo": 0, "hi": 1}],
             "tasks": [{"name": "t(1)", "effect": "s = s + 1;"}, {"name": "main", "subtasks": ["t(1)"]}],
             "goal": "s >= 0"}
FAULT_TWICE = "tasks[0].effect: 1:1: s = 2 is outside its range {0..1}\n    trace: <init -> t.1 -> t.1>"


def test_maxsat_names_a_fault_of_a_task_whose_event_is_not_its_name(capsys, tmp_path):
    # before: "task t(1): s = 2 is outside its range {0..1}, trace <init -> t(1) -> t(1)>", no file, no field
    g = tmp_path / "twice.json"
    g.write_text(json.dumps(TWICE_GTN))
    code, _, err = run(capsys, "plan", str(g), "--engine", "maxsat", "--horizon", "3")
    assert code == 2 and f"{g}: {FAULT_TWICE}" in err


@pytest.mark.parametrize("what", ["explicit", "validate"])
def test_a_gtn_fault_trace_is_of_events_and_names_the_field(capsys, tmp_path, what):
    # before: explicit "trace: <init -> t(1) -> t.1>"; validate "task t(1): effect 1:1: ..." (no file, no field)
    code, err, g = _fault_of(capsys, tmp_path, TWICE_GTN, what, "explicit", ["t(1)", "t(1)"])
    assert code == 2 and f"{g}: {FAULT_TWICE}" in err


def test_an_integral_linear_conversion_of_a_large_amount_is_exact(capsys, tmp_path):
    # before: Λ 724 on every engine ("optimal"), where reward 12345678901234567892 minus the energy
    # 12345678901234567891 at linear [1] is 1: the amount went through a float (12345678901234567168)
    g = tmp_path / "lin.json"
    g.write_text(json.dumps({
        "format": "gravitas-gtn/1", "root": "main", "critical": ["g"], "goals": {"g": "done == 1"},
        "variables": [{"name": "done", "init": 0, "lo": 0, "hi": 1}],
        "resources": [{"name": "energy", "initial": 10**23, "conversion": {"kind": "linear", "params": [1]}}],
        "tasks": [{"name": "a", "guard": "done == 0", "effect": "done = 1;",
                   "consumes": {"energy": 12345678901234567891}, "reward": 12345678901234567892},
                  {"name": "main", "subtasks": ["a"]}]}))
    for engine in ("explicit", "smt"):
        code, out, _ = run(capsys, "plan", str(g), "--engine", engine, "--format", "json")
        assert code == 0 and json.loads(out)["lambda"] == 1, engine


def test_the_pipeline_generator_refuses_a_size_no_engine_plans(capsys):
    # before: `plan 'pipeline.py:pipeline(100000, 0)' --timeout 10` filled 2.2 GB building (n + 1)² tables and was
    # still running at 60 s (the limit starts after the target is loaded); `pipeline.py abc` was a traceback
    from examples.gtn import pipeline as ex

    code, _, err = run(capsys, "plan", str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(100000, 0)")
    assert code == 2 and f"a pipeline has 1 to {ex.MAX_SEGMENTS} segments, got 100000" in err
    for argv in (["abc"], ["0"]):
        with pytest.raises(SystemExit) as stop:
            ex.main(argv)
        assert stop.value.code == 2
    assert "usage:" in capsys.readouterr().err
