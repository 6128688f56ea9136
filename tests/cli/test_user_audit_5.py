"""Regressions of the fifth user audit (docs/decisions/2026-12-18-user-audit-5.md), one test per defect."""

from __future__ import annotations

import json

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
