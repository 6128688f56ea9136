"""The lark tree -> AST transformer of the CSP# grammar (``grammar.lark``).

One method per rule or alias of the grammar; ``__default__`` raises, so a
rule without a method is a loud bug (a test checks that every rule has one).
Every node gets the :class:`~gravitas_smt.errors.Span` of its text. Chains of
one binary process operator are flattened into one n-ary node.
"""

from __future__ import annotations

from lark import Token, Transformer_NonRecursive, v_args
from lark.exceptions import GrammarError, VisitError

from .. import budget
from ..errors import InternalError, ParseError, Span, UnsupportedError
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
    Op,
    Stmt,
    Unary,
    While,
)
from ..lang.build import nest
from ..lang.subst import target_name
from .ast import (
    Assertion,
    AssertKind,
    Atomic,
    Case,
    ChanIn,
    ChanOut,
    Choice,
    EventRef,
    Guard,
    Hide,
    IfKind,
    IfProc,
    Indexed,
    IndexedOp,
    Interrupt,
    LBinary,
    LEvent,
    LProp,
    LUnary,
    Parallel,
    Prefix,
    ProcCall,
    ProcDef,
    Seq,
    Skip,
    Stop,
)
from .raw import (
    RawAlphabet,
    RawArray,
    RawAssert,
    RawChannel,
    RawDefine,
    RawEnum,
    RawImport,
    RawInclude,
    RawMacro,
    RawVar,
)
from .scope import subst_expr, subst_proc

#: the character that marks the ``;`` ending a process definition (see :mod:`.parser`)
END_MARK = "\u2063"
#: the bound variable of ``|||{N}@P`` (N copies of P); no CSP# name can clash with it
REPLICA_VAR = "#copy"


def _op(tok: str) -> Op:
    return Op(str(tok))


