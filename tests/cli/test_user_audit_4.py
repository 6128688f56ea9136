"""Regressions of the fourth user audit (docs/decisions/2026-12-18-user-audit-4.md), one test per defect;
the first ones are the third audit's leftovers (R3, R5, R6)."""

from __future__ import annotations

import json

from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

#: a write of v0 past its range on the fourth a: both engines must name it, with its position
FAULT = """var v0:{0..6} = 0;
var n = 0;
P() = [n < 5] a{n = n + 1; v0 = v0 + 2;} -> P() [] [n >= 5] stop{n = n;} -> Skip;
#assert P() reaches (n == 5);
"""


def test_check_json_is_one_object_with_a_list_of_the_answers(capsys):
    # before (R6): one object for a model with one assertion, a bare list for several
    code, out, _ = run(capsys, "check", str(EXAMPLES / "csp" / "coins.csp"), "--format", "json")
    d = json.loads(out)
    assert code == 0 and isinstance(d, dict) and d["verdict"] == "VALID" and len(d["assertions"]) == 3
    assert "witness" not in d and d["skipped"] == [] and d["model"].endswith("coins.csp")
    code, out, _ = run(capsys, "check", str(EXAMPLES / "csp" / "coins.csp"), "--assert", "1", "--format", "json")
    one = json.loads(out)  # one assertion: its fields at the top as before, and the list
    assert one["assertions"] == [{k: one[k] for k in one["assertions"][0]}]
    assert one["value"] == 2 and one["witness"] == ["three", "four"]
    # the one assertion asked for, not checked by the engine: the same keys, and it is named in `skipped`
    code, out, _ = run(capsys, "check", str(EXAMPLES / "csp" / "dining.csp"), "--assert", "1", "--engine", "smt",
                       "--format", "json")
    d = json.loads(out)
    assert code == 2 and d["verdict"] == "INCONCLUSIVE" and d["assertion"] == "College() deadlockfree"
    assert {"witness", "loop", "value", "reason"} <= set(d) and d["stats"] == {"engine": "smt"}
    assert d["assertions"] == []
    assert d["skipped"] == [{"assertion": "College() deadlockfree", "reason": d["reason"]}]


def test_smt_names_the_faulting_write_as_explicit_does(capsys, tmp_path):
    # before (R5): "ModelError: a step of the model goes wrong after 3 steps"
    f = tmp_path / "fault.csp"
    f.write_text(FAULT)
    errs = {}
    for engine in ("explicit", "smt"):
        code, _, err = run(capsys, "check", str(f), "--engine", engine)
        assert code == 2 and "Traceback" not in err
        errs[engine] = err
    assert f"{f}:3:28: v0 = 8 is outside its range {{0..6}}" in errs["smt"]
    assert errs["smt"] == errs["explicit"]


def _gtn(tmp_path, name, doc) -> str:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return str(p)


def test_a_task_fault_names_the_file_and_the_field(capsys, tmp_path):
    # before (R3): "error: task a: effect 1:1: score = -3 is outside its range {0..10}", no file
    g = _gtn(tmp_path, "obj.json", {
        "format": "gravitas-gtn/1", "root": "main", "objective": "score",
        "variables": [{"name": "score", "init": 0, "lo": 0, "hi": 10}],
        "tasks": [{"name": "a", "effect": "score = score - 3;"}, {"name": "main", "subtasks": ["a"]}]})
    for engine in ("explicit", "heuristic"):
        code, _, err = run(capsys, "plan", g, "--engine", engine)
        assert code == 2 and f"{g}: tasks[0].effect: 1:1: score = -3 is outside its range {{0..10}}" in err, err
        assert "trace: <init -> a>" in err


