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
from ..lang.subst import Substitution, index_chain, substitute, substitute_stmt
from ..lang.walk import EXPR_NODES, STMT_NODES, Walker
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


#: the process node classes of :mod:`gravitas_smt.csp.ast`
PROC_NODES: tuple[type, ...] = (
    Stop, Skip, Prefix, ChanOut, ChanIn, Guard, IfProc, Case, Seq, Choice, Parallel, Indexed, Atomic, Hide,
    Interrupt, ProcCall,
)  # fmt: skip


@dataclass(frozen=True, slots=True)
class _CondRef:
    """A named condition to resolve (the walker's entry point for :meth:`Scope.condition`)."""

    name: str
    span: Span | None = None


class ProcRebuild(Walker):
    """Rebuilds a process term from its visited parts; the passes over processes extend it.

    Hooks: :meth:`_bind` (the context inside a binder), :meth:`_binders`
    (the names a channel input binds) and :meth:`_channel` (a channel's
    indices); the context is whatever the pass threads (bound names).
    """

    nodes = PROC_NODES

    def _bind(self, ctx, *names: str):
        raise NotImplementedError

    def _binders(self, p: ChanIn) -> list[str]:
        return [x.name for x in p.params if isinstance(x, Name)]

    def _channel(self, p: ChanOut | ChanIn, ctx):
        return (yield from self._all(p.index))

    @staticmethod
    def _all(xs):
        """The results of visiting each of ``xs`` in order, as a tuple (a sub-generator)."""
        out = []
        for x in xs:
            out.append((yield x))
        return tuple(out)

    def _event(self, ev: EventRef):
        if not ev.indices:
            return ev
        return EventRef(ev.name, (yield from self._all(ev.indices)), ev.span)

    def Stop(self, p: Stop, ctx) -> Proc:
        return p

    Skip = Stop

    def Prefix(self, p: Prefix, ctx):
        ev = yield from self._event(p.event)
        body = yield p.body
        return Prefix(ev, body, (yield p.block) if p.block is not None else None, p.span)

    def ChanOut(self, p: ChanOut, ctx):
        idx = yield from self._channel(p, ctx)
        vals = yield from self._all(p.values)
        body = yield p.body
        blk = (yield p.block) if p.block is not None else None
        return ChanOut(p.channel, vals, body, blk, p.span, index=idx)

    def ChanIn(self, p: ChanIn, ctx):
        idx = yield from self._channel(p, ctx)
        binders = self._binders(p)
        inner = self._bind(ctx, *binders)
        pats = []
        for x in p.params:
            pats.append(x if isinstance(x, Name) and x.name in binders else (yield x))
        guard = (yield (p.guard, inner)) if p.guard is not None else None
        body = yield (p.body, inner)
        blk = (yield (p.block, inner)) if p.block is not None else None
        return ChanIn(p.channel, tuple(pats), body, blk, guard, p.span, index=idx)

    def Guard(self, p: Guard, ctx):
        cond = yield p.cond
        return Guard(cond, (yield p.body), p.span)

    def IfProc(self, p: IfProc, ctx):
        orelse = (yield p.orelse) if p.orelse is not None else None
        test = yield p.test
        return IfProc(test, (yield p.then), orelse, p.kind, p.span)

    def Case(self, p: Case, ctx):
        branches = []
        for c, q in p.branches:
            c2 = yield c
            branches.append((c2, (yield q)))
        default = (yield p.default) if p.default is not None else None
        return Case(tuple(branches), default, p.span)

    def Seq(self, p: Seq, ctx):
        first = yield p.first
        return Seq(first, (yield p.second), p.span)

    def Choice(self, p: Choice, ctx):
        return Choice((yield from self._all(p.procs)), p.internal, p.span)

    def Parallel(self, p: Parallel, ctx):
        return Parallel((yield from self._all(p.procs)), p.interleave, p.span)

    def Indexed(self, p: Indexed, ctx):
        lo = yield p.lo
        hi = yield p.hi
        return Indexed(p.op, p.var, lo, hi, (yield (p.body, self._bind(ctx, p.var))), p.span)

    def Atomic(self, p: Atomic, ctx):
        return Atomic((yield p.body), p.span)

    def Hide(self, p: Hide, ctx):
        body = yield p.body
        events = []
        for e in p.events:
            events.append((yield from self._event(e)))
        return Hide(body, tuple(events), p.span)

    def Interrupt(self, p: Interrupt, ctx):
        body = yield p.body
        return Interrupt(body, (yield p.handler), p.span)

    def ProcCall(self, p: ProcCall, ctx):
        return ProcCall(p.name, (yield from self._all(p.args)), p.span)


