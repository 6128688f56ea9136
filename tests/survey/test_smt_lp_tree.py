"""The survey smt's LP prefix tree: the LP's path and child bounds, node LPs, and a ``lower`` that rises.

The closing rules the LP adds to :func:`prefix_tree` (the LP's path bound ``Z - Σ pen - tail``, its child
bound, a node LP re-solved with the prefix fixed) must keep every plan better than ``lower``: with
``lower`` one below the oracle's optimum the tree's check must be satisfiable or leave that plan to
a frontier prefix. With ``improve`` the tree raises ``lower`` to the best plan it meets: from far
below, it must end at exactly the oracle's optimum, closed and ``unsat``. A deliberately wrong LP
("nothing more can be gained after a prefix") is caught by the first check; the engine proves the
oracle's value when its first tree is cut short, so that the LP tree (and its frontier) does the proof.
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import varied_missions
from oracle import oracle

from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.survey import smt
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import LabelSearch
from gravitas_smt.survey.lp_bound import LPBound
from gravitas_smt.survey.walk_bound import NO, WalkBound
from gravitas_smt.survey.walk_tree import prefix_tree, skeleton_text

missions = varied_missions(4)


def _bounds(m, level: int, lower, walk: bool, cls=LPBound):
    """The decision problem, its label search, a walk bound (or None) and a solved LP (or None)."""
    prob = decision_problem(m, level)
    s = LabelSearch(prob)
    if s.impossible:
        return prob, s, None, None
    wb = WalkBound(s) if walk else None
    if wb is not None and wb.ok:
        wb.optimise(lower, iters=5)
    else:
        wb = None
    lp = cls(s)
    lp.solve()
    return prob, s, wb, lp if lp.ok else None


def _check(prob, tree) -> z3.CheckSatResult:
    solver = z3.Solver()
    solver.from_string(skeleton_text(prob.horizon, len(prob.options), tree))
    return solver.check()


def _a_better_plan_survives(m, level: int, node_depth: int, child: bool, walk: bool, cls=LPBound) -> bool:
    """With ``lower`` one below the optimum: the LP tree's check is sat, or a frontier prefix is left open."""
    status, value, _ = oracle(m, level)
    if status == "infeasible":
        return True
    prob, s, wb, lp = _bounds(m, level, value, walk, cls)
    tree = prefix_tree(s, wb, value - 1, prob.horizon, 10**6, child=child, lp=lp, node_depth=node_depth)
    return bool(tree.frontier) or _check(prob, tree) == z3.sat


@settings(max_examples=30, deadline=None)
@given(missions, st.sampled_from((1, 2)), st.sampled_from((0, 2, 8)), st.booleans(), st.booleans())
def test_the_lp_tree_keeps_a_better_plan(m, level, node_depth, child, walk):
    assert _a_better_plan_survives(m, level, node_depth, child, walk), (m.name, level)


@settings(max_examples=30, deadline=None)
@given(missions, st.sampled_from((1, 2)), st.sampled_from((0, 8)), st.sampled_from((None, 0.5, 0.1)))
def test_a_rising_lower_ends_at_the_oracles_optimum(m, level, node_depth, start):
    """``improve`` from below (no plan, or 50 % or 10 % of the optimum's size below it): the tree's best is the
    optimum."""
    status, value, _ = oracle(m, level)
    if status == "infeasible":
        return
    lower = NO if start is None else value - 1 - int(start * abs(value))
    prob, s, wb, lp = _bounds(m, level, value, True)
    tree = prefix_tree(s, wb, lower, prob.horizon, 10**6, child=True, lp=lp, node_depth=node_depth, improve=True)
    assert not tree.frontier and _check(prob, tree) == z3.unsat, (m.name, level)
    assert tree.lower == value, (m.name, level, tree.lower, value)
    assert tree.best is not None and tree.best[2] == value


class _NothingAfterwards(LPBound):
    """A wrong LP: no penalty anywhere and ``Z`` 0, so that a prefix's bound is 0 (nothing more, nothing before)."""

    def solve(self, rounds: int = 30, deadline=None) -> float:
        super().solve(rounds)
        self.pen = np.zeros_like(self.pen)
        self.value, self.tail = 0.0, dict.fromkeys(self.tail, 0.0)
        return self.value


def test_a_wrong_lp_bound_is_caught():
    lost = 0
    for seed in range(6):
        m = generate_mission(4, 90 + seed)
        assert _a_better_plan_survives(m, 1, 0, False, False)
        lost += not _a_better_plan_survives(m, 1, 0, False, False, _NothingAfterwards)
    assert lost > 0


@settings(max_examples=20, deadline=None)
@given(missions, st.sampled_from((1, 2)), st.sampled_from((None, 40)))
def test_the_lp_tree_engine_proves_the_oracles_optimum(m, level, budget):
    """The first tree cut after 2 prefixes: the LP tree does the proof (``budget`` 40: with a frontier)."""
    status, value, _ = oracle(m, level)
    with mock.patch.object(smt, "FIRST_TREE", {1: 2, 2: 2}):
        r = smt.plan_smt(m, level, walk_cuts=budget)
    assert (r.status.value, r.lambda_) == (status, value), (m.name, level)


def test_the_lp_tree_is_used_and_says_so():
    m = generate_mission(12, 4012)  # a first tree of ~2000 prefixes: cut at 50
    status, value, _ = oracle(m, 1)
    with mock.patch.object(smt, "FIRST_TREE", {1: 50, 2: 50}):
        r = smt.plan_smt(m, 1)
    assert (r.status.value, r.lambda_) == (status, value)
    assert r.stats.extra["tree_node_lps"] > 0 and "node LPs" in r.stats.search
