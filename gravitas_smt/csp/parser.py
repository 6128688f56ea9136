"""Parse CSP# text with lark (LALR) into raw declarations and AST nodes.

This module is the syntax half of the front end: :func:`parse_items` turns
one file's text into a list of declarations (:class:`RawVar`,
:class:`RawDefine`, ...) whose processes, expressions and statements are
already the AST nodes of :mod:`gravitas_smt.csp.ast` and
:mod:`gravitas_smt.lang.ast`, with source spans. Name resolution (constants,
conditions, macros, includes, scope checks) is :mod:`.resolve`'s job.

Two lexical points need help beyond LALR(1):

* A process definition ends with ``;``, which is also sequential
  composition (``P = a -> Skip; b -> Skip;``). :func:`mark_definition_ends`
  replaces the ``;`` that ends a definition (the first one at bracket depth 0
  followed by the start of another declaration or by the end of the file) by
  the grammar's ``END`` character; lengths are unchanged, so positions are too.
* A leading byte-order mark is replaced by a space (again keeping positions).

Syntax errors become :class:`~gravitas_smt.errors.ParseError` with a span,
the offending line with a caret, and the expected tokens in plain words.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ..errors import GravitasError, ParseError, Span, source_context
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
    LTL,
    LUnary,
    Parallel,
    Prefix,
    Proc,
    ProcCall,
    ProcDef,
    Seq,
    Skip,
    Stop,
)

END_MARK = "\u2063"
GRAMMAR = Path(__file__).with_name("grammar.lark")


@cache
def _lark() -> Lark:
    return Lark(
        GRAMMAR.read_text(encoding="utf-8"),
        parser="lalr",
        start=["start", "expr_entry", "block_entry", "ltl_entry"],
        propagate_positions=True,
        maybe_placeholders=True,
    )


# ------------------------------------------------------------ raw declarations


@dataclass(frozen=True, slots=True)
class RawVar:
    """``var``/``hvar`` as written: sizes, range and initialiser are still expressions."""

    name: str
    dims: tuple[Expr, ...]
    lo: Expr | None
    hi: Expr | None
    init: Expr | RawArray | None
    hidden: bool
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawArray:
    """An array literal: items are ``("one", e)``, ``("repeat", e, n)``, ``("range", a, b)``, ``("nested", RawArray)``."""

    items: tuple[tuple, ...]
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawDefine:
    """``#define NAME expr;`` (a constant or a named condition, decided by resolution)."""

    name: str
    expr: Expr
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawMacro:
    """``#define f(params) body;`` with a block or an expression body."""

    name: str
    params: tuple[str, ...]
    body: Block | Expr
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawEnum:
    names: tuple[str, ...]
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawChannel:
    name: str
    dims: tuple[Expr, ...]
    capacity: Expr
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawImport:
    library: str
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawInclude:
    path: str
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawAlphabet:
    """``#alphabet P {...};``: plain events and indexed ``x:{0..N}@e.x`` items."""

    process: str
    items: tuple[EventRef | tuple[tuple[tuple[str, Expr, Expr], ...], EventRef], ...]
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class RawAssert:
    """An assertion as parsed; LTL atoms are still bare events (names resolve later)."""

    assertion: Assertion
    refines: ProcCall | None = None
    refinement: str | None = None


Raw = RawVar | RawDefine | RawMacro | RawEnum | RawChannel | RawImport | RawInclude | RawAlphabet | RawAssert | ProcDef


@dataclass(frozen=True, slots=True)
class SourceFile:
    """One parsed file: its name, text (as read) and declarations in order."""

    filename: str | None
    text: str
    items: tuple[Raw, ...] = field(default=())


# ------------------------------------------------------------------ pre-scan

_SCAN = re.compile(r'//[^\n]*|/\*.*?\*/|"[^"\n]*"|[A-Za-z_$][\w$]*|\d+|\s+|.', re.S)
_ITEM_KEYWORDS = frozenset({"var", "hvar", "channel", "enum"})


