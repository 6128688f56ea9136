"""``gravitas parse`` and ``gravitas check``: output formats and exit codes."""

from __future__ import annotations

import json

from conftest import EXAMPLES

from gravitas_smt.cli import main

CSP = EXAMPLES / "csp"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_parse_ok_and_bad(capsys, tmp_path):
    code, out, _ = run(capsys, "parse", str(CSP / "dining.csp"))
    assert code == 0 and "3 processes" in out
    bad = tmp_path / "bad.csp"
    bad.write_text("P() = a -> ;\n")
    code, _, err = run(capsys, "parse", str(bad))
    assert code == 2 and "bad.csp:1:" in err and "Traceback" not in err


def test_check_text_in_pats_layout(capsys):
    code, out, _ = run(capsys, "check", str(CSP / "dining.csp"), "--assert", "1")
    assert code == 1
    assert "The Assertion (College() deadlockfree) is NOT valid." in out
    assert "<init -> get.0.0 -> get.1.1 -> get.2.2 -> get.3.3>" in out
    for field in ("Visited States:", "Total Transitions:", "Time Used:", "Estimated Memory Used:"):
        assert field in out
    assert "Shortest Witness Trace using Breadth First Search" in out


def test_check_all_valid_is_exit_0(capsys):
    code, out, _ = run(capsys, "check", str(CSP / "dining_free.csp"), "--assert", "1")
    assert code == 0 and "is VALID." in out


def test_check_json(capsys):
    code, out, _ = run(capsys, "check", str(CSP / "coins.csp"), "--format", "json")
    data = json.loads(out)["assertions"]
    assert code == 0 and len(data) == 3
    first = data[0]
    assert first["verdict"] == "VALID" and first["value"] == 2 and first["witness"] == ["three", "four"]
    assert first["stats"]["states"] > 0 and "transitions" in first["stats"]
    code, out, _ = run(capsys, "check", str(CSP / "mutex.csp"), "--assert", "3", "--format", "json")
    one = json.loads(out)
    assert code == 1 and one["verdict"] == "NOT VALID" and one["loop"] == ["enter.1", "leave.1", "req.1"]


def test_dfs_option(capsys):
    code, out, _ = run(capsys, "check", str(CSP / "river.csp"), "--assert", "1", "--search", "dfs")
    assert code == 0 and "Depth First Search" in out


def test_limits_give_inconclusive(capsys):
    code, out, _ = run(capsys, "check", str(CSP / "dining_free.csp"), "--assert", "1", "--max-states", "10")
    assert code == 1 and "NEITHER PROVED NOR DISPROVED" in out and "state limit 10" in out
    code, out, _ = run(capsys, "check", str(CSP / "dining_free.csp"), "--assert", "1", "--timeout", "1e-9")
    assert code == 1 and "timeout" in out


def test_a_timeout_that_is_not_a_number_is_exit_2(capsys):
    """NaN compares false with everything: it used to run with no limit at all."""
    code, out, err = run(capsys, "check", str(CSP / "river.csp"), "--assert", "1", "--timeout", "nan")
    assert code == 2 and out == "" and "--timeout" in err


def test_an_option_the_engine_does_not_take_is_exit_2(capsys):
    # --max-states and --search are the explicit engine's; the smt engine used to drop them silently
    for extra in (("--max-states", "10"), ("--search", "dfs")):
        code, out, err = run(capsys, "check", str(CSP / "dining.csp"), "--engine", "smt", *extra)
        assert code == 2 and out == "" and "Traceback" not in err
        assert f"{extra[0]}: not an option of --engine smt" in err and "max_horizon" in err


def test_no_certificate_checks_by_the_loop_and_is_the_smt_engines_flag(capsys):
    # coins' min(coins): the certificate proves it, the loop answers it too, in a fraction of a GTN's time
    args = ("check", str(CSP / "coins.csp"), "--assert", "1", "--engine", "smt")
    code, on, _ = run(capsys, *args)
    assert code == 0 and "(certificate)" in on
    code, off, _ = run(capsys, *args, "--no-certificate")
    assert code == 0 and "(certificate)" not in off and "Search Engine: z3" in off
    value = [ln for ln in on.splitlines() if "satisfied with the" in ln]
    assert value and value == [ln for ln in off.splitlines() if "satisfied with the" in ln]
    code, out, err = run(capsys, "check", str(CSP / "dining.csp"), "--no-certificate")
    assert code == 2 and out == "" and "--no-certificate: not an option of --engine explicit" in err


