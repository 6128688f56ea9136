"""The Z3 encoder agrees with the reference interpreter on every expression and statement form."""

from __future__ import annotations

import pytest
import z3
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import z3expr
from gravitas_smt.encode.z3expr import SymState, Z3Encoder
from gravitas_smt.errors import EncodingError, GravitasError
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
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate, execute
from tests._twins import slow_twin

LAYOUT = Layout(
    [
        VarDecl("x", (0,), lo=-9, hi=9),
        VarDecl("y", (0,), lo=-9, hi=9),
        VarDecl("b", (False,), is_bool=True),
        VarDecl("a", (0, 0, 0), shape=(3,), lo=-9, hi=9),
    ]
)
ENV = Env(LAYOUT, consts={"T": (4, -7, 2), "K": 3}, funcs={"sq": lambda v: v * v})

#: bounded recursive strategies (a few leaves per term: the encoder's cases are local, and
#: generation rather than checking dominated the time of unbounded ones)
_int_leaves = st.one_of(
    st.integers(-6, 6).map(Const),
    st.sampled_from(["x", "y", "K"]).map(Name),
    st.builds(lambda v: Call("sq", (v,)), st.sampled_from(["x", "y"]).map(Name)),
)
_bool_leaves = st.one_of(st.booleans().map(Const), st.just(Name("b")))
_CMP = st.sampled_from([Op.LT, Op.LE, Op.EQ, Op.NE, Op.GT, Op.GE])
_LOGIC = st.sampled_from([Op.AND, Op.OR, Op.XOR, Op.IMPLIES])


def _compare(i):
    return st.builds(lambda o, a, b: Binary(o, a, b), _CMP, i, i)


def _bools_over(i):
    """Comparisons of ``i`` terms and constants, joined by the Boolean operators."""
    return st.recursive(
        st.one_of(_bool_leaves, _compare(i)),
        lambda b: st.one_of(
            st.builds(lambda o, x, y: Binary(o, x, y), _LOGIC, b, b), st.builds(lambda v: Unary(Op.NOT, v), b)
        ),
        max_leaves=4,
    )


def _extend_ints(i):
    return st.one_of(
        st.builds(lambda j: Index(Name("a"), j), i),
        st.builds(lambda j: Index(Name("T"), j), i),
        st.builds(
            lambda o, a, b: Binary(o, a, b),
            st.sampled_from([Op.ADD, Op.SUB, Op.MUL, Op.DIV, Op.MOD]),
            i,
            i,
        ),
        st.builds(lambda v: Unary(Op.NEG, v), i),
        # a flat condition: the Boolean structure is the business of the bools strategy
        st.builds(Cond, st.one_of(_bool_leaves, _compare(i)), i, i),
    )


ints = st.recursive(_int_leaves, _extend_ints, max_leaves=8)
bools = _bools_over(ints)
#: the operands of statements: the expressions themselves are tested above
small_ints = st.recursive(_int_leaves, _extend_ints, max_leaves=3)
small_bools = _bools_over(small_ints)
values = st.tuples(
    st.integers(-9, 9),
    st.integers(-9, 9),
    st.booleans(),
    st.lists(st.integers(-9, 9), min_size=3, max_size=3),
)


def _symbolic():
    vals = {
        "x": [z3.Int("x")],
        "y": [z3.Int("y")],
        "b": [z3.Bool("b")],
        "a": [z3.Int(f"a{i}") for i in range(3)],
    }
    return SymState(vals)


def _pin(s: z3.Solver, st0: SymState, v) -> None:
    x, y, b, a = v
    s.add(st0.vals["x"][0] == x, st0.vals["y"][0] == y, st0.vals["b"][0] == b)
    s.add(*[t == ai for t, ai in zip(st0.vals["a"], a, strict=True)])


def _flat(v):
    x, y, b, a = v
    return [x, y, b, *a]


def _check_expr(e, v):
    try:
        want = evaluate(e, ENV, _flat(v))
        ok = True
    except GravitasError:
        ok = False
    s0 = _symbolic()
    term = Z3Encoder(ENV).expr(e, s0)
    s = z3.Solver()
    _pin(s, s0, v)
    assert s.check() == z3.sat
    m = s.model()
    assert z3.is_true(m.eval(s0.fault(), model_completion=True)) == (not ok), e
    if ok:
        got = m.eval(term, model_completion=True)
        got = z3.is_true(got) if z3.is_bool(got) else got.as_long()
        assert got == want, e


