"""The step summaries' invariants: every fault-free run stays above the floors and within the per-step
ranges (exhaustive runs), and a too-tight range is caught."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings

from gravitas_smt.encode import step_relax
from gravitas_smt.encode.step_relax import task_summary
from gravitas_smt.encode.task_level import task_problem
from tests._twins import slow_twin
from tests.encode.test_step_arcs import runs, small_problem
from tests.gtn.pipeline_oracle import family
from tests.gtn.test_roundtrip import gtns


def violations(prob, max_len: int) -> list:
    """``(cell, step, value, why)`` wherever a fault-free run leaves a floor or a step range."""
    rel = task_summary(prob)
    if not rel.ok:
        return []
    steps, all_runs = runs(prob, max_len)
    bad = []
    cells = [c for c in rel.an.R]
    for done, end in all_runs:
        states = [v for _, v in done] + [end]
        for j, v in enumerate(states):
            for c in cells:
                x = v[steps.layout[c[0]].offset + c[1]]
                if c in rel.floor and x < rel.floor[c]:
                    bad.append((c, j, x, "floor"))
                rng = rel.step_range(c)
                if rng is not None and not rng[0] + j * rng[1] <= x <= rng[2] + j * rng[3]:
                    bad.append((c, j, x, "range"))
    return bad


def test_the_invariants_hold_on_every_run_of_a_two_segment_pipeline():
    prob = task_problem(family.pipeline(2, 1))
    rel = task_summary(prob)
    assert rel.floor == {("energy", 0): 0, ("time", 0): 0}
    assert rel.step_range(("energy", 0))[2] == family.instance(2, 1).energy  # the dock's recharge
    assert violations(prob, prob.horizon) == []


def test_a_too_tight_range_is_caught(monkeypatch):
    # a plausible slip: the resets' constants left out of the range
    def no_resets(self, r):
        lo, dlo, hi, dhi = step_range(self, r)
        return lo, dlo, int(self.an.decls[r[0]].init[r[1]]) - 1, dhi

    step_range = step_relax.StepSummary.step_range
    monkeypatch.setattr(step_relax.StepSummary, "step_range", no_resets)
    prob = task_problem(family.pipeline(1, 1))
    assert violations(prob, prob.horizon)


def _check_random(g) -> None:
    prob = small_problem(g)
    assert violations(prob, prob.horizon) == []


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_the_invariants_hold_on_random_gtns_quick(g):
    _check_random(g)


test_the_invariants_hold_on_random_gtns = slow_twin(
    test_the_invariants_hold_on_random_gtns_quick, max_examples=60, name="test_the_invariants_hold_on_random_gtns"
)