class Scope(ProcRebuild):
    """Rewrites nodes against :class:`Names`; ``fail`` builds the error to raise.

    A walker over expressions, statements and processes whose context is the
    :class:`Bound` names at each point; nesting depth costs heap, not stack.
    """

    nodes = EXPR_NODES + STMT_NODES + PROC_NODES + (_CondRef,)

    def __init__(self, names: Names, raw_conditions: Mapping[str, Expr], fail: Fail) -> None:
        self.n = names
        self.raw_conditions = raw_conditions
        self.fail = fail
        self._resolving: list[str] = []
        self._depth = 0

    def unknown(self, node, b):
        kind = "process node"
        if isinstance(node, Expr | Stmt):
            kind = "expression node" if isinstance(node, Expr) else "statement"
        raise self.fail(f"unexpected {kind} {type(node).__name__}", getattr(node, "span", None))

    # ------------------------------------------------------------ entry points
    def condition(self, name: str, span: Span | None = None) -> Expr:
        """The resolved expression of a named condition (conditions may use each other)."""
        return self.run(_CondRef(name, span), Bound())

    def expr(self, e: Expr, b: Bound) -> Expr:
        return self.run(e, b)

    def block(self, blk: Block, b: Bound) -> Block:
        return self.run(blk, b)

    def proc(self, p: Proc, b: Bound) -> Proc:
        return self.run(p, b)

    def proc_call(self, p: ProcCall, b: Bound) -> ProcCall:
        return self.run(p, b)

    def event(self, ev: EventRef, b: Bound) -> EventRef:
        if not ev.indices:
            return ev
        return EventRef(ev.name, tuple(self.run(i, b) for i in ev.indices), ev.span)

    # --------------------------------------------------------- conditions
    def _CondRef(self, c: _CondRef, b: Bound):
        name, span = c.name, c.span
        if name in self.n.conditions:
            return self.n.conditions[name]
        if name in self._resolving:
            cycle = " -> ".join([*self._resolving[self._resolving.index(name) :], name])
            raise self.fail(f"named conditions define each other in a cycle: {cycle}", span)
        self._resolving.append(name)
        try:
            e = yield (self.raw_conditions[name], Bound())
        finally:
            self._resolving.pop()
        self.n.conditions[name] = e
        return e

    # -------------------------------------------------------- expressions
    def Const(self, e: Const, b: Bound) -> Expr:
        return e

    def Index(self, e: Index, b: Bound):
        base = yield e.base
        return Index(base, (yield e.index), e.span)

    def Unary(self, e: Unary, b: Bound):
        return Unary(e.op, (yield e.operand), e.span)

    def Binary(self, e: Binary, b: Bound):
        left = yield e.left
        return Binary(e.op, left, (yield e.right), e.span)

    def Cond(self, e: Cond, b: Bound):
        test = yield e.test
        then = yield e.then
        return Cond(test, then, (yield e.orelse), e.span)

    def Fold(self, e: Fold, b: Bound):
        lo = yield e.lo
        hi = yield e.hi
        return Fold(e.op, e.var, lo, hi, (yield (e.body, b.plus(e.var))), e.span)

    def Name(self, e: Name, b: Bound):
        n = e.name
        if n in b or n in self.n.variables or n in self.n.consts:
            return e
        if n in self.raw_conditions:
            return (yield (_CondRef(n, e.span), b))
        if n in self.n.macros:
            params, body = self.n.macros[n]
            value = body if isinstance(body, Expr) else block_value(body)
            if not params and value is not None:
                return (yield from self._expand(n, value, {}, b, e.span))
            if params:
                raise self.fail(
                    f"macro {n} takes {len(params)} argument(s); call it as call({n}, ...)", e.span
                )
            raise self.fail(f"macro {n} has a statement body and cannot be used as a value", e.span)
        if n in self.n.processes:
            raise self.fail(f"process {n} used as a value", e.span)
        known = [*b.fixed, *b.local, *self.n.variables, *self.n.consts, *self.raw_conditions]
        raise self.fail(f"undeclared name {n}{did_you_mean(n, known)}", e.span)

    def Call(self, e: Call, b: Bound):
        f = e.func
        if f in self.n.macros:
            params, body = self.n.macros[f]
            body = body if isinstance(body, Expr) else block_value(body)  # type: ignore[assignment]
            if body is None:
                raise self.fail(
                    f"macro {f} has a statement body and cannot be used in an expression", e.span
                )
            self.check_arity("macro", f, len(params), len(e.args), e.span)
            return (yield from self._expand(f, body, dict(zip(params, e.args, strict=True)), b, e.span))
        if f in self.n.funcs:
            return Call(f, (yield from self._all(e.args)), e.span)
        if f in self.n.processes:
            raise self.fail(f"process {f} called inside an expression", e.span)
        raise self.fail(
            f"unknown function {f} (not a macro; no #import or registered function provides it)"
            + did_you_mean(f, [*self.n.funcs, *self.n.macros]),
            e.span,
        )

    def _expand(self, name: str, body, args: dict[str, Expr], b: Bound, span: Span | None):
        """A macro's body with the arguments substituted, scope-checked in turn (a sub-generator)."""
        self._enter(name, span)
        try:
            m = subst_block(body, args) if isinstance(body, Block) else subst_expr(body, args)
            return (yield (m, b))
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
    def Block(self, blk: Block, b: Bound):
        out: list[Stmt] = []
        for s in blk.stmts:
            out.append((yield (s, b)))
            if type(s) is Local:  # a local is visible in the statements after it
                b = b.plus_local(s.name)
        return Block(tuple(out), blk.span)

    def Assign(self, s: Assign, b: Bound):
        target = yield from self._lvalue(s.target, b)
        return Assign(target, s.op, (yield s.value), s.span)

    def Local(self, s: Local, b: Bound):
        init = (yield s.init) if s.init is not None else None
        size = yield from self._all(s.size)
        return Local(s.name, init, size, s.span)

    def If(self, s: If, b: Bound):
        orelse = (yield s.orelse) if s.orelse is not None else None
        test = yield s.test
        return If(test, (yield s.then), orelse, s.span)

    def While(self, s: While, b: Bound):
        test = yield s.test
        return While(test, (yield s.body), s.span)

    def ExprStmt(self, s: ExprStmt, b: Bound):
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
                return (yield from self._expand(e.func, body, dict(zip(params, e.args, strict=True)), b, e.span))
        return ExprStmt((yield e), s.span)

    def _lvalue(self, t: Expr, b: Bound):
        base, _ = index_chain(t)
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
        return (yield t)

    # ---------------------------------------------------------- processes
    def _bind(self, b: Bound, *names: str) -> Bound:
        return b.plus(*names)

    def _binders(self, p: ChanIn) -> list[str]:
        return [x.name for x in p.params if isinstance(x, Name) and x.name not in self.n.consts]

    def _channel(self, p: ChanOut | ChanIn, b: Bound):
        name, index = p.channel, p.index
        if name not in self.n.channels:
            raise self.fail(f"undeclared channel {name}{did_you_mean(name, self.n.channels)}", p.span)
        shape = self.n.channels[name]
        if len(index) != len(shape):
            raise self.fail(
                f"channel {name} has {len(shape)} dimensions, used with {len(index)} indices", p.span
            )
        return (yield from self._all(index))

    def ProcCall(self, p: ProcCall, b: Bound):
        if p.name not in self.n.processes:
            if p.name in self.n.variables or p.name in self.n.consts or p.name in b:
                raise self.fail(f"{p.name} is not a process", p.span)
            known = [*self.n.processes, "Skip", "Stop"]
            raise self.fail(f"unknown process {p.name}{did_you_mean(p.name, known)}", p.span)
        self.check_arity("process", p.name, self.n.processes[p.name], len(p.args), p.span)
        return ProcCall(p.name, (yield from self._all(p.args)), p.span)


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