def mark_definition_ends(text: str) -> str:
    """Replace the ``;`` ending each process definition by :data:`END_MARK`.

    >>> mark_definition_ends("P = a -> Skip; b -> Skip; Q = P;").count(END_MARK)
    2
    """
    toks = [(m.group(), m.start()) for m in _SCAN.finditer(text)]
    toks = [t for t in toks if not (t[0].isspace() or t[0].startswith(("//", "/*")))]
    marks: list[int] = []
    depth = 0
    at_start = True
    in_proc = False
    n = len(toks)
    for k, (tok, pos) in enumerate(toks):
        if at_start:
            in_proc = _is_name(tok) and tok not in _ITEM_KEYWORDS
            at_start = False
        if tok in "([{":
            depth += 1
        elif tok in ")]}":
            depth = max(depth - 1, 0)
        elif tok == ";" and depth == 0:
            if not in_proc:
                at_start = True
            elif _starts_item(toks, k + 1, n):
                marks.append(pos)
                at_start = True
    if not marks:
        return text
    chars = list(text)
    for pos in marks:
        chars[pos] = END_MARK
    return "".join(chars)


def _is_name(tok: str) -> bool:
    return bool(tok) and (tok[0].isalpha() or tok[0] in "_$")


def _starts_item(toks: list[tuple[str, int]], k: int, n: int) -> bool:
    if k >= n:
        return True
    tok = toks[k][0]
    if tok == "#" or tok in _ITEM_KEYWORDS:
        return True
    if not _is_name(tok):
        return False
    k += 1
    if k < n and toks[k][0] == "(":
        k += 1
        while k < n and (_is_name(toks[k][0]) or toks[k][0] == ","):
            k += 1
        if k >= n or toks[k][0] != ")":
            return False
        k += 1
    return k < n and toks[k][0] == "=" and not (k + 1 < n and toks[k + 1][0] == "=")


def prepare(text: str) -> str:
    """Text ready for the grammar: BOM blanked, definition ends marked (positions kept)."""
    if text.startswith("\ufeff"):
        text = " " + text[1:]
    return mark_definition_ends(text)


# ------------------------------------------------------------------- errors

_READABLE = {
    "SEMICOLON": "';'",
    "END": "';' (end of the definition)",
    "LPAR": "'('",
    "RPAR": "')'",
    "LSQB": "'['",
    "RSQB": "']'",
    "LBRACE": "'{'",
    "RBRACE": "'}'",
    "COMMA": "','",
    "COLON": "':'",
    "DOT": "'.'",
    "EQUAL": "'='",
    "BANG": "'!'",
    "QMARK": "'?'",
    "AT": "'@'",
    "HASH": "'#'",
    "NAME": "a name",
    "INT": "a number",
    "STRING": "a quoted string",
    "ASSIGN_OP": "an assignment ('=', '+=', ...)",
    "INCDEC": "'++' or '--'",
    "EQOP": "'==' or '!='",
    "RELOP": "a comparison",
    "ADDOP": "'+' or '-'",
    "MULOP": "'*', '/' or '%'",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "BACKSLASH": "'\\'",
    "VAR": "'var'",
    "HVAR": "'hvar'",
    "REFMODEL": "'<T>', '<F>' or '<FD>'",
    "$END": "the end of the input",
}


def _readable(term: str) -> str:
    if term in _READABLE:
        return _READABLE[term]
    try:
        pattern = _lark().get_terminal(term).pattern
    except KeyError:
        return term
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return term.lower()


def _expected_words(expected: set[str] | frozenset[str]) -> str:
    words = sorted({_readable(t) for t in expected if not t.startswith("__ANON") or True})
    if len(words) > 12:
        words = words[:12] + ["..."]
    return ", ".join(words)


