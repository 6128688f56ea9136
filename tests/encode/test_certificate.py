"""The optimum proven by an inductive invariant (encode/certificate.py): the same answers, and no wrong one."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode.bmc import bmc_reaches, check_model
from gravitas_smt.encode.certificate import Certificate, certify, prove, search
from gravitas_smt.encode.potential import GainsBound, gains_bound
from gravitas_smt.gtn import to_csp
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import conj, eq
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.resources import analyse
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle

from .test_bmc import assert_agrees_with_explicit, goals
from .test_unroll import ENV, LAYOUT, edges


def _pipeline(n: int, seed: int):
    model = parse_model(to_csp(family.pipeline(n, seed)))
    a = model.assertions[0]
    ts = build_system(model, a.process, compiled=True)
    goal = resolve_conditions(a.condition, model.conditions)
    obj = resolve_conditions(a.objective, model.conditions)
    return model, ts, derive(ts, [goal, obj], blocks=True), goal, obj


@pytest.mark.parametrize(("n", "seed"), [(2, 0), (3, 1), (3, 4), (4, 2)])
def test_pipeline_optimum_is_proven_by_the_certificate(n, seed):
    model, ts, _, _, _ = _pipeline(n, seed)
    got = check_model(model, model.assertions[0], timeout=120)
    want = oracle(family.instance(n, seed))[0]
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, want, None)
    assert "inductive invariant" in got.stats.search, got.stats.extra.get("certificate")
    assert got.stats.extra["certificate"]["knapsack"] == "energy"
    assert replay(ts, got.witness).ok


def test_the_loop_still_answers_without_the_certificate():
    _, ts, _, goal, obj = _pipeline(2, 0)
    got = bmc_reaches(ts, goal, obj, "max", certificate=False)
    assert got.value == oracle(family.instance(2, 0))[0] and got.reason is None
    assert "inductive invariant" not in got.stats.search


def _parts(n: int, seed: int):
    _, ts, bs, goal, obj = _pipeline(n, seed)
    gb = gains_bound(ts, obj, goal, "max")
    assert isinstance(gb, GainsBound)
    return ts, bs, goal, obj, gb


def test_a_claimed_optimum_below_the_true_one_is_not_proven():
    ts, bs, goal, obj, gb = _parts(3, 0)
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None)
    res = analyse(ts, goal, obj, "max").resources
    assert prove(bs, gb, goal, obj, opt, inside, res, None)[0]
    ok, stats = prove(bs, gb, goal, obj, opt - 1, inside, res, None)
    assert not ok and stats["failed"].startswith("goal")


def test_dropping_a_state_of_the_invariant_is_caught():
    ts, bs, goal, obj, gb = _parts(3, 0)
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None)
    res = analyse(ts, goal, obj, "max").resources
    ok, stats = prove(bs, gb, goal, obj, opt, inside[1:], res, None)  # the initial state is the first expanded
    assert not ok and stats["failed"].startswith(("initial", "step"))


class _TooTight(GainsBound):
    """A bound that claims 40 less than the gains analysis allows: it prunes runs that beat it."""

    def __init__(self, gb: GainsBound) -> None:
        self.__dict__.update(gb.__dict__)

    def ahead(self, u, j):
        excl, gain = super().ahead(u, j)
        return excl, gain - 40

    def concrete(self, system, state):
        b = super().concrete(system, state)
        return None if b is None else b - 40


@pytest.mark.parametrize(("n", "seed"), [(3, 0), (4, 1)])
def test_a_too_tight_bound_gives_no_certificate(n, seed):
    _, bs, goal, obj, gb = _parts(n, seed)
    got = certify(bs, _TooTight(gb), goal, obj)
    want = oracle(family.instance(n, seed))[0]
    assert isinstance(got, Certificate) and got.value <= want  # a real run, not proven optimal
    assert not got.proven and got.stats["failed"].startswith(("goal", "step"))


@settings(max_examples=40, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), goals, st.sampled_from(["max", "min"]))
def test_random_systems_agree_with_the_certificate(es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


def _task(src: int, dst: int, flag: int | None, gain: int, spend: int, n: int) -> Edge:
    """A step that gains ``gain`` of x and spends ``spend`` of y (its guard keeps y >= 0), once with a flag."""
    guard = [Binary(Op.GE, Name("y"), Const(spend))]
    upd = [Assign(Name("x"), "+=" if gain >= 0 else "-=", Const(abs(gain))), Assign(Name("y"), "-=", Const(spend))]
    if flag is not None:
        guard.append(eq(Index(Name("d"), Const(flag)), False))
        upd.append(Assign(Index(Name("d"), Const(flag)), "=", Const(True)))
    return Edge(src, dst, f"t{n}", guard=conj(*guard), update=Block(tuple(upd)))


tasks = st.builds(_task, st.integers(0, 1), st.integers(0, 2), st.sampled_from([0, 1, None]), st.integers(-2, 3),
                  st.integers(0, 2), st.integers(0, 9))


@settings(max_examples=40, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=5), goals, st.sampled_from(["max", "min"]))
def test_random_task_systems_agree_with_the_certificate(es, goal, sense):
    """Once-flagged steps with gains and a budget: the kind of system the certificate is tried on."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


def test_a_knapsack_with_costs_too_high_is_caught():
    """Every item's cost tripled: the bound drops below what runs gain, and the proof fails."""
    import gravitas_smt.encode.certificate as cert

    _, bs, goal, obj, gb = _parts(4, 1)
    real = cert._knapsack

    def tight(*args):
        k = real(*args)
        k.items = [(c, a, vals, 3 * cost) for c, a, vals, cost in k.items]
        return k

    cert._knapsack = tight
    try:
        got = certify(bs, gb, goal, obj)
    finally:
        cert._knapsack = real
    assert isinstance(got, Certificate) and not got.proven
    assert got.value <= oracle(family.instance(4, 1))[0]