# ---------------------------------------------------------------- macro values


def block_value(blk: Block) -> Expr | None:
    """The value of a macro block used as an expression, when it has one.

    PAT macros are textual; ``#define d if (a > b) {a - b} else {b - a};`` is
    used as a value. A block of one expression statement is that expression;
    ``if (c) {v} else {w}`` with value branches is ``c ? v : w``.
    """
    return _BlockValue().run(blk)


class _BlockValue(Walker):
    """The value of a statement, or None (one method per statement kind)."""

    nodes = STMT_NODES

    def Block(self, s, ctx):
        return (yield s.stmts[0]) if len(s.stmts) == 1 else None

    def ExprStmt(self, s, ctx):
        return s.expr

    def If(self, s, ctx):
        if s.orelse is None:
            return None
        then = yield s.then
        if then is None:
            return None
        orelse = yield s.orelse
        return Cond(s.test, then, orelse, s.span) if orelse is not None else None

    def _none(self, s, ctx):
        return None

    Assign = Local = While = _none


# -------------------------------------------------------------- substitution


def subst_expr(e: Expr, m: Mapping[str, Expr]) -> Expr:
    """``e`` with the names in ``m`` replaced (fold variables shadow): :func:`~gravitas_smt.lang.subst.substitute`."""
    return substitute(e, m)