def _syntax_error(exc: UnexpectedInput, text: str, filename: str | None) -> ParseError:
    line, column = exc.line, exc.column
    if isinstance(exc, UnexpectedEOF) or line is None or line < 1:
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    if isinstance(exc, UnexpectedCharacters):
        found = repr(text[exc.pos_in_stream]) if exc.pos_in_stream < len(text) else "end of input"
        msg = f"unexpected character {found}"
        if exc.allowed:
            msg += f"; expected {_expected_words(exc.allowed)}"
    elif isinstance(exc, UnexpectedToken):
        tok = exc.token
        found = "end of input" if tok.type == "$END" else repr(str(tok).replace(END_MARK, ";"))
        msg = f"unexpected {found}; expected {_expected_words(exc.expected)}"
    else:
        msg = "unexpected end of input"
        if getattr(exc, "expected", None):
            msg += f"; expected {_expected_words(exc.expected)}"
    span = Span(filename, line, column)
    return ParseError(f"syntax error: {msg}", span, source_context(text, line, column))


def run_parser(text: str, start: str, filename: str | None, transformer: Transformer):
    """Parse ``text`` from rule ``start`` and transform it; errors become ParseError."""
    ready = prepare(text) if start == "start" else (" " + text[1:] if text.startswith("\ufeff") else text)
    try:
        tree = _lark().parse(ready, start=start)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text, filename) from None
    try:
        return transformer.transform(tree)
    except VisitError as exc:
        inner = exc.orig_exc
        if isinstance(inner, GravitasError):
            if inner.span is not None and not inner.context:
                inner.context = source_context(text, inner.span.line, inner.span.column)
                inner.args = (inner.render(),)
            raise inner from None
        raise


# -------------------------------------------------------------- transformer


def _op(tok: str) -> Op:
    return Op(str(tok))


