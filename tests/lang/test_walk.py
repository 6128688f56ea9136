"""The walker over the syntax trees and the passes built on it.

- the default raises on a node class a walker does not handle, and a walker
  that lists a class without a method cannot be defined;
- every node class of ``lang.ast`` (and of the CSP# processes) has a method in
  every walker user, found by enumerating the classes;
- deep trees (5,000 nested ``+``, ``!``, ``if``; 20,000 in the slow tier) go through every pass
  without RecursionError (built directly, not through the parser);
- substitution, free names and printing agree with the recursive
  implementations they replaced (kept below as oracles) on random expressions.
"""

from __future__ import annotations

import inspect
import pickle
from dataclasses import dataclass

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

import gravitas_smt.lang.ast as A
from gravitas_smt.csp import ast as C
from gravitas_smt.csp.scope import PROC_NODES, Bound, Names, Scope, subst_proc
from gravitas_smt.encode.z3expr import SymState, Z3Encoder, concrete
from gravitas_smt.errors import GravitasError, InputError, SemanticError
from gravitas_smt.gtn.scope import Scope as GtnScope
from gravitas_smt.lang.ast import (
    Assign,
    Binary,
    Block,
    Call,
    Cond,
    Const,
    Expr,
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
from gravitas_smt.lang.codegen import compile_block, compile_expr
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate, execute
from gravitas_smt.lang.intervals import interval
from gravitas_smt.lang.show import show, show_stmt
from gravitas_smt.lang.subst import assignments, free_names, names, substitute, substitute_stmt, written_names
from gravitas_smt.lang.walk import EXPR_NODES, STMT_NODES, UnknownNode, Walker, depth, nodes
from tests._twins import slow_twin
from tests.csp.test_parser_roundtrip import exprs

DEEP = 20_000  # the slow tier's depth; the fast tier's 5,000 is already far past Python's recursion limit


@pytest.fixture(params=[5_000, pytest.param(DEEP, marks=pytest.mark.slow)])
def deep(request) -> int:
    return request.param


def _classes(module, base) -> set[type]:
    return {
        c for _, c in inspect.getmembers(module, inspect.isclass)
        if issubclass(c, base) and c is not base and c.__module__ == module.__name__
    }  # fmt: skip


def _walkers() -> list[type]:
    """Every walker class defined in the package (imported above, so all subclasses exist)."""
    import gravitas_smt.csp.resolve  # noqa: F401 - defines a walker
    import gravitas_smt.lang.subst  # noqa: F401

    out, todo = [], [Walker]
    while todo:
        w = todo.pop()
        out.append(w)
        todo.extend(w.__subclasses__())
    return [w for w in out if w.__module__.startswith("gravitas_smt.")]


# ------------------------------------------------------------ the protocol


@dataclass(frozen=True)
class Alien(Expr):
    """A node no walker knows."""

    x: int = 0


def test_the_node_tuples_list_every_class_of_the_language():
    assert set(EXPR_NODES) == _classes(A, A.Expr)
    assert set(STMT_NODES) == _classes(A, A.Stmt)
    assert set(PROC_NODES) == _classes(C, C.Proc)


def test_every_walker_in_the_package_has_a_method_for_each_node_kind_it_walks():
    walkers = _walkers()
    names = {w.__name__ for w in walkers}
    # the users this issue asked for, so that the enumeration cannot pass by finding none
    assert {"_Show", "_Eval", "Substitution", "_FreeNames", "_Gen", "_Interval", "Z3Encoder"} <= names
    assert {"Scope", "_SubstProc", "_Check", "_ScopeLTL", "_BlockValue"} <= names
    for w in walkers:
        if w is Walker:
            continue
        if any(c in w.nodes for c in EXPR_NODES):
            assert set(EXPR_NODES) <= set(w._table), w.__name__
        if any(c in w.nodes for c in STMT_NODES):
            assert set(STMT_NODES) <= set(w._table), w.__name__
        if any(c in w.nodes for c in PROC_NODES):
            assert set(PROC_NODES) <= set(w._table), w.__name__
        for cls, (method, _) in w._table.items():
            assert callable(method) and cls.__name__ in dir(w)


def test_a_walker_listing_a_class_without_its_method_cannot_be_defined():
    with pytest.raises(TypeError, match="Name"):

        class Bad(Walker):
            nodes = (Const, Name)

            def Const(self, e, ctx):
                return e


def test_the_default_raises_on_an_unknown_node():
    class OnlyConst(Walker):
        nodes = (Const,)

        def Const(self, e, ctx):
            return e.value

    with pytest.raises(UnknownNode) as info:
        OnlyConst().run(Name("x"))
    assert info.value.node_type == "Name" and isinstance(info.value, GravitasError)


def _scope() -> Scope:
    names = Names({}, {"x": VarDecl("x", (0,))}, {}, {}, {}, {})
    return Scope(names, {}, lambda msg, span: SemanticError(msg, span))


def test_every_user_raises_a_gravitas_error_on_an_unknown_node():
    env = Env(Layout([VarDecl("x", (0,))]))
    e = Binary(Op.ADD, Name("x"), Alien())
    users = [
        lambda: substitute(e, {"x": Const(1)}),
        lambda: free_names(e),
        lambda: show(e),
        lambda: evaluate(e, env, [0]),
        lambda: compile_expr(e, env),
        lambda: interval(e, env),
        lambda: Z3Encoder(env).expr(e, SymState({"x": [z3.Int("x")]})),
        lambda: _scope().expr(e, Bound()),
        lambda: GtnScope({"x"}, set(), set(), set()).check_expr(e, "here"),
        lambda: subst_proc(C.Guard(e, C.Skip()), {"x": Const(1)}),
    ]
    for run in users:
        with pytest.raises(GravitasError, match="Alien"):
            run()


def test_an_error_travels_through_the_pending_methods_finally_blocks():
    env = Env(Layout([VarDecl("x", (0,))]))
    local: dict = {}
    e = Fold(Op.ADD, "i", Const(0), Const(3), Binary(Op.DIV, Const(1), Binary(Op.SUB, Name("i"), Const(2))))
    with pytest.raises(GravitasError, match="division by zero"):
        evaluate(e, env, [0], local)
    assert "i" not in local  # the fold restored its variable on the way out


# ------------------------------------------------------------ deep trees


def _deep_add(n: int = DEEP) -> Expr:
    e: Expr = Name("x")
    for _ in range(n):
        e = Binary(Op.ADD, e, Const(1))
    return e


def _deep_not(n: int = DEEP) -> Expr:
    e: Expr = Binary(Op.GT, Name("x"), Const(0))
    for _ in range(n):
        e = Unary(Op.NOT, e)
    return e


def _deep_if(n: int = DEEP) -> Block:
    s = Block((Assign(Name("x"), "+=", Const(1)),))
    for _ in range(n):
        s = Block((If(Binary(Op.GE, Name("x"), Const(0)), s),))
    return s


ENV = Env(Layout([VarDecl("x", (3,))]))


def test_deep_expressions_go_through_every_pass(deep):
    add, neg = _deep_add(deep), _deep_not(deep)
    assert depth(add) == deep + 1 and sum(1 for _ in nodes(neg)) == deep + 3
    assert evaluate(add, ENV, [3]) == 3 + deep
    assert evaluate(neg, ENV, [3]) is True  # an even number of negations of x > 0
    assert compile_expr(add, ENV)((5,)) == 5 + deep
    assert free_names(add) == {"x"} and free_names(neg) == {"x"}
    assert names(add) == {"x"} and names(neg) == {"x"}
    text = show(add)
    assert text.startswith("(" * deep + "x + 1)") and text.endswith(" + 1)")
    assert show(neg) == "!" * deep + "(x > 0)"
    sub = substitute(add, {"x": Const(2)})
    assert evaluate(sub, ENV, [0]) == 2 + deep and free_names(sub) == set()
    assert interval(substitute(add, {"x": Const(0)}), ENV) == (deep, deep)
    enc = Z3Encoder(ENV)
    x = z3.Int("x")
    term = enc.expr(add, SymState({"x": [x]}))
    s = z3.Solver()
    s.add(x == 1, term != 1 + deep)
    assert s.check() == z3.unsat
    assert z3.is_bool(enc.expr(neg, SymState({"x": [x]})))
    # equal, hashable and picklable like any expression
    assert add == _deep_add(deep) and hash(add) == hash(_deep_add(deep)) and {add: 1}[_deep_add(deep)] == 1
    assert add != _deep_add(deep - 1)


def test_deep_expressions_go_through_the_scope_passes(deep):
    add = _deep_add(deep)
    assert _scope().expr(add, Bound()) == add
    GtnScope({"x"}, set(), set(), set()).check_expr(add, "the goal")
    p = C.Guard(_deep_not(deep), C.Skip())
    q = subst_proc(p, {"x": Const(1)})
    assert q.cond == substitute(_deep_not(deep), {"x": Const(1)}) and q.body == C.Skip()
    assert _scope().proc(p, Bound()).cond == p.cond


def test_deep_statements_go_through_every_pass(deep):
    blk = _deep_if(deep)
    w = [0]
    execute(blk, ENV, w)
    assert w == [1]
    assert compile_block(blk, ENV)((4,)) == (5,)
    assert show_stmt(blk).count("if (") == deep
    assert free_names(blk) == {"x"} and len(list(assignments(blk))) == 1
    assert written_names(blk) == {"x"} and names(blk) == {"x"}
    assert substitute_stmt(blk, {"x": Name("y")}) != blk
    small = _deep_if(3_000)  # each concrete test costs Z3 a simplify call
    assert concrete(Z3Encoder(ENV).block(small, SymState({"x": [z3.IntVal(2)]})).vals["x"][0]) == 3
    assert _scope().block(blk, Bound()) == blk
    GtnScope({"x"}, set(), set(), set()).check_stmt(blk, "an effect")


def test_deep_process_terms_go_through_scope_and_substitution(deep):
    p: C.Proc = C.Skip()
    for _ in range(deep):
        p = C.Prefix(C.EventRef("a", (Name("i"),)), p)
    names = Names({}, {}, {}, {}, {}, {})
    scope = Scope(names, {}, lambda msg, span: SemanticError(msg, span))
    # process terms compare recursively (csp.ast), so the chains are checked link by link
    for q, event in ((scope.proc(p, Bound().plus("i")), Name("i")), (subst_proc(p, {"i": Const(1)}), Const(1))):
        n = 0
        while isinstance(q, C.Prefix):
            assert q.event == C.EventRef("a", (event,))
            q, n = q.body, n + 1
        assert n == deep and q == C.Skip()
    with pytest.raises(SemanticError, match="undeclared name i"):
        scope.proc(p, Bound())


def test_nesting_past_the_documented_limit_is_bad_input(monkeypatch):
    import gravitas_smt.lang.walk as W

    monkeypatch.setattr(W, "MAX_DEPTH", 100)
    assert show(_deep_not(99)) == "!" * 99 + "(x > 0)"
    with pytest.raises(W.NestingLimit, match="deeper than 100") as info:
        show(_deep_not(100))
    assert isinstance(info.value, InputError)


def test_expressions_pickle_through_their_constructor():
    e = Binary(Op.AND, Name("x"), Fold(Op.OR, "i", Const(0), Const(2), Index(Name("a"), Name("i"))))
    back = pickle.loads(pickle.dumps(e))
    assert back == e and hash(back) == hash(e)


# ------------------------------------------- agreement with the old passes


def _old_subst(e, m):  # csp/scope.py's subst_expr before the walker
    if not m:
        return e
    if isinstance(e, Name):
        return m.get(e.name, e)
    if isinstance(e, Const):
        return e
    if isinstance(e, Index):
        return Index(_old_subst(e.base, m), _old_subst(e.index, m), e.span)
    if isinstance(e, Unary):
        return Unary(e.op, _old_subst(e.operand, m), e.span)
    if isinstance(e, Binary):
        return Binary(e.op, _old_subst(e.left, m), _old_subst(e.right, m), e.span)
    if isinstance(e, Cond):
        return Cond(_old_subst(e.test, m), _old_subst(e.then, m), _old_subst(e.orelse, m), e.span)
    if isinstance(e, Call):
        return Call(e.func, tuple(_old_subst(a, m) for a in e.args), e.span)
    assert isinstance(e, Fold)
    inner = {k: v for k, v in m.items() if k != e.var}
    return Fold(e.op, e.var, _old_subst(e.lo, m), _old_subst(e.hi, m), _old_subst(e.body, inner), e.span)


def _old_free(e):  # csp/resolve.py's _free_names before the walker
    if isinstance(e, Name):
        return {e.name}
    if isinstance(e, Const):
        return set()
    if isinstance(e, Fold):
        return _old_free(e.lo) | _old_free(e.hi) | (_old_free(e.body) - {e.var})
    kids = {
        Index: lambda: (e.base, e.index),
        Unary: lambda: (e.operand,),
        Binary: lambda: (e.left, e.right),
        Cond: lambda: (e.test, e.then, e.orelse),
        Call: lambda: e.args,
    }[type(e)]()
    return set().union(*(_old_free(k) for k in kids))


def _old_show(e):  # lang/show.py's show before the walker
    if isinstance(e, Const):
        if isinstance(e.value, bool):
            return "true" if e.value else "false"
        return str(e.value) if e.value >= 0 else f"({e.value})"
    if isinstance(e, Name):
        return e.name
    if isinstance(e, Index):
        return f"{_old_show(e.base)}[{_old_show(e.index)}]"
    if isinstance(e, Unary):
        return f"!{_old_show(e.operand)}" if e.op is Op.NOT else f"(-{_old_show(e.operand)})"
    if isinstance(e, Binary):
        if e.op is Op.IMPLIES:
            return f"(!{_old_show(e.left)} || {_old_show(e.right)})"
        return f"({_old_show(e.left)} {e.op.value} {_old_show(e.right)})"
    if isinstance(e, Cond):
        return f"({_old_show(e.test)} ? {_old_show(e.then)} : {_old_show(e.orelse)})"
    if isinstance(e, Call):
        return f"call({', '.join([e.func, *map(_old_show, e.args)])})"
    assert isinstance(e, Fold)
    return f"({e.op.value} {e.var}:{{{_old_show(e.lo)}..{_old_show(e.hi)}}}@{_old_show(e.body)})"


def _old_inline(e, defs, bound=frozenset()):  # gtn/scope.py's substitute before the walker
    if isinstance(e, Name):
        return _old_inline(defs[e.name], defs) if e.name in defs and e.name not in bound else e
    if isinstance(e, Fold):
        return Fold(
            e.op, e.var, _old_inline(e.lo, defs, bound), _old_inline(e.hi, defs, bound),
            _old_inline(e.body, defs, bound | {e.var}), e.span,
        )  # fmt: skip
    return _old_subst_children(e, lambda x: _old_inline(x, defs, bound))


def _old_subst_children(e, f):
    if isinstance(e, Const):
        return e
    if isinstance(e, Index):
        return Index(f(e.base), f(e.index), e.span)
    if isinstance(e, Unary):
        return Unary(e.op, f(e.operand), e.span)
    if isinstance(e, Binary):
        return Binary(e.op, f(e.left), f(e.right), e.span)
    if isinstance(e, Cond):
        return Cond(f(e.test), f(e.then), f(e.orelse), e.span)
    assert isinstance(e, Call)
    return Call(e.func, tuple(f(a) for a in e.args), e.span)


MAPS = st.dictionaries(st.sampled_from(["x", "y", "a", "i"]), exprs, max_size=3)


@settings(max_examples=60, deadline=None)
@given(exprs, MAPS)
def test_substitution_free_names_and_printing_agree_with_the_old_passes(e, m):
    assert substitute(e, m) == _old_subst(e, m)
    assert free_names(e) == _old_free(e)
    assert show(e) == _old_show(e)
    assert show(substitute(e, m)) == _old_show(_old_subst(e, m))


test_substitution_free_names_and_printing_agree_with_the_old_passes_many = slow_twin(
    test_substitution_free_names_and_printing_agree_with_the_old_passes, max_examples=150
)


@settings(max_examples=40, deadline=None)
@given(exprs, st.sampled_from(["x", "y"]), exprs)
def test_recursive_inlining_agrees_with_the_old_gtn_substitute(e, name, d):
    defs = {name: d} if name not in free_names(d) else {}  # definitions must be acyclic
    goal = Binary(Op.AND, Name("g"), e)
    defs["g"] = Binary(Op.OR, Name(name), Const(True))
    if "g" in free_names(e) or "g" in free_names(d):
        return
    assert substitute(goal, defs, recursive=True) == _old_inline(goal, defs)


test_recursive_inlining_agrees_with_the_old_gtn_substitute_many = slow_twin(
    test_recursive_inlining_agrees_with_the_old_gtn_substitute, max_examples=100
)


def test_statements_print_and_substitute_as_before():
    blk = Block(
        (
            Local("t", Name("x")),
            Assign(Index(Name("a"), Name("t")), "+=", Name("x")),
            If(Name("x"), Block((ExprStmt(Call("f", (Name("t"),))),)), Block(())),
            While(Binary(Op.LT, Name("x"), Const(3)), Block((Assign(Name("x"), "=", Const(3)),))),
            Local("arr", None, (Const(4),)),
        )
    )
    assert show_stmt(blk) == (
        "var t = x; a[t] += x; if (x) { call(f, t); } else {  } "
        "while ((x < 3)) { x = 3; } var arr[4];"
    )
    # GTN effects: a local hides a definition after it; CSP# macros are textual
    shadowed = substitute_stmt(blk, {"t": Const(9)}, recursive=True, locals_shadow=True)
    assert show_stmt(shadowed).startswith("var t = x; a[t] += x;")
    textual = substitute_stmt(blk, {"t": Const(9)})
    assert show_stmt(textual).startswith("var t = x; a[9] += x;")


def test_names_keep_fold_variables_and_written_names_see_every_branch():
    e = Binary(Op.AND, Name("g"), Fold(Op.AND, "i", Const(0), Name("n"), Index(Name("a"), Name("i"))))
    assert names(e) == {"g", "n", "a", "i"} and free_names(e) == {"g", "n", "a"}
    s = Block((
        Local("t", Const(0)),
        If(Name("c"), Assign(Index(Name("a"), Name("t")), "=", Const(1)), Block((Assign(Name("b"), "+=", Name("t")),))),
        While(Name("c"), Block((Local("u", None), Assign(Name("c"), "=", Const(False))))),
        ExprStmt(Call("f", (Name("d"),))),
    ))
    assert written_names(s) == {"a", "b", "c"}
    assert written_names(s, locals=True) == {"a", "b", "c", "t", "u"}
    assert [a.target for a in assignments(s)] == [Index(Name("a"), Name("t")), Name("b"), Name("c")]
