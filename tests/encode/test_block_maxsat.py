"""``check --engine maxsat`` (the large-block system as weighted MaxSAT) agrees with explicit and smt, or says why
not."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.csp import load_model, parse_model
from gravitas_smt.encode import block_maxsat
from gravitas_smt.encode.block_maxsat import block_steps, check_runs, tightened
from gravitas_smt.encode.query import compile_query
from gravitas_smt.encode.task_maxsat import NotApplicable, TaskMaxSAT
from gravitas_smt.errors import InternalError, ModelError
from gravitas_smt.gtn import to_csp
from gravitas_smt.gtn.pipeline import gtn_model
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_roundtrip import gtns

ROOT = Path(__file__).resolve().parents[2]


def _agree(model, index: int, smt: bool = False) -> None:
    a = model.assertions[index]
    got = check(model, a, engine="maxsat", timeout=60)
    want = check(model, a, engine="explicit")
    assert (got.verdict, got.value) == (want.verdict, want.value), (a.text, got.reason)
    assert got.reason is None
    if got.value is not None or got.verdict is Verdict.NOT_VALID:  # an optimum or "no state": under the bound
        assert got.stats.bound is not None
    if smt:
        other = check(model, a, engine="smt", timeout=60)
        assert (other.verdict, other.value) == (got.verdict, got.value)
    if got.witness is not None:
        q = compile_query(model, a)
        assert replay(q.ts, got.witness).ok


@pytest.mark.parametrize(("name", "index"), [("coins.csp", 0), ("coins.csp", 1), ("coins.csp", 2),
                                             ("auv_obstacle.csp", 2)])
def test_bundled_models_agree_with_explicit_and_smt(name, index):
    _agree(load_model(ROOT / "examples" / "csp" / name), index, smt=True)


@pytest.mark.parametrize(("n", "seed"), [(2, 0), (3, 1)])
def test_pipeline_csp_agrees_with_the_oracle_and_smt(n, seed):
    model = parse_model(to_csp(family.pipeline(n, seed)))
    got = check(model, 0, engine="maxsat", timeout=60)
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, oracle(family.instance(n, seed))[0], None)
    smt = check(model, 0, engine="smt", timeout=60)
    assert smt.value == got.value
    # one block step per task execution: the horizon is the tasks' bound plus the template's first choice
    assert got.stats.horizon <= 2 + 2 + n + 1 + 1 + 1 + 1


@pytest.mark.slow
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(3, 5), seed=st.integers(0, 1000), search=st.booleans())
def test_pipeline_csp_agrees_with_the_oracle_random(n, seed, search):
    model = parse_model(to_csp(family.pipeline(n, seed)))
    a = model.assertions[0]
    got = block_maxsat.check_model(model, a, timeout=120, search=search)
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, oracle(family.instance(n, seed))[0], None)


def _random_agrees(g) -> None:
    model = gtn_model(g)
    a = model.assertions[0]
    try:
        got = check(model, a, engine="maxsat", timeout=60)
    except NotApplicable:
        assume(False)
    except ModelError:
        with pytest.raises(ModelError):
            check(model, a, engine="explicit")
        return
    want = check(model, a, engine="explicit")
    _bound_holds(model)
    if got.reason is not None:  # no complete bound: the best within k is at most the optimum
        assume(want.verdict is Verdict.VALID and got.verdict is Verdict.VALID)
        assert got.value <= want.value
        return
    assert (got.verdict, got.value) == (want.verdict, want.value)


def _bound_holds(model) -> None:
    """The horizon the leaf bounds give (or the ranking bound) admits no run one step longer."""
    q = compile_query(model, model.assertions[0])
    steps = tightened(TaskMaxSAT(block_steps(q.ts, q.goal, q.objective, q.sense), unroll=False))
    if steps.complete:
        check_runs(steps)  # an InternalError if the bound is wrong


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(gtns())
def test_random_gtn_models_agree_with_explicit_quick(g):
    _random_agrees(g)


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(gtns())
def test_random_gtn_models_agree_with_explicit(g):
    _random_agrees(g)


@pytest.mark.parametrize("method", ["lsu", "rc2"])
def test_the_linear_search_and_rc2_agree_without_the_certificate(method):
    model = parse_model(to_csp(family.pipeline(2, 1)))
    r = check(model, 0, engine="maxsat", method=method, certificate=False)
    assert (r.value, r.reason) == (oracle(family.instance(2, 1))[0], None)
    assert ("rc2" in r.stats.search) is (method == "rc2")


def test_min_is_max_of_the_negation_and_plain_reaches_needs_no_objective():
    model = load_model(ROOT / "examples" / "csp" / "coins.csp")
    lo, hi, plain = (check(model, i, engine="maxsat") for i in range(3))
    assert (lo.value, hi.value, plain.value) == (2, 7, None)
    assert plain.verdict is Verdict.VALID and plain.witness


# ---------------------------------------------------------------- outside the fragment
@pytest.mark.parametrize(("name", "index", "why"), [
    ("auv_energy.csp", 0, "Λ is not a sum of per-execution terms"),
    ("auv_energy.csp", 2, "energy has a declared range"),
    ("auv_mission.csp", 0, "visited is written and has no declared range"),
])
def test_a_model_outside_the_fragment_says_why(name, index, why):
    model = load_model(ROOT / "examples" / "csp" / name)
    with pytest.raises(NotApplicable, match=why):
        check(model, index, engine="maxsat")


def test_an_objective_that_is_an_expression_is_refused():
    model = parse_model("var x:{0..3} = 0;\nP() = [x < 3] a{x = x + 1} -> P();\n"
                        "#assert P() reaches x == 3 with max(x + 1);")
    with pytest.raises(NotApplicable, match="not a variable"):
        check(model, 0, engine="maxsat")


def test_a_reachable_fault_is_the_model_error_with_its_trace():
    model = parse_model("var x:{0..2} = 0;\nvar y = 0;\nP() = a{x = x + 1; y += 1} -> P();\n"
                        "#assert P() reaches x == 2 with max(y);")
    with pytest.raises(ModelError) as first:
        check(model, 0, engine="explicit")
    with pytest.raises(ModelError) as exc:
        check(model, 0, engine="maxsat", max_horizon=6)
    assert exc.value.trace == first.value.trace == ("a", "a")  # the run before the faulting step, as explicit
    assert str(exc.value) == str(first.value)


def test_the_fault_check_finds_the_earliest_fault_and_the_run_before_it():
    # R2 of the fourth audit: the solver's model was any fault's, and its steps after the fault free (8 events
    # where n < 5 allows 5); now the earliest block step that faults, the trace up to it, the run before it
    # replaying on the model
    model = parse_model("var x0:{0..3} = 1;\nvar n:{0..9} = 0;\nvar L = 0;\n"
                        "P() = [n < 5] ev0{n = n + 1; x0 = ((x0 + n) % 5) % 4; L += 9;} -> P() [] [n < 5] "
                        "ev1{n = n + 1; x0 = x0 * 2 % 7; L += 2;} -> P();\n#assert P() reaches n == 9 with max(L);")
    q = compile_query(model, model.assertions[0])
    steps = block_steps(q.ts, q.goal, q.objective, q.sense)
    with pytest.raises(ModelError) as exc:
        check_runs(steps)
    e = exc.value
    assert e.fault_step == 1 and len(e.trace) == len(e.before) + 1 == 2
    assert replay(q.ts, e.before).ok


# ---------------------------------------------------------------- the plan-length bound
def _pipeline_steps(n: int, seed: int):
    model = parse_model(to_csp(family.pipeline(n, seed)))
    q = compile_query(model, model.assertions[0])
    steps = block_steps(q.ts, q.goal, q.objective, q.sense)
    return tightened(TaskMaxSAT(steps, unroll=False))


def test_a_wrong_plan_length_bound_is_caught():
    steps = _pipeline_steps(2, 0)
    assert steps.complete
    check_runs(steps)  # the bound holds: no run one step longer
    # tau, dive, inspect(1), surface, transmit, recover: a run of 6 block steps, so 5 is wrong
    with pytest.raises(InternalError, match="bound 5 is wrong"):
        check_runs(replace(steps, horizon=5))


def test_a_wrong_bound_in_the_engine_is_caught(monkeypatch):
    model = parse_model(to_csp(family.pipeline(2, 0)))
    real = block_maxsat.tightened
    monkeypatch.setattr(block_maxsat, "tightened", lambda enc: replace(real(enc), horizon=5))
    with pytest.raises(InternalError, match="is wrong"):
        check(model, 0, engine="maxsat", certificate=False)  # the SAT certificate would need no bound
    unchecked = block_maxsat.check_model(model, model.assertions[0], verify=False, search=False)
    assert unchecked.verdict is Verdict.VALID  # unchecked, it would answer


def test_the_sat_certificate_proves_the_pipeline_over_one_block_step():
    model = parse_model(to_csp(family.pipeline(3, 2)))
    r = check(model, 0, engine="maxsat")
    assert r.stats.search == block_maxsat.SAT_CERTIFICATE and r.stats.bound == 1
    assert r.value == oracle(family.instance(3, 2))[0] and r.reason is None
    without = check(model, 0, engine="maxsat", certificate=False)
    assert without.value == r.value and without.stats.bound == without.stats.horizon > 1


def test_leaf_bounds_cut_the_ranking_bound_of_the_pipeline():
    steps = _pipeline_steps(4, 0)
    assert steps.complete and "counter inspected[1]" in steps.bound_reason and "(the ranking bound: 14)" in \
        steps.bound_reason
    assert steps.horizon == 12


def test_without_a_proven_bound_the_answer_is_the_best_within_k():
    model = parse_model(to_csp(family.pipeline(2, 0)))
    r = check(model, 0, engine="maxsat", max_horizon=3, certificate=False)  # the certificate needs no horizon
    assert r.stats.bound is None and "within 3 block steps" in r.reason
    assert r.verdict in (Verdict.VALID, Verdict.INCONCLUSIVE)
