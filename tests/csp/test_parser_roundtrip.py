"""The parse-print round trip: ``parse_expr(show(e)) == e`` for random expressions (and blocks).

``show`` prints fully parenthesised CSP#. The parser never produces a negative
literal (``-5`` is ``Unary(NEG, Const(5))``) nor ``Op.IMPLIES`` (CSP# has no
such operator), so the generated trees use neither.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_block, parse_expr
from gravitas_smt.lang.ast import (
    Assign,
    Binary,
    Block,
    Call,
    Cond,
    Const,
    ExprStmt,
    Fold,
    If,
    Index,
    Local,
    Name,
    Op,
    Unary,
    While,
)
from gravitas_smt.lang.show import show, show_stmt
from tests._twins import slow_twin

NAMES = st.sampled_from(["x", "y", "a", "b", "pos", "n_1"])
BINOPS = st.sampled_from([op for op in Op if op not in (Op.IMPLIES, Op.NEG, Op.NOT)])

leaves = st.one_of(
    st.integers(min_value=0, max_value=10**6).map(Const),
    st.booleans().map(Const),
    NAMES.map(Name),
)


def _indexable(children):
    return st.recursive(
        NAMES.map(Name), lambda base: st.builds(Index, base, children), max_leaves=3
    )


def _extend(children):
    return st.one_of(
        st.builds(Unary, st.sampled_from([Op.NOT, Op.NEG]), children),
        st.builds(Binary, BINOPS, children, children),
        st.builds(Cond, children, children, children),
        st.builds(Index, _indexable(children), children),
        st.builds(
            Call, st.sampled_from(["f", "Pow", "g2"]), st.lists(children, max_size=3).map(tuple)
        ),
        st.builds(
            Fold,
            st.sampled_from([Op.AND, Op.OR]),
            st.sampled_from(["i", "j"]),
            children,
            children,
            children,
        ),
    )


exprs = st.recursive(leaves, _extend, max_leaves=25)


@settings(max_examples=60, deadline=None)
@given(exprs)
def test_parse_of_show_is_the_identity_on_expressions(e):
    assert parse_expr(show(e)) == e


test_parse_of_show_is_the_identity_on_expressions_many = slow_twin(
    test_parse_of_show_is_the_identity_on_expressions, max_examples=300
)


def _stmts(depth: int):
    targets = st.one_of(NAMES.map(Name), st.builds(Index, NAMES.map(Name), exprs))
    simple = st.one_of(
        st.builds(Assign, targets, st.sampled_from(["=", "+=", "-=", "*=", "/=", "%="]), exprs),
        st.builds(Local, NAMES, exprs),
        st.builds(lambda n, s: Local(n, None, (s,)), NAMES, exprs),
        st.builds(
            lambda f, args: ExprStmt(Call(f, tuple(args))),
            st.sampled_from(["f", "g"]),
            st.lists(exprs, max_size=2),
        ),
    )
    if depth == 0:
        return simple
    inner = st.lists(_stmts(depth - 1), max_size=3).map(lambda ss: Block(tuple(ss)))
    return st.one_of(
        simple,
        st.builds(If, exprs, inner, st.none() | inner),
        st.builds(While, exprs, inner),
    )


@settings(max_examples=16, deadline=None)
@given(st.lists(_stmts(2), max_size=4).map(lambda ss: Block(tuple(ss))))
def test_parse_of_show_is_the_identity_on_blocks(blk):
    assert parse_block(show_stmt(blk)) == blk


test_parse_of_show_is_the_identity_on_blocks_many = slow_twin(
    test_parse_of_show_is_the_identity_on_blocks, max_examples=100
)


def test_show_examples_read_back():
    e = Binary(Op.SUB, Unary(Op.NEG, Const(3)), Index(Index(Name("m"), Const(0)), Name("x")))
    assert show(e) == "((-3) - m[0][x])" and parse_expr(show(e)) == e
