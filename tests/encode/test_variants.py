"""Every encoding variant of the unrolling (edge choice, table reads, build) gives the same answers and witnesses."""

from __future__ import annotations

from functools import cache

import pytest
import z3
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check, load_model
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.encode.unroll import BUILDS, CHOICES, Encoding, Unrolling, encoding
from gravitas_smt.encode.z3expr import TABLE_MODES
from gravitas_smt.errors import GravitasError, OptionError
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.explicit.reach import reaches
from gravitas_smt.lang.ast import TRUE, Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin

from .test_bmc import goals as bmc_goals
from .test_unroll import ENV as PLAIN_ENV
from .test_unroll import LAYOUT as PLAIN_LAYOUT
from .test_unroll import _matches_successors
from .test_unroll import edges as plain_edges

_KEPT = Encoding()
#: the encoding kept as the default, then each choice and each table mode that did not pay (see the module
#: docstring of encode/unroll.py), one option away from the default: the two options encode different parts
#: (the edge choice, the table reads), so their cross product is not swept
_ONE_AWAY = [(c, _KEPT.tables) for c in CHOICES if c != _KEPT.choice] + [
    (_KEPT.choice, t) for t in TABLE_MODES if t != _KEPT.tables
]
VARIANTS = [pytest.param(c, t, id=f"{c}-{t}") for c, t in [(_KEPT.choice, _KEPT.tables), *_ONE_AWAY]]
#: the sweeps over whole models leave the default out: test_bmc.py sweeps it over every example
UNPAID = [pytest.param(c, t, id=f"{c}-{t}") for c, t in _ONE_AWAY]
# build="substitute" gives the very formulas of build="encode" (test_substitute_builds_the_same_formulas), so
# the answers of each variant are checked with the default build only

# a model whose guards and updates read constant tables (1-D, 2-D, Bool) and a variable array
# with symbolic indices, some of which can leave the table (a fault)
TLAYOUT = Layout(
    [
        VarDecl("x", (0,), lo=0, hi=4),
        VarDecl("y", (1,), lo=-2, hi=3),
        VarDecl("a", (0, 2, 1), shape=(3,), lo=0, hi=5),
    ]
)
TENV = Env(TLAYOUT, consts={"T": (3, 1, 4, 1, 5), "M": ((0, 1, 2), (2, 0, 1)), "B": (True, False, True, True)})

_idx = st.sampled_from(
    [
        Name("x"),
        Binary(Op.ADD, Name("y"), Const(2)),
        Binary(Op.MOD, Name("x"), Const(3)),
        Binary(Op.MOD, Name("x"), Const(2)),
        Const(1),
    ]
)
_reads = st.one_of(
    st.builds(lambda i: Index(Name("T"), i), _idx),
    st.builds(lambda i, j: Index(Index(Name("M"), i), j), _idx, _idx),
    st.builds(lambda i: Index(Name("a"), i), _idx),
)
_tguards = st.one_of(
    st.just(TRUE),
    st.builds(lambda i: Index(Name("B"), i), _idx),
    st.builds(
        lambda o, r, c: Binary(o, r, Const(c)), st.sampled_from([Op.LT, Op.LE, Op.NE]), _reads, st.integers(0, 4)
    ),
)
_tupdates = st.one_of(
    st.builds(Assign, st.sampled_from(["x", "y"]).map(Name), st.just("="), _reads),
    st.builds(lambda i, r: Assign(Index(Name("a"), i), "=", r), _idx, _reads),
    st.builds(lambda i: Assign(Index(Name("a"), i), "+=", Const(1)), _idx),
)
table_edges = st.builds(
    lambda s, d, g, us, n: Edge(s, d, f"e{n}", guard=g, update=Block(tuple(us))),
    st.integers(0, 1),
    st.integers(0, 1),
    _tguards,
    st.lists(_tupdates, max_size=2),
    st.integers(0, 99),
)


@pytest.mark.parametrize(("choice", "tables"), VARIANTS)
@settings(max_examples=6, deadline=None)
@given(es=st.lists(table_edges, min_size=1, max_size=3), k=st.integers(1, 3))
def test_table_reads_match_successors(choice, tables, es, k):
    ts = TransitionSystem(TLAYOUT, TENV, (Location("A"), Location("B")), tuple(es))
    _matches_successors(Unrolling(ts, choice=choice, tables=tables), k)


test_table_reads_match_successors_many = slow_twin(test_table_reads_match_successors, max_examples=12)


@pytest.mark.parametrize(("choice", "tables"), VARIANTS)
@settings(max_examples=3, deadline=None)
@given(es=st.lists(plain_edges, min_size=1, max_size=4), k=st.integers(1, 3))
def test_plain_unrolling_matches_successors(choice, tables, es, k):
    locs = (Location("A"), Location("B"), Location("C"))
    ts = TransitionSystem(PLAIN_LAYOUT, PLAIN_ENV, locs, tuple(es))
    _matches_successors(Unrolling(ts, choice=choice, tables=tables), k)


test_plain_unrolling_matches_successors_many = slow_twin(test_plain_unrolling_matches_successors, max_examples=6)


