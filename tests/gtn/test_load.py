"""GTN files: gravitas-gtn/1 JSON and TOML, Python files and modules; bad input names the field."""

from __future__ import annotations

import json

import pytest

from gravitas_smt.gtn.load import GtnFileError, is_gtn_target, load_gtn
from gravitas_smt.gtn_plan import plan_gtn
from tests.conftest import EXAMPLES

DOC = {
    "format": "gravitas-gtn/1",
    "name": "two",
    "root": "main",
    "variables": [{"name": "done", "init": [0, 0], "lo": 0, "hi": 1}],
    "resources": [{"name": "energy", "initial": 10, "conversion": {"kind": "linear", "params": [1]}}],
    "tasks": [
        {"name": "a(0)", "guard": "done[0] == 0", "effect": "done[0] = 1;", "consumes": {"energy": 4}, "reward": 9},
        {"name": "a(1)", "guard": "done[1] == 0", "effect": "done[1] = 1;", "consumes": {"energy": 7}, "reward": 12},
        {"name": "main", "subtasks": ["a(0)", "a(1)"]},
    ],
    "goals": {"some": "done[0] + done[1] >= 1"},
    "critical": ["some"],
}


def test_json_and_toml_give_the_same_plan(tmp_path):
    j = tmp_path / "g.json"
    j.write_text(json.dumps(DOC))
    t = tmp_path / "g.toml"
    t.write_text((EXAMPLES / "gtn" / "two_tasks.toml").read_text())
    assert is_gtn_target(str(j)) and is_gtn_target(str(t))
    a, b = plan_gtn(load_gtn(str(j)), "smt"), plan_gtn(load_gtn(str(t)), "smt")
    assert a.lambda_ == b.lambda_ == 5 and a.plan == b.plan == ("a(0)",)


def test_python_file_target():
    g = load_gtn(str(EXAMPLES / "gtn" / "pipeline.py") + ":mission")
    assert g.name == "pipeline_4_s0"
    assert load_gtn(str(EXAMPLES / "gtn" / "auv_survey.py") + ":auv_gtn").name == "auv_survey"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"format": "x"}, "format"),
        ({"root": 3}, "root"),
        ({"tasks": []}, "tasks"),
        ({"colour": 1}, "colour"),
        ({"variables": [{"name": "v", "init": "zero"}]}, "variables[0].init"),
        ({"resources": [{"name": "energy"}]}, "resources[0].initial"),
        ({"variables": [{"name": "done", "init": [0, 0], "lo": 0, "hi": -1}]}, "variables[0].hi"),
        ({"variables": [{"name": "done", "init": [0, 3], "lo": 0, "hi": 1}]}, "variables[0].init"),
        ({"tasks": [{**DOC["tasks"][0], "guard": "done[0] =="}, *DOC["tasks"][1:]]}, "tasks[0].guard"),
        ({"tasks": [DOC["tasks"][0], {**DOC["tasks"][1], "effect": "done[1] = ;"}, DOC["tasks"][2]]},
         "tasks[1].effect"),
        ({"tasks": [{**DOC["tasks"][0], "consumes": {"energy": "4 +"}}, *DOC["tasks"][1:]]},
         "tasks[0].consumes.energy"),
        ({"tasks": [{**DOC["tasks"][0], "reward": "9 *"}, *DOC["tasks"][1:]]}, "tasks[0].reward"),
        ({"goals": {"some": "done[0] >"}}, "goals.some"),
        ({"goal": "&& some"}, "goal"),
        ({"name": 3}, "name"),
        ({"objective": ["Lambda"]}, "objective"),
        ({"consts": {"T": [[1, 2], [3]]}}, "consts.T"),
        ({"resources": [{"name": "energy", "initial": 10, "conversion": {"kind": "linear", "params": [1, 2, 3]}}]},
         "resources[0].conversion.params"),
        ({"resources": [{"name": "energy", "initial": 10, "conversion": {"kind": "linear", "params": [1], "x": 0}}]},
         "resources[0].conversion.x"),
        ({"resources": [{"name": "energy", "initial": 10, "unit": "J"}]}, "resources[0].unit"),
        ({"tasks": [{**DOC["tasks"][0], "event": "has space"}, *DOC["tasks"][1:]]}, "tasks[0].event"),
        ({"tasks": [{**DOC["tasks"][0], "event": 7}, *DOC["tasks"][1:]]}, "tasks[0].event"),
    ],
)
def test_bad_fields_are_named(tmp_path, change, field):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({**DOC, **change}))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert exc.value.field == field
    assert str(exc.value).startswith(f"{p}: {field}: ")


