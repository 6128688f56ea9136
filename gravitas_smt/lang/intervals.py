"""Interval analysis of expressions: one sound walker, valued by declarations or by a caller's ranges.

:class:`IntervalWalker` is the interval arithmetic over the expression trees
(``+``, ``-``, ``*``, negation, a conditional's two branches joined;
comparisons, logic and ``!`` are ``(0, 1)``; ``/``, ``%``, calls and folds
unknown, None) with the two leaf lookups, a name's and an index's, left to
subclasses: what the program knows about a variable differs between callers.
:func:`interval` values them by the declared ``{lo..hi}`` ranges, the values
of constants and bound names, and the values in constant tables (the encoders
tabulate user functions over the arguments they can receive);
:mod:`gravitas_smt.encode.ranges` by a step's ranges. Bitwise ``&``, ``|``
and ``^`` are logical on booleans and bitwise on integers, which the walker
cannot tell apart: ``(0, 1)`` when both operands lie in ``0..1`` (booleans,
or integers whose bitwise answer stays there), unknown otherwise. A walker,
so a deep expression needs no deep Python stack; a shallow one (at most
:data:`DIRECT_DEPTH` levels, every expression of the bundled models) is valued
by direct recursion over the same methods, the same answers without the
walker's generators (1.6-1.7 times faster on a 9-node expression:
docs/decisions/2026-12-18-gtn-smt-fixed-cost-11.md).

>>> from .ast import Binary, Const, Name, Op
>>> from .decl import Layout, VarDecl
>>> from .interp import Env
>>> env = Env(Layout([VarDecl("x", (0,), lo=0, hi=5)]))
>>> interval(Binary(Op.SUB, Const(10), Binary(Op.MUL, Name("x"), Const(2))), env)
(0, 10)
>>> interval(Binary(Op.BOR, Name("x"), Const(1)), env) is None
True
"""

from __future__ import annotations

from .ast import Binary, Cond, Const, Expr, Index, Name, Op, Unary
from .interp import Env
from .subst import index_chain
from .walk import EXPR_NODES, Walker

Interval = tuple[int, int]


def join(a: Interval | None, b: Interval | None) -> Interval | None:
    """The least interval holding both (None, unknown, when either is)."""
    return None if a is None or b is None else (min(a[0], b[0]), max(a[1], b[1]))


def plus(a: Interval, b: Interval) -> Interval:
    return (a[0] + b[0], a[1] + b[1])


def minus(a: Interval, b: Interval) -> Interval:
    return (a[0] - b[1], a[1] - b[0])


def times(a: Interval, b: Interval) -> Interval:
    ps = [x * y for x in a for y in b]
    return (min(ps), max(ps))


#: the arithmetic operators the walker bounds, by operator
ARITHMETIC = {Op.ADD: plus, Op.SUB: minus, Op.MUL: times}
_BITWISE = (Op.BAND, Op.BOR, Op.XOR)
_UNKNOWN = (Op.DIV, Op.MOD)
#: the deepest expression :meth:`IntervalWalker.run` values by direct recursion (deeper: the explicit-stack walk)
DIRECT_DEPTH = 64


class _TooDeep(Exception):
    """The direct valuation went past :data:`DIRECT_DEPTH` levels (the walk takes over)."""


def interval(e: Expr, env: Env) -> Interval | None:
    """A sound ``(lo, hi)`` of ``e``'s values from declared ranges, or None when unknown."""
    return _Interval(env).run(e)


