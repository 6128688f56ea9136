"""The factory's conjunction and disjunction (one constant folding for both), its plain nest, the index chain."""

from __future__ import annotations

from functools import reduce

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_expr
from gravitas_smt.lang.ast import FALSE, TRUE, Binary, Const, Index, Name, Op
from gravitas_smt.lang.build import conj, conjuncts, disj, nest
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate
from gravitas_smt.lang.subst import index_chain, nodes, target_name

VARS = ("a", "b", "c")
LAYOUT = Layout([VarDecl(v, (False,), is_bool=True) for v in VARS])
ENV = Env(LAYOUT)
parts = st.lists(st.sampled_from([TRUE, FALSE, *(Name(v) for v in VARS)]), max_size=5)


@settings(max_examples=80, deadline=None)
@given(parts, st.tuples(*(st.booleans() for _ in VARS)))
def test_conj_and_disj_mean_all_and_any(xs, values):
    vals = [evaluate(x, ENV, values) for x in xs]
    assert evaluate(conj(*xs), ENV, values) == all(vals)
    assert evaluate(disj(*xs), ENV, values) == any(vals)


@settings(max_examples=80, deadline=None)
@given(parts)
def test_constants_fold_away(xs):
    """A constant is left only where the whole is one; otherwise the names, left-nested, in their order."""
    for build, op, unit, zero in ((conj, Op.AND, TRUE, FALSE), (disj, Op.OR, FALSE, TRUE)):
        e = build(*xs)
        names = [x for x in xs if type(x) is Name]
        if zero in xs:
            assert e == zero
        elif not names:
            assert e == unit
        else:
            assert e == reduce(lambda p, q: Binary(op, p, q), names)
            assert not any(type(n) is Const for n in nodes(e))


@settings(max_examples=40, deadline=None)
@given(parts.filter(bool), st.sampled_from([Op.AND, Op.OR]))
def test_nest_keeps_every_part_as_written(xs, op):
    """No folding: the parser's enumerated fold keeps its constants and puts its span on every node."""
    span = parse_expr("a").span
    e = nest(op, xs, span)
    assert e == reduce(lambda p, q: Binary(op, p, q, span), xs)
    assert all(n.span is span for n in nodes(e) if type(n) is Binary)


def test_the_parser_unfolds_an_enumerated_fold_without_folding_constants():
    assert parse_expr("&& i:{1, 2}@(i > 0 || true)") == nest(
        Op.AND, [parse_expr("1 > 0 || true"), parse_expr("2 > 0 || true")]
    )


def test_conjuncts_undo_conj():
    assert conjuncts(conj("a", "b", conj("c", "a"))) == [Name("a"), Name("b"), Name("c"), Name("a")]
    assert conjuncts(disj("a", "b")) == [disj("a", "b")]


@given(st.lists(st.integers(0, 9), max_size=4), st.sampled_from([Name("t"), Const(3)]))
def test_index_chain_takes_an_index_chain_apart(idx, base):
    e = base
    for i in idx:
        e = Index(e, Const(i))
    got_base, got = index_chain(e)
    assert got_base == base and got == [Const(i) for i in idx]
    assert target_name(e) == ("t" if base == Name("t") else None)