def test_a_name_in_a_reward_names_the_field_as_the_docs_say(capsys, tmp_path):
    # before (R3): "FILE: 1:1: reward of task main: undeclared name abc"
    g = _gtn(tmp_path, "rew.json", {"format": "gravitas-gtn/1", "root": "main",
                                    "tasks": [{"name": "a"}, {"name": "main", "subtasks": ["a"], "reward": "abc"}]})
    code, _, err = run(capsys, "plan", g)
    assert code == 2 and err.strip() == f"error: {g}: tasks[1].reward: 1:1: undeclared name abc"
    g = _gtn(tmp_path, "goal.json", {"format": "gravitas-gtn/1", "root": "main", "goals": {"g": "zz > 1"},
                                     "tasks": [{"name": "main", "consumes": {"e": "q"}}],
                                     "resources": [{"name": "e", "initial": 3}]})
    code, _, err = run(capsys, "plan", g)
    assert code == 2 and f"{g}: tasks[0].consumes.e: 1:1: undeclared name q" in err


def test_a_file_without_its_format_says_what_it_is_read_as(capsys, tmp_path):
    # before (R3): an empty .toml "format: must be 'gravitas-gtn/1'", {} in JSON "field 'format': required
    # field is missing", neither saying what the file was taken for
    toml = tmp_path / "empty.toml"
    toml.write_text("")
    code, _, err = run(capsys, "plan", str(toml))
    assert code == 2 and "format: required field is missing (this file is read as a GTN" in err
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    for argv in (("plan", str(empty)), ("verify", str(empty), "--level", "1")):
        code, _, err = run(capsys, *argv)
        assert code == 2 and "'format': required field is missing (this file is read as a survey mission" in err
        assert '"format": "gravitas-gtn/1"' in err


def test_a_keyword_or_an_open_bracket_in_a_python_target_says_so(capsys):
    # before: `pipeline(n=3)` "must be Python literals" (the docs: a keyword is refused), `pipeline(3` "no such
    # attribute in the module"
    target = str(EXAMPLES / "gtn" / "pipeline.py")
    code, _, err = run(capsys, "plan", f"{target}:pipeline(n=3)")
    assert code == 2 and "a keyword argument is refused: the arguments are positional Python literals" in err
    code, _, err = run(capsys, "plan", f"{target}:pipeline(3")
    assert code == 2 and "expected NAME or NAME(ARGS), its brackets closed" in err


def test_a_gtn_given_to_a_survey_command_says_which_commands_take_it(capsys, tmp_path):
    # before: view, simulate: "field 'format': expected 'gravitas-survey/1', got 'gravitas-gtn/1'"; verify and
    # validate of a .toml GTN: "field '<file>': not JSON: Expecting value at line 1 column 1"
    toml = str(EXAMPLES / "gtn" / "harbour.toml")
    code, _, err = run(capsys, "view", toml)
    assert code == 2 and "a GTN: `gravitas view` draws survey missions" in err
    code, _, err = run(capsys, "simulate", toml, "--out", str(tmp_path / "run"))
    assert code == 2 and "a GTN: `gravitas simulate` flies a survey mission" in err and not (tmp_path / "run").exists()
    code, _, err = run(capsys, "verify", toml, "--level", "1")
    assert code == 2 and "a GTN, not a survey mission" in err


def test_validate_and_to_csp_take_a_gtn(capsys, tmp_path):
    # before: `validate G.toml REPORT.json` "not JSON"; `mission to-csp G.toml` "--level is required"
    toml = str(EXAMPLES / "gtn" / "harbour.toml")
    code, out, _ = run(capsys, "plan", toml, "--engine", "smt", "--format", "json", "--quiet")
    report = tmp_path / "report.json"
    report.write_text(out)
    code, out, _ = run(capsys, "validate", toml, str(report))
    assert code == 0 and out == "plan validates: valid: lambda 89, left battery 5\n"
    d = json.loads(report.read_text())
    d["lambda"] = 99
    report.write_text(json.dumps(d))
    code, out, _ = run(capsys, "validate", toml, str(report), "--format", "json")
    v = json.loads(out)
    assert code == 1 and v["ok"] is False and v["reason"] == "the report claims lambda 99, the replay gives 89"
    report.write_text(json.dumps(["dive", "nosuch"]))
    code, out, _ = run(capsys, "validate", toml, str(report))
    assert code == 1 and out == "plan does not validate: step 2 (nosuch): no task named 'nosuch'\n"
    code, out, _ = run(capsys, "mission", "to-csp", toml)
    assert code == 0 and "#assert" in out and "with max(Lambda)" in out
    code, _, err = run(capsys, "mission", "to-csp", str(EXAMPLES / "missions" / "tiny.json"))
    assert code == 2 and "--level 1|2 is required for a survey mission" in err
    # a power conversion of an expression amount is a Python function the CSP# text calls: not checkable alone
    g = _gtn(tmp_path, "f.json", {"format": "gravitas-gtn/1", "root": "main",
                                  "resources": [{"name": "e", "initial": 20,
                                                 "conversion": {"kind": "power", "params": [1.0, 1.5]}}],
                                  "tasks": [{"name": "a", "consumes": {"e": "e / 2"}},
                                            {"name": "main", "subtasks": ["a"], "ordered": True}]})
    code, out, err = run(capsys, "mission", "to-csp", g)
    assert code == 2 and out == "" and "calls Python functions the text cannot define (lambda_e" in err


