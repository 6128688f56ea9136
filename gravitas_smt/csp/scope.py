"""Scope checking and expansion of one model's expressions, statements and processes.

:class:`Scope` rewrites the parser's nodes into what the engines consume:

* a named condition (``#define goal x == 3;``) is replaced by its expression
  wherever it is used, so engines never see condition names;
* a macro (``#define f(i) {stmts};`` or ``#define f(i) expr;``) is expanded
  where it is called, ``call(f, x)`` or ``f(x)``, by substituting the
  arguments for the parameters (textually, as PAT does);
* every other name must be a process parameter, a bound name (indexed
  process variable, fold variable, channel input, block local), a global
  variable, a constant or an enum member; otherwise a :class:`SemanticError`
  says so at the name's position. Assignments to constants and parameters,
  unknown processes, wrong arities, unknown channels and functions are
  errors too.

Constants stay as ``Name`` nodes (the interpreter looks them up in
``Model.consts``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from difflib import get_close_matches

from ..errors import SemanticError, Span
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
from ..lang.decl import VarDecl
from .ast import (
    Atomic,
    Case,
    ChanIn,
    ChanOut,
    Choice,
    EventRef,
    Guard,
    Hide,
    IfProc,
    Indexed,
    Interrupt,
    Parallel,
    Prefix,
    Proc,
    ProcCall,
    Seq,
    Skip,
    Stop,
)

#: macro expansions nested deeper than this are taken to be recursive
MAX_MACRO_DEPTH = 50

Fail = Callable[[str, Span | None], SemanticError]


@dataclass
class Names:
    """What a model declares, as resolution has collected it."""

    consts: Mapping[str, object]
    variables: Mapping[str, VarDecl]
    macros: Mapping[str, tuple[tuple[str, ...], Block | Expr]]
    processes: Mapping[str, int]  # name -> arity
    channels: Mapping[str, tuple[int, ...]]  # name -> shape (() for a plain channel)
    funcs: Mapping[str, Callable]
    conditions: dict[str, Expr] = field(default_factory=dict)  # resolved, filled lazily


@dataclass(frozen=True, slots=True)
class Bound:
    """Names bound at a point: read-only ones (parameters, ranges, inputs) and block locals."""

    fixed: frozenset[str] = frozenset()
    local: frozenset[str] = frozenset()

    def plus(self, *names: str) -> Bound:
        return Bound(self.fixed | frozenset(names), self.local - frozenset(names))

    def plus_local(self, name: str) -> Bound:
        return Bound(self.fixed - {name}, self.local | {name})

    def __contains__(self, name: str) -> bool:
        return name in self.fixed or name in self.local


class Scope:
    """Rewrites nodes against :class:`Names`; ``fail`` builds the error to raise."""

    def __init__(self, names: Names, raw_conditions: Mapping[str, Expr], fail: Fail) -> None:
        self.n = names
        self.raw_conditions = raw_conditions
        self.fail = fail
        self._resolving: list[str] = []
        self._depth = 0

    # --------------------------------------------------------- conditions
    def condition(self, name: str, span: Span | None = None) -> Expr:
        """The resolved expression of a named condition (conditions may use each other)."""
        if name in self.n.conditions:
            return self.n.conditions[name]
        if name in self._resolving:
            cycle = " -> ".join([*self._resolving[self._resolving.index(name) :], name])
            raise self.fail(f"named conditions define each other in a cycle: {cycle}", span)
        self._resolving.append(name)
        try:
            e = self.expr(self.raw_conditions[name], Bound())
        finally:
            self._resolving.pop()
        self.n.conditions[name] = e
        return e

    # -------------------------------------------------------- expressions
    def expr(self, e: Expr, b: Bound) -> Expr:
        if isinstance(e, Const):
            return e
        if isinstance(e, Name):
            return self.name(e, b)
        if isinstance(e, Index):
            base = self.expr(e.base, b)
            return Index(base, self.expr(e.index, b), e.span)
        if isinstance(e, Unary):
            return Unary(e.op, self.expr(e.operand, b), e.span)
        if isinstance(e, Binary):
            return Binary(e.op, self.expr(e.left, b), self.expr(e.right, b), e.span)
        if isinstance(e, Cond):
            return Cond(self.expr(e.test, b), self.expr(e.then, b), self.expr(e.orelse, b), e.span)
        if isinstance(e, Fold):
            lo, hi = self.expr(e.lo, b), self.expr(e.hi, b)
            return Fold(e.op, e.var, lo, hi, self.expr(e.body, b.plus(e.var)), e.span)
        if isinstance(e, Call):
            return self.call(e, b)
        raise self.fail(f"unexpected expression node {type(e).__name__}", getattr(e, "span", None))

    def name(self, e: Name, b: Bound) -> Expr:
        n = e.name
        if n in b or n in self.n.variables or n in self.n.consts:
            return e
        if n in self.raw_conditions:
            return self.condition(n, e.span)
        if n in self.n.macros:
            params, body = self.n.macros[n]
            value = body if isinstance(body, Expr) else block_value(body)
            if not params and value is not None:
                return self.expand_expr(n, value, {}, b, e.span)
            if params:
                raise self.fail(
                    f"macro {n} takes {len(params)} argument(s); call it as call({n}, ...)", e.span
                )
            raise self.fail(f"macro {n} has a statement body and cannot be used as a value", e.span)
        if n in self.n.processes:
            raise self.fail(f"process {n} used as a value", e.span)
        known = [*b.fixed, *b.local, *self.n.variables, *self.n.consts, *self.raw_conditions]
        raise self.fail(f"undeclared name {n}{did_you_mean(n, known)}", e.span)

    def call(self, e: Call, b: Bound) -> Expr:
        f = e.func
        if f in self.n.macros:
            params, body = self.n.macros[f]
            body = body if isinstance(body, Expr) else block_value(body)  # type: ignore[assignment]
            if body is None:
                raise self.fail(
                    f"macro {f} has a statement body and cannot be used in an expression", e.span
                )
            self.check_arity("macro", f, len(params), len(e.args), e.span)
            return self.expand_expr(f, body, dict(zip(params, e.args, strict=True)), b, e.span)
        if f in self.n.funcs:
            return Call(f, tuple(self.expr(a, b) for a in e.args), e.span)
        if f in self.n.processes:
            raise self.fail(f"process {f} called inside an expression", e.span)
        raise self.fail(
            f"unknown function {f} (not a macro; no #import or registered function provides it)"
            + did_you_mean(f, [*self.n.funcs, *self.n.macros]),
            e.span,
        )

    def expand_expr(
        self, name: str, body: Expr, args: dict[str, Expr], b: Bound, span: Span | None
    ) -> Expr:
        self._enter(name, span)
        try:
            return self.expr(subst_expr(body, args), b)
        finally:
            self._depth -= 1

    def _enter(self, name: str, span: Span | None) -> None:
        self._depth += 1
        if self._depth > MAX_MACRO_DEPTH:
            self._depth = 0
            raise self.fail(f"macro {name} expands into itself (recursive macro)", span)

    @staticmethod
    def check_arity_msg(kind: str, name: str, want: int, got: int) -> str:
        return f"{kind} {name} takes {want} argument{'s' if want != 1 else ''}, given {got}"

    def check_arity(self, kind: str, name: str, want: int, got: int, span: Span | None) -> None:
        if want != got:
            raise self.fail(self.check_arity_msg(kind, name, want, got), span)

    # --------------------------------------------------------- statements
    def block(self, blk: Block, b: Bound) -> Block:
        out: list[Stmt] = []
        for s in blk.stmts:
            t, b = self.stmt(s, b)
            out.append(t)
        return Block(tuple(out), blk.span)

    def stmt(self, s: Stmt, b: Bound) -> tuple[Stmt, Bound]:
        if isinstance(s, Block):
            return self.block(s, b), b
        if isinstance(s, Assign):
            return Assign(self.lvalue(s.target, b), s.op, self.expr(s.value, b), s.span), b
        if isinstance(s, Local):
            init = self.expr(s.init, b) if s.init is not None else None
            size = tuple(self.expr(x, b) for x in s.size)
            return Local(s.name, init, size, s.span), b.plus_local(s.name)
        if isinstance(s, If):
            orelse = self.block(s.orelse, b) if s.orelse is not None else None
            return If(self.expr(s.test, b), self.block(s.then, b), orelse, s.span), b
        if isinstance(s, While):
            return While(self.expr(s.test, b), self.block(s.body, b), s.span), b
        if isinstance(s, ExprStmt):
            return self.expr_stmt(s, b), b
        raise self.fail(f"unexpected statement {type(s).__name__}", getattr(s, "span", None))

    def expr_stmt(self, s: ExprStmt, b: Bound) -> Stmt:
        e = s.expr
        if isinstance(e, Name) and e.name in self.n.macros:
            e = Call(e.name, (), e.span)
        if not isinstance(e, Call):
            raise self.fail(
                "this statement has no effect (an expression that is not a call)", s.span
            )
        if e.func in self.n.macros:
            params, body = self.n.macros[e.func]
            self.check_arity("macro", e.func, len(params), len(e.args), e.span)
            if isinstance(body, Block):
                self._enter(e.func, e.span)
                try:
                    return self.block(subst_block(body, dict(zip(params, e.args, strict=True))), b)
                finally:
                    self._depth -= 1
        return ExprStmt(self.expr(e, b), s.span)

    def lvalue(self, t: Expr, b: Bound) -> Expr:
        base = t
        while isinstance(base, Index):
            base = base.base
        if not isinstance(base, Name):
            raise self.fail("only variables can be assigned", getattr(t, "span", None))
        n = base.name
        if n in b.local:
            pass
        elif n in b.fixed:
            raise self.fail(f"cannot assign to parameter {n}", base.span)
        elif n in self.n.consts:
            raise self.fail(f"cannot assign to constant {n}", base.span)
        elif n in self.raw_conditions:
            raise self.fail(f"cannot assign to named condition {n}", base.span)
        elif n not in self.n.variables:
            known = [*b.local, *self.n.variables]
            raise self.fail(f"undeclared variable {n}{did_you_mean(n, known)}", base.span)
        return self.expr(t, b)

    # ---------------------------------------------------------- processes
    def event(self, ev: EventRef, b: Bound) -> EventRef:
        if not ev.indices:
            return ev
        return EventRef(ev.name, tuple(self.expr(i, b) for i in ev.indices), ev.span)

    def opt_block(self, blk: Block | None, b: Bound) -> Block | None:
        return self.block(blk, b) if blk is not None else None

    def channel(
        self, name: str, index: tuple[Expr, ...], b: Bound, span: Span | None
    ) -> tuple[Expr, ...]:
        if name not in self.n.channels:
            raise self.fail(f"undeclared channel {name}{did_you_mean(name, self.n.channels)}", span)
        shape = self.n.channels[name]
        if len(index) != len(shape):
            raise self.fail(
                f"channel {name} has {len(shape)} dimensions, used with {len(index)} indices", span
            )
        return tuple(self.expr(i, b) for i in index)

    def proc(self, p: Proc, b: Bound) -> Proc:  # noqa: C901 - one case per process form
        if isinstance(p, Stop | Skip):
            return p
        if isinstance(p, Prefix):
            return Prefix(
                self.event(p.event, b), self.proc(p.body, b), self.opt_block(p.block, b), p.span
            )
        if isinstance(p, ChanOut):
            idx = self.channel(p.channel, p.index, b, p.span)
            vals = tuple(self.expr(v, b) for v in p.values)
            return ChanOut(
                p.channel, vals, self.proc(p.body, b), self.opt_block(p.block, b), p.span, index=idx
            )
        if isinstance(p, ChanIn):
            idx = self.channel(p.channel, p.index, b, p.span)
            binders = [
                x.name for x in p.params if isinstance(x, Name) and x.name not in self.n.consts
            ]
            inner = b.plus(*binders)
            pats = tuple(
                x if isinstance(x, Name) and x.name in binders else self.expr(x, b)
                for x in p.params
            )
            guard = self.expr(p.guard, inner) if p.guard is not None else None
            body, blk = self.proc(p.body, inner), self.opt_block(p.block, inner)
            return ChanIn(p.channel, pats, body, blk, guard, p.span, index=idx)
        if isinstance(p, Guard):
            return Guard(self.expr(p.cond, b), self.proc(p.body, b), p.span)
        if isinstance(p, IfProc):
            orelse = self.proc(p.orelse, b) if p.orelse is not None else None
            return IfProc(self.expr(p.test, b), self.proc(p.then, b), orelse, p.kind, p.span)
        if isinstance(p, Case):
            branches = tuple((self.expr(c, b), self.proc(q, b)) for c, q in p.branches)
            default = self.proc(p.default, b) if p.default is not None else None
            return Case(branches, default, p.span)
        if isinstance(p, Seq):
            return Seq(self.proc(p.first, b), self.proc(p.second, b), p.span)
        if isinstance(p, Choice):
            return Choice(tuple(self.proc(q, b) for q in p.procs), p.internal, p.span)
        if isinstance(p, Parallel):
            return Parallel(tuple(self.proc(q, b) for q in p.procs), p.interleave, p.span)
        if isinstance(p, Indexed):
            lo, hi = self.expr(p.lo, b), self.expr(p.hi, b)
            return Indexed(p.op, p.var, lo, hi, self.proc(p.body, b.plus(p.var)), p.span)
        if isinstance(p, Atomic):
            return Atomic(self.proc(p.body, b), p.span)
        if isinstance(p, Hide):
            return Hide(self.proc(p.body, b), tuple(self.event(e, b) for e in p.events), p.span)
        if isinstance(p, Interrupt):
            return Interrupt(self.proc(p.body, b), self.proc(p.handler, b), p.span)
        if isinstance(p, ProcCall):
            return self.proc_call(p, b)
        raise self.fail(f"unexpected process node {type(p).__name__}", getattr(p, "span", None))

    def proc_call(self, p: ProcCall, b: Bound) -> ProcCall:
        if p.name not in self.n.processes:
            if p.name in self.n.variables or p.name in self.n.consts or p.name in b:
                raise self.fail(f"{p.name} is not a process", p.span)
            known = [*self.n.processes, "Skip", "Stop"]
            raise self.fail(f"unknown process {p.name}{did_you_mean(p.name, known)}", p.span)
        self.check_arity("process", p.name, self.n.processes[p.name], len(p.args), p.span)
        return ProcCall(p.name, tuple(self.expr(a, b) for a in p.args), p.span)


def did_you_mean(name: str, known) -> str:
    """`` (did you mean X?)`` when a declared name is close to ``name``, else nothing.

    >>> did_you_mean("skip", ["Skip", "Stop"])
    ' (did you mean Skip?)'
    """
    by_case = {k.lower(): k for k in known}
    if name.lower() in by_case:
        return f" (did you mean {by_case[name.lower()]}?)"
    close = get_close_matches(name, list(known), n=1, cutoff=0.8)
    return f" (did you mean {close[0]}?)" if close else ""


# -------------------------------------------------------------- substitution


def block_value(blk: Block) -> Expr | None:
    """The value of a macro block used as an expression, when it has one.

    PAT macros are textual; ``#define d if (a > b) {a - b} else {b - a};`` is
    used as a value. A block of one expression statement is that expression;
    ``if (c) {v} else {w}`` with value branches is ``c ? v : w``.
    """
    if len(blk.stmts) != 1:
        return None
    s = blk.stmts[0]
    if isinstance(s, ExprStmt):
        return s.expr
    if isinstance(s, Block):
        return block_value(s)
    if isinstance(s, If) and s.orelse is not None:
        then, orelse = block_value(s.then), block_value(s.orelse)
        if then is not None and orelse is not None:
            return Cond(s.test, then, orelse, s.span)
    return None


def subst_expr(e: Expr, m: Mapping[str, Expr]) -> Expr:
    """``e`` with the names in ``m`` replaced (fold variables shadow)."""
    if not m:
        return e
    if isinstance(e, Name):
        return m.get(e.name, e)
    if isinstance(e, Const):
        return e
    if isinstance(e, Index):
        return Index(subst_expr(e.base, m), subst_expr(e.index, m), e.span)
    if isinstance(e, Unary):
        return Unary(e.op, subst_expr(e.operand, m), e.span)
    if isinstance(e, Binary):
        return Binary(e.op, subst_expr(e.left, m), subst_expr(e.right, m), e.span)
    if isinstance(e, Cond):
        return Cond(subst_expr(e.test, m), subst_expr(e.then, m), subst_expr(e.orelse, m), e.span)
    if isinstance(e, Call):
        return Call(e.func, tuple(subst_expr(a, m) for a in e.args), e.span)
    if isinstance(e, Fold):
        inner = {k: v for k, v in m.items() if k != e.var}
        return Fold(
            e.op, e.var, subst_expr(e.lo, m), subst_expr(e.hi, m), subst_expr(e.body, inner), e.span
        )
    return e


def subst_block(blk: Block, m: Mapping[str, Expr]) -> Block:
    """A macro's block with its parameters replaced by the arguments."""
    return Block(tuple(_subst_stmt(s, m) for s in blk.stmts), blk.span)


