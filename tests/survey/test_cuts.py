"""The prefix branch-and-bound cuts of the mission encoding never exclude the oracle's optimum."""

from __future__ import annotations

import dataclasses

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.smt import MissionSMT

missions = st.builds(
    lambda seed, n, tight, rend, crit: _variant(random_mission(seed, n, tight=tight), rend, crit),
    st.integers(0, 10**6),
    st.integers(1, 3),
    st.booleans(),
    st.sampled_from(("optional", "required")),
    st.integers(-1, 2),
)


def _variant(m, rend, crit):
    """``m`` with the given rendezvous mode and (``crit >= 0``) area ``crit`` made critical."""
    if 0 <= crit < len(m.areas):
        areas = tuple(dataclasses.replace(a, critical=(k == crit)) for k, a in enumerate(m.areas))
        m = m.replace(areas=areas)
    return m.replace(rendezvous=rend)


def _check(m, level: int) -> None:
    status, value, _ = oracle(m, level)
    enc = MissionSMT(decision_problem(m, level), cuts=True)
    s = z3.SolverFor("QF_LIA")
    s.add(enc.assertions)
    if status == "infeasible":
        assert s.check() == z3.unsat
        return
    # the optimum is still a model of the encoding with its cuts ...
    s.push()
    s.add(enc.lam == value)
    assert s.check() == z3.sat, (m.name, level, value)
    s.pop()
    # ... and the solver with the cuts proves exactly it
    r = enc.solve()
    assert (r.status.value, r.lambda_) == (status, value)


@settings(max_examples=12, deadline=None)
@given(missions, st.sampled_from((1, 2)))
def test_cuts_keep_the_oracle_optimum(m, level):
    _check(m, level)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(missions, st.sampled_from((1, 2)))
def test_cuts_keep_the_oracle_optimum_many(m, level):
    _check(m, level)
