"""cli/runs: a long plan compressed for the terminal says exactly the plan (expanding it gives it back)."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.cli.runs import LEAST, plan_lines, plan_runs


@settings(deadline=None)  # a pure function; the shared machine's load made one example pass 200 ms
@given(st.lists(st.sampled_from(["a", "b", "c"]), max_size=60))
def test_the_runs_expand_to_the_plan_and_count_its_steps(plan):
    runs = plan_runs(plan)
    assert [t for _, block, n in runs for t in block * n] == plan
    step = 1
    for first, block, n in runs:
        assert first == step and (n == 1 or n >= LEAST)
        step += len(block) * n
    assert len(plan_lines(plan)) == len(runs)


def test_the_step_cap_walk_is_one_line():
    assert plan_lines(["a"] * 1000) == ["  1-1000. a × 1000"]
