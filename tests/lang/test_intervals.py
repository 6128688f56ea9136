"""The interval walker of ``lang/intervals``: one walker for the declared ranges and for a step's ranges.

Both valuations (:func:`~gravitas_smt.lang.intervals.interval`, by declarations; the per-step
ranges of :mod:`gravitas_smt.encode.ranges`) are the one :class:`IntervalWalker` with their own
name and index lookups, so a law checked here holds for both: every concrete value the
interpreter gives lies in the interval (property test on random well-typed expressions and
states). Regression (issue 12, item 5, the twin walkers): ``&``, ``|`` and ``^`` on integers
answered ``(0, 1)`` from the declarations (``5 | 2`` is 7) and None from the ranges; now both
say unknown unless both operands lie in ``0..1``.
"""

from __future__ import annotations

from functools import cache

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.encode.ranges import IntervalState
from gravitas_smt.errors import GravitasError
from gravitas_smt.lang.ast import Binary, Call, Cond, Const, Index, Name, Op, Unary
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate
from gravitas_smt.lang.intervals import IntervalWalker, interval
from gravitas_smt.lang.walk import nodes
from tests._twins import slow_twin

LAYOUT = Layout([
    VarDecl("x", (0,), lo=-3, hi=5),
    VarDecl("y", (0,), lo=0, hi=1),
    VarDecl("z", (0,), lo=-40, hi=40),
    VarDecl("a", (0, 0, 0), shape=(3,), lo=-2, hi=9),
    VarDecl("b", (False,), is_bool=True),
    VarDecl("flags", (False, False), shape=(2,), is_bool=True),
])  # fmt: skip
ENV = Env(LAYOUT, consts={"K": 6, "tab": (4, -2, 7), "grid": ((1, 2), (-5, 3))}, bound={"p": 2})
INTS = ("x", "y", "z")


def _env_of(lay: Layout) -> Env:
    return Env(lay, ENV.consts, ENV.funcs, ENV.bound)


# ------------------------------------------------------------ random well-typed expressions and states
_ARITH = st.sampled_from([Op.ADD, Op.SUB, Op.MUL, Op.DIV, Op.MOD, Op.BAND, Op.BOR, Op.XOR])
_COMPARE = st.sampled_from([Op.EQ, Op.NE, Op.LT, Op.LE, Op.GT, Op.GE])
_LOGIC = st.sampled_from([Op.AND, Op.OR, Op.IMPLIES, Op.XOR, Op.BAND, Op.BOR])
@cache
def _exprs(depth: int):
    """(integer, boolean) expressions at most ``depth`` operators deep."""
    ints = st.one_of(st.integers(-6, 6).map(Const), st.sampled_from([*INTS, "K", "p"]).map(Name))
    bools = st.one_of(st.booleans().map(Const), st.just(Name("b")))
    if depth == 0:
        return ints, bools
    i, b = _exprs(depth - 1)
    return st.one_of(
        ints,
        st.builds(lambda e: Index(Name("a"), e), i),
        st.builds(lambda e: Index(Name("tab"), e), i),
        st.builds(lambda e, f: Index(Index(Name("grid"), e), f), i, i),
        st.builds(lambda e: Unary(Op.NEG, e), i),
        st.builds(Binary, _ARITH, i, i),
        st.builds(Cond, b, i, i),
    ), st.one_of(
        bools,
        st.builds(lambda e: Index(Name("flags"), e), i),
        st.builds(Binary, _COMPARE, i, i),
        st.builds(lambda e: Unary(Op.NOT, e), b),
        st.builds(Binary, _LOGIC, b, b),
    )


INT_EXPRS, BOOL_EXPRS = _exprs(4)
EXPRS = st.one_of(INT_EXPRS, BOOL_EXPRS)


@st.composite
def states(draw):
    """A state within the declared ranges."""
    values = []
    for d in LAYOUT.decls:
        for _ in range(d.size):
            values.append(draw(st.booleans()) if d.is_bool else draw(st.integers(d.lo, d.hi)))
    return tuple(values)


def _concrete(e, env: Env, values):
    try:
        return int(evaluate(e, env, values))
    except GravitasError:  # division by zero, an index out of bounds: no value to contain
        return None


