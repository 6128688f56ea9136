"""``gravitas plan`` on GTNs: Python files and declarative files, text and JSON, exit codes."""

from __future__ import annotations

import json

from gravitas_smt.cli import main
from tests.conftest import EXAMPLES
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle

PIPE = str(EXAMPLES / "gtn" / "pipeline.py")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_python_target_as_json(capsys):
    code, out, _ = run(capsys, "plan", PIPE + ":mission", "--engine", "explicit", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["status"] == "optimal" and d["engine"] == "explicit"
    assert d["lambda"] == oracle(family.instance(4, 0))[0]
    assert {"task": "recover", "args": [], "name": "recover"} in d["plan"]
    assert set(d["resources_left"]) == {"energy", "time"} and d["trace"]


def test_plan_toml_as_text(capsys):
    code, out, _ = run(capsys, "plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--engine", "smt")
    assert code == 0
    assert "engine smt: optimal" in out and "1. a(0)" in out and "lambda: 5" in out
    assert "energy left: 6 of 10" in out and "inductive invariant" in out
    assert "search: z3 proof of an inductive invariant (certificate)" in out


def test_plan_smt_as_json_says_which_part_answered(capsys):
    code, out, _ = run(capsys, "plan", PIPE + ":mission", "--engine", "smt", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["status"] == "optimal" and d["lambda"] == oracle(family.instance(4, 0))[0]
    assert d["stats"]["search"] == "z3 proof of an inductive invariant (certificate)"
    assert d["stats"]["certificate"]["expanded"] == d["stats"]["states"]
    assert d["plan"][-1] == {"task": "recover", "args": [], "name": "recover"}


def test_no_certificate_runs_the_task_level_loop_alone(capsys):
    code, out, _ = run(capsys, "plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--engine", "smt",
                       "--no-certificate")
    assert code == 0 and "engine smt: optimal" in out and "lambda: 5" in out
    assert "search: z3 loop" in out and "certificate" not in out
    code, out, err = run(capsys, "plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--engine", "explicit",
                         "--no-certificate")
    assert code == 2 and out == "" and "--no-certificate is an option of the smt engine" in err


def test_plan_smt_with_a_short_time_limit_is_honest(capsys):
    code, out, _ = run(capsys, "plan", PIPE + ":mission", "--engine", "smt", "--timeout", "0.01",
                       "--format", "json")
    d = json.loads(out)
    assert d["status"] in ("feasible", "unknown") and "time limit" in d["reason"]
    assert code == (0 if d["status"] == "feasible" else 1)


def test_bad_targets_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "plan", PIPE + ":nothing")
    assert code == 2 and "nothing" in err and "Traceback" not in err
    bad = tmp_path / "bad.toml"
    bad.write_text("format = 'gravitas-gtn/1'\nroot = 'main'\n[[tasks]]\nname = 'main'\nguard = 'x >'\n")
    code, _, err = run(capsys, "plan", str(bad))
    assert code == 2 and "Traceback" not in err
    code, _, err = run(capsys, "plan", PIPE + ":mission", "--level", "2")
    assert code == 2 and "--level" in err
    code, _, err = run(capsys, "plan", PIPE + ":mission", "--engine", "nope")
    assert code == 2 and "unknown engine" in err


def test_survey_plan_still_needs_its_level(capsys):
    code, _, err = run(capsys, "plan", str(EXAMPLES / "missions" / "tiny.json"))
    assert code == 2 and "--level" in err
    code, out, _ = run(capsys, "plan", str(EXAMPLES / "missions" / "tiny.json"), "--level", "1")
    assert code == 0 and "optimal" in out


def test_a_timeout_that_is_not_a_positive_number_exits_2(capsys):
    toml = str(EXAMPLES / "gtn" / "two_tasks.toml")
    for t in ("nan", "-1", "0"):
        code, out, err = run(capsys, "plan", toml, "--engine", "smt", "--timeout", t)
        assert code == 2 and out == "" and "timeout" in err, t


def test_a_write_outside_a_range_names_the_task(capsys, tmp_path):
    """A fault found by the GTN semantics (the greedy warm start, the heuristic) says which task wrote what: in a
    gravitas-gtn/1 file, the file and the task's field (the fourth audit)."""
    p = tmp_path / "g.json"
    p.write_text(json.dumps({"format": "gravitas-gtn/1", "root": "main",
                             "variables": [{"name": "done", "init": 0, "lo": 0, "hi": 1}],
                             "tasks": [{"name": "a", "guard": "done == 0", "effect": "done = 7;", "reward": 1},
                                       {"name": "main", "subtasks": ["a"]}]}))
    code, out, err = run(capsys, "plan", str(p), "--engine", "heuristic")
    assert code == 2 and out == "" and f"{p}: tasks[0].effect: 1:1: done = 7 is outside its range {{0..1}}" in err


def test_horizon_is_taken_by_maxsat_too(capsys):
    """--horizon K with maxsat: the best plan within K task executions, feasible, never optimal (was exit 2)."""
    toml = str(EXAMPLES / "gtn" / "two_tasks.toml")
    code, out, _ = run(capsys, "plan", toml, "--engine", "maxsat", "--horizon", "0", "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["status"] == "unknown" and "within 0 task executions" in d["reason"]
    code, out, _ = run(capsys, "plan", toml, "--engine", "maxsat", "--horizon", "1", "--format", "json")
    d = json.loads(out)  # 1 is the proven bound (energy 10 pays for one task): the proof is kept
    assert code == 0 and d["status"] == "optimal" and d["lambda"] == 5
    code, out, _ = run(capsys, "plan", PIPE + ":mission", "--engine", "maxsat", "--horizon", "3", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["status"] == "feasible" and d["reason"] == "best within 3 task executions"
    assert len([s for s in d["plan"] if s["task"] != "inspection"]) <= 3
    code, _, err = run(capsys, "plan", toml, "--engine", "explicit", "--horizon", "1")
    assert code == 2 and "--horizon" in err


def test_horizon_is_the_heuristics_step_cap(capsys, tmp_path):
    """--horizon K with the heuristic: its greedy walk stops after K task executions (a task that can repeat
    for ever and no plan-length bound: the walk would otherwise run to its default cap)."""
    p = tmp_path / "u.json"
    p.write_text(json.dumps({"format": "gravitas-gtn/1", "root": "main", "variables": [{"name": "n", "init": 0}],
                             "tasks": [{"name": "ping", "effect": "n = n + 1;", "reward": 1},
                                       {"name": "main", "subtasks": ["ping"]}]}))
    code, out, _ = run(capsys, "plan", str(p), "--engine", "heuristic", "--horizon", "7", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["status"] == "feasible" and d["lambda"] == 7
    assert [s["task"] for s in d["plan"]] == ["ping"] * 7 and "step cap (7 task executions)" in d["reason"]


def test_a_range_fault_names_the_task_on_every_engine(capsys, tmp_path):
    """explicit pointed into the generated CSP# (<input>:8:42); now it names the task and field as the others do
    (in a gravitas-gtn/1 file: the file and ``tasks[i].effect``), with the trace to it (here the third execution
    of a counter that may reach only 2)."""
    p = tmp_path / "g.json"
    p.write_text(json.dumps({"format": "gravitas-gtn/1", "root": "main",
                             "variables": [{"name": "n", "init": 0, "lo": 0, "hi": 2}],
                             "tasks": [{"name": "tick", "guard": "n < 5", "effect": "n = n + 1;", "reward": 1},
                                       {"name": "main", "subtasks": ["tick"]}]}))
    for engine in ("explicit", "smt", "maxsat", "heuristic"):
        code, out, err = run(capsys, "plan", str(p), "--engine", engine)
        assert code == 2 and out == "", engine
        assert f"{p}: tasks[0].effect: 1:1: " in err and "<input>" not in err, (engine, err)  # file and field
        assert "n = 3 is outside its range {0..2}" in err, (engine, err)
        assert "<init -> tick -> tick -> tick>" in err, (engine, err)


def test_a_run_of_one_task_is_one_line_of_the_plan_and_the_trace(capsys, tmp_path):
    """The heuristic at its step cap printed 1,000 plan lines and a trace of 1,000 events; now a run is one line
    (``1-1000. a × 1000``, ``go_x × 1000``), the JSON complete."""
    p = tmp_path / "G.toml"
    p.write_text('format = "gravitas-gtn/1"\nroot = "main"\n[[tasks]]\nname = "a"\nreward = 3\nevent = "go.x"\n'
                 '[[tasks]]\nname = "main"\nsubtasks = ["a"]\nordered = false\n')
    code, out, _ = run(capsys, "plan", str(p), "--engine", "heuristic")
    assert code == 0 and "\n  1-1000. a × 1000\nlambda: 3000\n" in out and " × 1000>" in out
    assert len(out.splitlines()) < 15
    code, out, _ = run(capsys, "plan", str(p), "--engine", "heuristic", "--format", "json")
    d = json.loads(out)
    assert code == 0 and len(d["plan"]) == len(d["trace"]) == 1000
