"""Regressions of the sixth user audit (docs/decisions/2026-12-18-user-audit-6.md), one test per defect."""

from __future__ import annotations

import json
import time

import pytest

from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

TWO = str(EXAMPLES / "gtn" / "two_tasks.toml")

#: a Python GTN whose function spins for 30 s (its own ``except Exception`` in the loop) before it returns one
SLOW = '''import time
from gravitas_smt.gtn import make_gtn, make_task

def mission():
    t0 = time.monotonic()
    while time.monotonic() - t0 < 30:
        try:
            sum(range(1000))
        except Exception:
            pass
    return make_gtn([make_task("a", reward=1), make_task("main", subtasks=["a"], ordered=True)], "main")
'''


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_the_time_limit_covers_the_loading_of_a_python_gtn(capsys, tmp_path, fmt):
    # before: `plan slow.py --timeout 1` ran the file's 30 s, then planned with a fresh second: "optimal", exit 0
    f = tmp_path / "slow.py"
    f.write_text(SLOW)
    t0 = time.monotonic()
    code, out, err = run(capsys, "plan", str(f), "--timeout", "1", "--format", fmt, "--out", str(tmp_path / "r.json"))
    assert time.monotonic() - t0 < 10
    said = f"time limit of 1 s reached while loading the GTN {f}"
    assert code == 1 and "Traceback" not in err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["status"] == "unknown" and report["plan"] is None and report["reason"].startswith(said)
    if fmt == "json":
        assert json.loads(out) == report
    else:
        assert out.startswith(f"GTN {f}, engine explicit: unknown\n  ({said}")


#: a GTN the explicit engine searches until its limit (a counter without a range, each step worth 1), loaded in 2.5 s
ENDLESS = """import time
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.lang.decl import VarDecl

time.sleep(2.5)
mission = make_gtn([make_task("a", effect="n = n + 1;", reward=1), make_task("main", subtasks=["a"])], "main",
                   [VarDecl("n", (0,))])
"""


def test_the_planner_gets_what_the_load_left_of_the_limit(capsys, tmp_path):
    # before: a file that took 2.5 s of a 3 s limit left the search the whole 3 s again (5.5 s in all)
    f = tmp_path / "endless.py"
    f.write_text(ENDLESS)
    code, out, _ = run(capsys, "plan", str(f), "--timeout", "3", "--format", "json")
    r = json.loads(out)
    assert r["status"] in ("unknown", "feasible") and r["reason"].startswith("time limit of 3 s reached"), r["reason"]
    assert r["seconds"] < 2, r["seconds"]  # the planning call's own wall time: about the 0.5 s left
