"""Compile expressions and statements to Python closures, for the explicit engine's hot loop.

The generated code has the semantics of :mod:`gravitas_smt.lang.interp` (the
reference; a property test checks that they agree): C#-style ``/`` and ``%``,
short-circuit ``&&``/``||``, range annotations and array bounds enforced on
every write (raising :class:`~gravitas_smt.lang.interp.RangeViolation`). A
state's values are a flat tuple laid out by a
:class:`~gravitas_smt.lang.decl.Layout`; a compiled block takes such a tuple
and returns a new one, so states are never copied deeply or shared mutably.

>>> from .decl import Layout, VarDecl
>>> from .interp import Env
>>> from .ast import Assign, Binary, Block, Const, Name, Op
>>> env = Env(Layout([VarDecl("x", (1,), lo=0, hi=5)]))
>>> compile_expr(Binary(Op.LT, Name("x"), Const(3)), env)((1,))
True
>>> compile_block(Block((Assign(Name("x"), "+=", Const(2)),)), env)((1,))
(3,)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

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
    While,
)
from .interp import MAX_LOOP, Env, RangeViolation, c_div, c_mod, evaluate, execute
from .subst import index_chain
from .walk import EXPR_NODES, STMT_NODES, Walker, depth

_PY_OP = {
    Op.ADD: "+", Op.SUB: "-", Op.MUL: "*",
    Op.EQ: "==", Op.NE: "!=", Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">=",
    Op.XOR: "^", Op.BAND: "&", Op.BOR: "|",
}  # fmt: skip
#: the Python source of each binary operator (C#'s ``/`` and ``%`` through helpers that raise ModelError)
_BINOP_SOURCE = {
    Op.AND: "(bool({a}) and bool({b}))",
    Op.OR: "(bool({a}) or bool({b}))",
    Op.IMPLIES: "((not {a}) or bool({b}))",
    Op.DIV: "_div({a}, {b}, {span})",
    Op.MOD: "_mod({a}, {b}, {span})",
    **{op: f"({{a}} {py} {{b}})" for op, py in _PY_OP.items()},
}
#: folds over constant ranges up to this length are unrolled
UNROLL = 64
#: generated source nesting brackets (or indented blocks) deeper than this runs on the interpreter
#: instead: CPython's parser refuses 200 nested brackets and 100 levels of indentation
MAX_NESTING, MAX_INDENT = 180, 90
_COMPOUND = {"+=": Op.ADD, "-=": Op.SUB, "*=": Op.MUL, "/=": Op.DIV, "%=": Op.MOD}


def _div(a, b, span):
    try:
        return c_div(a, b)
    except ZeroDivisionError:
        raise ModelError("division by zero", span) from None


def _mod(a, b, span):
    try:
        return c_mod(a, b)
    except ZeroDivisionError:
        raise ModelError("division by zero", span) from None


def _bound(i, n, what, span):
    if not 0 <= i < n:
        raise RangeViolation(f"index {i} out of bounds 0..{n - 1} of {what}", span)
    return i


def _range_fail(name, value, lo, hi, span):
    raise RangeViolation(f"{name} = {value} is outside its range {{{lo}..{hi}}}", span)


def _call(f, name, span, *args):
    try:
        return f(*args)
    except Exception as exc:  # a user function's failure is the model's error
        raise ModelError(f"function {name}{tuple(args)} failed: {exc}", span) from None


class _Gen(Walker):
    """Python source for one closure; constants it needs go into ``self.ns``.

    Expression methods return source text, their context is the name of the
    values tuple (``v``, or ``w`` inside a block); statement methods append
    lines, their context is ``(lines, indent)``.
    """

    nodes = EXPR_NODES + STMT_NODES

    def __init__(self, env: Env) -> None:
        self.env = env
        self.ns: dict[str, object] = {
            "_div": _div, "_mod": _mod, "_bound": _bound, "_range_fail": _range_fail, "_call": _call,
        }  # fmt: skip
        self.locals: dict[str, tuple[str, bool]] = {}  # CSP# local -> (python name, is array)
        self.fresh = 0

    def const(self, obj) -> str:
        name = f"_k{len(self.ns)}"
        self.ns[name] = obj
        return name

    def tmp(self, stem: str = "t") -> str:
        self.fresh += 1
        return f"_{stem}{self.fresh}"

    # ------------------------------------------------------------ expressions
    def expr(self, e: Expr, v: str) -> str:
        return self.run(e, v)

    def unknown(self, node, ctx):
        raise SemanticError(f"cannot compile {type(node).__name__}", getattr(node, "span", None))

    def Const(self, e: Const, v: str) -> str:
        return repr(e.value)

    def Unary(self, e: Unary, v: str):
        inner = yield e.operand
        return f"(not {inner})" if e.op is Op.NOT else f"(-{inner})"

    def Cond(self, e: Cond, v: str):
        then = yield e.then
        test = yield e.test
        return f"({then} if {test} else {(yield e.orelse)})"

    def Call(self, e: Call, v: str):
        f = self.env.funcs.get(e.func)
        if f is None:
            raise SemanticError(f"unknown function {e.func}", e.span)
        args = []
        for a in e.args:
            args.append(f", {(yield a)}")
        return f"_call({self.const(f)}, {e.func!r}, {self.const(e.span)}{''.join(args)})"

    def Name(self, e: Name, v: str) -> str:
        n = e.name
        if n in self.locals:
            py, is_array = self.locals[n]
            if is_array:
                raise SemanticError(f"array {n} used as a value", e.span)
            return py
        if n in self.env.bound:
            return repr(self.env.bound[n])
        slots = self.env.layout.slots
        if n in slots:
            if slots[n].decl.shape:
                raise SemanticError(f"array {n} used as a value", e.span)
            return f"{v}[{slots[n].offset}]"
        if n in self.env.consts:
            c = self.env.consts[n]
            return repr(c) if isinstance(c, int | bool) else self.const(c)
        raise SemanticError(f"undeclared name {n}", e.span)

    def Binary(self, e: Binary, v: str):
        a = yield e.left
        return self.binop(e.op, a, (yield e.right), e.span)

    def binop(self, op: Op, a: str, b: str, span) -> str:
        form = _BINOP_SOURCE[op]
        return form.format(a=a, b=b, span=self.const(span) if "{span}" in form else "")

    def _path(self, e: Expr, v: str):
        """The variable an index chain names and the source of its indices (a sub-generator)."""
        base, chain = index_chain(e)
        idx: list[str] = []
        for i in reversed(chain):  # the outermost index first, as the interpreter
            idx.append((yield (i, v)))
        if not isinstance(base, Name):
            raise SemanticError("only variables can be indexed", getattr(base, "span", None))
        idx.reverse()
        return base.name, idx

    def flat(self, name: str, idx: list[str], span) -> str:
        """Source of the flat position of global array element ``name[idx]`` (bounds checked)."""
        slot = self.env.layout.slots[name]
        shape = slot.decl.shape
        if len(idx) != len(shape):
            raise SemanticError(f"{name} has {len(shape)} dimensions, got {len(idx)} indices", span)
        sp = self.const(span)
        if all(_is_int(i) for i in idx) and all(0 <= int(i) < n for i, n in zip(idx, shape, strict=True)):
            flat = 0
            for i, n in zip(idx, shape, strict=True):
                flat = flat * n + int(i)
            return str(slot.offset + flat)
        pos = str(slot.offset)
        stride = 1
        for i, n in reversed(list(zip(idx, shape, strict=True))):
            pos = f"{pos} + {stride} * {self.checked(i, str(n), name, sp)}"
            stride *= n
        return pos

    def checked(self, i: str, n: str, name: str, sp: str) -> str:
        """``i`` checked against ``0..n-1`` inline (the walrus keeps it evaluated once)."""
        t = self.tmp("i")
        return f"({t} if 0 <= ({t} := {i}) < {n} else _bound({t}, {n}, {name!r}, {sp}))"

    def Index(self, e: Index, v: str):
        name, idx = yield from self._path(e, v)
        sp = self.const(e.span)
        if name in self.locals:
            py, is_array = self.locals[name]
            if not is_array or len(idx) != 1:
                raise SemanticError(f"{name} is not a one-dimensional local array", e.span)
            return f"{py}[_bound({idx[0]}, len({py}), {name!r}, {sp})]"
        if name in self.env.layout.slots:
            return f"{v}[{self.flat(name, idx, e.span)}]"
        if name in self.env.consts:
            out = self.const(self.env.consts[name])
            for i in idx:
                out = f"{out}[_bound({i}, len({out}), {name!r}, {sp})]"
            return out
        raise SemanticError(f"undeclared array {name}", e.span)

    def Fold(self, e: Fold, v: str):
        lo, hi = (yield e.lo), (yield e.hi)
        if _is_int(lo) and _is_int(hi) and int(hi) - int(lo) < UNROLL and e.op in (Op.AND, Op.OR, Op.ADD):
            return (yield from self._unrolled(e, v, int(lo), int(hi)))
        py = self.tmp("f")
        saved = self.locals.get(e.var)
        self.locals[e.var] = (py, False)
        try:
            body = yield e.body
        finally:
            if saved is None:
                del self.locals[e.var]
            else:
                self.locals[e.var] = saved
        rng = f"range({(yield e.lo)}, ({(yield e.hi)}) + 1)"
        if e.op is Op.AND:
            return f"all({body} for {py} in {rng})"
        if e.op is Op.OR:
            return f"any({body} for {py} in {rng})"
        if e.op is Op.ADD:
            return f"sum({body} for {py} in {rng})"
        raise SemanticError(f"cannot fold with {e.op.value}", e.span)

    def _unrolled(self, e: Fold, v: str, lo: int, hi: int):
        """A fold over a constant range as one expression per index (constant array positions)."""
        saved = self.locals.get(e.var)
        parts = []
        try:
            for k in range(lo, hi + 1):
                self.locals[e.var] = (repr(k), False)
                parts.append((yield e.body))
        finally:
            if saved is None:
                del self.locals[e.var]
            else:
                self.locals[e.var] = saved
        if e.op is Op.ADD:
            return "(0 + " + " + ".join(parts) + ")" if parts else "0"
        if not parts:
            return repr(e.op is Op.AND)
        joiner = " and " if e.op is Op.AND else " or "
        return "(" + joiner.join(f"bool({x})" for x in parts) + ")"

    # ------------------------------------------------------------- statements
    def Block(self, s: Block, ctx):
        for t in s.stmts:  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield t
        if not s.stmts:
            ctx[0].append(f"{ctx[1]}pass")

    def If(self, s: If, ctx):
        out, ind = ctx
        out.append(f"{ind}if {(yield (s.test, 'w'))}:")
        yield (s.then, (out, ind + " "))
        if s.orelse is not None:
            out.append(f"{ind}else:")
            yield (s.orelse, (out, ind + " "))

    def While(self, s: While, ctx):
        out, ind = ctx
        n = self.tmp("n")
        out.append(f"{ind}{n} = 0")
        out.append(f"{ind}while {(yield (s.test, 'w'))}:")
        yield (s.body, (out, ind + " "))
        out.append(f"{ind} {n} += 1")
        msg = repr(f"while loop ran more than {MAX_LOOP} times")
        out.append(f"{ind} if {n} > {MAX_LOOP}: raise _ModelError({msg}, {self.const(s.span)})")
        self.ns["_ModelError"] = ModelError

    def Local(self, s: Local, ctx):
        out, ind = ctx
        py = self.tmp("l")
        if s.size:
            out.append(f"{ind}{py} = [0] * ({(yield (s.size[0], 'w'))})")
            self.locals[s.name] = (py, True)
        else:
            init = (yield (s.init, "w")) if s.init is not None else "0"
            out.append(f"{ind}{py} = {init}")
            self.locals[s.name] = (py, False)

    def ExprStmt(self, s: ExprStmt, ctx):
        ctx[0].append(f"{ctx[1]}{(yield (s.expr, 'w'))}")

    def Assign(self, s: Assign, ctx):
        out, ind = ctx
        # the interpreter's order: index expressions, the value, bounds, the operation, the range
        name, idx = yield from self._path(s.target, "w")
        held = []
        for i in idx:
            if _is_int(i):
                held.append(i)
            else:
                t = self.tmp("j")
                out.append(f"{ind}{t} = {i}")
                held.append(t)
        new = self.tmp("r")
        out.append(f"{ind}{new} = {(yield (s.value, 'w'))}")
        op = _COMPOUND.get(s.op)
        sp = self.const(s.span)
        if name in self.locals:
            py, is_array = self.locals[name]
            ref = f"{py}[_bound({held[0]}, len({py}), {name!r}, {sp})]" if held else py
            out.append(f"{ind}{ref} = {self.binop(op, ref, new, s.span) if op else new}")
            return
        slots = self.env.layout.slots
        if name not in slots:
            if name in self.env.consts or name in self.env.bound:
                raise SemanticError(f"cannot assign to constant or parameter {name}", s.span)
            raise SemanticError(f"undeclared variable {name}", s.span)
        decl = slots[name].decl
        pos = self.flat(name, held, s.span) if (held or decl.shape) else str(slots[name].offset)
        if not _is_int(pos):
            p = self.tmp("p")
            out.append(f"{ind}{p} = {pos}")
            pos = p
        x = self.tmp("x")
        out.append(f"{ind}{x} = {self.binop(op, f'w[{pos}]', new, s.span) if op else new}")
        if not decl.is_bool and (decl.lo is not None or decl.hi is not None):
            test = " or ".join(
                ([f"{x} < {decl.lo}"] if decl.lo is not None else [])
                + ([f"{x} > {decl.hi}"] if decl.hi is not None else [])
            )
            out.append(
                f"{ind}if {x}.__class__ is not bool and ({test}): "
                f"_range_fail({name!r}, {x}, {decl.lo}, {decl.hi}, {sp})"
            )
        out.append(f"{ind}w[{pos}] = {x}")


def _is_int(src: str) -> bool:
    return src.lstrip("-").isdigit()


def _too_deep(src: str) -> bool:
    """True when ``src`` nests brackets deeper than Python's compiler accepts (:data:`MAX_NESTING`)."""
    level = top = 0
    for ch in src:
        if ch in "([{":
            level += 1
            top = max(top, level)
        elif ch in ")]}":
            level -= 1
    return top > MAX_NESTING


