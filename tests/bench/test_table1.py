"""The Table 1 harness: real fresh-process cells, resume, loud disagreement, outputs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import EXAMPLES

from gravitas_smt.bench import table1
from gravitas_smt.bench.measure import Measurement, measure_plan
from gravitas_smt.bench.table1 import (
    Table1Config,
    check_agreement,
    markdown,
    run_table1,
    write_outputs,
)
from gravitas_smt.cli import main
from gravitas_smt.errors import InternalError


def test_a_fresh_process_cell_measures_a_validated_plan():
    m = measure_plan(str(EXAMPLES / "missions" / "tiny.json"), 1, "smt", timeout=30)
    assert m.status == "optimal" and m.value == 273 and m.plan[-1] == {"area": "rendezvous"}
    assert 0 < m.cpu_seconds <= m.process_cpu_seconds and m.peak_rss_mb > 10


@pytest.mark.slow  # a few seconds: the fast tier keeps its cheaper twins
def test_small_table_runs_agrees_and_resumes(tmp_path, monkeypatch):
    cfg = Table1Config(out_dir=tmp_path, levels=(1,), areas=(2,), engines=("smt", "maxsat", "oracle"), runs=1)
    data = run_table1(cfg)
    values = {e: data["cells"][f"L1/n2/{e}"][0]["lambda"] for e in cfg.engines}
    assert len(set(values.values())) == 1, values
    assert (tmp_path / "missions" / "areas-2-seed-1.json").exists()

    calls = []
    monkeypatch.setattr(table1, "measure_plan", lambda *a: calls.append(a))
    again = run_table1(cfg)  # everything is on disk: nothing is measured again
    assert calls == [] and again["cells"] == data["cells"]

    paths = write_outputs(again, tmp_path)
    text = paths["markdown"].read_text()
    assert "| 1 | 2 |" in text and "PAT, Jetson TX2 (paper)" in text
    assert paths["png"].read_bytes()[:4] == b"\x89PNG"
    assert "lambda" in paths["csv"].read_text().splitlines()[0]


def _run(status, value):
    return Measurement(status, value, [], 0.1, 0.5, 50.0).as_dict()


def test_disagreeing_engines_fail_loudly():
    cells = {"L2/n3/smt": [_run("optimal", 10)], "L2/n3/maxsat": [_run("optimal", 11)]}
    with pytest.raises(InternalError, match="disagree"):
        check_agreement(cells, 2, 3, ("smt", "maxsat"))


def test_a_heuristic_beating_the_optimum_fails_loudly():
    cells = {"L1/n2/smt": [_run("optimal", 10)], "L1/n2/heuristic": [_run("feasible", 12)]}
    with pytest.raises(InternalError, match="beats"):
        check_agreement(cells, 1, 2, ("smt", "heuristic"))


def test_markdown_shows_the_paper_next_to_ours():
    data = {"config": {"levels": [2], "areas": [5], "engines": ["smt"], "cell_limit": 60, "explicit_limit": 20},
            "cells": {"L2/n5/smt": [_run("optimal", 3) | {"timed_out": False}]}}
    row = markdown(data).splitlines()[-1]
    assert row.startswith("| 2 | 5 | 0.10 s / 50 MB") and "290.70 s / 796.3 MB" in row


def test_the_cpsat_peer_is_a_column_with_its_solver_time(monkeypatch):
    cpsat = Measurement("optimal", 3, [], 0.6, 1.0, 130.0, solver_seconds=0.02).as_dict() | {"timed_out": False}
    data = {"config": {"levels": [1], "areas": [4], "engines": ["smt", "cpsat"], "cell_limit": 60,
                       "explicit_limit": 20},
            "cells": {"L1/n4/smt": [_run("optimal", 3) | {"timed_out": False}], "L1/n4/cpsat": [cpsat]}}
    assert "| 0.60 s / 130 MB (solver 0.02 s) |" in markdown(data).splitlines()[-1]
    assert "cpsat" in table1.default_engines()  # ortools comes with the test extra
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)
    assert "cpsat" not in table1.default_engines() and "explicit" in table1.default_engines()


def test_cli_rejects_impossible_options(capsys):
    assert main(["bench", "table1", "--levels", "3"]) == 2
    assert main(["bench", "table1", "--engines", "pat"]) == 2
    assert main(["bench", "table1", "--min-areas", "6", "--max-areas", "5"]) == 2
    err = capsys.readouterr().err
    assert "--levels" in err and "pat" in err and "--min-areas" in err


def test_quick_runs_write_their_own_folder(monkeypatch, capsys):
    """--quick never resumes from or overwrites the committed full results."""
    seen = []
    monkeypatch.setattr(table1, "run_table1", lambda cfg, progress=None: seen.append(cfg.out_dir) or {})
    monkeypatch.setattr(table1, "write_outputs", lambda data, out: {})
    monkeypatch.setattr(table1, "markdown", lambda data: "")
    for argv in (["--quick"], [], ["--quick", "--out", "elsewhere"]):
        assert main(["bench", "table1", "--quiet", *argv]) == 0
    assert seen == [Path("experiments/results/quick"), Path("experiments/results"), Path("elsewhere")]
    assert "experiments/results/quick/table1.json" in capsys.readouterr().out


def test_results_file_is_json_with_machine_and_seeds(tmp_path):
    cfg = Table1Config(out_dir=tmp_path, levels=(1,), areas=(1,), engines=("oracle",), runs=1, seed=4)
    run_table1(cfg)
    saved = json.loads((tmp_path / "table1.json").read_text())
    assert saved["machine"]["versions"]["z3-solver"] and saved["config"]["instance_seeds"] == {"1": 5}