def test_bad_assertion_index_and_model_error(capsys, tmp_path):
    code, _, err = run(capsys, "check", str(CSP / "coins.csp"), "--assert", "9")
    assert code == 2 and "3 assertions" in err
    model = tmp_path / "range.csp"
    model.write_text("var x:{0..1} = 0;\nP() = inc{x = x + 1;} -> P();\n#assert P() deadlockfree;\n")
    code, _, err = run(capsys, "check", str(model))
    assert code == 2 and "outside its range" in err and "<init -> inc>" in err


def test_unsupported_assertion_is_reported_and_the_rest_checked(capsys, tmp_path):
    model = tmp_path / "ref.csp"
    model.write_text("P() = a -> P();\n#assert P() refines P();\n#assert P() deadlockfree;\n")
    code, out, err = run(capsys, "check", str(model))
    assert code == 2 and "unsupported: refinement" in err and "(P() deadlockfree) is VALID." in out


def test_a_bounded_optimum_is_not_printed_as_optimal():
    from gravitas_smt.cli.csp_cmds import render
    from gravitas_smt.csp.ast import AssertKind
    from gravitas_smt.result import CheckResult, Stats, Verdict

    stats = Stats(engine="smt", horizon=18, bound=18, bound_reason="ranking")
    bounded = CheckResult("P() reaches g with max(v)", Verdict.VALID, stats, witness=("a",), value=250,
                          reason="best max found within the time limit, not proven optimal")
    text = render(bounded, AssertKind.REACHES)
    assert "optimal value" not in text and "with the value 250" in text
    assert "Reason: best max found within the time limit" in text
    proven = CheckResult("P() reaches g with max(v)", Verdict.VALID, stats, witness=("a",), value=250)
    assert "with the optimal value 250" in render(proven, AssertKind.REACHES)


def test_smt_answers_the_reaches_assertions_and_names_the_others(capsys):
    """Audit 2: one deadlockfree among the assertions stopped ``--engine smt`` before it answered any."""
    code, out, err = run(capsys, "check", str(CSP / "dining.csp"), "--engine", "smt")
    assert code == 2 and "Traceback" not in err
    assert "College() reaches eating) is VALID" in out
    assert "error: College() deadlockfree: the smt engine answers reaches assertions, not deadlockfree" in err
    assert "error: College() |= [] <> eat.0: the smt engine answers reaches assertions" in err
    code, out, err = run(capsys, "check", str(CSP / "dining.csp"), "--engine", "smt", "--format", "json")
    d = json.loads(out)
    assert code == 2 and d["assertions"][0]["verdict"] == "VALID" and d["verdict"] == "INCONCLUSIVE"
    assert [s["assertion"] for s in d["skipped"]] == ["College() deadlockfree", "College() |= [] <> eat.0"]


def test_json_of_a_model_not_loaded_has_the_answer_shape(capsys, tmp_path):
    """Audit 2: a limit met while loading printed ``{"model", "verdict", "reason"}``, without the keys every
    other ``check --format json`` answer has (the README's ``assertion, verdict, witness, value, stats``)."""
    model = tmp_path / "wide.csp"
    model.write_text("var a[5000];\nP() = x -> P();\n#assert P() deadlockfree;\n")
    code, out, _ = run(capsys, "check", str(model), "--max-states", "1000", "--format", "json")
    d = json.loads(out)
    assert code == 1 and d["verdict"] == "INCONCLUSIVE" and "5000 cells of array a" in d["reason"]
    assert {"assertion", "verdict", "witness", "loop", "value", "reason", "stats"} <= set(d)
    assert d["assertion"] is None and d["witness"] is None and d["stats"]["engine"] == "explicit"
