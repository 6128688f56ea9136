"""The numeric options of the commands: every bad number is exit 2 naming the flag, never a traceback.

Regressions of the second user audit (docs/decisions/2026-12-17-user-audit-2.md): ``verify --timeout
nan`` crashed in Z3's ``int(timeout * 1000)``, ``check --timeout -1`` and ``--max-states -1`` ran,
``simulate --seed -1`` and ``campaign --seed -1`` crashed in numpy.
"""

from __future__ import annotations

import pytest

from gravitas_smt.cli.limits import at_least, seconds
from gravitas_smt.errors import OptionError
from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

DINING = str(EXAMPLES / "csp" / "dining.csp")
TINY_MISSION = str(EXAMPLES / "missions" / "tiny.json")
TINY_WORLD = str(EXAMPLES / "worlds" / "tiny.json")


def test_seconds_and_counts():
    assert seconds("--timeout", 3.0) == 3.0 and seconds("--timeout", float("inf")) is None
    for bad in (0.0, -1.0, float("nan"), float("-inf")):
        with pytest.raises(OptionError, match="--timeout must be a positive number of seconds"):
            seconds("--timeout", bad)
    assert at_least("--runs", 1, 1) == 1 and at_least("--runs", None, 1) is None
    with pytest.raises(OptionError, match="--runs must be an integer of at least 1, got 0"):
        at_least("--runs", 0, 1)


@pytest.mark.parametrize("value", ["nan", "inf", "1e309", "0", "-1"])
def test_verify_timeout_that_is_not_positive_and_finite_is_exit_2_or_no_limit(capsys, value):
    code, out, err = run(capsys, "verify", TINY_MISSION, "--level", "1", "--lemma", "energy",
                         "--method", "induction", "--timeout", value)
    assert "Traceback" not in err
    if value in ("inf", "1e309"):  # no limit, as in check and plan
        assert code == 0 and "VALID" in out
    else:
        assert code == 2 and out == "" and f"--timeout must be a positive number of seconds, got {float(value)}" in err


@pytest.mark.parametrize("argv", [("--timeout", "0"), ("--timeout", "-1"), ("--max-states", "-1")])
def test_check_limits_below_their_range_are_exit_2(capsys, argv):
    code, out, err = run(capsys, "check", DINING, "--assert", "1", *argv)
    assert code == 2 and out == "" and argv[0] in err and "Traceback" not in err


def test_check_infinite_timeout_is_no_limit(capsys):
    code, out, _ = run(capsys, "check", DINING, "--assert", "3", "--timeout", "inf")
    assert code == 0 and "is VALID" in out


def test_simulate_negative_seed_is_exit_2(capsys, tmp_path):
    code, out, err = run(capsys, "simulate", TINY_WORLD, "--seed", "-1", "--out", str(tmp_path / "r"), "--quiet")
    assert code == 2 and "--seed must be an integer of at least 0, got -1" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()


def test_campaign_negative_seed_and_bad_scheduler_are_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "campaign", TINY_WORLD, "--seed", "-1", "--runs", "1", "--scheduler", "serial",
                       "--out", str(tmp_path / "c"), "--quiet")
    assert code == 2 and "--seed must be an integer of at least 0" in err
    code, _, err = run(capsys, "campaign", TINY_WORLD, "--runs", "1", "--scheduler", "bogus",
                       "--out", str(tmp_path / "c"), "--quiet")
    assert code == 2 and "--scheduler bogus" in err and "Traceback" not in err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("extra", [("--cell-limit", "nan"), ("--explicit-limit", "nan"), ("--cell-limit", "-1"),
                                   ("--runs", "0")])
def test_table1_limits_are_checked_before_any_run(capsys, tmp_path, extra):
    """Audit 2: ``--cell-limit nan`` passed ``cell_limit <= 0`` (NaN compares false) and ran with no limit."""
    code, out, err = run(capsys, "bench", "table1", "--out", str(tmp_path / "t1"), "--quiet", *extra)
    assert code == 2 and out == "" and extra[0] in err and not (tmp_path / "t1").exists()
