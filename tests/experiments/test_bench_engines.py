"""experiments/bench_engines.py: the source trees compiled before the runs, and the header saying so."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_PATH = Path(__file__).resolve().parents[2] / "experiments" / "bench_engines.py"
_spec = importlib.util.spec_from_file_location("bench_engines", _PATH)
be = sys.modules["bench_engines"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(be)


def test_compile_trees_writes_bytecode_for_the_folders_a_run_imports(tmp_path):
    (tmp_path / "gravitas_smt" / "sub").mkdir(parents=True)
    (tmp_path / "gravitas_smt" / "sub" / "m.py").write_text("X = 1\n")
    (tmp_path / "experiments").mkdir()
    (tmp_path / "experiments" / "e.py").write_text("Y = 2\n")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "o.py").write_text("Z = 3\n")
    done = be.compile_trees([tmp_path])
    assert done == [tmp_path / "gravitas_smt", tmp_path / "experiments"]  # no tests folder: skipped
    assert list((tmp_path / "gravitas_smt" / "sub" / "__pycache__").glob("m.*.pyc"))
    assert list((tmp_path / "experiments" / "__pycache__").glob("e.*.pyc"))
    assert not (tmp_path / "other" / "__pycache__").exists()


def test_the_header_says_which_bytecode_state_was_measured(capsys, monkeypatch):
    from gravitas_smt.bench.measure import Measurement

    compiled = []
    monkeypatch.setattr(be, "compile_trees", compiled.append)
    run = Measurement("optimal", 7, [], 0.1, 0.5, 50.0, engine_seconds=0.1)
    monkeypatch.setattr(be, "measure_plan", lambda *a: run)
    argv = ["--levels", "1", "--sizes", "2", "--seeds", "1", "--engines", "gtn-smt"]
    assert be.main(argv) == 0
    assert "bytecode: compiled first" in capsys.readouterr().out and len(compiled) == 1
    assert be.main([*argv, "--no-compile"]) == 0
    assert "bytecode: as found (--no-compile" in capsys.readouterr().out and len(compiled) == 1
