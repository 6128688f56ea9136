"""The maxsat engine's first stage: the certificate's search as the linear search's incumbent, and the SAT
certificate (the search's invariant checked by PySAT over one task step), each against the oracle, and each
rejecting a wrong proposal."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import maxsat_cert
from gravitas_smt.encode.query import compile_query
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_maxsat import TaskMaxSAT
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.gtn_plan import plan_gtn
from gravitas_smt.result import Status
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle


def _proposal(n: int, seed: int, knapsack: bool = True):
    g = family.pipeline(n, seed)
    model, names = gtn_model_and_names(g)
    prop = maxsat_cert.propose(compile_query(model, model.assertions[0]), knapsack=knapsack)
    assert not isinstance(prop, str), prop
    return g, names, prop


def _incumbent_agrees(n: int, seed: int) -> None:
    r = plan_gtn(family.pipeline(n, seed), "maxsat", cases=False)  # the linear search proves the search's plan
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(n, seed))[0]
    assert r.stats.extra["incumbent"] == "optimal"  # the search found the optimum: one unsat call proved it
    assert "the certificate's search's plan" in r.stats.search


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 3), seed=st.integers(0, 1000))
def test_the_search_s_plan_proven_by_the_linear_search_agrees_with_the_oracle_quick(n, seed):
    _incumbent_agrees(n, seed)


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(4, 6), seed=st.integers(0, 1000))
def test_the_search_s_plan_proven_by_the_linear_search_agrees_with_the_oracle(n, seed):
    _incumbent_agrees(n, seed)


def test_an_incumbent_below_the_optimum_is_beaten_and_one_at_it_is_proven():
    opt = oracle(family.instance(3, 4))[0]
    enc = TaskMaxSAT(task_problem(family.pipeline(3, 4)))
    best, proven, st_ = enc.solve(incumbent=opt - 1)
    assert proven and best is not None and best[1] == opt and st_["incumbent"] == "beaten"
    best, proven, st_ = enc.solve(incumbent=opt)
    assert proven and best is None and st_["incumbent"] == "optimal"
    # an incumbent above the optimum (no plan has it) is "proven" by the same unsat call: which is why the engine
    # only passes the Λ of a plan it replayed
    best, proven, st_ = enc.solve(incumbent=opt + 1)
    assert proven and best is None


# the proposals of the fast tests come from the search without the knapsack (more states, a bound with unit
# weights on Λ: seconds here, where the knapsack's weighted PB constraints take 15-45 s at 2-3 segments)
@pytest.mark.parametrize("n,seed", [(2, 0), (3, 1)])
def test_the_sat_certificate_proves_the_optimum(n, seed):
    g, names, prop = _proposal(n, seed, knapsack=False)
    assert prop.opt == oracle(family.instance(n, seed))[0]
    ok, stats = maxsat_cert.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of)
    assert ok, stats.get("failed")


@pytest.mark.slow
def test_the_sat_certificate_proves_the_optimum_with_the_knapsack():
    g, names, prop = _proposal(3, 1)
    assert prop.knap is not None and prop.opt == oracle(family.instance(3, 1))[0]
    ok, stats = maxsat_cert.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of)
    assert ok, stats.get("failed")


def test_the_sat_certificate_rejects_a_wrong_optimum():
    g, names, prop = _proposal(3, 1, knapsack=False)
    prop.opt -= 1  # a value below the optimum: the optimal plan's goal state is inside Inv with Λ > opt
    ok, stats = maxsat_cert.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of)
    assert not ok and stats["failed"].startswith(("goal", "step", "initial"))


def test_the_sat_certificate_rejects_a_wrong_invariant():
    g, names, prop = _proposal(3, 1, knapsack=False)
    # R without every other state: some state's successors are no longer covered
    prop.inside = [s for k, s in enumerate(prop.inside) if k % 2 == 0]
    ok, stats = maxsat_cert.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of)
    assert not ok and stats["failed"].startswith(("step", "initial"))


def test_the_sat_certificate_rejects_a_bound_that_is_too_low():
    g, names, prop = _proposal(3, 1, knapsack=False)
    # the gains bound claimed smaller than it is (every open flag worth 20 less): the pruned states are no longer
    # bounded by the optimum, and some step leaves the invariant
    real = prop.gb.concrete
    prop.gb.concrete = lambda system, state: real(system, state) - 20 * sum(
        1 for f in prop.gb.gains.flags if state[1][f.cell] == f.open)
    ok, stats = maxsat_cert.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of)
    assert not ok and stats["failed"].startswith(("step", "initial", "goal"))


@pytest.mark.slow
def test_the_engine_answers_by_the_sat_certificate_and_says_so():
    r = plan_gtn(family.pipeline(2, 3), "maxsat", cases=False, certificate=True)
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(2, 3))[0]
    assert r.stats.search == maxsat_cert.SEARCH
    assert r.stats.bound_reason.startswith("an inductive invariant, proven by SAT over one task step")