@v_args(meta=True)
class ToAst(Transformer_NonRecursive):
    """lark tree -> AST. One method per rule or alias; anything else is a bug (``__default__``)."""

    def __init__(self, filename: str | None = None, text: str = "") -> None:
        super().__init__(visit_tokens=False)  # no method is named after a terminal: tokens stay Tokens
        self.filename = filename
        self.text = text
        self._nodes = 0

    def _call_userfunc(self, tree, new_children=None):
        """lark's dispatch, with each rule's function looked up once per class.

        lark's own builds a new ``v_args`` wrapper (``functools.update_wrapper``) at every
        node and meets no method at every token; this is one dict lookup. Every 64th node is a
        :func:`~gravitas_smt.budget.tick`: the transform of a long text keeps the run's time limit.
        """
        self._nodes += 1
        if not self._nodes & 63:
            budget.tick("parsing", every=4)
        children = new_children if new_children is not None else tree.children
        f = _RULE_FUNCS.get(tree.data)
        if f is None:
            return self.__default__(tree.data, children, tree.meta)
        try:
            return f(self, tree.meta, children)
        except GrammarError:
            raise
        except Exception as exc:  # noqa: BLE001 - as lark's own: the parser unwraps it
            raise VisitError(tree.data, tree, exc) from exc

    # ----------------------------------------- helpers (named ``_x``: ``v_args`` leaves them unwrapped)
    def _span(self, meta) -> Span | None:
        if getattr(meta, "empty", True):
            return None
        return Span(self.filename, meta.line, meta.column, meta.end_line, meta.end_column)

    def _tspan(self, tok: Token) -> Span:
        return Span(self.filename, tok.line, tok.column, tok.end_line, tok.end_column)

    def _source(self, meta) -> str:
        return self.text[meta.start_pos : meta.end_pos]

    def __default__(self, data, children, meta):
        raise InternalError(f"the CSP# transformer has no method for grammar rule {data!r}")

    # tokens are kept as Tokens (names, numbers); INT is converted where used
    # --------------------------------------------------------------- file
    def start(self, meta, ch):
        return [c for c in ch if c is not None]

    def expr_entry(self, meta, ch):
        return ch[0]

    def block_entry(self, meta, ch):
        return Block(_stmts(ch), self._span(meta))

    def ltl_entry(self, meta, ch):
        return ch[0]

    # -------------------------------------------------------- declarations
    def var_decl(self, meta, ch):
        kw, name, dims, rng, init = ch
        lo, hi = rng if rng is not None else (None, None)
        return RawVar(str(name), dims, lo, hi, init, kw.type == "HVAR", self._span(meta))

    def dims(self, meta, ch):
        return tuple(ch)

    def cdims(self, meta, ch):
        return tuple(ch)

    def range_ann(self, meta, ch):
        return (ch[0], ch[1])  # the upper bound may be None: ``{0..}``

    def var_init(self, meta, ch):
        return ch[0]

    def array_lit(self, meta, ch):
        items: list = []
        for c in ch:
            if c is None:
                continue
            if c[0] == "run":
                items.extend(("one", v) for v in c[1])
            else:
                items.append(c)
        return RawArray(tuple(items), self._span(meta))

    def item_run(self, meta, ch):
        span = self._tspan(ch[0])
        return ("run", tuple(Const(int(v), span) for v in ch[0].split(",")))

    def int_list(self, meta, ch):
        tok = ch[0]
        span = self._tspan(tok)
        values = tok[1:-1].split(",")
        return RawArray(tuple(("one", Const(int(v), span)) for v in values), self._span(meta))

    def item_one(self, meta, ch):
        return ("one", ch[0])

    def item_repeat(self, meta, ch):
        return ("repeat", ch[0], ch[1])

    def item_range(self, meta, ch):
        return ("range", ch[0], ch[1])

    def item_nested(self, meta, ch):
        return ("nested", ch[0])

    def define(self, meta, ch):
        return RawDefine(str(ch[0]), ch[1], self._span(meta))

    def macro_one(self, meta, ch):
        name, param, body = ch
        if not isinstance(param, Name):
            raise ParseError(
                f"#define {name}: expected a parameter name in parentheses or a single expression",
                getattr(param, "span", None) or self._span(meta),
            )
        return RawMacro(str(name), (param.name,), body, self._span(meta))

    def macro_many(self, meta, ch):
        name, first, rest, body = ch
        return RawMacro(str(name), (str(first), *rest), body, self._span(meta))

    def macro_none(self, meta, ch):
        return RawMacro(str(ch[0]), (), ch[1], self._span(meta))

    def macro_plain(self, meta, ch):
        return RawMacro(str(ch[0]), (), ch[1], self._span(meta))

    def macro_if(self, meta, ch):
        name, test, then, orelse = ch
        body = Block((If(test, then, orelse, self._span(meta)),), self._span(meta))
        return RawMacro(str(name), (), body, self._span(meta))

    def names(self, meta, ch):
        return tuple(str(c) for c in ch)

    def enum_decl(self, meta, ch):
        return RawEnum(ch[0], self._span(meta))

    def channel_decl(self, meta, ch):
        return RawChannel(str(ch[0]), ch[1], ch[2], self._span(meta))

    def import_(self, meta, ch):
        return RawImport(str(ch[0])[1:-1], self._span(meta))

    def include(self, meta, ch):
        return RawInclude(str(ch[0])[1:-1], self._span(meta))

    def alphabet(self, meta, ch):
        return RawAlphabet(str(ch[0]), tuple(c for c in ch[1:] if c is not None), self._span(meta))

    def alpha_indexed(self, meta, ch):
        return (ch[0], ch[1])

    def proc_def(self, meta, ch):
        name, params, body, _end = ch
        return ProcDef(str(name), params or (), body, self._span(meta))

    # ---------------------------------------------------------- assertions
    def assertion(self, meta, ch):
        proc, (kind, extra) = ch
        text = " ".join(self._source(meta).split())
        text = text.removeprefix("#assert").strip().removesuffix(";").strip()
        text = " ".join(text.replace(END_MARK, ";").split())
        span = self._span(meta)
        if kind is AssertKind.REACHES:
            cond, sense, obj = extra
            a = Assertion(proc, kind, text, condition=cond, objective=obj, sense=sense, span=span)
            return RawAssert(a)
        if kind is AssertKind.LTL:
            return RawAssert(Assertion(proc, kind, text, ltl=extra, span=span))
        if kind is AssertKind.REFINES:
            model, spec = extra
            return RawAssert(Assertion(proc, kind, text, span=span), spec, model)
        return RawAssert(Assertion(proc, kind, text, span=span))

    def proc_ref(self, meta, ch):
        name, args = ch
        return ProcCall(str(name), args or (), self._span(meta))

    def a_deadlockfree(self, meta, ch):
        return (AssertKind.DEADLOCKFREE, None)

    def a_divergencefree(self, meta, ch):
        return (AssertKind.DIVERGENCEFREE, None)

    def a_deterministic(self, meta, ch):
        return (AssertKind.DETERMINISTIC, None)

    def a_nonterminating(self, meta, ch):
        return (AssertKind.NONTERMINATING, None)

    def a_reaches(self, meta, ch):
        return (AssertKind.REACHES, (ch[0], None, None))

    def a_reaches_max(self, meta, ch):
        return (AssertKind.REACHES, (ch[0], "max", ch[1]))

    def a_reaches_min(self, meta, ch):
        return (AssertKind.REACHES, (ch[0], "min", ch[1]))

    def a_ltl(self, meta, ch):
        return (AssertKind.LTL, ch[0])

    def a_refines(self, meta, ch):
        model, spec = ch
        return (AssertKind.REFINES, (str(model)[1:-1] if model is not None else "T", spec))

    # ----------------------------------------------------------------- LTL
    def _lbin(op):  # noqa: N805
        def method(self, meta, ch):
            return LBinary(op, ch[0], ch[-1], self._span(meta))

        return method

    def _lun(op):  # noqa: N805
        def method(self, meta, ch):
            return LUnary(op, ch[-1], self._span(meta))

        return method

    l_iff = _lbin("<->")
    l_implies = _lbin("->")
    l_or = _lbin("||")
    l_and = _lbin("&&")
    l_until = _lbin("U")
    l_release = _lbin("R")
    l_not = _lun("!")
    l_always = _lun("[]")
    l_eventually = _lun("<>")
    l_next = _lun("X")

    def l_atom(self, meta, ch):
        return LEvent(ch[0], self._span(meta))

    def l_true(self, meta, ch):
        return LProp(Const(True, self._span(meta)), self._span(meta))

    def l_false(self, meta, ch):
        return LProp(Const(False, self._span(meta)), self._span(meta))

    # ----------------------------------------------------------- processes
    def _flat(cls, attr, **kw):  # noqa: N805
        def method(self, meta, ch):
            procs = []
            for c in ch:
                if isinstance(c, cls) and all(getattr(c, k) == v for k, v in kw.items()):
                    procs.extend(getattr(c, attr))
                else:
                    procs.append(c)
            return cls(tuple(procs), span=self._span(meta), **kw)

        return method

    p_interleave = _flat(Parallel, "procs", interleave=True)
    p_parallel = _flat(Parallel, "procs", interleave=False)
    p_extchoice = _flat(Choice, "procs", internal=False)
    p_intchoice = _flat(Choice, "procs", internal=True)

    def p_interrupt(self, meta, ch):
        return Interrupt(ch[0], ch[1], self._span(meta))

    def p_hiding(self, meta, ch):
        return Hide(ch[0], tuple(c for c in ch[1:] if c is not None), self._span(meta))

    def p_sequence(self, meta, ch):
        return seq_chain(ch, self._span(meta))

    def p_guarded(self, meta, ch):
        return Guard(ch[0], ch[1], self._span(meta))

    def p_event(self, meta, ch):
        event, block, body = ch
        return Prefix(event, body, block, self._span(meta))

    def p_tau_block(self, meta, ch):
        block, body = ch
        return Prefix(EventRef("tau", (), self._span(meta)), body, block, self._span(meta))

    def p_chan_out(self, meta, ch):
        name, idx, vals, block, body = ch
        return ChanOut(str(name), vals, body, block, self._span(meta), index=idx or ())

    def p_chan_in(self, meta, ch):
        name, idx, pats, block, body = ch
        return ChanIn(str(name), pats, body, block, None, self._span(meta), index=idx or ())

    def p_chan_in_guarded(self, meta, ch):
        name, idx, guard, pats, block, body = ch
        return ChanIn(str(name), pats, body, block, guard, self._span(meta), index=idx or ())

    def chan_vals(self, meta, ch):
        return tuple(ch)

    def chan_pats(self, meta, ch):
        return tuple(ch)

    def p_skip(self, meta, ch):
        return Skip(self._span(meta))

    def p_stop(self, meta, ch):
        return Stop(self._span(meta))

    def p_call(self, meta, ch):
        return ProcCall(str(ch[0]), ch[1] or (), self._span(meta))

    def p_ref(self, meta, ch):
        return ProcCall(str(ch[0]), (), self._span(meta))

    def p_atomic(self, meta, ch):
        return Atomic(ch[0], self._span(meta))

    def p_if(self, meta, ch):
        return IfProc(ch[0], ch[1], ch[2], IfKind.IF, self._span(meta))

    def p_ifa(self, meta, ch):
        return IfProc(ch[0], ch[1], ch[2], IfKind.IFA, self._span(meta))

    def p_ifb(self, meta, ch):
        return IfProc(ch[0], ch[1], None, IfKind.IFB, self._span(meta))

    def p_case(self, meta, ch):
        branches = tuple(c for c in ch[:-1])
        return Case(branches, ch[-1], self._span(meta))

    def case_branch(self, meta, ch):
        return (ch[0], ch[1])

    def _indexed(op):  # noqa: N805
        def method(self, meta, ch):
            ranges, body = ch
            span = self._span(meta)
            for r in reversed(ranges):
                if len(r) == 3:
                    body = Indexed(op, r[0], r[1], r[2], body, span)
                else:  # ``i:{1, 3, 5}``: one copy of the body per listed value
                    body = _spread(op, [subst_proc(body, {r[0]: v}) for v in r[1]], span)
            return body

        return method

    p_ind_interleave = _indexed(IndexedOp.INTERLEAVE)
    p_ind_parallel = _indexed(IndexedOp.PAR)
    p_ind_ext = _indexed(IndexedOp.EXT)
    p_ind_int = _indexed(IndexedOp.INT)
    p_ind_seq = _indexed(IndexedOp.SEQ)

    def _replicated(op):  # noqa: N805
        def method(self, meta, ch):
            count, body = ch
            span = self._span(meta)
            hi = Binary(Op.SUB, count, Const(1), span)
            return Indexed(op, REPLICA_VAR, Const(0, span), hi, body, span)

        return method

    p_rep_interleave = _replicated(IndexedOp.INTERLEAVE)
    p_rep_parallel = _replicated(IndexedOp.PAR)
    p_rep_ext = _replicated(IndexedOp.EXT)
    p_rep_int = _replicated(IndexedOp.INT)

    def p_rep_unbounded(self, meta, ch):
        raise UnsupportedError(
            "unbounded replication {..}@P (an infinite number of processes)", self._span(meta)
        )

    def ranges(self, meta, ch):
        return tuple(ch)

    def range(self, meta, ch):
        return (str(ch[0]), ch[1], ch[2])

    def range_set(self, meta, ch):
        return (str(ch[0]), tuple(ch[1:]))

    def event(self, meta, ch):
        return EventRef(str(ch[0]), tuple(ch[1:]), self._span(meta))

    # ---------------------------------------------------------- statements
    def block(self, meta, ch):
        return Block(_stmts(ch), self._span(meta))

    def stmt_last(self, meta, ch):
        return ch[0]

    def s_empty(self, meta, ch):
        return None

    def s_if(self, meta, ch):
        test, then, orelse = ch
        return If(
            test,
            _as_block(then),
            _as_block(orelse) if orelse is not None else None,
            self._span(meta),
        )

    def s_while(self, meta, ch):
        return While(ch[0], _as_block(ch[1]), self._span(meta))

    def _target(self, target: Expr, meta) -> Expr:
        if target_name(target) is None:
            raise ParseError("only a variable or an array element can be assigned", self._span(meta))
        return target

    def s_assign(self, meta, ch):
        target, op, value = ch
        return Assign(self._target(target, meta), str(op), value, self._span(meta))

    def s_incdec(self, meta, ch):
        target, op = ch
        return Assign(
            self._target(target, meta), "+=" if str(op) == "++" else "-=", Const(1), self._span(meta)
        )

    def s_preincdec(self, meta, ch):
        op, target = ch
        return Assign(
            self._target(target, meta), "+=" if str(op) == "++" else "-=", Const(1), self._span(meta)
        )

    def s_local(self, meta, ch):
        _kw, name, dims, init = ch
        if len(dims) > 1:
            raise ParseError("local arrays have one dimension", self._span(meta))
        if isinstance(init, RawArray):
            return self._local_array(str(name), dims, init, self._span(meta))
        return Local(str(name), init, dims, self._span(meta))

    def _local_array(self, name: str, dims: tuple, init: RawArray, span) -> tuple:
        """``var a = [e0, e1, e2];`` as ``var a[3]; a[0] = e0; a[1] = e1; a[2] = e2;`` (spliced into the block)."""
        items = []
        for item in init.items:
            if item[0] != "one":
                raise ParseError("a local array literal lists its values: [e0, e1, ...]", init.span)
            items.append(item[1])
        size = dims or (Const(len(items), span),)
        out: list = [Local(name, None, size, span)]
        out += [Assign(Index(Name(name, span), Const(k, span), span), "=", e, span) for k, e in enumerate(items)]
        return tuple(out)

    def s_expr(self, meta, ch):
        return ExprStmt(ch[0], self._span(meta))

    # --------------------------------------------------------- expressions
    def e_cond(self, meta, ch):
        return Cond(ch[0], ch[1], ch[2], self._span(meta))

    def e_or(self, meta, ch):
        return Binary(Op.OR, ch[0], ch[1], self._span(meta))

    def e_and(self, meta, ch):
        return Binary(Op.AND, ch[0], ch[1], self._span(meta))

    def e_bin(self, meta, ch):
        return Binary(_op(ch[1]), ch[0], ch[2], self._span(meta))

    def _tok(self, meta, ch):
        return str(ch[0])

    bit_op = eq_op = rel_op = add_op = mul_op = assign_op = _tok

    def e_not(self, meta, ch):
        return Unary(Op.NOT, ch[0], self._span(meta))

    def e_neg(self, meta, ch):
        return Unary(Op.NEG, ch[0], self._span(meta))

    def e_index(self, meta, ch):
        return Index(ch[0], ch[1], self._span(meta))

    def e_int(self, meta, ch):
        return Const(int(ch[0]), self._span(meta))

    def e_true(self, meta, ch):
        return Const(True, self._span(meta))

    def e_false(self, meta, ch):
        return Const(False, self._span(meta))

    def e_name(self, meta, ch):
        return Name(str(ch[0]), self._span(meta))

    def e_fold_and(self, meta, ch):
        return self._fold(Op.AND, meta, ch)

    def e_fold_or(self, meta, ch):
        return self._fold(Op.OR, meta, ch)

    def _fold(self, op, meta, ch):
        ranges, body = ch
        span = self._span(meta)
        for r in reversed(ranges):
            if len(r) == 3:
                body = Fold(op, r[0], r[1], r[2], body, span)
            else:
                parts = [subst_expr(body, {r[0]: v}) for v in r[1]]
                body = nest(op, parts, span)
        return body

    def e_call(self, meta, ch):
        return Call(str(ch[0]), tuple(ch[1:]), self._span(meta))

    def e_func(self, meta, ch):
        return Call(str(ch[0]), ch[1] or (), self._span(meta))

    def args(self, meta, ch):
        return tuple(ch)


