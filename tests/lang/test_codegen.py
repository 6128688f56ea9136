"""The generated closures (lang/codegen.py) agree with the reference interpreter (lang/interp.py)."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.errors import ModelError
from gravitas_smt.lang.ast import (
    Assign,
    Binary,
    Block,
    Cond,
    Const,
    Fold,
    If,
    Index,
    Local,
    Name,
    Op,
    Unary,
    While,
)
from gravitas_smt.lang.codegen import compile_block, compile_expr, compile_guard
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, RangeViolation, evaluate, execute
from tests._twins import slow_twin

LAYOUT = Layout(
    [
        VarDecl("x", (3,), lo=-20, hi=20),
        VarDecl("y", (-2,)),
        VarDecl("a", (1, 0, 4), shape=(3,), lo=0, hi=9),
        VarDecl("m", (1, 2, 3, 4), shape=(2, 2)),
        VarDecl("b", (True,), is_bool=True),
    ]
)
ENV = Env(LAYOUT, consts={"K": 2, "T": (5, 6, 7)}, funcs={"twice": lambda v: 2 * v})

ints = st.integers(-6, 6)
leaf = st.one_of(
    ints.map(Const),
    st.sampled_from(["x", "y", "K"]).map(Name),
    st.builds(lambda i: Index(Name("a"), Const(i)), st.integers(-1, 3)),
    st.builds(lambda i, j: Index(Index(Name("m"), Const(i)), Const(j)), st.integers(0, 2), st.integers(0, 1)),
    st.builds(lambda i: Index(Name("T"), Const(i)), st.integers(0, 3)),
)
ARITH = [Op.ADD, Op.SUB, Op.MUL, Op.DIV, Op.MOD]
CMP = [Op.EQ, Op.NE, Op.LT, Op.LE, Op.GT, Op.GE]


def _extend(children):
    num = st.one_of(
        st.builds(Binary, st.sampled_from(ARITH), children, children),
        st.builds(lambda e: Unary(Op.NEG, e), children),
        st.builds(lambda e: Index(Name("a"), e), children),
    )
    boolean = st.one_of(
        st.builds(Binary, st.sampled_from(CMP), children, children),
        st.builds(Binary, st.sampled_from([Op.AND, Op.OR, Op.XOR, Op.IMPLIES]), children, children),
        st.builds(lambda e: Unary(Op.NOT, e), children),
    )
    return st.one_of(
        num,
        boolean,
        st.builds(Cond, children, children, children),
        st.builds(lambda e: Fold(Op.ADD, "i", Const(0), Const(2), Binary(Op.MUL, Name("i"), e)), children),
        st.builds(lambda e: Fold(Op.AND, "i", Const(0), Const(2), Binary(Op.LT, Name("i"), e)), children),
    )


exprs = st.recursive(leaf, _extend, max_leaves=8)


def outcome(f):
    try:
        return ("ok", f())
    except RangeViolation:
        return ("range",)
    except ModelError:
        return ("model",)
    except ZeroDivisionError:
        return ("model",)


VALUES = LAYOUT.initial()


@settings(max_examples=120, deadline=None)
@given(exprs)
def test_expressions_agree(e):
    ref = outcome(lambda: evaluate(e, ENV, VALUES))
    got = outcome(lambda: compile_expr(e, ENV)(VALUES))
    assert got == ref
    if ref[0] == "ok":
        assert type(got[1]) is type(ref[1])


test_expressions_agree_many = slow_twin(test_expressions_agree, max_examples=300)


#: the operands of statements, smaller: the expressions themselves are tested above
operands = st.recursive(leaf, _extend, max_leaves=3)
targets = st.one_of(
    st.just(Name("x")),
    st.just(Name("y")),
    st.builds(lambda i: Index(Name("a"), Const(i)), st.integers(-1, 3)),
    st.builds(lambda i: Index(Index(Name("m"), Const(i)), Const(1)), st.integers(0, 2)),
    st.builds(lambda e: Index(Name("a"), e), operands),
)
assigns = st.builds(Assign, targets, st.sampled_from(["=", "+=", "-=", "*=", "/=", "%="]), operands)


def _stmts(children):
    return st.one_of(
        st.builds(
            lambda t, a, b: If(t, Block(tuple(a)), Block(tuple(b))),
            operands,
            st.lists(children, max_size=2),
            st.lists(children, max_size=2),
        ),
        st.builds(lambda body: Block(tuple(body)), st.lists(children, max_size=3)),
    )


stmts = st.recursive(assigns, _stmts, max_leaves=6)


blocks = st.lists(stmts, min_size=1, max_size=4)


@settings(max_examples=40, deadline=None)
@given(blocks)
def test_blocks_agree(body):
    _blocks_agree(body)


test_blocks_agree_many = slow_twin(test_blocks_agree, max_examples=250)


def _blocks_agree(body):
    block = Block(tuple(body))

    def ref():
        v = list(VALUES)
        execute(block, ENV, v)
        return tuple(v)

    fn = compile_block(block, ENV)
    assert outcome(ref) == outcome(lambda: fn(VALUES))


def test_loops_locals_and_calls():
    block = Block(
        (
            Local("s", Const(0)),
            Local("arr", None, (Const(3),)),
            While(
                Binary(Op.LT, Name("s"), Const(3)),
                Block((Assign(Index(Name("arr"), Name("s")), "=", Name("s")), Assign(Name("s"), "+=", Const(1)))),
            ),
            Assign(Name("x"), "=", Binary(Op.ADD, Index(Name("arr"), Const(2)), Name("s"))),
        )
    )
    v = list(VALUES)
    execute(block, ENV, v)
    assert compile_block(block, ENV)(VALUES) == tuple(v) and v[0] == 5
    from gravitas_smt.lang.ast import Call

    e = Call("twice", (Name("x"),))
    assert compile_expr(e, ENV)(VALUES) == evaluate(e, ENV, VALUES) == 6


def test_range_violation_is_raised_by_both():
    block = Block((Assign(Name("x"), "=", Const(21)),))
    with pytest.raises(RangeViolation):
        execute(block, ENV, list(VALUES))
    with pytest.raises(RangeViolation, match="outside its range"):
        compile_block(block, ENV)(VALUES)


def test_guards_compile_to_none_when_empty():
    assert compile_guard([], ENV) is None
    assert compile_guard([Binary(Op.GT, Name("x"), Const(1)), Name("b")], ENV)(VALUES) is True
