"""``gravitas plan GTN``: its numeric options, checked by :mod:`gravitas_smt.cli.limits`.

Regression of the second user audit (docs/decisions/2026-12-17-user-audit-2.md):
``plan two_tasks.toml --engine smt --timeout inf`` was an OverflowError.
"""

from __future__ import annotations

import pytest

from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

TWO_TASKS = str(EXAMPLES / "gtn" / "two_tasks.toml")


@pytest.mark.parametrize("value", ["inf", "1e309", "nan", "0", "-1"])
def test_timeout_inf_is_no_limit_and_nan_zero_negative_are_exit_2(capsys, value):
    code, out, err = run(capsys, "plan", TWO_TASKS, "--engine", "smt", "--timeout", value)
    assert "Traceback" not in err
    if value in ("inf", "1e309"):
        assert code == 0 and "optimal" in out and "lambda: 5" in out
    else:
        assert code == 2 and out == "" and f"--timeout must be a positive number of seconds, got {float(value)}" in err