def compile_expr(e: Expr, env: Env) -> Callable[[Sequence], object]:
    """A function ``values -> value`` computing ``e`` as :func:`~.interp.evaluate` does."""
    if depth(e) > MAX_NESTING:  # every inner node adds a bracket: too deep without looking further
        return lambda v: evaluate(e, env, v)
    g = _Gen(env)
    src = f"lambda v: {g.expr(e, 'v')}"
    if _too_deep(src):
        return lambda v: evaluate(e, env, v)
    return eval(src, g.ns)  # noqa: S307 - source generated from our own AST


def compile_guard(guards: Sequence[Expr], env: Env) -> Callable[[Sequence], bool] | None:
    """A predicate for the conjunction of ``guards``; None when there is none (always true)."""
    if not guards:
        return None
    held = tuple(guards)
    if max(map(depth, held)) > MAX_NESTING:
        return lambda v: all(bool(evaluate(x, env, v)) for x in held)
    g = _Gen(env)
    src = "lambda v: " + " and ".join(f"bool({g.expr(x, 'v')})" for x in held)
    if _too_deep(src):
        return lambda v: all(bool(evaluate(x, env, v)) for x in held)
    return eval(src, g.ns)  # noqa: S307


def compile_block(block: Stmt | Sequence[Stmt], env: Env) -> Callable[[tuple], tuple] | None:
    """A function ``values -> new values`` running the block(s) in order; None for no statements."""
    stmts = [block] if isinstance(block, Stmt) else list(block)
    if not any(not isinstance(s, Block) or s.stmts for s in stmts):
        return None
    if max(map(depth, stmts)) > MAX_NESTING:
        return _interpreted(stmts, env)
    g = _Gen(env)
    lines = ["def _run(v):", " w = list(v)"]
    for s in stmts:
        saved = dict(g.locals)
        g.run(s, (lines, " "))
        g.locals = saved  # locals live for one block
    lines.append(" return tuple(w)")
    src = "\n".join(lines)
    if _too_deep(src) or max(len(x) - len(x.lstrip(" ")) for x in lines) > MAX_INDENT:
        return _interpreted(stmts, env)
    exec(src, g.ns)  # noqa: S102
    return g.ns["_run"]  # type: ignore[return-value]