def test_check_of_a_gtn_or_a_mission_says_which_commands_take_it(capsys):
    # before: "harbour.toml:1:3: syntax error: unexpected 'A'", "tiny.json:1:1: syntax error: unexpected '{'"
    code, _, err = run(capsys, "check", str(EXAMPLES / "gtn" / "harbour.toml"))
    assert code == 2 and "a GTN, not a CSP# model: `gravitas plan` plans it" in err and "syntax error" not in err
    code, _, err = run(capsys, "parse", str(EXAMPLES / "missions" / "tiny.json"))
    assert code == 2 and "a JSON file, not a CSP# model" in err and "mission to-csp" in err



def test_an_error_in_a_python_gtn_names_the_file_and_the_function(capsys, tmp_path):
    # before: "task a: guard 1:4: syntax error: ..." and "<input>:1:1: guard of task a: undeclared name x", no file
    f = tmp_path / "g.py"
    f.write_text("from gravitas_smt.gtn import make_gtn, make_task\n"
                 "def mission():\n    return make_gtn([make_task('a', guard='x > 1'), "
                 "make_task('main', subtasks=['a'])], 'main')\n")
    code, _, err = run(capsys, "plan", str(f))
    assert code == 2 and err.strip() == f"error: {f}: mission: task a: guard: 1:1: undeclared name x"


# ---- defects reported to their owners (docs/decisions/2026-12-18-user-audit-4.md): strict xfail, so that the
# marker goes with the fix

def test_explicit_answers_a_model_whose_objective_reads_a_block_local(capsys, tmp_path):
    # R1: `check` (explicit, branch and bound on) was "loc.csp:3:37: undeclared name t", exit 2; smt, maxsat: 6.
    # The local is substituted (a bound), or, where its value is lost (n written before the use), no bound.
    f = tmp_path / "loc.csp"
    f.write_text("var L = 0;\nvar n:{0..3} = 0;\nP() = [n < 3] a{var t = n + 1; L += t; n = n + 1;} -> P();\n"
                 "#assert P() reaches (n == 3) with max(L);\n")
    code, out, err = run(capsys, "check", str(f))
    assert code == 0 and "optimal value 6" in out, err
    f.write_text("var L = 0;\nvar n:{0..3} = 0;\nP() = [n < 3] a{var t = n + 1; n = n + 1; L += t;} -> P() [] "
                 "[n < 3] b{var u = 0; if (n > 1) { u = 5; } L += u; n = n + 1;} -> P();\n"
                 "#assert P() reaches (n == 3) with max(L);\n")
    for engine in ("explicit", "smt", "maxsat"):
        code, out, err = run(capsys, "check", str(f), "--engine", engine)
        assert code == 0 and "optimal value 8" in out, (engine, err)


FAULTY = ("var x0:{0..3} = 1;\nvar n:{0..9} = 0;\nvar L = 0;\n"
          "P() = [n < 5] ev0{n = n + 1; x0 = ((x0 + n) % 5) % 4; L += 9;} -> P() [] [n < 5] ev1{n = n + 1; "
          "x0 = x0 * 2 % 7; L += 2;} -> P() [] [n < 5] ev2{n = n + 1; x0 = (x0 * 2 % 7) % 4; L += 3;} -> P();\n")


