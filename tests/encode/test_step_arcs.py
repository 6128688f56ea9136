"""The arc relaxation: every row holds on every fault-free run (exhaustive), a too-tight one is caught,
and the optimum with the rows in the unrolling is the optimum without them."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings

from gravitas_smt.encode import step_arcs
from gravitas_smt.encode.step_arcs import task_arcs
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import GravitasError
from gravitas_smt.gtn.semantics import _Steps
from tests._twins import slow_twin
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_roundtrip import gtns


def runs(prob, max_len: int):
    """Every fault-free attempt up to ``max_len`` steps: ``(executions [(task, state before)], final state)``."""
    g, aut = prob.gtn, prob.automaton
    steps = _Steps(g)

    def go(q, v, done, depth):
        yield done, v
        if depth == max_len:
            return
        for e in aut.successors(q):
            u = v
            try:
                for t in e.tasks:
                    u = steps.fire(g.tasks[t], u) if u is not None else None
            except GravitasError:  # a fault: no run goes on from it
                continue
            if u is not None:
                yield from go(e.dst, u, [*done, (e.task, v)], depth + 1)

    return steps, go(aut.initial, steps.layout.initial(), [], 0)


def key_values(arcs, steps, lam0, done, end) -> dict:
    """The keys of the rows (``n``, ``x``, ``end``, ``lam``) counted on one run."""
    def at(v, cells):
        return tuple(v[steps.layout[n].offset + k] for n, k in cells)

    val: dict = {("lam",): steps.value(arcs.rel.an.objective, end) - lam0}
    for a, v in done:
        val[("n", a)] = val.get(("n", a), 0) + 1
        for ac in arcs.cells:
            sigma = at(v, ac.cells)
            if a in ac.writers:
                key = sigma
            elif a in ac.readers:
                pattern = ac.readers[a][0]
                key = tuple(None if p is None else s for s, p in zip(sigma, pattern, strict=True))
            else:
                continue
            k = ("x", ac.cells, a, key)
            val[k] = val.get(k, 0) + 1
    for ac in arcs.cells:
        val[("end", ac.cells, at(end, ac.cells))] = 1
    return val


def violations(prob, max_len: int) -> list:
    """The rows some fault-free run of at most ``max_len`` steps breaks (with the run)."""
    arcs = task_arcs(prob)
    if not arcs.ok:
        return []
    hi = {a: min(prob.bound.executions.get(a) or max_len, max_len) for a in arcs.actions}
    rows = arcs.rows(hi)
    steps, all_runs = runs(prob, max_len)
    lam0 = steps.value(prob.gtn.objective, steps.layout.initial())
    bad = []
    for done, end in all_runs:
        val = key_values(arcs, steps, lam0, done, end)
        assert set(val) <= set(arcs.variables())  # the run names only keys the rows know
        bad += [(r, [a for a, _ in done]) for r in rows if not r.holds(val)]
    return bad


def test_the_rows_hold_on_every_run_of_a_two_segment_pipeline():
    prob = task_problem(family.pipeline(2, 1))
    arcs = task_arcs(prob)
    assert arcs.ok and arcs.reason == "arcs over pos, docked"
    assert violations(prob, prob.horizon) == []


@pytest.mark.slow
def test_the_rows_hold_on_every_run_of_a_three_segment_pipeline():
    prob = task_problem(family.pipeline(3, 2))
    assert violations(prob, prob.horizon) == []


def test_the_arc_bound_is_at_least_the_optimum():
    # the rows' LP value as Z3's Optimize computes it over the rows alone
    import z3

    inst, prob = family.instance(3, 0), task_problem(family.pipeline(3, 0))
    arcs = task_arcs(prob)
    hi = {a: min(prob.bound.executions[a], prob.horizon) for a in arcs.actions}
    var = {k: z3.Real(str(k)) for k in arcs.variables()}
    opt = z3.Optimize()
    opt.add([v >= 0 for k, v in var.items() if k != ("lam",)])
    for r in arcs.rows(hi):
        lhs = z3.Sum([c * var[k] for k, c in r.coef])
        opt.add(lhs <= r.rhs if r.sense == "<=" else lhs == r.rhs)
    h = opt.maximize(var[("lam",)])
    assert opt.check() == z3.sat
    assert oracle(inst)[0] <= h.value().as_fraction()


@pytest.mark.parametrize("slip", ["gain", "visit"])
def test_a_too_tight_relaxation_is_caught(monkeypatch, slip):
    if slip == "gain":  # one less gain per execution than the task really has
        per_key = step_arcs.StepArcs._per_key

        def lower(self, a, f, pick):
            out = per_key(self, a, f, pick)
            return {k: (v - 1 if isinstance(v, int) else v) for k, v in out.items()}

        monkeypatch.setattr(step_arcs.StepArcs, "_per_key", lower)
    else:  # the initial value not counted as a visit of a once-only writer
        flow = step_arcs.StepArcs._flow

        def no_init(self, ac, hi):
            return [r if not (r.sense == "<=" and r.rhs == 1 and r.coef[0][0][0] == "x") else
                    step_arcs.Row(r.coef, "<=", 0) for r in flow(self, ac, hi)]

        monkeypatch.setattr(step_arcs.StepArcs, "_flow", no_init)
    prob = task_problem(family.pipeline(2, 1))
    assert violations(prob, prob.horizon)


# one segment fast (its inspection tabled as each of two would be); the former 2-segment case slow
@pytest.mark.parametrize(("n", "seed"), [(1, 0), pytest.param(2, 0, marks=pytest.mark.slow),
                                         pytest.param(3, 1, marks=pytest.mark.slow)])
def test_the_optimum_with_arc_rows_is_the_oracle(n, seed):
    prob = task_problem(family.pipeline(n, seed))
    for solver in ("fd", "lia"):
        best, proven, _ = TaskSMT(prob, arcs=True, solver=solver).solve()
        assert proven and best[1] == oracle(family.instance(n, seed))[0]


def small_problem(g):
    """The task problem of a random GTN (its proven bound, else horizon 3), kept to horizons small enough to
    enumerate every run."""
    try:
        prob = task_problem(g, None)
    except GravitasError:
        prob = task_problem(g, 3)
    assume(prob.horizon <= 5)
    return prob


def _same_optimum(g) -> None:
    prob = small_problem(g)
    assert violations(prob, prob.horizon) == []
    base = TaskSMT(prob, window=False, solver="lia").solve()
    with_arcs = TaskSMT(prob, window=False, arcs=True).solve()
    assert base[1] and with_arcs[1]
    assert (base[0] and base[0][1]) == (with_arcs[0] and with_arcs[0][1])


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_random_gtns_keep_their_optimum_with_arc_rows_quick(g):
    _same_optimum(g)


test_random_gtns_keep_their_optimum_with_arc_rows = slow_twin(
    test_random_gtns_keep_their_optimum_with_arc_rows_quick,
    max_examples=60,
    name="test_random_gtns_keep_their_optimum_with_arc_rows",
)
