"""The SAT certificate case by case (:mod:`gravitas_smt.encode.maxsat_cases`): it proves the oracle's optimum, the
maxsat engine answers by it and says what proved what, and a wrong proposal (optimum, invariant, bound) or a bound
that grows along a leaf is rejected, never claimed."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gravitas_smt import gtn_plan
from gravitas_smt.encode import maxsat_cases, maxsat_cert
from gravitas_smt.encode.query import compile_query
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_maxsat import TaskMaxSAT, _Ok
from gravitas_smt.errors import GravitasError
from gravitas_smt.gtn import optimum
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.gtn_plan import plan_gtn
from gravitas_smt.result import Status
from tests._twins import slow_twin
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_roundtrip import gtns


def _proposal(n: int, seed: int):
    g = family.pipeline(n, seed)
    model, names = gtn_model_and_names(g)
    prop = maxsat_cert.propose(compile_query(model, model.assertions[0]))
    assert not isinstance(prop, str), prop
    return g, names, prop


def _prove(g, names, prop, concrete=True):
    return maxsat_cases.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of, concrete=concrete)


@pytest.mark.parametrize("n,seed", [(1, 0), (2, 0), (3, 1), (4, 2)])
def test_the_case_by_case_certificate_proves_the_optimum(n, seed):
    g, names, prop = _proposal(n, seed)
    assert prop.opt == oracle(family.instance(n, seed))[0]
    ok, stats = _prove(g, names, prop, concrete=False)
    assert ok, stats.get("failed")
    assert stats["queries"]["rows"] > 0 and stats["queries"]["base"] == 1 and stats["queries"]["faults"] == 1


@pytest.mark.parametrize("n,seed", [(1, 0), (2, 0), (3, 1), (4, 2), (6, 3)])
def test_the_concrete_check_proves_the_optimum(n, seed):
    g, names, prop = _proposal(n, seed)
    assert prop.opt == oracle(family.instance(n, seed))[0]
    ok, stats = _prove(g, names, prop)
    assert ok, stats.get("failed")
    assert stats["method"] == "concrete" and stats["checked"] > 0
    q = stats["queries"]
    assert q["base"] == q["faults"] == q["complete"] == 1 and q["lemma"] > 0 and "rows" not in q


def _mutated_after_the_cnf(monkeypatch, mutate):
    """The task outcomes the concrete check reads changed by ``mutate(enc)`` once the one-step CNF is built from the
    true ones: only the lemmas can tell."""
    real = maxsat_cases._Checks

    class Checks(real):
        def __init__(self, enc, *a, **k):
            super().__init__(enc, *a, **k)
            mutate(enc)

    monkeypatch.setattr(maxsat_cases, "_Checks", Checks)


def _first_spending(enc, resource):
    for t in enc.tasks:
        for i, (_, out) in enumerate(enc.leaves[t]):
            if isinstance(out, _Ok) and any(r == resource and kind == "d" and v < 0 for r, kind, v in out.res):
                return t, i
    raise AssertionError("no outcome spends " + resource)


def test_an_outcome_that_spends_more_than_the_encodings_step_is_caught_by_its_lemma(monkeypatch):
    g, names, prop = _proposal(3, 1)

    def mutate(enc):  # every outcome that spends energy said to spend 5 more (its successor lower: easier to cover)
        for t in enc.tasks:
            enc.leaves[t] = [(cube, dataclasses.replace(out, res=tuple((r, k, v - 5 if r == "energy" and k == "d"
                                                                         and v < 0 else v) for r, k, v in out.res)))
                             if isinstance(out, _Ok) else (cube, out) for cube, out in enc.leaves[t]]

    _mutated_after_the_cnf(monkeypatch, mutate)
    ok, stats = _prove(g, names, prop)
    assert not ok and stats["failed"].startswith("lemma") and "energy" in stats["failed"]


def test_an_outcome_that_writes_other_values_than_the_encodings_step_is_caught_by_its_lemma(monkeypatch):
    g, names, prop = _proposal(3, 1)
    moved = {}

    def mutate(enc):  # one outcome that writes a discrete cell said to write another of its values
        for t in enc.tasks:
            for i, (cube, out) in enumerate(enc.leaves[t]):
                if isinstance(out, _Ok) and out.writes:
                    o, v = out.writes[0]
                    other = next(w for w in enc.cells.domain[o] if w != v)
                    enc.leaves[t][i] = (cube, dataclasses.replace(out, writes=((o, other), *out.writes[1:])))
                    moved[t] = i
                    return

    _mutated_after_the_cnf(monkeypatch, mutate)
    ok, stats = _prove(g, names, prop)
    assert moved and not ok and stats["failed"].startswith("lemma: sat")


def test_an_outcome_said_to_need_more_than_the_encodings_step_is_caught_by_its_lemma(monkeypatch):
    g, names, prop = _proposal(3, 1)

    def mutate(enc):  # an outcome that needs energy said to need 1,000 more: the concrete check would skip it
        t, i = _first_spending(enc, "energy")
        cube, out = enc.leaves[t][i]
        enc.leaves[t][i] = (cube, dataclasses.replace(out, req=tuple((r, a + 1000 if r == "energy" else a)
                                                                     for r, a in out.req)))

    _mutated_after_the_cnf(monkeypatch, mutate)
    ok, stats = _prove(g, names, prop)
    assert not ok and stats["failed"].startswith("lemma: sat")


def _engine_agrees(n: int, seed: int) -> None:
    r = plan_gtn(family.pipeline(n, seed), "maxsat")
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(n, seed))[0]
    assert r.stats.search == maxsat_cert.SEARCH, r.stats.search  # the case-by-case certificate answered
    assert "proven by SAT (PySAT)" in r.stats.bound_reason and "exact arithmetic" in r.stats.bound_reason
    assert r.stats.extra["cases"]["proof_seconds"] >= 0


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 4), seed=st.integers(0, 1000))
def test_the_maxsat_engine_agrees_with_the_oracle_by_the_case_by_case_certificate_quick(n, seed):
    _engine_agrees(n, seed)


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(5, 8), seed=st.integers(0, 1000))
def test_the_maxsat_engine_agrees_with_the_oracle_by_the_case_by_case_certificate(n, seed):
    _engine_agrees(n, seed)


@pytest.mark.parametrize("concrete", [True, False])
def test_a_wrong_optimum_is_rejected(concrete):
    g, names, prop = _proposal(3, 1)
    prop.opt -= 1  # below the optimum: the optimal plan's states leave R's rows above the bound
    ok, stats = _prove(g, names, prop, concrete)
    assert not ok and stats["failed"]


@pytest.mark.parametrize("concrete", [True, False])
def test_a_wrong_invariant_is_rejected(concrete):
    g, names, prop = _proposal(3, 1)
    prop.inside = [s for k, s in enumerate(prop.inside) if k % 2 == 0]  # some state's successors are not covered
    ok, stats = _prove(g, names, prop, concrete)
    assert not ok and stats["failed"].startswith(("rows", "initial"))


@pytest.mark.parametrize("concrete", [True, False])
def test_a_bound_that_is_too_low_is_rejected(concrete):
    g, names, prop = _proposal(3, 1)
    # the gains bound claimed smaller than it is (every open flag worth 20 less), and no knapsack: the states it
    # prunes are no longer under the optimum
    real = prop.gb.concrete
    prop.gb.concrete = lambda system, state: real(system, state) - 20 * sum(
        1 for f in prop.gb.gains.flags if state[1][f.cell] == f.open)
    prop.knap = None
    ok, stats = _prove(g, names, prop, concrete)
    assert not ok and stats["failed"]


def test_a_bound_that_grows_along_a_leaf_is_caught_by_the_arithmetic():
    g, names, prop = _proposal(3, 1)
    enc = TaskMaxSAT(task_problem(g), unroll=False)
    ch = maxsat_cert._Checks(enc, prop, maxsat_cert.location_configs(prop.system, enc.prob.automaton,
                                                                     names.tasks_of), margin=False)
    assert maxsat_cases.bound_steps(ch, enc) is None
    e = next(e for e in enc.prob.automaton.edges if isinstance(ch.forms.get(e.dst), list)
             and isinstance(ch.forms.get(e.src), list) and e.src != e.dst)
    qq, const, ws, p, cells = ch.forms[e.dst][0]
    ch.forms[e.dst] = [(qq, const + 1000, ws, p, cells), *ch.forms[e.dst][1:]]  # the gains form 1000 higher there
    why = maxsat_cases.bound_steps(ch, enc)
    assert why is not None and "may grow" in why


@pytest.mark.parametrize("concrete", [True, False])
def test_the_time_limit_gives_no_proof(concrete):
    g, names, prop = _proposal(3, 1)
    ok, stats = maxsat_cases.prove(TaskMaxSAT(task_problem(g), unroll=False), prop, names.tasks_of, deadline=0.0,
                                   concrete=concrete)
    assert not ok and "time limit" in stats["failed"]


def test_an_unproven_case_by_case_certificate_leaves_the_plan_to_the_linear_search(monkeypatch):
    monkeypatch.setattr(maxsat_cases, "prove", lambda *a, **k: (False, {"failed": "rows: sat (a test)"}))
    r = gtn_plan.plan_gtn(family.pipeline(3, 1), "maxsat")
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(3, 1))[0]
    assert r.stats.search != maxsat_cert.SEARCH and "the SAT certificate case by case: rows: sat (a test)" in \
        r.stats.search
    assert r.stats.extra["incumbent"] == "optimal"  # the linear search's unsat call proved the search's plan


def _random_proposal(g):
    """The proposal for a random GTN with a complete bound where the maxsat encoding applies, or a skipped example."""
    try:
        prob = task_problem(g)
        enc = TaskMaxSAT(prob, unroll=False)
        model, names = gtn_model_and_names(g)
        prop = maxsat_cert.propose(compile_query(model, model.assertions[0]))
    except GravitasError:
        assume(False)
    assume(not isinstance(prop, str))
    return enc, names, prop


def _check_random(g) -> None:
    enc, names, prop = _random_proposal(g)
    want = optimum(g)
    ok, stats = maxsat_cases.prove(enc, prop, names.tasks_of)
    rows_ok, rows_stats = maxsat_cases.prove(enc, prop, names.tasks_of, concrete=False)
    assert ok == rows_ok, (stats.get("failed"), rows_stats.get("failed"))  # the same verdict either way
    if ok:
        assert want is not None and prop.opt == want.value
    prop.opt -= 1  # below the optimum: never proven
    low, low_stats = maxsat_cases.prove(enc, prop, names.tasks_of)
    assert not low and low_stats["failed"]


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(gtns())
def test_the_concrete_check_agrees_with_the_row_queries_on_random_gtns_quick(g):
    _check_random(g)


test_the_concrete_check_agrees_with_the_row_queries_on_random_gtns = slow_twin(
    test_the_concrete_check_agrees_with_the_row_queries_on_random_gtns_quick, max_examples=60,
    name="test_the_concrete_check_agrees_with_the_row_queries_on_random_gtns")