@v_args(meta=True)
class ToAst(Transformer):
    """lark tree -> AST. One method per rule or alias; anything else is a bug (``__default__``)."""

    def __init__(self, filename: str | None = None, text: str = "") -> None:
        super().__init__(visit_tokens=True)
        self.filename = filename
        self.text = text

    # ------------------------------------------------------------- helpers
    def span(self, meta) -> Span | None:
        if getattr(meta, "empty", True):
            return None
        return Span(self.filename, meta.line, meta.column, meta.end_line, meta.end_column)

    def tspan(self, tok: Token) -> Span:
        return Span(self.filename, tok.line, tok.column, tok.end_line, tok.end_column)

    def source(self, meta) -> str:
        return self.text[meta.start_pos : meta.end_pos]

    def __default__(self, data, children, meta):
        raise NotImplementedError(f"no transformer method for grammar rule {data!r}")

    # tokens are kept as Tokens (names, numbers); INT is converted where used
    # --------------------------------------------------------------- file
    def start(self, meta, ch):
        return [c for c in ch if c is not None]

    def expr_entry(self, meta, ch):
        return ch[0]

    def block_entry(self, meta, ch):
        return Block(tuple(s for s in ch if s is not None), self.span(meta))

    def ltl_entry(self, meta, ch):
        return ch[0]

    # -------------------------------------------------------- declarations
    def var_decl(self, meta, ch):
        kw, name, dims, rng, init = ch
        lo, hi = rng if rng is not None else (None, None)
        return RawVar(str(name), dims, lo, hi, init, kw.type == "HVAR", self.span(meta))

    def dims(self, meta, ch):
        return tuple(ch)

    def cdims(self, meta, ch):
        return tuple(ch)

    def range_ann(self, meta, ch):
        return (ch[0], ch[1])

    def var_init(self, meta, ch):
        return ch[0]

    def array_lit(self, meta, ch):
        return RawArray(tuple(c for c in ch if c is not None), self.span(meta))

    def item_one(self, meta, ch):
        return ("one", ch[0])

    def item_repeat(self, meta, ch):
        return ("repeat", ch[0], ch[1])

    def item_range(self, meta, ch):
        return ("range", ch[0], ch[1])

    def item_nested(self, meta, ch):
        return ("nested", ch[0])

    def define(self, meta, ch):
        return RawDefine(str(ch[0]), ch[1], self.span(meta))

    def macro_one(self, meta, ch):
        name, param, body = ch
        if not isinstance(param, Name):
            raise ParseError(
                f"#define {name}: expected a parameter name in parentheses or a single expression",
                getattr(param, "span", None) or self.span(meta),
            )
        return RawMacro(str(name), (param.name,), body, self.span(meta))

    def macro_many(self, meta, ch):
        name, first, rest, body = ch
        return RawMacro(str(name), (str(first), *rest), body, self.span(meta))

    def macro_none(self, meta, ch):
        return RawMacro(str(ch[0]), (), ch[1], self.span(meta))

    def macro_plain(self, meta, ch):
        return RawMacro(str(ch[0]), (), ch[1], self.span(meta))

    def names(self, meta, ch):
        return tuple(str(c) for c in ch)

    def enum_decl(self, meta, ch):
        return RawEnum(ch[0], self.span(meta))

    def channel_decl(self, meta, ch):
        return RawChannel(str(ch[0]), ch[1], ch[2], self.span(meta))

    def import_(self, meta, ch):
        return RawImport(str(ch[0])[1:-1], self.span(meta))

    def include(self, meta, ch):
        return RawInclude(str(ch[0])[1:-1], self.span(meta))

    def alphabet(self, meta, ch):
        return RawAlphabet(str(ch[0]), tuple(c for c in ch[1:] if c is not None), self.span(meta))

    def alpha_indexed(self, meta, ch):
        return (ch[0], ch[1])

    def proc_def(self, meta, ch):
        name, params, body, _end = ch
        return ProcDef(str(name), params or (), body, self.span(meta))

    # ---------------------------------------------------------- assertions
    def assertion(self, meta, ch):
        proc, (kind, extra) = ch
        text = " ".join(self.source(meta).split())
        text = text.removeprefix("#assert").strip().removesuffix(";").strip()
        text = " ".join(text.replace(END_MARK, ";").split())
        span = self.span(meta)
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
        return ProcCall(str(name), args or (), self.span(meta))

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
            return LBinary(op, ch[0], ch[-1], self.span(meta))

        return method

    def _lun(op):  # noqa: N805
        def method(self, meta, ch):
            return LUnary(op, ch[-1], self.span(meta))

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
        return LEvent(ch[0], self.span(meta))

    def l_true(self, meta, ch):
        return LProp(Const(True, self.span(meta)), self.span(meta))

    def l_false(self, meta, ch):
        return LProp(Const(False, self.span(meta)), self.span(meta))

    # ----------------------------------------------------------- processes
    def _flat(cls, attr, **kw):  # noqa: N805
        def method(self, meta, ch):
            procs = []
            for c in (ch[0], ch[-1]):
                if isinstance(c, cls) and all(getattr(c, k) == v for k, v in kw.items()):
                    procs.extend(getattr(c, attr))
                else:
                    procs.append(c)
            return cls(tuple(procs), span=self.span(meta), **kw)

        return method

    p_interleave = _flat(Parallel, "procs", interleave=True)
    p_parallel = _flat(Parallel, "procs", interleave=False)
    p_extchoice = _flat(Choice, "procs", internal=False)
    p_intchoice = _flat(Choice, "procs", internal=True)

    def p_interrupt(self, meta, ch):
        return Interrupt(ch[0], ch[1], self.span(meta))

    def p_hiding(self, meta, ch):
        return Hide(ch[0], tuple(c for c in ch[1:] if c is not None), self.span(meta))

    def p_sequence(self, meta, ch):
        return Seq(ch[0], ch[1], self.span(meta))

    def p_guarded(self, meta, ch):
        return Guard(ch[0], ch[1], self.span(meta))

    def p_event(self, meta, ch):
        event, block, body = ch
        return Prefix(event, body, block, self.span(meta))

    def p_tau_block(self, meta, ch):
        block, body = ch
        return Prefix(EventRef("tau", (), self.span(meta)), body, block, self.span(meta))

    def p_chan_out(self, meta, ch):
        name, idx, vals, block, body = ch
        return ChanOut(str(name), vals, body, block, self.span(meta), index=idx or ())

    def p_chan_in(self, meta, ch):
        name, idx, pats, block, body = ch
        return ChanIn(str(name), pats, body, block, None, self.span(meta), index=idx or ())

    def p_chan_in_guarded(self, meta, ch):
        name, idx, guard, pats, block, body = ch
        return ChanIn(str(name), pats, body, block, guard, self.span(meta), index=idx or ())

    def chan_vals(self, meta, ch):
        return tuple(ch)

    def chan_pats(self, meta, ch):
        return tuple(ch)

    def p_skip(self, meta, ch):
        return Skip(self.span(meta))

    def p_stop(self, meta, ch):
        return Stop(self.span(meta))

    def p_call(self, meta, ch):
        return ProcCall(str(ch[0]), ch[1] or (), self.span(meta))

    def p_ref(self, meta, ch):
        return ProcCall(str(ch[0]), (), self.span(meta))

    def p_atomic(self, meta, ch):
        return Atomic(ch[0], self.span(meta))

    def p_if(self, meta, ch):
        return IfProc(ch[0], ch[1], ch[2], IfKind.IF, self.span(meta))

    def p_ifa(self, meta, ch):
        return IfProc(ch[0], ch[1], ch[2], IfKind.IFA, self.span(meta))

    def p_ifb(self, meta, ch):
        return IfProc(ch[0], ch[1], None, IfKind.IFB, self.span(meta))

    def p_case(self, meta, ch):
        branches = tuple(c for c in ch[:-1])
        return Case(branches, ch[-1], self.span(meta))

    def case_branch(self, meta, ch):
        return (ch[0], ch[1])

    def _indexed(op):  # noqa: N805
        def method(self, meta, ch):
            ranges, body = ch
            span = self.span(meta)
            for var, lo, hi in reversed(ranges):
                body = Indexed(op, var, lo, hi, body, span)
            return body

        return method

    p_ind_interleave = _indexed(IndexedOp.INTERLEAVE)
    p_ind_parallel = _indexed(IndexedOp.PAR)
    p_ind_ext = _indexed(IndexedOp.EXT)
    p_ind_int = _indexed(IndexedOp.INT)
    p_ind_seq = _indexed(IndexedOp.SEQ)

    def ranges(self, meta, ch):
        return tuple(ch)

    def range(self, meta, ch):
        return (str(ch[0]), ch[1], ch[2])

    def event(self, meta, ch):
        return EventRef(str(ch[0]), tuple(ch[1:]), self.span(meta))

    # ---------------------------------------------------------- statements
    def block(self, meta, ch):
        return Block(tuple(s for s in ch if s is not None), self.span(meta))

    def stmt_last(self, meta, ch):
        return ch[0]

    def s_empty(self, meta, ch):
        return None

    def s_if(self, meta, ch):
        test, then, orelse = ch
        return If(test, _as_block(then), _as_block(orelse) if orelse is not None else None, self.span(meta))

    def s_while(self, meta, ch):
        return While(ch[0], _as_block(ch[1]), self.span(meta))

    def s_assign(self, meta, ch):
        target, op, value = ch
        return Assign(target, str(op), value, self.span(meta))

    def s_incdec(self, meta, ch):
        target, op = ch
        return Assign(target, "+=" if str(op) == "++" else "-=", Const(1), self.span(meta))

    def s_preincdec(self, meta, ch):
        op, target = ch
        return Assign(target, "+=" if str(op) == "++" else "-=", Const(1), self.span(meta))

    def s_local(self, meta, ch):
        _kw, name, dims, init = ch
        if isinstance(init, RawArray):
            raise ParseError("array literals are not supported for local variables", init.span)
        if len(dims) > 1:
            raise ParseError("local arrays have one dimension", self.span(meta))
        return Local(str(name), init, dims, self.span(meta))

    def s_expr(self, meta, ch):
        return ExprStmt(ch[0], self.span(meta))

    def s_name(self, meta, ch):
        # a parameterless macro used as a statement; resolution expands or rejects it
        return ExprStmt(Call(str(ch[0]), (), self.span(meta)), self.span(meta))

    # --------------------------------------------------------- expressions
    def e_cond(self, meta, ch):
        return Cond(ch[0], ch[1], ch[2], self.span(meta))

    def e_or(self, meta, ch):
        return Binary(Op.OR, ch[0], ch[1], self.span(meta))

    def e_and(self, meta, ch):
        return Binary(Op.AND, ch[0], ch[1], self.span(meta))

    def e_xor(self, meta, ch):
        return Binary(Op.XOR, ch[0], ch[1], self.span(meta))

    def e_bin(self, meta, ch):
        return Binary(_op(ch[1]), ch[0], ch[2], self.span(meta))

    def _tok(self, meta, ch):
        return str(ch[0])

    eq_op = rel_op = add_op = mul_op = assign_op = _tok

    def e_not(self, meta, ch):
        return Unary(Op.NOT, ch[0], self.span(meta))

    def e_neg(self, meta, ch):
        return Unary(Op.NEG, ch[0], self.span(meta))

    def e_index(self, meta, ch):
        return Index(ch[0], ch[1], self.span(meta))

    def e_int(self, meta, ch):
        return Const(int(ch[0]), self.span(meta))

    def e_true(self, meta, ch):
        return Const(True, self.span(meta))

    def e_false(self, meta, ch):
        return Const(False, self.span(meta))

    def e_name(self, meta, ch):
        return Name(str(ch[0]), self.span(meta))

    def e_fold_and(self, meta, ch):
        return self._fold(Op.AND, meta, ch)

    def e_fold_or(self, meta, ch):
        return self._fold(Op.OR, meta, ch)

    def _fold(self, op, meta, ch):
        ranges, body = ch
        span = self.span(meta)
        for var, lo, hi in reversed(ranges):
            body = Fold(op, var, lo, hi, body, span)
        return body

    def e_call(self, meta, ch):
        return Call(str(ch[0]), tuple(ch[1:]), self.span(meta))

    def e_func(self, meta, ch):
        return Call(str(ch[0]), ch[1] or (), self.span(meta))

    def args(self, meta, ch):
        return tuple(ch)


