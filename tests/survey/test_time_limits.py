"""The survey planners stop at the deadline during encoding too (no wall-clock assertion here).

The figures (wall time of the answer against the limit, five seeds, every
engine) are ``experiments/bench_limits.py``'s; these tests check the
mechanism: an expired :class:`Deadline` stops each stage, and the answer is
``unknown`` or the replayed heuristic plan as ``feasible``, never ``optimal``.
"""

from __future__ import annotations

import pytest

from gravitas_smt.deadline import Deadline, TimeUp
from gravitas_smt.mission import generate_mission, model_system
from gravitas_smt.planning import plan
from gravitas_smt.result import Status
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.dominance import dominated_pairs
from gravitas_smt.survey.maxsat import MissionMaxSAT
from gravitas_smt.survey.smt import MissionSMT

BIG = generate_mission(14, 1)  # its encodings take many seconds: the limit falls inside them


@pytest.mark.parametrize("stage", [dominated_pairs, MissionSMT, MissionMaxSAT])
def test_an_expired_deadline_stops_each_stage(stage):
    prob = decision_problem(generate_mission(4, 2), 2)
    stage(prob)  # runs to the end without one
    with pytest.raises(TimeUp):
        stage(prob, deadline=Deadline(0.0)) if stage is not dominated_pairs else stage(prob, Deadline(0.0))


def test_maxsat_out_of_time_while_encoding_is_unknown():
    model_system(BIG, 2)  # the replay model built (cached): the limit falls in the engine, not in its build
    r = plan(BIG, 2, engine="maxsat", timeout=0.05)
    assert r.status is Status.UNKNOWN and r.plan is None
    assert "while encoding" in r.reason and "0.05 s" in r.reason


def test_smt_out_of_time_while_encoding_answers_the_replayed_heuristic_plan():
    model_system(BIG, 2)  # as above
    r = plan(BIG, 2, engine="smt", timeout=0.6)
    assert r.status in (Status.FEASIBLE, Status.UNKNOWN)
    if r.status is Status.FEASIBLE:  # plan() replayed it on the model
        assert r.plan and r.lambda_ is not None and "optimality not proven" in r.reason
    assert "time limit of 0.6 s reached" in r.reason  # while starting, in the prefix tree or while encoding


def test_without_a_limit_small_missions_are_still_optimal():
    m = generate_mission(3, 5)
    a, b = plan(m, 2, engine="smt"), plan(m, 2, engine="maxsat")
    assert a.status is b.status is Status.OPTIMAL and a.lambda_ == b.lambda_
