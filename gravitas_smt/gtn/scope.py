"""Scope checking of GTN expressions and statements: every name must be declared.

A guard, an effect, a resource amount or a goal condition may read state
variables, constants (scalars and tables), named goal conditions, user
functions, fold variables and the block's own ``var`` locals; an effect may
write only state variables and its locals. Anything else is a
:class:`~gravitas_smt.errors.SemanticError` that names the task (or goal) and
the offending name, with its source span where the expression has one.

>>> from gravitas_smt.lang.ast import Name, Op
>>> sorted(names_read(Binary(Op.ADD, Name("x"), Name("y"))))
['x', 'y']
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

from ..errors import SemanticError
from ..lang.ast import (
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
    Stmt,
    Unary,
    While,
)


def fresh_name(base: str, taken: set[str]) -> str:
    """``base``, or ``base_1``, ``base_2``, ... : the first not in ``taken``, which it joins.

    >>> taken = {"goal"}
    >>> fresh_name("goal", taken), fresh_name("goal", taken), fresh_name("x", taken)
    ('goal_1', 'goal_2', 'x')
    """
    name, k = base, 1
    while name in taken:
        name, k = f"{base}_{k}", k + 1
    taken.add(name)
    return name


def subexprs(e: Expr) -> Iterator[Expr]:
    """``e`` and every expression below it, pre-order."""
    yield e
    if isinstance(e, Index):
        yield from subexprs(e.base)
        yield from subexprs(e.index)
    elif isinstance(e, Unary):
        yield from subexprs(e.operand)
    elif isinstance(e, Binary):
        yield from subexprs(e.left)
        yield from subexprs(e.right)
    elif isinstance(e, Cond):
        for x in (e.test, e.then, e.orelse):
            yield from subexprs(x)
    elif isinstance(e, Call):
        for a in e.args:
            yield from subexprs(a)
    elif isinstance(e, Fold):
        for x in (e.lo, e.hi, e.body):
            yield from subexprs(x)


def names_read(e: Expr) -> set[str]:
    """Every ``Name`` in ``e`` (fold variables included; callers bind them)."""
    return {x.name for x in subexprs(e) if isinstance(x, Name)}


def stmt_exprs(s: Stmt) -> Iterator[Expr]:
    """Every expression a statement reads (assignment targets included)."""
    if isinstance(s, Block):
        for t in s.stmts:
            yield from stmt_exprs(t)
    elif isinstance(s, Assign):
        yield s.target
        yield s.value
    elif isinstance(s, Local):
        if s.init is not None:
            yield s.init
        yield from s.size
    elif isinstance(s, If):
        yield s.test
        yield from stmt_exprs(s.then)
        if s.orelse is not None:
            yield from stmt_exprs(s.orelse)
    elif isinstance(s, While):
        yield s.test
        yield from stmt_exprs(s.body)
    elif isinstance(s, ExprStmt):
        yield s.expr


def target_name(target: Expr) -> str | None:
    """The variable an assignment target writes (``a[i][j]`` writes ``a``)."""
    while isinstance(target, Index):
        target = target.base
    return target.name if isinstance(target, Name) else None


def names_written(s: Stmt) -> set[str]:
    """Every variable (or local) a statement may assign."""
    out: set[str] = set()
    if isinstance(s, Block):
        for t in s.stmts:
            out |= names_written(t)
    elif isinstance(s, Assign):
        n = target_name(s.target)
        if n is not None:
            out.add(n)
    elif isinstance(s, If):
        out |= names_written(s.then)
        if s.orelse is not None:
            out |= names_written(s.orelse)
    elif isinstance(s, While):
        out |= names_written(s.body)
    return out


class Scope:
    """The names a GTN declares, by kind, and the checks over them."""

    def __init__(
        self, variables: set[str], consts: set[str], goals: set[str], funcs: set[str]
    ) -> None:
        self.variables = variables
        self.consts = consts
        self.goals = goals
        self.funcs = funcs

    def check_expr(self, e: Expr, where: str, bound: frozenset[str] = frozenset()) -> None:
        """Raise SemanticError if ``e`` reads an undeclared name or calls an unknown function."""
        self._expr(e, where, set(bound))

    def _expr(self, e: Expr, where: str, bound: set[str]) -> None:
        if isinstance(e, Const):
            return
        if isinstance(e, Name):
            if (
                e.name not in bound
                and e.name not in self.variables
                and e.name not in self.consts
                and e.name not in self.goals
            ):
                raise SemanticError(f"{where}: undeclared name {e.name}", e.span)
            return
        if isinstance(e, Fold):
            self._expr(e.lo, where, bound)
            self._expr(e.hi, where, bound)
            self._expr(e.body, where, bound | {e.var})
            return
        if isinstance(e, Call) and e.func not in self.funcs:
            raise SemanticError(f"{where}: unknown function {e.func}", e.span)
        children = {
            Index: lambda: (e.base, e.index),
            Unary: lambda: (e.operand,),
            Binary: lambda: (e.left, e.right),
            Cond: lambda: (e.test, e.then, e.orelse),
            Call: lambda: e.args,
        }.get(type(e))
        if children is None:
            raise SemanticError(
                f"{where}: unknown expression {type(e).__name__}", getattr(e, "span", None)
            )
        for c in children():
            self._expr(c, where, bound)

    def check_stmt(self, s: Stmt, where: str, bound: set[str] | None = None) -> None:
        """Raise SemanticError if ``s`` reads an undeclared name or writes a non-variable."""
        bound = set() if bound is None else bound
        if isinstance(s, Block):
            inner = set(bound)  # locals are scoped to their block
            for t in s.stmts:
                self.check_stmt(t, where, inner)
        elif isinstance(s, Local):
            for x in (s.init, *s.size):
                if x is not None:
                    self._expr(x, where, bound)
            bound.add(s.name)
        elif isinstance(s, Assign):
            n = target_name(s.target)
            if n is None or (n not in bound and n not in self.variables):
                raise SemanticError(f"{where}: cannot assign to {n}: not a state variable", s.span)
            self._expr(s.target, where, bound)
            self._expr(s.value, where, bound)
        elif isinstance(s, If):
            self._expr(s.test, where, bound)
            self.check_stmt(s.then, where, set(bound))
            if s.orelse is not None:
                self.check_stmt(s.orelse, where, set(bound))
        elif isinstance(s, While):
            self._expr(s.test, where, bound)
            self.check_stmt(s.body, where, set(bound))
        elif isinstance(s, ExprStmt):
            self._expr(s.expr, where, bound)
        else:
            raise SemanticError(
                f"{where}: unknown statement {type(s).__name__}", getattr(s, "span", None)
            )


def substitute(e: Expr, defs: Mapping[str, Expr], bound: frozenset[str] = frozenset()) -> Expr:
    """``e`` with every free ``Name`` in ``defs`` replaced by its definition, recursively.

    Used to inline named goal conditions (``defs`` must be acyclic).

    >>> from gravitas_smt.lang.ast import Op
    >>> from gravitas_smt.lang.show import show
    >>> g = Binary(Op.GT, Name("y"), Const(0))
    >>> show(substitute(Binary(Op.AND, Name("g"), Name("x")), {"g": g}))
    '((y > 0) && x)'
    """
    if isinstance(e, Name):
        if e.name in defs and e.name not in bound:
            return substitute(defs[e.name], defs)
        return e
    if isinstance(e, Const):
        return e
    if isinstance(e, Index):
        return Index(substitute(e.base, defs, bound), substitute(e.index, defs, bound), e.span)
    if isinstance(e, Unary):
        return Unary(e.op, substitute(e.operand, defs, bound), e.span)
    if isinstance(e, Binary):
        return Binary(
            e.op, substitute(e.left, defs, bound), substitute(e.right, defs, bound), e.span
        )
    if isinstance(e, Cond):
        return Cond(*(substitute(x, defs, bound) for x in (e.test, e.then, e.orelse)), e.span)
    if isinstance(e, Call):
        return Call(e.func, tuple(substitute(a, defs, bound) for a in e.args), e.span)
    if isinstance(e, Fold):
        inner = bound | {e.var}
        return Fold(
            e.op,
            e.var,
            substitute(e.lo, defs, bound),
            substitute(e.hi, defs, bound),
            substitute(e.body, defs, inner),
            e.span,
        )
    raise TypeError(f"cannot substitute in {type(e).__name__}")


def substitute_stmt(s: Stmt, defs: Mapping[str, Expr], bound: frozenset[str] = frozenset()) -> Stmt:
    """:func:`substitute` over every expression a statement reads (locals shadow definitions)."""
    if isinstance(s, Block):
        out = []
        for t in s.stmts:
            out.append(substitute_stmt(t, defs, bound))
            if isinstance(t, Local):
                bound = bound | {t.name}
        return Block(tuple(out), s.span)
    if isinstance(s, Assign):
        return Assign(
            substitute(s.target, defs, bound), s.op, substitute(s.value, defs, bound), s.span
        )
    if isinstance(s, Local):
        init = substitute(s.init, defs, bound) if s.init is not None else None
        return Local(s.name, init, tuple(substitute(x, defs, bound) for x in s.size), s.span)
    if isinstance(s, If):
        orelse = substitute_stmt(s.orelse, defs, bound) if s.orelse is not None else None
        return If(
            substitute(s.test, defs, bound), substitute_stmt(s.then, defs, bound), orelse, s.span
        )
    if isinstance(s, While):
        return While(substitute(s.test, defs, bound), substitute_stmt(s.body, defs, bound), s.span)
    if isinstance(s, ExprStmt):
        return ExprStmt(substitute(s.expr, defs, bound), s.span)
    raise TypeError(f"cannot substitute in {type(s).__name__}")