def _subst_stmt(s: Stmt, m: Mapping[str, Expr]) -> Stmt:
    if isinstance(s, Block):
        return subst_block(s, m)
    if isinstance(s, Assign):
        return Assign(subst_expr(s.target, m), s.op, subst_expr(s.value, m), s.span)
    if isinstance(s, Local):
        init = subst_expr(s.init, m) if s.init is not None else None
        return Local(s.name, init, tuple(subst_expr(x, m) for x in s.size), s.span)
    if isinstance(s, If):
        orelse = subst_block(s.orelse, m) if s.orelse is not None else None
        return If(subst_expr(s.test, m), subst_block(s.then, m), orelse, s.span)
    if isinstance(s, While):
        return While(subst_expr(s.test, m), subst_block(s.body, m), s.span)
    if isinstance(s, ExprStmt):
        return ExprStmt(subst_expr(s.expr, m), s.span)
    return s


def subst_proc(p: Proc, m: Mapping[str, Expr]) -> Proc:  # noqa: C901 - one case per process form
    """``p`` with the names in ``m`` replaced in every expression (binders shadow)."""
    if not m or isinstance(p, Stop | Skip):
        return p

    def ev(e: EventRef) -> EventRef:
        return (
            EventRef(e.name, tuple(subst_expr(i, m) for i in e.indices), e.span) if e.indices else e
        )

    def blk(b: Block | None, mm: Mapping[str, Expr] = m) -> Block | None:
        return subst_block(b, mm) if b is not None else None

    if isinstance(p, Prefix):
        return Prefix(ev(p.event), subst_proc(p.body, m), blk(p.block), p.span)
    if isinstance(p, ChanOut):
        vals = tuple(subst_expr(v, m) for v in p.values)
        idx = tuple(subst_expr(i, m) for i in p.index)
        return ChanOut(p.channel, vals, subst_proc(p.body, m), blk(p.block), p.span, index=idx)
    if isinstance(p, ChanIn):
        bound = {x.name for x in p.params if isinstance(x, Name)}
        inner = {k: v for k, v in m.items() if k not in bound}
        pats = tuple(x if isinstance(x, Name) else subst_expr(x, m) for x in p.params)
        guard = subst_expr(p.guard, inner) if p.guard is not None else None
        idx = tuple(subst_expr(i, m) for i in p.index)
        return ChanIn(
            p.channel,
            pats,
            subst_proc(p.body, inner),
            blk(p.block, inner),
            guard,
            p.span,
            index=idx,
        )
    if isinstance(p, Guard):
        return Guard(subst_expr(p.cond, m), subst_proc(p.body, m), p.span)
    if isinstance(p, IfProc):
        orelse = subst_proc(p.orelse, m) if p.orelse is not None else None
        return IfProc(subst_expr(p.test, m), subst_proc(p.then, m), orelse, p.kind, p.span)
    if isinstance(p, Case):
        branches = tuple((subst_expr(c, m), subst_proc(q, m)) for c, q in p.branches)
        return Case(branches, subst_proc(p.default, m) if p.default is not None else None, p.span)
    if isinstance(p, Seq):
        return Seq(subst_proc(p.first, m), subst_proc(p.second, m), p.span)
    if isinstance(p, Choice):
        return Choice(tuple(subst_proc(q, m) for q in p.procs), p.internal, p.span)
    if isinstance(p, Parallel):
        return Parallel(tuple(subst_proc(q, m) for q in p.procs), p.interleave, p.span)
    if isinstance(p, Indexed):
        inner = {k: v for k, v in m.items() if k != p.var}
        return Indexed(
            p.op, p.var, subst_expr(p.lo, m), subst_expr(p.hi, m), subst_proc(p.body, inner), p.span
        )
    if isinstance(p, Atomic):
        return Atomic(subst_proc(p.body, m), p.span)
    if isinstance(p, Hide):
        return Hide(subst_proc(p.body, m), tuple(ev(e) for e in p.events), p.span)
    if isinstance(p, Interrupt):
        return Interrupt(subst_proc(p.body, m), subst_proc(p.handler, m), p.span)
    if isinstance(p, ProcCall):
        return ProcCall(p.name, tuple(subst_expr(a, m) for a in p.args), p.span)
    return p


# ----------------------------------------------------------- unguarded calls


def head_calls(p: Proc) -> list[ProcCall]:
    """Process calls ``p`` can unfold before making any step (event, tau, channel, ``if``).

    A cycle of these (``P() = P();``, ``P() = Q() [] a -> P(); Q() = P();``)
    is recursion that never makes progress. A call under a guard is not
    counted: ``[cap[j] == 0] Visitor(i, j + 1)`` stops when the data says so.
    """
    if isinstance(p, ProcCall):
        return [p]
    if isinstance(p, Choice | Parallel):
        return [c for q in p.procs for c in head_calls(q)]
    if isinstance(p, Atomic | Hide | Indexed):
        return head_calls(p.body)
    if isinstance(p, Interrupt):
        return head_calls(p.body) + head_calls(p.handler)
    if isinstance(p, Seq):
        return head_calls(p.first)
    return []
