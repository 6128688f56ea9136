"""Print expressions and statements back as CSP# text.

Output is fully parenthesised where precedence could matter, so that
``parse(show(e)) == e`` holds structurally (the round trip is a tested law).
"""

from __future__ import annotations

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


def show(e: Expr) -> str:
    """CSP# text of an expression.

    >>> show(Binary(Op.AND, Name("a"), Unary(Op.NOT, Binary(Op.LT, Name("x"), Const(3)))))
    '(a && !(x < 3))'
    """
    if isinstance(e, Const):
        if isinstance(e.value, bool):
            return "true" if e.value else "false"
        return str(e.value) if e.value >= 0 else f"({e.value})"
    if isinstance(e, Name):
        return e.name
    if isinstance(e, Index):
        return f"{show(e.base)}[{show(e.index)}]"
    if isinstance(e, Unary):
        return f"!{show(e.operand)}" if e.op is Op.NOT else f"(-{show(e.operand)})"
    if isinstance(e, Binary):
        if e.op is Op.IMPLIES:
            return f"(!{show(e.left)} || {show(e.right)})"
        return f"({show(e.left)} {e.op.value} {show(e.right)})"
    if isinstance(e, Cond):
        return f"({show(e.test)} ? {show(e.then)} : {show(e.orelse)})"
    if isinstance(e, Call):
        return f"call({', '.join([e.func, *map(show, e.args)])})"
    if isinstance(e, Fold):
        return f"({e.op.value} {e.var}:{{{show(e.lo)}..{show(e.hi)}}}@{show(e.body)})"
    raise TypeError(f"cannot show {type(e).__name__}")


def show_stmt(s: Stmt, indent: str = "") -> str:
    """CSP# text of a statement (a block prints its statements without braces).

    >>> show_stmt(Block((Assign(Name("x"), "+=", Const(1)), Assign(Name("y"), "=", Name("x")))))
    'x += 1; y = x;'
    """
    if isinstance(s, Block):
        return " ".join(show_stmt(t) for t in s.stmts)
    if isinstance(s, Assign):
        return f"{show(s.target)} {s.op} {show(s.value)};"
    if isinstance(s, Local):
        if s.size:
            return f"var {s.name}[{show(s.size[0])}];"
        return f"var {s.name} = {show(s.init)};" if s.init is not None else f"var {s.name};"
    if isinstance(s, If):
        out = f"if ({show(s.test)}) {{ {show_stmt(s.then)} }}"
        if s.orelse is not None:
            out += f" else {{ {show_stmt(s.orelse)} }}"
        return out
    if isinstance(s, While):
        return f"while ({show(s.test)}) {{ {show_stmt(s.body)} }}"
    if isinstance(s, ExprStmt):
        return f"{show(s.expr)};"
    raise TypeError(f"cannot show {type(s).__name__}")