@pytest.mark.parametrize(
    ("change", "problem"),
    [
        ({"root": "nope"}, "the root task 'nope' is not a task of the GTN"),
        ({"critical": ["other"]}, "critical goal 'other' is not a named goal"),
        ({"tasks": [*DOC["tasks"][:2], {"name": "main", "subtasks": ["a(0)", "a(2)"]}]},
         "task main: unknown sub-task 'a(2)'"),
    ],
)
def test_the_gtns_own_checks_name_the_file(tmp_path, change, problem):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({**DOC, **change}))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert str(exc.value) == f"{p}: {problem}"


def test_a_syntax_error_keeps_its_column_and_caret(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({**DOC, "tasks": [{**DOC["tasks"][0], "guard": "done[0] =="}, *DOC["tasks"][1:]]}))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert exc.value.problem.startswith("1:11: syntax error")
    assert exc.value.context.splitlines() == ["    done[0] ==", "              ^"]


def test_bad_python_targets(tmp_path):
    with pytest.raises(GtnFileError, match="no such attribute"):
        load_gtn(str(EXAMPLES / "gtn" / "pipeline.py") + ":nothing")
    with pytest.raises(GtnFileError, match="not a GTN"):
        load_gtn(str(EXAMPLES / "gtn" / "pipeline.py") + ":MAX_DIVES")
    boom = tmp_path / "boom.py"
    boom.write_text("raise RuntimeError('no')\n")
    with pytest.raises(GtnFileError, match="running it failed"):
        load_gtn(str(boom))
    with pytest.raises(GtnFileError, match="no such Python file"):
        load_gtn(str(tmp_path / "absent.py"))


@pytest.mark.parametrize("text", [
    '{"format": "gravitas-gtn/2", "root": "main", "tasks": [{"name": "main"}]}',
    '{"format": "gravitas-gtn/1", "root": ',
])
def test_a_broken_gtn_json_is_a_gtn_target(tmp_path, text):
    """A JSON file that says it is a GTN (another version, or text that does not parse) goes to the GTN loader,
    whose error names the file, not to the survey path (which asks for --level)."""
    p = tmp_path / "g.json"
    p.write_text(text)
    assert is_gtn_target(str(p))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert str(exc.value).startswith(f"{p}: ")


def test_a_survey_json_is_not_a_gtn_target():
    assert not is_gtn_target(str(EXAMPLES / "missions" / "tiny.json"))


def test_a_python_target_may_call_a_generator_with_literal_arguments():
    """``FILE.py:NAME(ARGS)``: the family at any size from the command line, its arguments Python literals only."""
    pipe = str(EXAMPLES / "gtn" / "pipeline.py")
    assert load_gtn(pipe + ":pipeline(6, 2)").name == "pipeline_6_s2"
    assert load_gtn(pipe + ":pipeline(5)").name == "pipeline_5_s0"
    assert is_gtn_target(pipe + ":pipeline(8, 0)")
    with pytest.raises(GtnFileError, match="arguments must be Python literals"):
        load_gtn(pipe + ":pipeline(__import__('os').getpid())")
    with pytest.raises(GtnFileError, match="calling it failed: TypeError"):
        load_gtn(pipe + ":pipeline(1, 2, 3)")
    with pytest.raises(GtnFileError, match="is a GTN, not a function"):
        load_gtn(pipe + ":mission(4)")


def test_the_bundled_harbour_gtn_plans_alike_on_every_exact_engine():
    """examples/gtn/harbour.toml, worked by hand: rewards 50 + 70 + 15, battery 5 + 30 + 45 + 10 + 5 of 100 at
    0.5 per unit floored per execution (2 + 15 + 22 + 5 + 2); the second sample does not fit."""
    g = load_gtn(str(EXAMPLES / "gtn" / "harbour.toml"))
    for engine in ("explicit", "smt", "maxsat"):
        r = plan_gtn(g, engine)
        assert r.status.value == "optimal" and r.lambda_ == 135 - 46 and r.resources == {"battery": 5}, engine
        assert r.plan[0] == "dive" and r.plan[-1] == "surface" and sorted(r.plan[1:-1]) == [
            "inspect_hull", "inspect_pier", "sample_water"], engine
