"""The declarative GTN reader keeps the JSON inputs' limits and names the file (the third audit's R2-R4)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from gravitas_smt.gtn.load import GtnFileError, is_gtn_target, load_gtn
from tests.gtn.test_load import DOC

HEAD = json.dumps(DOC)[:-1]


@pytest.mark.parametrize(
    ("name", "text", "problem"),
    [
        ("big.json", HEAD + ', "consts": {"K": ' + "9" * 5000 + "}}", "not usable JSON"),
        ("deep.json", '{"format": "gravitas-gtn/1", "x": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested deeper"),
        ("deep.toml", 'format = "gravitas-gtn/1"\nx = ' + "[" * 100_000 + "]" * 100_000 + "\n", "nested deeper"),
        ("big.toml", 'format = "gravitas-gtn/1"\nK = ' + "9" * 5000 + "\n", "not usable TOML"),
        ("bad.json", "\xff", "not UTF-8"),
    ],
)
def test_broken_inputs_are_errors_naming_the_file(tmp_path, name, text, problem):
    p = tmp_path / name
    p.write_bytes(text.encode("latin-1"))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert str(exc.value).startswith(f"{p}: <file>: {problem}")


def test_the_command_line_exits_2_naming_the_file(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text('{"format": "gravitas-gtn/1", "x": ' + "[" * 100_000 + "]" * 100_000 + "}")
    assert is_gtn_target(str(p))
    r = subprocess.run([sys.executable, "-m", "gravitas_smt", "plan", str(p)], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    assert str(p) in r.stderr and "Traceback" not in r.stderr


def test_the_size_limit_holds(tmp_path, monkeypatch):
    from gravitas_smt import io as gio

    monkeypatch.setattr(gio, "MAX_JSON_BYTES", 10)
    for name in ("g.json", "g.toml"):
        p = tmp_path / name
        p.write_text('format = "gravitas-gtn/1"\n' if name.endswith("toml") else json.dumps(DOC))
        with pytest.raises(GtnFileError, match="over the limit"):
            load_gtn(str(p))


@pytest.mark.parametrize(
    ("change", "field", "problem"),
    [
        ({"variables": [{**DOC["variables"][0], "name": "größe"}]}, "variables[0].name", "not a CSP# identifier"),
        ({"variables": [{**DOC["variables"][0], "name": "a b"}]}, "variables[0].name", "not a CSP# identifier"),
        ({"variables": [{**DOC["variables"][0], "name": "if"}]}, "variables[0].name", "is a CSP# keyword"),
        ({"consts": {"else": 3}}, "consts.else", "is a CSP# keyword"),
        ({"goals": {"x y": "true"}, "critical": []}, "goals.x y", "not a CSP# identifier"),
        ({"tasks": [{**DOC["tasks"][0], "consumes": {"energy": -4}}, *DOC["tasks"][1:]]},
         "tasks[0].consumes.energy", "-4 is negative"),
    ],
)
def test_bad_names_and_negative_amounts_name_the_file_and_field(tmp_path, change, field, problem):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({**DOC, **change}))
    with pytest.raises(GtnFileError) as exc:
        load_gtn(str(p))
    assert exc.value.field == field
    assert str(exc.value).startswith(f"{p}: {field}: ") and problem in str(exc.value)


@pytest.mark.parametrize("name", ["größe", "a b", "if"])
def test_a_python_gtn_with_a_bad_variable_name_is_refused_by_name(name):
    from gravitas_smt.errors import SemanticError
    from gravitas_smt.gtn.build import make_gtn, make_task
    from gravitas_smt.lang.decl import VarDecl

    with pytest.raises(SemanticError, match=f"variable {name!r}: "):
        make_gtn([make_task("a", reward=1), make_task("main", subtasks=["a"])], "main", [VarDecl(name, (0,))])