def seq_chain(procs: list, span: Span | None):
    """``P1; P2; ...; Pn`` as ``Seq(P1, Seq(P2, ... Seq(Pn-1, Pn)))``, without its inner ``Skip``s.

    Nested to the right, so that a step of the chain rebuilds one ``Seq`` node,
    not one per element still to come (a chain of 20,000 is linear to explore). It
    behaves as PAT's left-nested reading ``((P1; P2); ...); Pn`` does under the
    semantics' rule that a step into ``Skip`` goes straight on: there a literal
    ``Skip`` between two elements is passed over without a step, so it is left out
    (tests/csp/test_deep_models.py compares the two readings' state graphs).
    """
    procs = [procs[0], *(q for q in procs[1:-1] if not isinstance(q, Skip)), procs[-1]]
    out = procs[-1]
    for q in reversed(procs[:-1]):
        out = Seq(q, out, span)
    return out


def _spread(op: IndexedOp, procs: list, span: Span | None):
    """The n-ary form of an indexed operator over explicit copies of its body."""
    if len(procs) == 1:
        return procs[0]
    if op is IndexedOp.SEQ:
        return seq_chain(procs, span)
    if op in (IndexedOp.EXT, IndexedOp.INT):
        return Choice(tuple(procs), op is IndexedOp.INT, span)
    return Parallel(tuple(procs), op is IndexedOp.INTERLEAVE, span)


def _as_block(s: Stmt | tuple) -> Block:
    if isinstance(s, tuple):  # a statement the transformer spelled as several (a local array literal)
        return Block(s, getattr(s[0], "span", None))
    return s if isinstance(s, Block) else Block((s,), getattr(s, "span", None))


def _stmts(ch: list) -> tuple[Stmt, ...]:
    """The statements of a block: empty ones dropped, several-statement spellings spliced in."""
    out: list[Stmt] = []
    for s in ch:
        if isinstance(s, tuple):
            out.extend(s)
        elif s is not None:
            out.append(s)
    return tuple(out)


#: rule or alias name -> ToAst's plain function ``(self, meta, children)`` (``v_args(meta=True)`` unwrapped)
_RULE_FUNCS = {
    name: attr.base_func
    for name, attr in vars(ToAst).items()
    if not name.startswith("_") and hasattr(attr, "base_func")
}
