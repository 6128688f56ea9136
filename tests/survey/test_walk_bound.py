"""The walk bound's dynamic program against its definition, walk by walk (tiny missions, few buckets)."""

from __future__ import annotations

import functools
import math

import numpy as np
from mission.random_missions import random_mission

from gravitas_smt.mission.tables import START
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import NO, LabelSearch
from gravitas_smt.survey.walk_bound import WalkBound


def _definition(wb: WalkBound, pi: np.ndarray) -> np.ndarray:
    """``h[b, row, x]`` by its definition: the best walk from ``row`` within ``b`` buckets whose first
    area is not ``x``, every later area not the one two steps back, every visit paying its penalty;
    over the moves as the label search has them (before the walk's own pruning of moves)."""
    s = wb.s
    moves = {wb.row[p]: [(wb.aidx[b], wb.row[q], de // wb.step, dl) for b, _n, q, de, dl in row]
             for p, row in s.moves.items()}

    @functools.cache
    def h(b: int, r: int, x: int) -> float:
        best = float(wb.base[b, r])
        for a, r2, c, dl in moves[r]:
            if a != x and c <= b:
                best = max(best, dl - pi[a] + h(b - c, r2, wb.parea[r]))
        return best

    rows, xs = len(wb.row), len(wb.aidx) + 1
    return np.array([[[h(b, r, x) for x in range(xs)] for r in range(rows)] for b in range(wb.nb + 1)])


def _walk_bounds():
    for seed in range(800, 812):
        m = random_mission(seed, 3)
        for level in (1, 2):
            s = LabelSearch(decision_problem(m, level))
            if s.impossible or not any(s.moves.values()):
                continue
            wb = WalkBound(s, buckets=30)
            if wb.ok:
                yield wb, np.random.default_rng(seed).uniform(0, 400, len(wb.aidx))


def test_the_table_is_the_best_walk():
    n = 0
    for wb, pi in _walk_bounds():
        assert np.array_equal(wb._dp(pi), _definition(wb, pi))
        n += 1
    assert n >= 15


def test_a_table_without_the_two_cycle_rule_is_caught():
    # the best walk alone for every x (the start's x, no area): a walk may then turn back into the area it came from
    caught = 0
    for wb, pi in _walk_bounds():
        h = wb._dp(pi)
        wrong = np.repeat(h[:, :, wb.none:wb.none + 1], len(wb.aidx) + 1, axis=2)
        caught += not np.array_equal(wrong, _definition(wb, pi))
    assert caught


def test_the_root_bound_after_optimising_is_finite_and_the_table_matches_upper():
    for wb, _pi in _walk_bounds():
        root = wb.optimise(None)
        assert root < math.inf
        assert wb.upper(0.0, START, 0, 0) == (math.floor(root + 1e-6) if root > -math.inf else NO)
