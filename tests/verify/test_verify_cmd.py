"""``gravitas verify``: verdicts, counterexamples, exit codes."""

from __future__ import annotations

import contextlib
import io
import json

from conftest import EXAMPLES

from gravitas_smt.cli import main

TINY = str(EXAMPLES / "missions" / "tiny.json")
TIGHT = str(EXAMPLES / "missions" / "two-areas-tight.json")


def _run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    return rc, out.getvalue(), err.getvalue()


def test_all_lemmas_proven_exit_0():
    rc, out, _ = _run("verify", TINY, "--level", "1")
    assert rc == 0
    for name in ("dontRunIntoObstacle", "energyNonNegative", "noSurfaceNearHostile"):
        assert f"[] {name}: VALID" in out
    assert out.count("explicit: VALID") == 3 and out.count("induction: VALID") == 3


def test_mutation_prints_counterexample_exit_1():
    rc, out, _ = _run(
        "verify", TIGHT, "--level", "1", "--lemma", "energy", "--drop-guard", "energy"
    )
    assert rc == 1 and "NOT VALID" in out and "counterexample" in out and "go_final" in out


def test_json_format_and_single_method():
    rc, out, _ = _run(
        "verify",
        TIGHT,
        "--level",
        "1",
        "--lemma",
        "obstacle",
        "--method",
        "induction",
        "--format",
        "json",
    )
    data = json.loads(out)
    (r,) = data["results"]
    assert rc == 0 and r["lemma"] == "dontRunIntoObstacle" and r["method"] == "induction"
    assert r["verdict"] == "VALID" and "explicit" not in r


def test_bad_input_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "gravitas-survey/1", "start": [0, 0]}')
    rc, _, err = _run("verify", str(bad), "--level", "1")
    assert rc == 2 and "error" in err
    assert _run("verify", TINY, "--level", "3")[0] == 2
    assert _run("verify", TINY, "--level", "1", "--lemma", "nonsense")[0] == 2
    rc, _, err = _run("verify", TINY, "--level", "1", "--drop-guard", "nonsense")
    assert rc == 2 and "unknown guard" in err
