"""Regressions of the third user audit (docs/decisions/2026-12-18-user-audit-3.md), one test per defect."""

from __future__ import annotations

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
