"""``gravitas simulate``: outputs, exit codes, errors naming the field."""

from __future__ import annotations

import json

from gravitas_smt.cli import main
from tests.conftest import EXAMPLES

from .worlds import small


def test_simulate_writes_log_summary_and_panels(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(
        [
            "simulate",
            str(EXAMPLES / "worlds" / "tiny.json"),
            "--seed",
            "2",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    assert rc == 0
    assert capsys.readouterr().out == ""
    summary = json.loads((out / "summary.json").read_text())
    assert summary["rendezvous"] and summary["areas_surveyed"] == ["A"]
    assert (out / "mission.png").read_bytes()[:4] == b"\x89PNG"
    lines = (out / "log.jsonl").read_text().splitlines()
    assert len(lines) == summary["log_lines"]
    assert not list(out.glob(".*tmp"))


def test_simulate_prints_a_summary_and_json(tmp_path, capsys):
    w = tmp_path / "w.json"
    w.write_text(json.dumps(small()))
    rc = main(
        ["simulate", str(w), "--out", str(tmp_path / "o"), "--format", "json", "--no-pictures"]
    )
    captured = capsys.readouterr()
    assert rc == 0
    assert json.loads(captured.out)["outcome"] == "rendezvous reached"
    assert not (tmp_path / "o" / "mission.png").exists()


def test_bad_world_is_exit_2_naming_the_field(tmp_path, capsys):
    w = tmp_path / "w.json"
    w.write_text(json.dumps(small(vessels=[{"name": "v", "side": "pirate", "position": [0, 0]}])))
    assert main(["simulate", str(w), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "vessels[0].side" in capsys.readouterr().err
    assert (
        main(["simulate", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o"), "--quiet"])
        == 2
    )
    assert (
        main(["simulate", str(w), "--out", str(tmp_path / "o"), "--engine", "nope", "--quiet"]) == 2
    )


def test_unreached_rendezvous_is_exit_1(tmp_path):
    w = tmp_path / "w.json"
    cur = {"strong": {"chance": 0.0, "factor": 2.5}, "scripted": [{"start": 60, "duration": 300}]}
    w.write_text(json.dumps(small(currents=cur, energy=1700)))
    assert main(["simulate", str(w), "--out", str(tmp_path / "o"), "--quiet", "--no-pictures"]) == 1