def _as_block(s: Stmt) -> Block:
    return s if isinstance(s, Block) else Block((s,), getattr(s, "span", None))


#: rule names and aliases the transformer must implement (checked by a test)
def grammar_rule_names() -> set[str]:
    """Every rule and alias of the grammar that reaches the transformer."""
    out: set[str] = set()
    for rule in _lark().rules:
        origin = rule.origin.name
        name = rule.alias or origin
        if isinstance(name, Token):
            name = str(name)
        if name.startswith("_") or (rule.options.expand1 and not rule.alias and len(rule.expansion) == 1):
            continue
        out.add(str(name))
    return out


def parse_items(text: str, filename: str | None = None) -> SourceFile:
    """Parse one file's text into its declarations (no includes followed, nothing resolved).

    >>> f = parse_items("var x = 0; P() = a{x++} -> P();")
    >>> [type(i).__name__ for i in f.items]
    ['RawVar', 'ProcDef']
    """
    items = run_parser(text, "start", filename, ToAst(filename, prepare(text)))
    return SourceFile(filename, text, tuple(items))


def parse_expr_raw(text: str) -> Expr:
    """An expression, unresolved."""
    return run_parser(text, "expr_entry", None, ToAst(None, text))


def parse_block_raw(text: str) -> Block:
    """A statement list as inside ``{ }``, unresolved."""
    return run_parser(text, "block_entry", None, ToAst(None, text))


def parse_ltl_raw(text: str) -> LTL:
    """An LTL formula whose atoms are still events (see :mod:`.resolve`)."""
    return run_parser(text, "ltl_entry", None, ToAst(None, text))


__all__ = [
    "Proc",
    "SourceFile",
    "parse_items",
    "parse_expr_raw",
    "parse_block_raw",
    "parse_ltl_raw",
    "Tree",
]
