"""Window dominance as a bmc hook: same optimum with and without it, nothing where nothing is proven."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

from gravitas_smt.api import load_model
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.encode.block_dominance import WindowHook, dominance_of, system_steps
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode.bmc import bmc_reaches, check_model
from gravitas_smt.gtn import to_csp
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env
from gravitas_smt.result import Verdict
from gravitas_smt.ts.system import Edge, Location, TransitionSystem

from tests.gtn.pipeline_oracle import family, optimum


def _query(model, index=None):
    a = next(x for x in model.assertions if x.objective is not None) if index is None else model.assertions[index]
    ts = build_system(model, a.process, compiled=True)
    goal = resolve_conditions(a.condition, model.conditions)
    obj = resolve_conditions(a.objective, model.conditions)
    return a, ts, goal, obj


def _both(model, a):
    off = check_model(model, a, dominance=False, certificate=False)  # the hook is on the loop's unrolling
    on = check_model(model, a, certificate=False)
    return off, on


@pytest.mark.parametrize("n,seed", [(2, 0), pytest.param(2, 1, marks=pytest.mark.slow), pytest.param(3, 0, marks=pytest.mark.slow)])
def test_pipeline_same_optimum_as_the_oracle_with_and_without(n, seed):
    inst = family.instance(n, seed)
    model = parse_model(to_csp(family.pipeline_gtn(inst)))
    a, ts, goal, obj = _query(model)
    off, on = _both(model, a)
    want = optimum(inst)[0]
    assert off.verdict is on.verdict is Verdict.VALID
    assert off.reason is None and on.reason is None  # both proven
    assert off.value == on.value == want
    assert on.stats.extra["window_dominance"] is True
    assert on.stats.extra["forbidden_windows"] > 0
    assert "window_dominance" not in off.stats.extra


def test_pipeline_forbids_windows_on_the_block_system_only_of_real_edges():
    model = parse_model(to_csp(family.pipeline_gtn(family.instance(3, 0))))
    _, ts, goal, obj = _query(model)
    bs = derive(ts, [goal, obj])
    steps = system_steps(bs)
    assert len(steps) == len(bs.edges)
    d = dominance_of(bs, goal, obj, "max")
    assert d.sound and d.forbidden
    for f in d.forbidden:  # each forbidden chain is a path of the automaton, and so is its alternative
        for chain in (f.steps, f.by):
            assert all(steps[x].dst == steps[y].src for x, y in zip(chain, chain[1:]))
        assert steps[f.steps[0]].src == steps[f.by[0]].src and steps[f.steps[-1]].dst == steps[f.by[-1]].dst


def test_auv_energy_same_answers_with_and_without():
    model = load_model(EXAMPLES / "csp" / "auv_energy.csp")
    for i, a in enumerate(model.assertions):
        if a.objective is None:
            continue
        off, on = _both(model, a)
        assert (off.verdict, off.value, off.reason) == (on.verdict, on.value, on.reason), i


def test_min_objective_and_no_resources_get_no_constraints():
    lay = Layout([VarDecl("x", (0,), lo=0, hi=4), VarDecl("y", (0,), lo=0, hi=4)])
    inc = Block((Assign(Name("x"), "+=", Const(1)),))
    sety = Block((Assign(Name("y"), "=", Name("x")),))
    ts = TransitionSystem(lay, Env(lay), (Location("P"),),
                          (Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=inc),
                           Edge(0, 0, "set", update=sety)))
    goal = Binary(Op.EQ, Name("y"), Const(3))
    # y is read by the goal in the wrong direction and x only as a bounded counter: no resource proven
    for sense in ("max", "min"):
        hook = WindowHook(goal, Name("y"), sense)
        r = bmc_reaches(ts, goal, Name("y"), sense, step_constraints=[hook], dominance=False)
        assert r.verdict is Verdict.VALID and r.value == 3
        assert not hook.used and hook.constraints == 0
    assert not dominance_of(ts, goal, Binary(Op.ADD, Name("y"), Const(0)), "max").sound



def test_api_passes_the_switch_to_the_smt_engine():
    from gravitas_smt.api import check

    model = load_model(EXAMPLES / "csp" / "auv_energy.csp")
    on, off = check(model, 0, engine="smt"), check(model, 0, engine="smt", dominance=False)
    assert on.value == off.value
    assert "window_dominance" in on.stats.extra and "window_dominance" not in off.stats.extra
