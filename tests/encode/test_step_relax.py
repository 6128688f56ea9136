"""The execution-count relaxation: never below a run's Λ (exhaustive runs), and a too-tight one caught."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from gravitas_smt.encode import step_relax
from gravitas_smt.encode.step_relax import task_relaxation
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.errors import GravitasError
from gravitas_smt.gtn.semantics import _Steps
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_roundtrip import gtns


def best_per_box(prob, max_len: int) -> dict[tuple, int]:
    """Every fault-free attempt up to ``max_len`` steps: the best Λ per (counts, resets' way in)."""
    g, aut = prob.gtn, prob.automaton
    steps = _Steps(g)
    lam = steps.layout[g.objective].offset
    rel = task_relaxation(prob)
    resets = set(rel.resets())
    out: dict[tuple, int] = {}

    def way(a: str, v) -> tuple:
        for sg in rel.ways(a):
            if all(v[steps.layout[n].offset + k] == x for (n, k), x in sg.items()):
                return tuple(sorted(sg.items()))
        raise AssertionError(f"{a} ran with a valuation none of its ways has")

    def go(q, v, counts: dict, ways: dict, depth: int) -> None:
        key = (tuple(sorted(counts.items())), tuple(sorted(ways.items())))
        out[key] = max(out.get(key, v[lam]), v[lam])
        if depth == max_len:
            return
        for e in aut.successors(q):
            u = v
            try:
                for t in e.tasks:
                    u = steps.fire(g.tasks[t], u) if u is not None else None
            except GravitasError:  # a fault: no run goes on from it
                continue
            if u is None:
                continue
            w = dict(ways)
            if e.task in resets and counts.get(e.task, 0) == 0:
                w[e.task] = way(e.task, v)
            go(e.dst, u, {**counts, e.task: counts.get(e.task, 0) + 1}, w, depth + 1)

    go(aut.initial, steps.layout.initial(), {}, {}, 0)
    return out


def violations(prob, max_len: int) -> list:
    """The boxes (a run's exact counts, its resets' ways; and the same counts as upper bounds only)
    where the bound is below the best Λ of the runs in them."""
    rel = task_relaxation(prob)
    hi0 = {a: prob.bound.executions.get(a) for a in rel.actions}
    bad = []
    for (counts, ways), lam in best_per_box(prob, max_len).items():
        n = {a: 0 for a in rel.actions} | dict(counts)
        if rel.bound(n, n) < lam:
            bad.append(("exact", counts, lam, rel.bound(n, n)))
        once = {a: n[a] for a, h in hi0.items() if h == 1}
        if rel.bound({}, {**hi0, **once}) < lam:
            bad.append(("once fixed", counts, lam))
        if ways and rel.bound(n, n, {a: dict(s) for a, s in ways}) < lam:
            bad.append(("way in", counts, ways, lam))
    return bad


def test_the_bound_holds_on_every_run_of_a_one_segment_pipeline():
    prob = task_problem(family.pipeline(1, 1))
    assert violations(prob, prob.horizon) == []


@pytest.mark.slow
def test_the_bound_holds_on_every_run_of_a_two_segment_pipeline():
    prob = task_problem(family.pipeline(2, 1))
    assert violations(prob, prob.horizon) == []


def test_the_root_bound_is_at_least_the_optimum_and_finite():
    inst = family.instance(2, 0)
    prob = task_problem(family.pipeline(2, 0))
    rel = task_relaxation(prob)
    ub = rel.bound({}, dict(prob.bound.executions))
    assert oracle(inst)[0] <= ub < float("inf")
    assert rel.resets() == ["dock"]


def test_a_too_tight_bound_is_caught(monkeypatch):
    # a plausible slip: the initial value of a cell never counted as a way in
    monkeypatch.setattr(step_relax.StepRelaxation, "_init_possible", lambda self, a, c, active, lo: False)
    prob = task_problem(family.pipeline(1, 1))
    assert violations(prob, prob.horizon)


def test_the_suffix_cut_is_integral_and_holds_at_the_start():
    prob = task_problem(family.pipeline(2, 2))
    rel = task_relaxation(prob)
    hi = dict(prob.bound.executions)
    den, m, coef = rel.cut(hi)
    assert den >= 1 and all(isinstance(x, int) for x in (*m.values(), *coef.values()))
    start = {r: prob.gtn.decl(r[0]).init[r[1]] - rel.floor[r] for r in m}
    at_start = sum(m[r] * start[r] for r in m) + sum(max(0, c) * hi[a] for a, c in coef.items())
    assert oracle(family.instance(2, 2))[0] * den <= at_start


def _check_random(g) -> None:
    try:
        prob = task_problem(g, None)
    except GravitasError:
        prob = task_problem(g, 3)
    assume(prob.horizon <= 5)
    assert violations(prob, prob.horizon) == []


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_the_bound_holds_on_random_gtns_quick(g):
    _check_random(g)


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_the_bound_holds_on_random_gtns(g):
    _check_random(g)