#: a start state for the regressions below
_V0 = (0, 0, False, [0, 0, 0])
_ZERO_DIV = Binary(Op.DIV, Const(1), Const(0))


@settings(max_examples=50, deadline=None)
@given(ints, values)
# a fault in the branch not taken is no fault (the search rarely draws these)
@example(Cond(Const(False), _ZERO_DIV, Const(1)), _V0)
@example(Cond(Const(True), Const(1), Index(Name("T"), Const(3))), _V0)
def test_int_expressions_agree_with_interp(e, v):
    _check_expr(e, v)


test_int_expressions_agree_with_interp_many = slow_twin(test_int_expressions_agree_with_interp, max_examples=1000)


@settings(max_examples=50, deadline=None)
@given(bools, values)
# short-circuit: the right operand is not evaluated, so its fault is none
@example(Binary(Op.AND, Const(False), Binary(Op.EQ, _ZERO_DIV, Const(0))), _V0)
@example(Binary(Op.OR, Name("b"), Binary(Op.LT, Index(Name("a"), Const(-1)), Const(0))), (0, 0, True, [0, 0, 0]))
def test_bool_expressions_agree_with_interp(e, v):
    _check_expr(e, v)


test_bool_expressions_agree_with_interp_many = slow_twin(test_bool_expressions_agree_with_interp, max_examples=600)


targets = st.one_of(
    st.sampled_from(["x", "y"]).map(Name), st.builds(lambda i: Index(Name("a"), i), small_ints)
)
_simple_stmts = st.one_of(
    st.builds(Assign, targets, st.sampled_from(["=", "+=", "-=", "*=", "/=", "%="]), small_ints),
    st.builds(Assign, st.just(Name("b")), st.just("="), small_bools),
    st.builds(ExprStmt, small_ints),
)
stmts = st.recursive(
    _simple_stmts,
    lambda s: st.builds(
        lambda t, a, b: If(t, Block(tuple(a)), Block(tuple(b)) if b else None),
        small_bools,
        st.lists(s, max_size=2),
        st.lists(s, max_size=2),
    ),
    max_leaves=3,
)


def _check_block(body, v):
    block = Block(tuple(body))
    vals = _flat(v)
    try:
        execute(block, ENV, vals)
        ok = True
    except GravitasError:
        ok = False
    s0 = _symbolic()
    out = Z3Encoder(ENV).block(block, s0)
    s = z3.Solver()
    _pin(s, s0, v)
    assert s.check() == z3.sat
    m = s.model()
    assert z3.is_true(m.eval(out.fault(), model_completion=True)) == (not ok), block
    if ok:
        got = []
        for n in ("x", "y", "b", "a"):
            for t in out.vals[n]:
                r = m.eval(t, model_completion=True)
                got.append(z3.is_true(r) if z3.is_bool(r) else r.as_long())
        assert got == vals, block


blocks = st.lists(stmts, min_size=1, max_size=3)


@settings(max_examples=40, deadline=None)
@given(blocks, values)
# a fault in the branch not taken is no fault
@example([If(Name("b"), Block((Assign(Name("x"), "%=", Const(0)),)))], _V0)
@example(
    [If(Unary(Op.NOT, Name("b")), Block(()), Block((Assign(Index(Name("a"), Name("y")), "=", Const(1)),)))],
    (0, 3, False, [0, 0, 0]),
)
def test_blocks_agree_with_interp(body, v):
    _check_block(body, v)


test_blocks_agree_with_interp_many = slow_twin(test_blocks_agree_with_interp, max_examples=600)


def test_c_sharp_division_and_modulo():
    enc = Z3Encoder(ENV)
    for a in range(-7, 8):
        for b in (-3, -2, 2, 3):
            e = Binary(Op.DIV, Const(a), Const(b))
            m = Binary(Op.MOD, Const(a), Const(b))
            assert z3.simplify(enc.expr(e, _symbolic())).as_long() == evaluate(e, ENV, [0] * 6)
            assert z3.simplify(enc.expr(m, _symbolic())).as_long() == evaluate(m, ENV, [0] * 6)


