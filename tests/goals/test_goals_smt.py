"""The SMT oracle and the unsat-core method on random small transition systems."""

from __future__ import annotations

from goals_testlib import DepthChecker, brute_force, goal_sets, reachable_by_depth, systems
from hypothesis import given, settings

from gravitas_smt.goals.checker import is_minimal_conflict
from gravitas_smt.goals.cores import core_conflict, shrink_core
from gravitas_smt.goals.enumerate import enumerate_all
from gravitas_smt.goals.minimise import minimal_conflict
from gravitas_smt.goals.smt_checker import SmtChecker
from tests._twins import slow_twin

HORIZON = 4


@settings(max_examples=20, deadline=None)
@given(systems, goal_sets)
def test_smt_answers_equal_bounded_bfs(system, goals):
    smt = SmtChecker(system, goals, HORIZON)
    truth = DepthChecker(system, goals, HORIZON)
    for s in [frozenset(), *(frozenset({n}) for n in goals.names), frozenset(goals.names)]:
        assert smt.achievable(s) == truth.achievable(s)


test_smt_answers_equal_bounded_bfs_many = slow_twin(test_smt_answers_equal_bounded_bfs, max_examples=40)


@settings(max_examples=15, deadline=None)
@given(systems, goal_sets)
def test_both_methods_give_verified_minimal_cores(system, goals):
    smt = SmtChecker(system, goals, HORIZON)
    by_core = core_conflict(smt, goals.names)
    by_minimise = minimal_conflict(smt, goals.names)
    assert (by_core is None) == (by_minimise is None)
    if by_core is None:
        return
    assert is_minimal_conflict(smt, by_core)
    assert is_minimal_conflict(smt, by_minimise)
    muses, _ = brute_force(smt, goals.names)
    assert by_core in muses and by_minimise in muses
    if len(muses) == 1:
        assert by_core == by_minimise


test_both_methods_give_verified_minimal_cores_many = slow_twin(
    test_both_methods_give_verified_minimal_cores, max_examples=40
)


@settings(max_examples=15, deadline=None)
@given(systems, goal_sets)
def test_enumeration_finds_every_mus_brute_force_finds(system, goals):
    bound = max(reachable_by_depth(system).values())
    smt = SmtChecker(system, goals, max(bound, 1), bound=bound, bound_reason="BFS depth (test)")
    assert smt.complete
    truth = DepthChecker(system, goals)
    muses, msses = brute_force(truth, goals.names)
    for shrink in (None, shrink_core):
        e = enumerate_all(smt, shrink=shrink) if shrink else enumerate_all(smt)
        assert set(e.muses) == muses and set(e.msses) == msses


test_enumeration_finds_every_mus_brute_force_finds_many = slow_twin(
    test_enumeration_finds_every_mus_brute_force_finds, max_examples=30
)