def _contains(r, v) -> bool:
    return r is None or r[0] <= v <= r[1]


# ------------------------------------------------------------ the laws
@settings(max_examples=130, deadline=None)  # the fast tier; 400 in the slow twin below
@given(EXPRS, states())
def test_the_declared_interval_contains_every_value_the_interpreter_gives(e, values):
    v = _concrete(e, ENV, values)
    if v is not None:
        assert _contains(interval(e, ENV), v)


test_the_declared_interval_contains_every_value_the_interpreter_gives_many = slow_twin(
    test_the_declared_interval_contains_every_value_the_interpreter_gives, max_examples=400
)


@settings(max_examples=130, deadline=None)  # the fast tier; 400 in the slow twin below
@given(EXPRS, states(), st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), min_size=6, max_size=6))
def test_the_step_ranges_interval_contains_every_value_of_a_state_within_them(e, values, widths):
    """The ranges' walker (a state's own intervals, any widths around the values) is as sound."""
    vals: dict[str, list] = {}
    k = 0
    for d in LAYOUT.decls:
        cells = []
        for _ in range(d.size):
            if not d.is_bool:
                lo, hi = widths[k % len(widths)]
                cells.append((values[k] - lo, values[k] + hi))
            k += 1
        if not d.is_bool:
            vals[d.name] = cells
    v = _concrete(e, ENV, values)
    if v is not None:
        assert _contains(IntervalState(ENV, vals).value(e), v)


test_the_step_ranges_interval_contains_every_value_of_a_state_within_them_many = slow_twin(
    test_the_step_ranges_interval_contains_every_value_of_a_state_within_them, max_examples=400
)


@settings(max_examples=70, deadline=None)  # the fast tier; 200 in the slow twin below
@given(INT_EXPRS, states())
def test_the_two_valuations_agree_where_the_ranges_are_the_declared_ones(e, values):
    """Same walker: a step's ranges equal to the declarations answer as the declarations do, but
    for what only the ranges know (an element's offsets within bounds, a table's elements)."""
    vals = {d.name: [(d.lo, d.hi)] * d.size for d in LAYOUT.decls if not d.is_bool}
    if not any(type(n) is Index for n in nodes(e)):
        assert IntervalState(ENV, vals).value(e) == interval(e, ENV)


test_the_two_valuations_agree_where_the_ranges_are_the_declared_ones_many = slow_twin(
    test_the_two_valuations_agree_where_the_ranges_are_the_declared_ones, max_examples=200
)


# ------------------------------------------------------------ the answers that changed, and those that did not
@pytest.mark.parametrize("op", [Op.BAND, Op.BOR, Op.XOR])
def test_bitwise_on_integers_is_unknown_where_it_was_0_1(op):
    e = Binary(op, Name("x"), Const(2))  # x in -3..5: 5 | 2 == 7, -3 & 2 == 0, -3 ^ 2 == -1
    assert interval(e, ENV) is None
    assert IntervalState(ENV, {"x": [(-3, 5)], "y": [(0, 1)], "z": [(0, 0)], "a": [(0, 0)] * 3}).value(e) is None
    assert evaluate(Binary(Op.BOR, Name("x"), Const(2)), ENV, (5, 0, 0, 0, 0, 0, False, False, False)) == 7


@pytest.mark.parametrize("op", [Op.BAND, Op.BOR, Op.XOR])
def test_bitwise_on_booleans_and_on_integers_within_0_1_is_0_1(op):
    assert interval(Binary(op, Name("b"), Binary(Op.LT, Name("x"), Const(2))), ENV) == (0, 1)
    assert interval(Binary(op, Name("y"), Const(1)), ENV) == (0, 1)
    ranges = {"x": [(0, 0)], "y": [(0, 1)], "z": [(0, 0)], "a": [(0, 0)] * 3}
    assert IntervalState(ENV, ranges).value(Binary(op, Name("y"), Const(1))) == (0, 1)