def test_local_fold_and_static_while():
    body = Block(
        (
            Local("i", Const(0)),
            Local("s", Const(0)),
            While(
                Binary(Op.LT, Name("i"), Const(3)),
                Block(
                    (
                        Assign(Name("s"), "+=", Index(Name("a"), Name("i"))),
                        Assign(Name("i"), "+=", Const(1)),
                    )
                ),
            ),
            Assign(
                Name("x"),
                "=",
                Binary(
                    Op.ADD,
                    Name("s"),
                    Fold(Op.ADD, "j", Const(0), Const(2), Index(Name("T"), Name("j"))),
                ),
            ),
        )
    )
    v = (0, 0, False, [1, 2, 3])
    vals = _flat(v)
    execute(body, ENV, vals)
    s0 = _symbolic()
    out = Z3Encoder(ENV).block(body, s0)
    s = z3.Solver()
    _pin(s, s0, v)
    assert s.check() == z3.sat
    assert s.model().eval(out.vals["x"][0]).as_long() == vals[0] == 6 + (4 - 7 + 2)


def test_symbolic_while_is_an_encoding_error():
    loop = While(Binary(Op.LT, Name("x"), Const(3)), Block((Assign(Name("x"), "+=", Const(1)),)))
    with pytest.raises(EncodingError, match="while"):
        Z3Encoder(ENV).block(loop, _symbolic())


def test_untabulable_function_is_named():
    env = Env(Layout([VarDecl("z", (0,))]), funcs={"mystery": lambda v: v + 1})
    with pytest.raises(EncodingError, match="mystery"):
        Z3Encoder(env).expr(Call("mystery", (Name("z"),)), SymState({"z": [z3.Int("z")]}))


# ---------------------------------------------------------------- 2-D tables and arrays
GRID = Layout(
    [
        VarDecl("i", (0,), lo=-9, hi=9),
        VarDecl("j", (0,), lo=-9, hi=9),
        VarDecl("g", tuple(range(6)), shape=(2, 3), lo=-9, hi=99),
    ]
)
D = ((1, 2, 3), (4, 5, 6))
GENV = Env(GRID, consts={"D": D, "E": ((0, 0, 0, 7), (0, 0, 0, 7), (0, 0, 0, 7))})
INDICES = [Name("i"), Name("j"), *map(Const, (-1, 0, 1, 2, 3))]


def _grid_state():
    return SymState(
        {"i": [z3.Int("i")], "j": [z3.Int("j")], "g": [z3.Int(f"g{p}") for p in range(6)]}
    )


def _at(st0: SymState, term, vals):
    """``term`` with the variables of ``st0`` replaced by the flat ``vals``, simplified."""
    keys = [t for n in ("i", "j", "g") for t in st0.vals[n]]
    r = z3.simplify(
        z3.substitute(term, *[(k, z3.IntVal(v)) for k, v in zip(keys, vals, strict=True)])
    )
    return z3.is_true(r) if z3.is_bool(r) else r.as_long()


def _ifs(t) -> int:
    """Distinct ``If`` nodes of a term (its DAG size in lookup chains)."""
    return sum(1 for x in _all(t) if z3.is_app_of(x, z3.Z3_OP_ITE))


def _all(t):
    """Distinct sub-terms of ``t``."""
    seen, todo, out = set(), [t], []
    while todo:
        x = todo.pop()
        if x.get_id() not in seen:
            seen.add(x.get_id())
            out.append(x)
            todo.extend(x.children())
    return out


@pytest.mark.parametrize("table", ["D", "g"])
@pytest.mark.parametrize("row", INDICES)
@pytest.mark.parametrize("col", INDICES)
def test_two_dimensional_reads_agree_with_interp(table, row, col):
    e = Index(Index(Name(table), row), col)
    s0 = _grid_state()
    term = Z3Encoder(GENV).expr(e, s0)
    for iv in range(-1, 4):
        for jv in range(-1, 4):
            vals = [iv, jv, *range(10, 16)]
            try:
                want, ok = evaluate(e, GENV, vals), True
            except GravitasError:
                ok = False
            assert _at(s0, s0.fault(), vals) == (not ok), (e, iv, jv)
            if ok:
                assert _at(s0, term, vals) == want, (e, iv, jv)


@pytest.mark.parametrize("row", INDICES)
@pytest.mark.parametrize("col", INDICES)
def test_two_dimensional_writes_agree_with_interp(row, col):
    block = Block((Assign(Index(Index(Name("g"), row), col), "+=", Const(50)),))
    s0 = _grid_state()
    out = Z3Encoder(GENV).block(block, s0)
    for iv in range(-1, 4):
        for jv in range(-1, 4):
            start = [iv, jv, *range(10, 16)]
            vals = list(start)
            try:
                execute(block, GENV, vals)
                ok = True
            except GravitasError:
                ok = False
            assert _at(s0, out.fault(), start) == (not ok), (block, iv, jv)
            if ok:
                got = [_at(s0, t, start) for n in ("i", "j", "g") for t in out.vals[n]]
                assert got == vals, (block, iv, jv)


