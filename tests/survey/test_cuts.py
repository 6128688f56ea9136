"""The prefix branch-and-bound cuts of the mission encoding never exclude the oracle's optimum."""

from __future__ import annotations

import z3
from hypothesis import given, settings
from hypothesis import strategies as st
from mission.random_missions import varied_missions
from oracle import oracle

from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.smt import MissionSMT
from tests._twins import slow_twin

missions = varied_missions(3)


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


test_cuts_keep_the_oracle_optimum_many = slow_twin(test_cuts_keep_the_oracle_optimum, max_examples=200)