def subst_block(blk: Block, m: Mapping[str, Expr]) -> Block:
    """A macro's block with its parameters replaced by the arguments (textually, as PAT does)."""
    return substitute_stmt(blk, m)  # type: ignore[return-value]


class _SubstProc(ProcRebuild, Substitution):
    """:class:`~gravitas_smt.lang.subst.Substitution` extended to processes (binders shadow)."""

    nodes = Substitution.nodes + PROC_NODES

    def _bind(self, bound: frozenset[str], *names: str) -> frozenset[str]:
        return bound | frozenset(names)


def subst_proc(p: Proc, m: Mapping[str, Expr]) -> Proc:
    """``p`` with the names in ``m`` replaced in every expression (binders shadow)."""
    if not m or isinstance(p, Stop | Skip):
        return p
    return _SubstProc(m).run(p, frozenset())


# ----------------------------------------------------------- unguarded calls


def head_calls(p: Proc) -> list[ProcCall]:
    """Process calls ``p`` can unfold before making any step (event, tau, channel, ``if``).

    A cycle of these (``P() = P();``, ``P() = Q() [] a -> P(); Q() = P();``)
    is recursion that never makes progress. A call under a guard is not
    counted: ``[cap[j] == 0] Visitor(i, j + 1)`` stops when the data says so.
    """
    out: list[ProcCall] = []
    todo = [p]
    while todo:
        q = todo.pop()
        if type(q) is ProcCall:
            out.append(q)  # type: ignore[arg-type]
        else:
            todo.extend(reversed(_HEADS.get(type(q), _NO_HEADS)(q)))
    return out


def _NO_HEADS(p: Proc) -> tuple:
    return ()


_HEADS = {
    Choice: lambda p: p.procs,
    Parallel: lambda p: p.procs,
    Atomic: lambda p: (p.body,),
    Hide: lambda p: (p.body,),
    Indexed: lambda p: (p.body,),
    Interrupt: lambda p: (p.body, p.handler),
    Seq: lambda p: (p.first,),
}
