"""The un-trusted component loop: rejections, disabled prefixes, accepted plans that validate."""

from __future__ import annotations

import pytest
from verify.missions import brute_optimum, energy_trap, hostile_trap, obstacle_trap

from gravitas_smt.heuristic.cegar import Replay, run
from gravitas_smt.heuristic.nominal import problem_of, to_plan_steps
from gravitas_smt.heuristic.search import DisabledSet, propose
from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.verify.heuristic_engine import loop_of

TRAPS = {"energy": energy_trap, "clearance": obstacle_trap, "hostile": hostile_trap}


@pytest.mark.parametrize("guard", sorted(TRAPS))
@pytest.mark.parametrize("level", [1, 2])
def test_first_plan_breaks_the_guard_and_the_loop_recovers(guard, level):
    m = TRAPS[guard]()
    first = propose(problem_of(m, level), DisabledSet(), seed=0)
    e = evaluate_plan(m, level, to_plan_steps(m, level, first))
    assert (
        not e.ok and e.guard == guard
    )  # the trap works: the heuristic's first plan breaks this guard
    loop = loop_of(m, level, check=evaluate_plan)
    assert loop.accepted is not None and loop.rejected >= 1
    assert loop.rejections[0].plan == first and loop.rejections[0].reason.startswith(guard)
    accepted = evaluate_plan(m, level, to_plan_steps(m, level, loop.accepted))
    assert accepted.ok and accepted.lambda_ == loop.replay.value
    assert accepted.lambda_ <= brute_optimum(m, level)


@pytest.mark.parametrize("guard", sorted(TRAPS))
def test_disabled_set_never_admits_a_repeat(guard):
    m = TRAPS[guard]()
    loop = loop_of(m, 2, check=evaluate_plan)
    proposals = [r.plan for r in loop.rejections] + [loop.accepted]
    assert len(set(proposals)) == len(proposals)
    for i, r in enumerate(loop.rejections):
        assert r.plan[: len(r.prefix)] == r.prefix
        for later in proposals[i + 1 :]:  # no later proposal goes through an earlier failing prefix
            assert later[: len(r.prefix)] != r.prefix


def test_budget_exhausted_without_a_plan_is_reported():
    m = energy_trap()
    never = lambda plan: Replay(False, 0, "nothing replays")  # noqa: E731
    out = run(problem_of(m, 1), never, max_rounds=3)
    assert out.accepted is None and out.rejected == 3 and "round limit" in out.stop_reason


def test_exhausted_heuristic_stops_by_itself():
    m = energy_trap()
    never = lambda plan: Replay(False, 0, "nothing replays")  # noqa: E731
    out = run(problem_of(m, 1), never, max_rounds=10_000)
    # each rejection disables a first step: three areas and the rendezvous alone, then nothing
    assert out.accepted is None and out.rejected == 4 and "no admissible plan" in out.stop_reason
    assert {r.prefix for r in out.rejections} == {(v,) for v in {r.plan[0] for r in out.rejections}}
