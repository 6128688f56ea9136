"""The survey smt's split path: the walk bound's prefix tree as clauses Z3 checks, Z3 below what it leaves open.

Every clause of :func:`prefix_tree` must hold in every plan better than its ``lower``: with ``lower``
one below the oracle's optimum a better plan exists, so the tree's check (:func:`skeleton_text`) must be
satisfiable or leave that plan to a frontier prefix; the engine must prove exactly the oracle's value
with the tree complete and with a tiny budget (frontier queries on the whole encoding). A deliberately
wrong bound ("nothing more can be gained after a prefix") is caught by the same checks.
"""

from __future__ import annotations

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import varied_missions
from oracle import oracle

from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import LabelSearch
from gravitas_smt.survey.smt import plan_smt
from gravitas_smt.survey.walk_bound import NO, WalkBound
from gravitas_smt.survey.walk_tree import prefix_tree, skeleton_text

missions = varied_missions(4)


def _walk(s, lower, cls=WalkBound):
    wb = cls(s)
    if not wb.ok:
        return None
    wb.optimise(lower, iters=10)
    return wb


def _a_better_plan_survives(m, level: int, cls=WalkBound, dominance: bool = True, child: bool = False) -> bool:
    """With ``lower`` one below the optimum: the tree's check is sat, or a frontier prefix is left open."""
    status, value, _ = oracle(m, level)
    if status == "infeasible":
        return True
    prob = decision_problem(m, level)
    s = LabelSearch(prob)
    tree = prefix_tree(s, _walk(s, value, cls), value - 1, prob.horizon, 10**6, dominance=dominance, child=child)
    solver = z3.Solver()
    solver.from_string(skeleton_text(prob.horizon, len(prob.options), tree))
    return bool(tree.frontier) or solver.check() == z3.sat


def _closed_at_optimum(m, level: int) -> bool:
    """With ``lower`` the optimum: the tree leaves nothing open and its check is unsat."""
    status, value, _ = oracle(m, level)
    prob = decision_problem(m, level)
    s = LabelSearch(prob)
    if s.impossible or status == "infeasible":
        return True
    tree = prefix_tree(s, _walk(s, value), value, prob.horizon, 10**6)
    solver = z3.Solver()
    solver.from_string(skeleton_text(prob.horizon, len(prob.options), tree))
    return not tree.frontier and solver.check() == z3.unsat


@settings(max_examples=30, deadline=None)
@given(missions, st.sampled_from((1, 2)), st.booleans(), st.booleans())
def test_the_tree_keeps_a_better_plan(m, level, dominance, child):
    assert _a_better_plan_survives(m, level, dominance=dominance, child=child), (m.name, level)


@settings(max_examples=20, deadline=None)
@given(missions, st.sampled_from((1, 2)))
def test_the_tree_closes_at_the_optimum(m, level):
    assert _closed_at_optimum(m, level), (m.name, level)


@settings(max_examples=20, deadline=None)
@given(missions, st.sampled_from((1, 2)), st.sampled_from((None, 3)))
def test_the_split_engine_proves_the_oracles_optimum(m, level, budget):
    """``budget`` 3: the tree stops after three prefixes, Z3 searches below the rest (frontier queries)."""
    status, value, _ = oracle(m, level)
    r = plan_smt(m, level, split=True, walk_cuts=budget)
    assert (r.status.value, r.lambda_) == (status, value)


class _NothingAfterwards(WalkBound):
    """A wrong walk bound: after any prefix, nothing more can be gained."""

    def upper(self, pi_done, q, used, lam, before=None):
        return lam if super().upper(pi_done, q, used, lam, before) > NO else NO


def test_a_wrong_prefix_bound_is_caught():
    lost = 0
    for seed in range(6):
        m = generate_mission(3, 70 + seed)
        assert _a_better_plan_survives(m, 2)
        lost += not _a_better_plan_survives(m, 2, _NothingAfterwards)
    assert lost > 0


def test_the_split_stats_say_what_z3_checked():
    m = generate_mission(5, 5)
    r = plan_smt(m, 2, split=True)
    status, value, _ = oracle(m, 2)
    assert (r.status.value, r.lambda_) == (status, value)
    assert r.stats.extra["tree_check"] == "unsat" and r.stats.search.startswith("z3 prefix tree")
    m = generate_mission(12, 4012)  # a tree of ~2000 prefixes
    status, value, _ = oracle(m, 1)
    small = plan_smt(m, 1, split=True, walk_cuts=50)
    assert (small.status.value, small.lambda_) == (status, value) and small.stats.extra["tree_frontier"] > 0


@pytest.mark.slow
@pytest.mark.parametrize(("level", "n", "seed"), [(1, 12, 4), (2, 8, 5), (2, 8, 2)])
def test_the_split_engine_on_benchmark_cells(level, n, seed):
    m = generate_mission(n, seed * 1000 + n)
    status, value, _ = oracle(m, level)
    r = plan_smt(m, level, split=True)
    assert (r.status.value, r.lambda_) == (status, value)