@pytest.mark.parametrize(("choice", "tables"), VARIANTS)
@settings(max_examples=4, deadline=None)
@given(
    es=st.lists(plain_edges, min_size=1, max_size=4),
    goal=bmc_goals,
    sense=st.sampled_from([None, "max", "min"]),
)
def test_random_systems_agree(choice, tables, es, goal, sense):
    """bmc (which builds its unrollings without options) under every variant against the explicit engine."""
    ts = TransitionSystem(PLAIN_LAYOUT, PLAIN_ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    g = lambda v: evaluate(goal, PLAIN_ENV, v)  # noqa: E731
    obj = Binary(Op.ADD, Name("x"), Name("y"))
    with encoding(choice, tables):
        try:
            f = lambda v: evaluate(obj, PLAIN_ENV, v)  # noqa: E731
            want = reaches(ts, g) if sense is None else reaches_optimum(ts, g, f, sense)
        except GravitasError:
            with pytest.raises(GravitasError):
                bmc_reaches(ts, goal, obj if sense else None, sense)
            return
        got = bmc_reaches(ts, goal, obj if sense else None, sense)
    assert got.verdict is want.verdict
    assert got.value == want.value


test_random_systems_agree_many = slow_twin(test_random_systems_agree, max_examples=8)


@pytest.mark.parametrize(("choice", "tables"), VARIANTS)
@settings(max_examples=4, deadline=None)
@given(
    plain=st.lists(plain_edges, min_size=1, max_size=4),
    tabled=st.lists(table_edges, min_size=1, max_size=3),
    goal=bmc_goals,
    tguard=_tguards,
)
def test_substitute_builds_the_same_formulas(choice, tables, plain, tabled, goal, tguard):
    """Renaming one template step gives, term for term, the formulas that encoding every step gives."""
    systems = [
        TransitionSystem(PLAIN_LAYOUT, PLAIN_ENV, (Location("A"), Location("B"), Location("C")), tuple(plain)),
        TransitionSystem(TLAYOUT, TENV, (Location("A"), Location("B")), tuple(tabled)),
    ]
    for ts, prop in zip(systems, (goal, tguard), strict=True):
        for stutter in (True, False):
            a, b = (Unrolling(ts, stutter=stutter, choice=choice, tables=tables, build=x) for x in BUILDS)
            for k in range(3):
                assert z3.And(a.trans(k)).eq(z3.And(b.trans(k)))
                assert a.fault(k).eq(b.fault(k))
                assert z3.And(a.trans(k, exclude_faults=False)).eq(z3.And(b.trans(k, exclude_faults=False)))
            try:
                p = a.prop(prop, 2)
            except GravitasError:
                continue
            assert p.eq(b.prop(prop, 2))


test_substitute_builds_the_same_formulas_many = slow_twin(test_substitute_builds_the_same_formulas, max_examples=8)


def _examples(names=None):
    for path in sorted((EXAMPLES / "csp").glob("*.csp")):
        if names is not None and path.stem not in names:
            continue
        model = load_model(path)
        for i, a in enumerate(model.assertions):
            if a.kind.value == "reaches":
                yield path, i


FAST = list(_examples({"coins", "river"}))
ALL = list(_examples())


@cache
def _reference(path, index):
    """The explicit engine's answer, computed once for every variant."""
    r = check(load_model(path), index, engine="explicit")
    return r.verdict, r.value


def _agree(choice, tables, cases):
    for path, index in cases:
        with encoding(choice, tables):
            got = check(load_model(path), index, engine="smt", timeout=60)
        assert (got.verdict, got.value) == _reference(path, index), (path.name, index)
        assert got.reason is None


@pytest.mark.parametrize(("choice", "tables"), UNPAID)
def test_examples_agree(choice, tables):
    _agree(choice, tables, FAST)


@pytest.mark.slow
@pytest.mark.parametrize(("choice", "tables"), UNPAID)
def test_all_examples_agree(choice, tables):
    _agree(choice, tables, ALL)


MISSION = EXAMPLES / "missions" / "two-areas-tight.json"


@cache
def _mission_reference():
    from gravitas_smt.goals.manager import consistent
    from gravitas_smt.mission.spec import load_mission

    return consistent(load_mission(MISSION), engine="explicit", level=1).achievable


@pytest.mark.slow
@pytest.mark.parametrize(("choice", "tables"), UNPAID)
def test_mission_goals_agree(choice, tables):
    """The goals manager's joint-achievability question on a mission, smt under the variant against explicit."""
    from gravitas_smt.goals.manager import consistent
    from gravitas_smt.mission.spec import load_mission

    with encoding(choice, tables):
        got = consistent(load_mission(MISSION), engine="smt", level=1)
    assert got.achievable == _mission_reference()
    assert got.qualifier == "proven"


def test_bad_options_are_option_errors():
    ts = TransitionSystem(TLAYOUT, TENV, (Location("A"),), (Edge(0, 0, "e"),))
    with pytest.raises(OptionError, match="choice"):
        Unrolling(ts, choice="binary")
    with pytest.raises(OptionError, match="tables"):
        Unrolling(ts, tables="hash")
    with pytest.raises(OptionError, match="build"):
        Unrolling(ts, build="lazy")
    with pytest.raises(OptionError, match="tables"), encoding(tables="hash"):
        pass
    with pytest.raises(OptionError, match="build"), encoding(build="lazy"):
        pass


def test_onehot_edge_term_names_the_edge():
    """``edge(k) == i`` and ``takes(k, i)`` agree under one-hot, with and without the stutter step."""
    ts = TransitionSystem(TLAYOUT, TENV, (Location("A"),), (Edge(0, 0, "e0"), Edge(0, 0, "e1"), Edge(0, 0, "e2")))
    for stutter in (True, False):
        u = Unrolling(ts, choice="onehot", stutter=stutter)
        options = range(-1 if stutter else 0, 3)
        for i in options:
            s = z3.Solver()
            s.add(u.init(), *u.trans(0), u.takes(0, i))
            assert s.check() == z3.sat
            assert s.model().eval(u.edge(0)).as_long() == i
            assert z3.is_true(s.model().eval(u.fired(0))) == (i != -1)
