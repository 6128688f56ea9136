"""The one factory for expressions: small helpers that flatten and fold constants.

>>> show(conj(Name("a"), TRUE, ge(Name("e"), 3)))
'(a && (e >= 3))'
"""

from __future__ import annotations

from functools import reduce

from ..errors import Span
from .ast import FALSE, TRUE, Binary, Const, Expr, Name, Op, Unary, Value
from .show import show  # noqa: F401  (used by the doctest)


def const(v: Value) -> Const:
    return Const(v)


def name(n: str) -> Name:
    return Name(n)


def lift(x: Expr | Value | str) -> Expr:
    """An expression from an expression, a Python int/bool, or a bare name."""
    if isinstance(x, Expr):
        return x
    if isinstance(x, bool | int):
        return Const(x)
    if isinstance(x, str):
        return Name(x)
    raise TypeError(f"not an expression: {x!r}")


def nest(op: Op, parts, span: Span | None = None) -> Expr:
    """``p1 op p2 op ...`` left-nested as written, nothing folded (a parser keeps the source's shape).

    >>> show(nest(Op.AND, [Name("a"), TRUE, Name("b")]))
    '((a && true) && b)'
    """
    return reduce(lambda a, b: Binary(op, a, b, span), parts)


def _junction(op: Op, unit: Const, zero: Const, xs) -> Expr:
    """``x1 op x2 op ...`` left-nested: ``zero`` absorbs the whole, ``unit`` drops out, none is ``unit``."""
    parts = [lift(x) for x in xs]
    if any(p == zero for p in parts):
        return zero
    parts = [p for p in parts if p != unit]
    return nest(op, parts) if parts else unit


def conj(*xs: Expr | Value | str) -> Expr:
    """``x1 && x2 && ...`` with the constants folded (:func:`disj` is its dual)."""
    return _junction(Op.AND, TRUE, FALSE, xs)


def conjuncts(e: Expr) -> list[Expr]:
    """The parts of a conjunction ``a && b && c`` (a non-conjunction is its own part), left to right.

    >>> [show(p) for p in conjuncts(conj("a", "b", "c"))]
    ['a', 'b', 'c']
    """
    out: list[Expr] = []
    todo = [e]
    while todo:
        x = todo.pop()
        if isinstance(x, Binary) and x.op is Op.AND:
            todo += (x.right, x.left)
        else:
            out.append(x)
    return out


def disj(*xs: Expr | Value | str) -> Expr:
    """``x1 || x2 || ...`` with the constants folded.

    >>> show(disj("a", FALSE, "b")), show(disj("a", TRUE)), show(disj())
    ('(a || b)', 'true', 'false')
    """
    return _junction(Op.OR, FALSE, TRUE, xs)


def neg(x: Expr | Value | str) -> Expr:
    e = lift(x)
    if isinstance(e, Const) and isinstance(e.value, bool):
        return Const(not e.value)
    return Unary(Op.NOT, e)


def _bin(op: Op):
    def make(a: Expr | Value | str, b: Expr | Value | str) -> Binary:
        return Binary(op, lift(a), lift(b))

    make.__name__ = op.name.lower()
    return make


add, sub, mul, div, mod = (_bin(o) for o in (Op.ADD, Op.SUB, Op.MUL, Op.DIV, Op.MOD))
eq, ne, lt, le, gt, ge = (_bin(o) for o in (Op.EQ, Op.NE, Op.LT, Op.LE, Op.GT, Op.GE))