def _interpreted(stmts: list[Stmt], env: Env) -> Callable[[tuple], tuple]:
    """:func:`compile_block`'s fallback for blocks nested too deeply for generated Python."""

    def run(v: tuple) -> tuple:
        w = list(v)
        for s in stmts:
            execute(s, env, w)
        return tuple(w)

    return run


class Closures:
    """Compiled guards and updates of one environment, each compiled once per distinct text.

    >>> from .decl import Layout, VarDecl
    >>> from .ast import Binary, Const, Name, Op
    >>> c = Closures(Env(Layout([VarDecl("x", (1,))])))
    >>> g = (Binary(Op.GT, Name("x"), Const(0)),)
    >>> c.guard(g) is c.guard(g), c.guard(())
    (True, None)
    """

    __slots__ = ("env", "guards", "updates")

    def __init__(self, env: Env) -> None:
        self.env = env
        self.guards: dict[tuple, object] = {}
        self.updates: dict[object, object] = {}

    def guard(self, guards: tuple[Expr, ...]):
        """:func:`compile_guard` of the conjunction ``guards`` (None when always true)."""
        f = self.guards.get(guards, 0)
        if f == 0:
            f = self.guards[guards] = compile_guard(guards, self.env)
        return f

    def update(self, blocks: Stmt | tuple[Stmt, ...]):
        """:func:`compile_block` of ``blocks`` (None when there is nothing to run)."""
        # the same text at two places is two updates: each fault names its own place (equality leaves spans out)
        key = (blocks, _places(blocks))
        f = self.updates.get(key, 0)
        if f == 0:
            f = self.updates[key] = compile_block(blocks, self.env)
        return f


def _places(blocks) -> tuple:
    """The spans of ``blocks``' statements, one level into each block: what tells two equal updates apart."""
    if isinstance(blocks, tuple):
        return tuple(_places(b) for b in blocks)
    return (blocks.span, *(getattr(s, "span", None) for s in getattr(blocks, "stmts", ())))