class IntervalWalker(Walker):
    """A sound ``(lo, hi)`` of an expression's values (None: unknown); override ``Name`` and ``Index``.

    The base knows nothing of names and elements (None); a subclass values them from what it knows.
    """

    nodes = EXPR_NODES
    #: whether :meth:`run` may value directly: the class keeps this base's methods for every node but the leaves
    #: (``Name`` and ``Index``, which must then be plain functions); set per subclass
    _direct = True

    def __init_subclass__(cls, **kw) -> None:
        super().__init_subclass__(**kw)
        base = IntervalWalker.__dict__
        cls._direct = all(getattr(cls, m) is base[m] for m in ("Const", "Unary", "Cond", "Binary", "Call", "Fold")) \
            and not any(cls._table[k][1] for k in (Name, Index))

    def run(self, root, ctx=None):
        """The interval of ``root`` (None: unknown): by direct recursion where the tree is at most
        :data:`DIRECT_DEPTH` deep and the class allows it, else (or past that depth) by the walk."""
        if self._direct:
            try:
                return self._value(root, ctx, DIRECT_DEPTH)
            except _TooDeep:
                pass
        return super().run(root, ctx)

    def _value(self, e, ctx, depth: int) -> Interval | None:
        """The walk's answer for ``e``, computed recursively: the same methods' arithmetic, children in the same
        order (both operands of a binary operator, both branches of a conditional)."""
        k = type(e)
        if k is Const:
            v = e.value
            return (int(v), int(v)) if isinstance(v, int) else None
        if k is Name:
            return self.Name(e, ctx)
        if k is Index:
            return self.Index(e, ctx)
        if depth == 0:
            raise _TooDeep
        if k is Binary:
            op = e.op
            if op in _UNKNOWN:
                return None
            bitwise = op in _BITWISE
            if not bitwise and op not in ARITHMETIC:
                return (0, 1)
            a = self._value(e.left, ctx, depth - 1)
            b = self._value(e.right, ctx, depth - 1)
            if a is None or b is None:
                return None
            if bitwise:
                return (0, 1) if min(a[0], b[0]) >= 0 and max(a[1], b[1]) <= 1 else None
            return ARITHMETIC[op](a, b)
        if k is Unary:
            if e.op is Op.NOT:
                return (0, 1)
            r = self._value(e.operand, ctx, depth - 1)
            return None if r is None else (-r[1], -r[0])
        if k is Cond:
            a = self._value(e.then, ctx, depth - 1)
            b = self._value(e.orelse, ctx, depth - 1)
            return join(a, b)
        if k in self._table:  # a call or a fold
            return None
        return self.unknown(e, ctx)

    def Const(self, e: Const, ctx) -> Interval | None:
        v = e.value
        return (int(v), int(v)) if isinstance(v, int) else None

    def Name(self, e: Name, ctx) -> Interval | None:
        return None

    def Index(self, e: Index, ctx) -> Interval | None:
        return None

    def Unary(self, e: Unary, ctx):
        if e.op is Op.NOT:
            return (0, 1)
        r = yield e.operand
        return None if r is None else (-r[1], -r[0])

    def Cond(self, e: Cond, ctx):
        a = yield e.then
        b = yield e.orelse
        return join(a, b)

    def Binary(self, e: Binary, ctx):
        op = e.op
        if op in _UNKNOWN:
            return None
        bitwise = op in _BITWISE
        if not bitwise and op not in ARITHMETIC:
            return (0, 1)  # a comparison or a logical operator
        a = yield e.left
        b = yield e.right
        if a is None or b is None:
            return None
        if bitwise:
            return (0, 1) if min(a[0], b[0]) >= 0 and max(a[1], b[1]) <= 1 else None
        return ARITHMETIC[op](a, b)

    def Call(self, e, ctx) -> None:
        return None

    def Fold(self, e, ctx) -> None:
        return None


class _Interval(IntervalWalker):
    """Names and elements valued by their declarations, constants and bound values."""

    def __init__(self, env: Env) -> None:
        self.env = env

    def Name(self, e: Name, ctx) -> Interval | None:
        env = self.env
        if e.name in env.bound:
            v = int(env.bound[e.name])
            return (v, v)
        if e.name in env.layout:
            d = env.layout[e.name].decl
            if d.is_bool:
                return (0, 1)
            return (d.lo, d.hi) if d.lo is not None and d.hi is not None else None
        c = env.consts.get(e.name)
        return (int(c), int(c)) if isinstance(c, int | bool) else None

    def Index(self, e: Index, ctx) -> Interval | None:
        base, _ = index_chain(e)
        if type(base) is not Name:
            return None
        if base.name in self.env.layout:  # type: ignore[attr-defined]
            return self.Name(base, ctx)  # type: ignore[arg-type]  (the element range of the array's declaration)
        return _table_range(self.env.consts.get(base.name))  # type: ignore[attr-defined]


def _table_range(v) -> Interval | None:
    """The least and greatest value in a (nested) constant table, None for no table."""
    if v is None:
        return None
    flat: list[int] = []
    todo = [v]
    while todo:
        x = todo.pop()
        if isinstance(x, tuple | list):
            todo.extend(x)
        else:
            flat.append(int(x))
    return (min(flat), max(flat)) if flat else None


__all__ = ["ARITHMETIC", "Interval", "IntervalWalker", "interval", "join", "minus", "plus", "times"]
