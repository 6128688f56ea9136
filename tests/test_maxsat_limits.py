"""maxsat keeps its time limit on a large GTN and answers with the best replayed plan in hand; the arcs analyses
tick the run's budget (the seventh audit's R6). Wall-clock bounds are the limit plus 3 s: the machine is shared."""

from __future__ import annotations

import time

import pytest

from gravitas_smt import budget
from gravitas_smt.gtn_plan import plan_gtn, replay_gtn
from gravitas_smt.result import Status
from tests.gtn.pipeline_oracle import family


@pytest.fixture(scope="module")
def large():
    return family.pipeline(30, 1)


def test_maxsat_at_a_small_limit_on_a_large_pipeline_answers_a_replayed_plan(large):
    # before: unknown ("time limit before any plan"), where smt answered the greedy plan (Λ 133)
    t0 = time.monotonic()
    r = plan_gtn(large, "maxsat", timeout=2.0)
    took = time.monotonic() - t0
    assert took < 2.0 + 3.0, (took, r.reason)
    assert r.status is Status.FEASIBLE, r.reason  # never optimal unproven
    assert "optimality not proven" in r.reason and "time limit" in r.reason
    rp = replay_gtn(large, r.plan)
    assert rp.ok and rp.lambda_ == r.lambda_ and r.trace == rp.trace and r.resources == dict(rp.resources)


@pytest.mark.slow  # 8 s of wall clock
def test_maxsat_keeps_the_certificate_search_s_run_when_the_search_stops(large):
    # the search stopped at its deadline hands over its best run (replayed), better than the greedy plan there
    import gravitas_smt.gtn_plan as gp

    greedy = gp.greedy_plan(large)
    t0 = time.monotonic()
    r = plan_gtn(large, "maxsat", timeout=8.0)
    assert time.monotonic() - t0 < 8.0 + 3.0
    assert r.status is Status.FEASIBLE and r.lambda_ >= greedy[1], r.reason
    assert replay_gtn(large, r.plan).lambda_ == r.lambda_


def _query(gtn):
    from gravitas_smt.encode.blocks import derive
    from gravitas_smt.encode.query import compile_query
    from gravitas_smt.gtn.pipeline import gtn_model_and_names

    model, _ = gtn_model_and_names(gtn)
    q = compile_query(model, model.assertions[0])
    return q, derive(q.ts, [q.goal, q.objective])


def test_the_arcs_analysis_ticks_the_budget(large):
    from gravitas_smt.encode import arcs

    q, system = _query(large)
    with pytest.raises(budget.LimitReached) as exc, budget.limited(0.0):  # its own loops tick before the projections
        arcs.analyse_arcs(system, q.goal, q.objective, q.sense)
    assert exc.value.where == arcs._WHERE
    t0 = time.monotonic()
    with pytest.raises(budget.LimitReached), budget.limited(0.3):  # 1.3-1.7 s without a limit
        arcs.analyse_arcs(system, q.goal, q.objective, q.sense)
    assert time.monotonic() - t0 < 0.3 + 3.0
    a = arcs.analyse_arcs(system, q.goal, q.objective, q.sense)  # no budget: no limit
    assert a.pos == ("pos", 0)


def test_the_step_arcs_analysis_ticks_the_budget():
    from gravitas_smt.encode import step_arcs
    from gravitas_smt.encode.task_level import task_problem

    prob = task_problem(family.pipeline(30, 1))
    t0 = time.monotonic()
    with pytest.raises(budget.LimitReached), budget.limited(0.2):  # 13 s without a limit
        step_arcs.task_arcs(prob)
    assert time.monotonic() - t0 < 0.2 + 3.0


@pytest.mark.parametrize("engine", ["smt", pytest.param("maxsat", marks=pytest.mark.slow)])
def test_check_keeps_its_limit_on_a_large_pipeline(large, engine):
    # check --engine smt: the certificate's knapsack runs the arcs analysis under bmc_reaches' budget; maxsat's
    # block encoding the certificate's search (the model's load is the CLI's, outside this call)
    from gravitas_smt.api import check
    from gravitas_smt.gtn.pipeline import gtn_model_and_names

    model, _ = gtn_model_and_names(large)
    t0 = time.monotonic()
    r = check(model, 0, engine, timeout=2.0)
    took = time.monotonic() - t0
    assert took < 2.0 + 3.0, (took, r.reason)
    assert r.verdict.value in ("VALID", "INCONCLUSIVE")