def test_constant_index_picks_the_sub_table_first(monkeypatch):
    enc, s0 = Z3Encoder(GENV), _grid_state()
    built = []
    real_if = z3expr._ite  # a table read builds its Ifs through it
    monkeypatch.setattr(z3expr, "_ite", lambda *a: built.append(a) or real_if(*a))
    wide = Env(GRID, consts={"W": tuple(tuple(10 * r + c for c in range(5)) for r in range(4))})
    Z3Encoder(wide).expr(Index(Index(Name("W"), Name("i")), Const(3)), _grid_state())
    assert len(built) == 3  # one chain over the 4 rows, none over the columns
    built.clear()
    Z3Encoder(wide).expr(Index(Index(Name("W"), Const(2)), Name("j")), _grid_state())
    assert len(built) == 4
    # one chain over the rows, not a chain per column
    assert _ifs(enc.expr(Index(Index(Name("D"), Name("i")), Const(2)), s0)) == 1
    assert _ifs(enc.expr(Index(Index(Name("D"), Const(1)), Name("j")), s0)) == 2
    # equal neighbours share a branch: a constant column is no chain at all
    assert _ifs(enc.expr(Index(Index(Name("E"), Name("i")), Const(3)), s0)) == 0
    # fully symbolic: nested chains, rows then columns (2 * 2 + 1)
    assert _ifs(enc.expr(Index(Index(Name("D"), Name("i")), Name("j")), s0)) == 5


def test_write_with_a_constant_row_touches_only_that_row():
    s0 = _grid_state()
    block = Block((Assign(Index(Index(Name("g"), Const(1)), Name("j")), "=", Const(0)),))
    out = Z3Encoder(GENV).block(block, s0)
    assert all(a.eq(b) for a, b in zip(out.vals["g"][:3], s0.vals["g"][:3], strict=True))
    assert not any(a.eq(b) for a, b in zip(out.vals["g"][3:], s0.vals["g"][3:], strict=True))


def test_the_low_level_constructors_build_z3pys_terms():
    """_ite, _cmp, _arith, _and, _or, _not and _int_val give the very terms z3py builds (Z3 shares equal terms), and
    hand anything else (a Real, a Python value) to z3py."""
    x, y, b, c = z3.Int("x"), z3.Int("y"), z3.Bool("b"), z3.Bool("c")
    r = z3.Real("r")
    t = z3expr.IntTerm(x.as_ast(), x.ctx)  # an Int term the encoder built
    assert z3expr._ite(b, x, y).eq(z3.If(b, x, y)) and z3expr._ite(b, c, b).eq(z3.If(b, c, b))
    assert z3expr._ite(b, t, z3expr._int_val(3)).eq(z3.If(b, x, 3))
    assert z3expr._ite(b, r, x).eq(z3.If(b, r, x))  # a Real: z3py's coercion
    for op, f in (("<", x.__lt__), ("<=", x.__le__), (">", x.__gt__), (">=", x.__ge__), ("==", x.__eq__)):
        assert z3expr._cmp(x, op, 5).eq(f(5)) and z3expr._cmp(t, op, y).eq(f(y))
    assert z3expr._cmp(r, "<", 1).eq(r < 1) and z3expr._cmp(x, "<", r).eq(x < r)
    for op, f in (("+", x.__add__), ("-", x.__sub__), ("*", x.__mul__)):
        assert z3expr._arith(x, op, y).eq(f(y)) and z3expr._arith(x, op, r).eq(f(r))
    assert z3expr._and(b, c).eq(z3.And(b, c)) and z3expr._or([b]).eq(z3.Or([b])) and z3expr._not(b).eq(z3.Not(b))
    assert z3expr._or([b, c, b]).eq(z3.Or(b, c, b))
    assert z3expr._int_val(7).eq(z3.IntVal(7)) and z3expr._int_val(2**70).eq(z3.IntVal(2**70))
    assert z3expr.as_int(b).eq(z3.If(b, 1, 0)) and z3expr.as_bool(x).eq(x != 0)
    assert z3expr.concrete(z3expr._int_val(-4)) == -4 and z3expr.concrete(z3expr._ite(b, x, x)) is None
