"""The reference interpreter of expressions and statements.

This is the semantics every faster path (generated Python code, the Z3
encoding) is tested against. It works on a mutable list of values laid out by
a :class:`~gravitas_smt.lang.decl.Layout`, with constants, user functions and
bound names (process parameters, fold variables) supplied by an :class:`Env`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from ..errors import ModelError, SemanticError
from .ast import (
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
    Stmt,
    Unary,
    Value,
    While,
)
from .decl import Layout
from .subst import index_chain
from .walk import EXPR_NODES, STMT_NODES, Walker

#: iterations after which a ``while`` loop in an event block is reported as non-terminating
MAX_LOOP = 1_000_000


def c_div(a: int, b: int) -> int:
    """Integer division truncating toward zero, as C# (and so PAT) does."""
    if b == 0:
        raise ZeroDivisionError("division by zero")
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def c_mod(a: int, b: int) -> int:
    """Remainder with the sign of the dividend, as C# does."""
    return a - b * c_div(a, b)


@dataclass(slots=True)
class Env:
    """What an expression can see besides the state's values.

    ``consts`` maps a name to a value or, for constant arrays, a tuple;
    ``bound`` maps process parameters, fold variables and channel inputs to
    values; ``funcs`` maps user-function names to Python callables.
    """

    layout: Layout
    consts: Mapping[str, Value | tuple] = field(default_factory=dict)
    funcs: Mapping[str, Callable[..., Value]] = field(default_factory=dict)
    bound: Mapping[str, Value] = field(default_factory=dict)

    def with_bound(self, extra: Mapping[str, Value]) -> Env:
        return Env(self.layout, self.consts, self.funcs, {**self.bound, **extra})


class RangeViolation(ModelError):
    """A write outside a variable's declared ``{lo..hi}`` range (or array bounds)."""


def evaluate(expr: Expr, env: Env, values: list[Value] | tuple[Value, ...], local: dict | None = None) -> Value:
    """Value of ``expr`` in a state.

    >>> from .decl import VarDecl
    >>> lay = Layout([VarDecl("x", (7,))])
    >>> evaluate(Binary(Op.DIV, Unary(Op.NEG, Name("x")), Const(2)), Env(lay), [7])
    -3
    """
    return _Eval(env, values, local or {}).run(expr)


def execute(stmt: Stmt, env: Env, values: list[Value]) -> None:
    """Run ``stmt`` in place on ``values``; range annotations are enforced on every write."""
    _Eval(env, values, {}).run(stmt)


