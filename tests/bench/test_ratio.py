"""The best project engine over CP-SAT's solver time, as both benchmark scripts print it."""

from __future__ import annotations

import pytest

from gravitas_smt.bench.ratio import SOLVER_FLOOR, best_to_solver, median_worst


def test_the_fastest_engine_per_instance_over_the_solver():
    engines = {"labels": {1: 0.2, 2: 4.0, 3: 0.3}, "maxsat": {1: 0.5, 2: 1.0, 3: None}}
    got = best_to_solver(engines, {1: 0.1, 2: 2.0, 3: 0.6})
    assert got == pytest.approx({1: 2.0, 2: 0.5, 3: 0.5})  # labels, maxsat, labels (maxsat did not prove 3)
    assert median_worst(got.values()) == pytest.approx((0.5, 2.0))


def test_an_instance_counts_only_where_cpsat_and_some_engine_proved_it():
    engines = {"labels": {1: 0.2, 2: None, 3: 0.1}}
    assert best_to_solver(engines, {1: None, 2: 1.0, 3: 0.2, 4: 0.3}) == {3: 0.5}
    assert best_to_solver(engines, {}) == {} and median_worst([]) is None


def test_a_solver_time_of_zero_is_floored():
    assert best_to_solver({"labels": {1: 0.001}}, {1: 0.0}) == {1: pytest.approx(0.001 / SOLVER_FLOOR)}