def test_arithmetic_and_leaves_answer_as_before():
    assert interval(Binary(Op.SUB, Const(10), Binary(Op.MUL, Name("x"), Const(2))), ENV) == (0, 16)
    assert interval(Unary(Op.NEG, Name("z")), ENV) == (-40, 40)
    assert interval(Cond(Name("b"), Name("y"), Name("K")), ENV) == (0, 6)
    assert interval(Index(Name("a"), Name("x")), ENV) == (-2, 9)  # the declaration, whatever the index
    assert interval(Index(Index(Name("grid"), Const(0)), Const(1)), ENV) == (-5, 3)  # the whole table
    assert interval(Name("p"), ENV) == (2, 2) and interval(Name("b"), ENV) == (0, 1)
    assert interval(Binary(Op.DIV, Name("x"), Const(2)), ENV) is None
    assert interval(Call("f", (Name("x"),)), ENV) is None
    s = IntervalState(ENV, {"x": [(1, 2)], "y": [(0, 1)], "z": [(0, 0)], "a": [(5, 5), (-1, 0), (3, 3)]})
    assert s.value(Index(Name("a"), Name("x"))) == (-1, 3)  # only the elements the index reaches
    assert s.value(Index(Name("tab"), Name("x"))) == (-2, 7)
    assert s.value(Index(Name("flags"), Const(0))) == (0, 1)


def test_not_is_0_1_even_of_an_unknown_operand():
    """``!f(x)`` is a boolean: the declared walker answered None (its operand unknown), the ranges (0, 1)."""
    e = Unary(Op.NOT, Call("f", (Name("x"),)))
    assert interval(e, ENV) == (0, 1)
    assert IntervalState(ENV, {"x": [(0, 0)], "y": [(0, 1)], "z": [(0, 0)], "a": [(0, 0)] * 3}).value(e) == (0, 1)


def test_the_base_walker_knows_no_name_and_a_deep_expression_needs_no_deep_stack():
    assert IntervalWalker().run(Binary(Op.ADD, Name("x"), Const(1))) is None
    e = Const(1)
    for _ in range(5_000):
        e = Binary(Op.ADD, e, Const(1))
    assert interval(e, ENV) == (5_001, 5_001)
    assert IntervalState(ENV, {}).value(e) == (5_001, 5_001)


# ------------------------------------------------------------ the direct valuation (speed only): the walk's answers
def _walked(walker, e):
    """The explicit-stack walk's answer, bypassing the direct valuation."""
    return super(IntervalWalker, walker).run(e)


@settings(max_examples=130, deadline=None)  # the fast tier; 400 in the slow twin below
@given(EXPRS, st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3)), min_size=6, max_size=6))
def test_the_direct_valuation_answers_as_the_walk_for_both_valuations(e, widths):
    from gravitas_smt.lang.intervals import _Interval

    assert _Interval(ENV).run(e) == _walked(_Interval(ENV), e)
    vals = {d.name: [(d.lo - w[0], d.hi + w[1]) for w in widths[:d.size]] for d in LAYOUT.decls if not d.is_bool}
    s = IntervalState(ENV, vals)
    assert s.value(e) == _walked(s._walker, e)


test_the_direct_valuation_answers_as_the_walk_for_both_valuations_many = slow_twin(
    test_the_direct_valuation_answers_as_the_walk_for_both_valuations, max_examples=400
)


def test_past_the_direct_depth_the_walk_answers_and_a_generator_override_is_never_bypassed():
    from gravitas_smt.lang.intervals import DIRECT_DEPTH, _Interval

    e = Name("x")
    for _ in range(DIRECT_DEPTH + 5):  # an odd number of negations of x in -3..5
        e = Unary(Op.NEG, Binary(Op.MUL, e, Const(1)))
    assert interval(e, ENV) == (-5, 3) == _walked(_Interval(ENV), e)

    class Wider(IntervalWalker):  # a subclass that changes a node's arithmetic keeps the walk
        def Name(self, e, ctx):
            return (0, 1)

        def Unary(self, e, ctx):
            r = yield e.operand
            return None if r is None else (r[0] - 1, r[1] + 1)

    assert not Wider._direct and Wider().run(Unary(Op.NEG, Name("x"))) == (-1, 2)