class _Eval(Walker):
    """The interpreter: one method per node; a method yields the child whose value it needs next."""

    nodes = EXPR_NODES + STMT_NODES

    def __init__(self, env: Env, values, local: dict) -> None:
        self.env = env
        self.values = values
        self.local = local  # locals of an event block: name -> value or list

    def unknown(self, node, ctx):
        what = "evaluate" if isinstance(node, Expr) else "execute"
        raise SemanticError(f"cannot {what} {type(node).__name__}", getattr(node, "span", None))

    # ---------------------------------------------------------- expressions
    def Const(self, e: Const, ctx) -> Value:
        return e.value

    def Name(self, e: Name, ctx) -> Value:
        n = e.name
        if n in self.local:
            v = self.local[n]
            if isinstance(v, list):
                raise SemanticError(f"array {n} used as a value", e.span)
            return v
        if n in self.env.bound:
            return self.env.bound[n]
        slots = self.env.layout.slots
        if n in slots:
            s = slots[n]
            if s.decl.shape:
                raise SemanticError(f"array {n} used as a value", e.span)
            return self.values[s.offset]
        if n in self.env.consts:
            return self.env.consts[n]  # type: ignore[return-value]
        raise SemanticError(f"undeclared name {n}", e.span)

    def Binary(self, e: Binary, ctx):
        op = e.op
        if op is Op.AND:
            return bool((yield e.left)) and bool((yield e.right))
        if op is Op.OR:
            return bool((yield e.left)) or bool((yield e.right))
        if op is Op.IMPLIES:
            return (not (yield e.left)) or bool((yield e.right))
        a = yield e.left
        b = yield e.right
        try:
            return _BINARY[op](a, b)
        except ZeroDivisionError:
            raise ModelError("division by zero", e.span) from None

    def Unary(self, e: Unary, ctx):
        v = yield e.operand
        return (not v) if e.op is Op.NOT else -v

    def Cond(self, e: Cond, ctx):
        return (yield e.then) if (yield e.test) else (yield e.orelse)

    def _path(self, e: Expr):
        """The variable an index chain reads or writes and its index values (a sub-generator)."""
        base, chain = index_chain(e)
        idx: list[int] = []
        for i in reversed(chain):  # the outermost index first, as before
            idx.append(int((yield i)))
        if not isinstance(base, Name):
            raise SemanticError("only variables can be indexed", getattr(base, "span", None))
        idx.reverse()
        return base.name, idx

    def Index(self, e: Index, ctx):
        name, idx = yield from self._path(e)
        if name in self.local:
            arr = self.local[name]
            if not isinstance(arr, list) or len(idx) != 1:
                raise SemanticError(f"{name} is not a one-dimensional local array", e.span)
            if not 0 <= idx[0] < len(arr):
                raise RangeViolation(f"index {idx[0]} out of bounds of local array {name}", e.span)
            return arr[idx[0]]
        slots = self.env.layout.slots
        if name in slots:
            try:
                return self.values[slots[name].flat(tuple(idx))]
            except IndexError as exc:
                raise RangeViolation(str(exc), e.span) from None
        if name in self.env.consts:
            v = self.env.consts[name]
            try:
                for i in idx:
                    if i < 0:
                        raise IndexError(i)
                    v = v[i]  # type: ignore[index]
            except (IndexError, TypeError):
                raise RangeViolation(f"index {idx} out of bounds of constant {name}", e.span) from None
            return v  # type: ignore[return-value]
        raise SemanticError(f"undeclared array {name}", e.span)

    def Call(self, e: Call, ctx):
        f = self.env.funcs.get(e.func)
        if f is None:
            raise SemanticError(f"unknown function {e.func}", e.span)
        args = []
        for a in e.args:
            args.append((yield a))
        try:
            return f(*args)
        except Exception as exc:  # a user function's failure is the model's error
            raise ModelError(f"function {e.func}{tuple(args)} failed: {exc}", e.span) from None

    def Fold(self, e: Fold, ctx):
        lo, hi = int((yield e.lo)), int((yield e.hi))
        saved = self.local.get(e.var, _MISSING)
        acc: Value = e.op is Op.AND if e.op in (Op.AND, Op.OR) else 0
        try:
            for i in range(lo, hi + 1):
                self.local[e.var] = i
                v = yield e.body
                if e.op is Op.AND:
                    if not v:
                        return False
                elif e.op is Op.OR:
                    if v:
                        return True
                else:
                    acc = _BINARY[e.op](acc, v)
            return acc
        finally:
            if saved is _MISSING:
                self.local.pop(e.var, None)
            else:
                self.local[e.var] = saved

    # ---------------------------------------------------------- statements
    def Block(self, s: Block, ctx):
        for t in s.stmts:  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield t

    def If(self, s: If, ctx):
        if (yield s.test):
            yield s.then
        elif s.orelse is not None:
            yield s.orelse

    def While(self, s: While, ctx):
        n = 0
        while (yield s.test):
            yield s.body
            n += 1
            if n > MAX_LOOP:
                raise ModelError(f"while loop ran more than {MAX_LOOP} times", s.span)

    def Local(self, s: Local, ctx):
        if s.size:
            n = int((yield s.size[0]))
            self.local[s.name] = [0] * n
        else:
            self.local[s.name] = (yield s.init) if s.init is not None else 0

    def ExprStmt(self, s: ExprStmt, ctx):
        yield s.expr

    def Assign(self, s: Assign, ctx):
        name, idx = yield from self._path(s.target)
        new = yield s.value
        if s.op != "=":
            old = yield s.target
            op = _COMPOUND[s.op]
            try:
                new = _BINARY[op](old, new)
            except ZeroDivisionError:
                raise ModelError("division by zero", s.span) from None
        if name in self.local:
            if idx:
                arr = self.local[name]
                if not 0 <= idx[0] < len(arr):
                    raise RangeViolation(f"index {idx[0]} out of bounds of local array {name}", s.span)
                arr[idx[0]] = new
            else:
                self.local[name] = new
            return
        slots = self.env.layout.slots
        if name not in slots:
            if name in self.env.consts or name in self.env.bound:
                raise SemanticError(f"cannot assign to constant or parameter {name}", s.span)
            raise SemanticError(f"undeclared variable {name}", s.span)
        slot = slots[name]
        try:
            pos = slot.flat(tuple(idx))
        except IndexError as exc:
            raise RangeViolation(str(exc), s.span) from None
        if not slot.decl.in_range(new):
            raise RangeViolation(
                f"{name} = {new} is outside its range {{{slot.decl.lo}..{slot.decl.hi}}}", s.span
            )
        self.values[pos] = new


_MISSING = object()

_BINARY: dict[Op, Callable[[Value, Value], Value]] = {
    Op.ADD: lambda a, b: a + b,
    Op.SUB: lambda a, b: a - b,
    Op.MUL: lambda a, b: a * b,
    Op.DIV: c_div,
    Op.MOD: c_mod,
    Op.EQ: lambda a, b: a == b,
    Op.NE: lambda a, b: a != b,
    Op.LT: lambda a, b: a < b,
    Op.LE: lambda a, b: a <= b,
    Op.GT: lambda a, b: a > b,
    Op.GE: lambda a, b: a >= b,
    Op.XOR: lambda a, b: a ^ b,  # Python's ^, & and | are C#'s on ints and on bools alike
    Op.BAND: lambda a, b: a & b,
    Op.BOR: lambda a, b: a | b,
}

_COMPOUND = {"+=": Op.ADD, "-=": Op.SUB, "*=": Op.MUL, "/=": Op.DIV, "%=": Op.MOD}
