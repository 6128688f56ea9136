"""Regressions of the third user audit (docs/decisions/2026-12-18-user-audit-3.md), one test per defect."""

from __future__ import annotations

import pytest

import gravitas_smt.cli.view_cmd as view_cmd
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call


def test_a_bug_is_exit_3_naming_it_an_internal_error(capsys, monkeypatch, tmp_path):
    # before: an exception no handler expected escaped main() as a bare traceback, exit 1 ("violated /
    # infeasible" to a script), where the README promises 3 for an internal error
    def boom(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(view_cmd, "cmd_view", boom)
    code, out, err = run(capsys, "view", str(tmp_path))
    assert code == 3 and out == ""
    assert "internal error (a bug in gravitas_smt" in err and "RuntimeError: a bug" in err


def test_out_onto_a_fifo_or_device_writes_into_it_and_keeps_it(tmp_path, capsys):
    # before: `plan M --out /dev/full` (or /dev/null, a FIFO) renamed the report over the device node: run as
    # root it replaced /dev/full by a regular file (exit 0), and a reader of a FIFO never saw the report
    import os
    import stat
    import threading

    from gravitas_smt.io import atomic_write
    from tests.conftest import EXAMPLES

    fifo = tmp_path / "report.fifo"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    code, _, err = run(capsys, "plan", str(EXAMPLES / "missions" / "tiny.json"), "--level", "1", "--quiet",
                       "--out", str(fifo))
    reader.join(10)
    assert code == 0, err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and b'"lambda": 273' in got[0]
    assert [p.name for p in tmp_path.iterdir()] == ["report.fifo"]  # no temporary file left beside it
    if os.path.exists("/dev/full") and stat.S_ISCHR(os.stat("/dev/full").st_mode):
        import pytest

        with pytest.raises(OSError, match="No space left"):  # the device's own answer, not a replaced node
            atomic_write("/dev/full", "x")
        assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def _tampered_report(tmp_path, capsys, **claims):
    import json

    from tests.conftest import EXAMPLES

    mission = str(EXAMPLES / "missions" / "tiny.json")
    code, out, _ = run(capsys, "plan", mission, "--level", "1", "--format", "json", "--quiet")
    assert code == 0
    report = json.loads(out)
    assert report["lambda"] == 273 and report["energy_used"] == 727
    report.update(claims)
    path = tmp_path / "claimed.json"
    path.write_text(json.dumps(report))
    return mission, str(path)


def test_validate_refuses_a_report_whose_claimed_value_the_replay_does_not_give(tmp_path, capsys):
    # before: a report claiming Λ 99999 for a plan worth 273 "validates: valid: lambda 273", exit 0
    import json

    mission, plan = _tampered_report(tmp_path, capsys, **{"lambda": 99999})
    code, out, _ = run(capsys, "validate", mission, plan, "--level", "1")
    assert code == 1 and out.startswith("plan does not validate")
    assert "the report claims lambda 99999, the replay gives 273" in out
    code, out, _ = run(capsys, "validate", mission, plan, "--level", "1", "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["ok"] is False and d["lambda"] == 273 and "claims lambda 99999" in d["reason"]
    mission, plan = _tampered_report(tmp_path, capsys, energy_used=5)
    code, out, _ = run(capsys, "validate", mission, plan, "--level", "1")
    assert code == 1 and "the report claims energy_used 5, the replay gives 727" in out
    mission, plan = _tampered_report(tmp_path, capsys)  # the true claims validate as before
    code, out, _ = run(capsys, "validate", mission, plan, "--level", "1")
    assert code == 0 and out.startswith("plan validates: valid: lambda 273")


def test_view_of_a_report_whose_claimed_value_is_wrong_says_not_valid(tmp_path, capsys):
    mission, plan = _tampered_report(tmp_path, capsys, **{"lambda": 99999})
    page = tmp_path / "p.html"
    code, _, err = run(capsys, "view", mission, "--plan", plan, "--out", str(page))
    assert code == 0, err
    text = page.read_text()
    assert "NOT VALID, the report claims lambda 99999, the replay gives 273" in text


def test_pddl_unsolvable_says_what_proved_it(capsys):
    # before: both engines' "unsolvable" read "no plan: the search is exhaustive" with "proof": null, which for
    # the smt engine named the wrong argument (it is a complete bound of the unrolling, not a search)
    import json
    from pathlib import Path

    import pytest

    pytest.importorskip("unified_planning")
    data = Path(__file__).parent / "data"
    domain, problem = str(data / "boxes-domain.pddl"), str(data / "boxes-blocked.pddl")
    code, out, _ = run(capsys, "plan", domain, problem, "--engine", "smt", "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["status"] == "infeasible"  # "unsolvable" before the eighth audit's R6
    assert d["proof"].startswith("complete bound 0: ") and d["reason"] == f"no plan: {d['proof']}"
    code, out, _ = run(capsys, "plan", domain, problem, "--engine", "explicit")
    assert code == 1 and "(no plan: exhaustive explicit-state search (1 states))" in out
    assert "proof: exhaustive explicit-state search (1 states)" in out


def test_gtn_unknown_within_a_horizon_says_so_in_text(tmp_path, capsys):
    # before: the text of `plan G --engine smt --horizon 4` on a GTN without a complete bound was "unknown" and a
    # horizon line, never "no plan within 4 task executions" (the reason was dropped because it holds the bound's)
    import json

    g = {"format": "gravitas-gtn/1", "root": "main",
         "variables": [{"name": "d", "init": 0, "lo": 0, "hi": 1}, {"name": "n", "init": 0}],
         "goals": {"g": "n == 7 && d == 1"}, "critical": ["g"],
         "tasks": [{"name": "a", "guard": "d == 0", "effect": "d = 1;", "reward": 5},
                   {"name": "tick", "effect": "n = n + 1;", "reward": -1},
                   {"name": "main", "subtasks": ["a", "tick"]}]}
    path = tmp_path / "unbounded.json"
    path.write_text(json.dumps(g))
    code, out, _ = run(capsys, "plan", str(path), "--engine", "smt", "--horizon", "4", "--quiet")
    assert code == 1 and out.startswith("GTN unbounded, engine smt: unknown\n  (no plan within 4 task executions)\n")
    assert "horizon: 4 task executions (not a complete bound: given horizon 4 (no complete bound:" in out


def test_gtn_negative_horizon_names_the_flag(capsys):
    # before: "error: horizon must be a non-negative integer, got -1", naming no flag
    from tests.conftest import EXAMPLES

    code, out, err = run(capsys, "plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--engine", "smt",
                         "--horizon", "-1")
    assert code == 2 and out == "" and "--horizon must be an integer of at least 0, got -1" in err





@pytest.mark.parametrize("engine", ["explicit", "smt", "maxsat"])
def test_engines_agree_on_two_tasks_that_share_two_resources(capsys, engine):
    # A wrong answer found by this audit, in a file it does not own (reported): with energy 8 and time 5, tasks
    # a (energy 5, time 5, reward 14) and b (energy 5, time 1, reward 10) give Λ 4 at best (either one); smt
    # and maxsat answered "optimal, Λ 0, horizon 0": after energy's joint bound cut the horizon 2 to 1, time's
    # subtracted both tasks' bounds again (1 - 2 + 1 = 0); each resource's bound starts from the plain sum now.
    import json
    from pathlib import Path

    path = Path(__file__).parent / "data" / "joint-bound.toml"
    code, out, _ = run(capsys, "plan", str(path), "--engine", engine, "--format", "json", "--quiet")
    d = json.loads(out)
    assert code == 0 and d["status"] == "optimal" and d["lambda"] == 4


def test_the_package_runs_as_a_module():
    # the third audit: ``python -m gravitas_smt`` failed ("is a package and cannot be directly executed")
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "gravitas_smt", "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("usage: gravitas")
