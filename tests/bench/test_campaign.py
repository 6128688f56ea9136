"""Campaigns: the same seeds give the same summaries on every executor, a real Dask cluster included."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES

from gravitas_smt.bench.campaign import run_campaign, statistics_of, write_campaign
from gravitas_smt.bench.executors import run_all
from gravitas_smt.cli import main
from gravitas_smt.errors import OptionError
from gravitas_smt.sim.run import without_wall_clock

TINY = str(EXAMPLES / "worlds" / "tiny.json")


def test_serial_executor_keeps_submission_order():
    assert run_all(divmod, [(7, 2), (9, 4), (1, 1)], scheduler="serial") == [(3, 1), (2, 1), (1, 0)]


@pytest.mark.slow
def test_local_dask_cluster_on_loopback_equals_serial():
    serial = run_campaign(TINY, 3, seed=11, scheduler="serial", engine="smt")
    dask = run_campaign(TINY, 3, seed=11, scheduler="local", workers=2, engine="smt")
    assert [r["seed"] for r in serial["runs"]] == [11, 12, 13]
    # every outcome field, the digest of the whole published-variable log included;
    # only the planner's wall-clock seconds are measurements that may differ
    assert [without_wall_clock(r) for r in dask["runs"]] == [without_wall_clock(r) for r in serial["runs"]]
    assert all(len(a["planner_seconds"]) == len(b["planner_seconds"])
               for a, b in zip(dask["runs"], serial["runs"], strict=True))


def test_unreachable_scheduler_is_an_option_error(monkeypatch):
    import dask.distributed

    real = dask.distributed.Client
    # the real client and its real failure, after 1 s of retries instead of the command's 10 s
    monkeypatch.setattr(dask.distributed, "Client", lambda address, timeout: real(address, timeout="1s"))
    with pytest.raises(OptionError, match="cannot reach the Dask scheduler"):
        run_all(abs, [(1,)], scheduler="tcp://127.0.0.1:9")


def test_statistics_count_what_happened():
    runs = [
        {"rendezvous": True, "lambda_achieved": 100, "areas_surveyed": ["A", "B"], "energy_left": 30,
         "replans": [{}, {}], "planner_seconds": [0.5, 0.1, 0.2]},
        {"rendezvous": True, "lambda_achieved": 50, "areas_surveyed": ["A"], "energy_left": 10,
         "replans": [{}], "planner_seconds": [0.4, 0.3]},
        {"rendezvous": False, "lambda_achieved": -20, "areas_surveyed": [], "energy_left": 0,
         "replans": [], "planner_seconds": [0.9]},
    ]
    st = statistics_of(runs)
    assert st["rendezvous_rate"] == pytest.approx(2 / 3)
    assert st["lambda"] == {"mean": pytest.approx(130 / 3), "median": 50, "min": -20, "max": 100}
    assert st["areas_surveyed"] == {"0": 1, "1": 1, "2": 1}
    assert st["energy_margin"] == {"mean": pytest.approx(40 / 3), "min": 0}
    assert st["replans"] == {"mean": 1, "max": 2, "total": 3}
    assert st["planner_seconds"]["p50"] == 0.3 and st["planner_seconds"]["max"] == 0.9


def test_campaign_writes_statistics_and_histogram(tmp_path):
    report = run_campaign(TINY, 2, seed=3, scheduler="serial", engine="smt")
    paths = write_campaign(report, tmp_path)
    saved = json.loads(paths["json"].read_text())
    assert saved["statistics"]["runs"] == 2 and len(saved["runs"]) == 2
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_campaign_rejects_bad_options(capsys, tmp_path):
    out = str(tmp_path / "c")
    assert main(["campaign", TINY, "--runs", "0", "--out", out]) == 2
    assert "--runs" in capsys.readouterr().err
    assert main(["campaign", "/nonexistent/world.json", "--runs", "1", "--scheduler", "serial", "--out", out]) == 2
    assert not (tmp_path / "c").exists()


def test_cli_campaign_requires_its_output_folder(capsys, tmp_path, monkeypatch):
    """Without --out nothing runs and nothing is written where the user happens to be."""
    monkeypatch.chdir(tmp_path)
    assert main(["campaign", TINY, "--runs", "1", "--scheduler", "serial", "--quiet"]) == 2
    assert "--out" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_text_report_rounds_each_line_alike():
    # the second user audit: "energy margin mean 1391, min 1391.005"
    from gravitas_smt.bench.campaign import text_report

    runs = [{"rendezvous": True, "lambda_achieved": 7, "areas_surveyed": ["A"], "energy_left": 1391.005,
             "replans": [], "planner_seconds": [0.1]},
            {"rendezvous": True, "lambda_achieved": 8, "areas_surveyed": ["A"], "energy_left": 1391.25,
             "replans": [{}], "planner_seconds": [0.2]}]
    text = text_report({"world": "w.json", "seed": 1, "engine": "smt", "statistics": statistics_of(runs)})
    assert "energy margin     mean 1391.1, min 1391.0" in text
    assert "Λ achieved        mean 7.5, median 7.5, min 7, max 8" in text
    empty = text_report({"world": "w.json", "seed": 1, "engine": "smt", "statistics": statistics_of([])})
    assert "energy margin     mean –, min –" in empty and "min –, max –" in empty
