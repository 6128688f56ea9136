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


def test_simulate_draws_no_bar_on_a_redirected_stderr(tmp_path, capsys):
    """Audit 2: tqdm wrote 40 kB of carriage-return frames into a redirected stderr (a log file)."""
    rc = main(["simulate", str(EXAMPLES / "worlds" / "tiny.json"), "--out", str(tmp_path / "r"), "--no-pictures"])
    out, err = capsys.readouterr()
    assert rc == 0 and "rendezvous" in out and err == ""


def test_simulate_out_that_cannot_be_made_names_the_folder_asked_for(tmp_path, capsys):
    """Audit 2: the error named the staging folder (``/proc/.nope.new-2815kkfa``), not ``--out``."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    rc = main(["simulate", str(EXAMPLES / "worlds" / "tiny.json"), "--out", str(blocker / "sub" / "run"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and f"{blocker / 'sub' / 'run'}:" in err and ".new-" not in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [blocker]


def test_campaign_out_that_cannot_be_written_is_refused_before_the_runs(tmp_path, capsys, monkeypatch):
    """Audit 2: a campaign ran every simulation and only then failed to write its unwritable ``--out``."""
    import gravitas_smt.bench.campaign as campaign

    def never(*_a, **_k):
        raise AssertionError("the runs started")

    monkeypatch.setattr(campaign, "run_campaign", never)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for out in (blocker, blocker / "camp"):
        rc = main(["campaign", str(EXAMPLES / "worlds" / "tiny.json"), "--runs", "1", "--scheduler", "serial",
                   "--out", str(out), "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and f"--out {out}" in err
