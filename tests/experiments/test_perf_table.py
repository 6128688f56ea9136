"""experiments/perf_table.py: its verdicts, its give-up rules, a loud disagreement, a real cell, --readme."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[2] / "experiments" / "perf_table.py"
_spec = importlib.util.spec_from_file_location("perf_table", _PATH)
pt = sys.modules["perf_table"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(pt)
Run = pt.Run


def _runs(*cpus, status="optimal", lam=7, solver=None):
    return {s: Run(status, lam if status == "optimal" else None, c, 50.0, solver) for s, c in enumerate(cpus)}


def test_time_targets_use_the_worst_seed_and_need_every_seed_proven():
    assert pt.targets("pipeline", 6, "smt", {"smt": _runs(1, 2, 4.9)}) == "≤ 5 s: met; ≤ 500 MB: met"
    assert pt.targets("pipeline", 6, "smt", {"smt": _runs(1, 2, 9)}).startswith("≤ 5 s: median only")
    assert pt.targets("pipeline", 6, "smt", {"smt": _runs(6, 7, 8)}).startswith("≤ 5 s: NOT met")
    cells = {"smt": {**_runs(1, 1), 2: Run("unknown", None, 60.0, 80.0)}}
    assert pt.targets("pipeline", 6, "smt", cells).startswith("≤ 5 s: NOT met (2/3 proven)")
    assert pt.targets("pipeline", 4, "smt", {"smt": _runs(1)}) == "≤ 500 MB: met"  # no time target at 4


def test_survey_ratio_targets_are_against_cpsat_solver_time_and_the_oracle():
    cells = {"cpsat": _runs(0.6, 0.6, solver=0.1), "oracle": _runs(0.2, 0.2),
             "smt": _runs(0.25, 0.35), "explicit": _runs(1.1, 1.3), "maxsat": _runs(0.05, 0.13)}
    assert pt.targets("L2", 10, "smt", cells) == "≤ 3× cpsat: median only"  # 2.5× and 3.5×
    assert pt.targets("L2", 10, "explicit", cells) == "≤ 5 s: met; ≤ 5× oracle: NOT met"  # 5.5× and 6.5×
    # the best engine per instance is maxsat on both seeds: 0.5× and 1.3× CP-SAT's solver time
    assert pt.targets("L2", 10, "cpsat", cells) == "best engine ≤ 1× solver: median only (0.9× / 1.3×)"
    row = pt.row("L2", 10, "smt", cells, skipped=False)
    assert row[3] == "2/0/0" and row[6] == "3.0× / 3.5×" and row[7] == "1.5× / 1.7×"


def test_an_instance_cpsat_did_not_prove_counts_at_the_solver_time_it_spent():
    cells = {"cpsat": {0: Run("optimal", 7, 0.6, 50.0, 0.1), 1: Run("feasible", 7, 20.5, 50.0, 20.0)},
             "labels": _runs(0.05, 1.0)}
    # 0.5x on seed 0; seed 1 at most 1.0 / 20.0 = 0.05x, since CP-SAT had not proven it after 20 s
    assert pt.targets("L2", 14, "cpsat", cells) == (
        "best engine ≤ 1× solver: met (0.3× / 0.5×; 1 not proven by CP-SAT, there at the time it spent:"
        " an upper bound)")
    # the same for one engine's ratio target and its column: smt 0.25 / 0.1 = 2.5x, then at most 2.0 / 20.0
    cells["smt"] = _runs(0.25, 2.0)
    assert pt.targets("L2", 14, "smt", cells) == "≤ 3× cpsat: met (1 not proven by CP-SAT: an upper bound)"
    assert pt.row("L2", 14, "smt", cells, skipped=False)[6] == "1.3× / 2.5×"
    cells["smt"] = _runs(0.35, 2.0)
    assert pt.targets("L2", 14, "smt", cells).startswith("≤ 3× cpsat: median only")  # 3.5x on seed 0
    # no solver time for the unproven run (killed): no verdict but NOT met
    cells["cpsat"][1] = Run("killed", None, 30.0, None, None)
    assert pt.targets("L2", 14, "cpsat", cells) == "best engine ≤ 1× solver: NOT met"
    assert pt.targets("L2", 14, "smt", cells) == "≤ 3× cpsat: NOT met"


def _fake(results):
    """A pipeline_run that answers from ``results[(engine, n)]`` (one Run or a list per seed) and logs its calls."""
    calls = []

    def run(n, seed, engine, limit):
        calls.append((engine, n, seed))
        r = results[engine, n]
        return r[seed] if isinstance(r, list) else r

    return run, calls


def test_an_engine_out_of_time_is_given_up_and_a_disagreement_is_loud(monkeypatch, tmp_path):
    run, calls = _fake({("oracle", 4): Run("optimal", 10, 0.01, 40.0), ("oracle", 6): Run("optimal", 12, 0.01, 40.0),
                        ("smt", 4): [Run("optimal", 10, 1.0, 90.0), Run("unknown", None, 60.0, 90.0),
                                     Run("unknown", None, 60.0, 90.0), None],
                        ("maxsat", 4): Run("optimal", 11, 1.0, 90.0), ("maxsat", 6): Run("optimal", 12, 1.0, 90.0)})
    monkeypatch.setattr(pt, "pipeline_run", run)
    rows, bad = pt.measure_family("pipeline", (4, 6), ("oracle", "smt", "maxsat"), (0, 1, 2, 3), 60.0, 2,
                                  tmp_path, lambda msg: None)
    assert ("smt", 4, 3) not in calls and not any(e == "smt" and n == 6 for e, n, _ in calls)
    by = {(r[1], r[2]): r for r in rows}
    assert by["4", "smt"][3] == "1/0/2 (1 not run)"
    assert by["6", "smt"][3].startswith("not run")
    assert len(bad) == 4 and all("DISAGREEMENT" in b and "size 4" in b for b in bad)  # maxsat says 11


def test_a_real_cell_is_measured_and_the_readme_is_rewritten_between_its_markers(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\nbefore\n{pt.BEGIN}\nold table\n{pt.END}\nafter\n")
    out = tmp_path / "table.md"
    code = pt.main(["--families", "pipeline", "--sizes", "pipeline=4", "--engines", "oracle", "--seeds", "3",
                    "--quiet", "--out", str(out), "--readme", str(readme)])
    assert code == 0
    text = readme.read_text()
    assert "old table" not in text and text.startswith("# x\nbefore\n") and text.endswith(f"{pt.END}\nafter\n")
    assert "| pipeline | 4 | oracle | 1/0/0 |" in text and out.read_text() in text


def test_bad_options_and_a_readme_without_markers_are_refused_before_anything_runs(tmp_path, capsys):
    (tmp_path / "R.md").write_text("no markers here")
    for argv in (["--readme", str(tmp_path / "R.md")], ["--readme", str(tmp_path / "none.md")],
                 ["--sizes", "L3=4"], ["--sizes", "L1=x"], ["--families", "pdd"], ["--engines", "pat"],
                 ["--seeds", "a"]):
        with pytest.raises(SystemExit) as e:
            pt.main(argv)
        assert e.value.code == 2, argv
    err = capsys.readouterr().err
    assert "perf_table:begin" in err and "none.md" in err and "L3=4" in err and "pat" in err


@pytest.mark.slow  # about a minute of fresh processes: the smoke test of the whole script
def test_quick_run_of_both_families_agrees(tmp_path):
    out = tmp_path / "quick.md"
    code = pt.main(["--quick", "--seeds", "1", "--quiet", "--out", str(out)])
    text = out.read_text()
    assert "| survey L1 | 4 | cpsat | 1/0/0 |" in text and "| pipeline | 4 | oracle | 1/0/0 |" in text
    assert "DISAGREEMENT" not in text
    assert code == (1 if "failed" in text else 0)
