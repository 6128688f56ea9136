"""gtn-smt keeps ``--timeout`` through its certificate's set-up and the task-level encoding (the audit's +11 s)."""

from __future__ import annotations

import pytest

from gravitas_smt.mission import generate_mission
from gravitas_smt.planning import plan
from tests._clock import timed


@pytest.mark.parametrize("seed", [1, 2])
def test_gtn_smt_answers_near_its_time_limit_on_a_large_survey(seed):
    m = generate_mission(14, seed)
    with timed() as took:
        r = plan(m, 2, engine="gtn-smt", timeout=1.0)
    # within 3 CPU seconds of work past the limit (4 s wall on a quiet machine); before: 8-20 s at 0.5 s
    assert took.kept(1.0, allowance=3.0, cap=60.0), (str(took), r.status, r.reason)
    assert r.status.value in ("feasible", "unknown", "optimal")


def test_a_tiny_limit_names_the_stage_it_stopped_not_a_rounded_share_of_it():
    # the fourth audit's R10: "--timeout 0.01" printed "timeout of 0.0 s reached while ...", the certificate's share
    from pathlib import Path

    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn_plan import plan_gtn

    gtn = load_gtn(str(Path(__file__).parents[1] / "examples" / "gtn" / "two_tasks.toml"))
    r = plan_gtn(gtn, engine="smt", timeout=0.01)
    assert r.status.value in ("unknown", "feasible")
    assert "timeout of 0.0 s" not in (r.reason or "") and "time limit" in (r.reason or "")