def test_maxsat_names_a_fault_with_a_trace_the_model_runs(capsys, tmp_path):
    # R2: `check --engine maxsat` was "block ev1: x0 = 6 is outside its range {0..3}", a trace of 5 events whose
    # 4th faults; with a goal met before any fault, exit 2 where explicit and smt answer VALID
    f = tmp_path / "fault.csp"
    f.write_text(FAULTY + "#define goal (n == 9);\n#assert P() reaches goal with max(L);\n")
    errs = [run(capsys, "check", str(f), "--engine", e)[2] for e in ("explicit", "maxsat")]
    assert "4:97: x0 = 4 is outside its range {0..3}" in errs[0] and "<init -> ev0>" in errs[0]
    assert errs[1] == errs[0]  # the write, its position and the run that leads to it
    f.write_text(FAULTY + "#define goal (n == 1);\n#assert P() reaches goal;\n")
    for engine in ("explicit", "smt", "maxsat"):
        code, out, err = run(capsys, "check", str(f), "--engine", engine)
        assert code == 0 and "is VALID" in out, (engine, err)


def test_maxsat_plan_names_a_task_fault_as_the_other_engines(capsys, tmp_path):
    # R4: `plan tick.json --engine maxsat` was "task tick: n = 3 is outside its range {0..2}" and a trace of four
    # ticks (one past the faulting execution)
    f = tmp_path / "tick.json"
    f.write_text(json.dumps({"format": "gravitas-gtn/1", "variables": [{"name": "n", "init": 0, "lo": 0, "hi": 2}],
                             "root": "main", "tasks": [{"name": "tick", "guard": "n < 5", "effect": "n = n + 1;",
                                                        "reward": 1},
                                                       {"name": "main", "subtasks": ["tick"], "ordered": False}]}))
    errs = [run(capsys, "plan", str(f), "--engine", e) for e in ("explicit", "maxsat")]
    assert errs[0][0] == errs[1][0] == 2
    assert "tick.json: tasks[0].effect: 1:1: n = 3 is outside its range {0..2}" in errs[0][2]
    assert "<init -> tick -> tick -> tick>" in errs[0][2] and errs[1][2] == errs[0][2]


def test_a_fault_one_tau_step_from_the_start_has_its_trace(capsys, tmp_path):
    # R11: explicit named the write with no trace line where smt gives `<init -> tau>` (dominance's flattened
    # chain of a leaf, the tau before the faulting event, was left out of the fault's trace)
    f = tmp_path / "obj2.csp"
    f.write_text("var n:{0..5} = 0;\nvar score:{0..10} = 0;\nvar Lambda = 0;\n"
                 "A() = [n < 3] a{Lambda += 1; n += 1; score = score - 3;} -> Skip;\n"
                 "S() = A(); (S() <> Skip);\nP() = (S() <> Skip); main -> Skip;\n"
                 "#assert P() reaches true with max(Lambda);\n")
    errs = [run(capsys, "check", str(f), "--engine", e)[2] for e in ("explicit", "smt")]
    assert "score = -3 is outside its range {0..10}" in errs[0] and "trace: <init -> tau>" in errs[0]
    assert errs[1] == errs[0]


def test_the_api_names_a_task_fault_of_maxsat_as_of_explicit():
    # R4 in the Python API: plan_gtn(engine="maxsat") raised "task tick: ..." naming no part of the task
    import pytest

    from gravitas_smt.errors import ModelError
    from gravitas_smt.gtn import make_gtn, make_task
    from gravitas_smt.gtn_plan import plan_gtn
    from gravitas_smt.lang.decl import VarDecl

    gtn = make_gtn([make_task("tick", "n < 5", "n = n + 1; Lambda += 1;"), make_task("main", subtasks=["tick"])],
                   "main", [VarDecl("n", (0,), lo=0, hi=2), VarDecl("Lambda", (0,))])
    said = []
    for engine in ("explicit", "maxsat"):
        with pytest.raises(ModelError) as err:
            plan_gtn(gtn, engine=engine)
        said.append((str(err.value), err.value.part_of, tuple(err.value.trace)))
    assert said[1] == said[0] and said[0][1] is not None, said
