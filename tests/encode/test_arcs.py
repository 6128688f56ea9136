"""The arc (assignment) relaxation (encode/arcs.py): found generically, and never changes an answer."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.encode.arcs import analyse_arcs
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.lang.ast import Name
from gravitas_smt.result import Verdict
from gravitas_smt.ts.gains import NoBound
from gravitas_smt.ts.system import Location, TransitionSystem
from tests._twins import slow_twin
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle

from .test_bmc import assert_agrees_with_explicit, goals
from .test_certificate import _pipeline, tasks
from .test_unroll import ENV, LAYOUT, edges


def test_the_position_of_the_pipeline_is_found():
    _, _, bs, goal, obj = _pipeline(3, 0)
    a = analyse_arcs(bs, goal, obj, "max")
    assert a.pos == ("pos", 0) and a.init_pos == 0
    inspect = {i: e.trace for i, e in enumerate(bs.edges) if any(t.startswith("inspect.") for t in e.trace)}
    assert {a.writes[i] for i in inspect} == {1, 2, 3}
    assert all(i in a.once for i in inspect)  # once-flags: inspected[k]
    for i, trace in inspect.items():  # inspecting k never starts from k (the projections know inspected[k])
        k = int(next(t for t in trace if t.startswith("inspect.")).split(".")[1])
        assert k not in a.tabled[i] and a.tabled[i]
    assert [b[0] for b in a.budgets] == ["energy", "time"]


def test_no_position_is_no_bound():
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"),), ())
    with pytest.raises(NoBound):
        analyse_arcs(ts, None, Name("x"), "max")


# one segment fast (its inspection tabled as each of two would be); the former 2-segment case slow
@pytest.mark.parametrize(("n", "seed"), [(1, 0), pytest.param(2, 0, marks=pytest.mark.slow),
                                         pytest.param(3, 1, marks=pytest.mark.slow)])
def test_arcs_keep_the_pipeline_optimum(n, seed):
    _, ts, _, goal, obj = _pipeline(n, seed)
    got = bmc_reaches(ts, goal, obj, "max", arcs=True, certificate=False, timeout=120)
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, oracle(family.instance(n, seed))[0], None)
    assert got.stats.extra["arcs"].startswith("pos:")


def test_a_too_tight_arc_gain_is_caught():
    """Each inspection's gain tabled 30 lower: the constraints cut the optimum (so the agreement tests can fail).
    One segment suffices (its inspection tabled and cut as each of two would be), at half the solver time."""
    _, ts, bs, goal, obj = _pipeline(1, 0)
    a = analyse_arcs(bs, goal, obj, "max")
    tight = dataclasses.replace(a, tabled={e: {q: (row[0] - 30, *row[1:]) for q, row in t.items()}
                                           for e, t in a.tabled.items()})
    import gravitas_smt.encode.bmc as bmc

    real = bmc.analyse_arcs
    bmc.analyse_arcs = lambda *args: tight
    try:
        got = bmc_reaches(ts, goal, obj, "max", arcs=True, certificate=False, timeout=120)
    finally:
        bmc.analyse_arcs = real
    assert got.value is None or got.value < oracle(family.instance(1, 0))[0]


@settings(max_examples=5, deadline=None)
@given(st.lists(st.one_of(edges, tasks), min_size=1, max_size=4), goals, st.sampled_from(["max", "min"]))
def test_random_systems_agree_with_arcs(es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, arcs=True, certificate=False)


test_random_systems_agree_with_arcs_many = slow_twin(test_random_systems_agree_with_arcs, max_examples=30)
