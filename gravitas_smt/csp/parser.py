"""Parse CSP# text with lark (LALR) into raw declarations and AST nodes.

This module is the syntax half of the front end: :func:`parse_items` turns
one file's text into a list of declarations (:class:`RawVar`,
:class:`RawDefine`, ... of :mod:`.raw`) whose processes, expressions and statements are
already the AST nodes of :mod:`gravitas_smt.csp.ast` and
:mod:`gravitas_smt.lang.ast`, with source spans (the transformer is
:mod:`.transform`). Name resolution (constants,
conditions, macros, includes, scope checks) is :mod:`.resolve`'s job.

Two lexical points need help beyond LALR(1):

* A process definition ends with ``;``, which is also sequential
  composition (``P = a -> Skip; b -> Skip;``). :func:`mark_definition_ends`
  replaces the ``;`` that ends a definition (the first one at bracket depth 0
  followed by the start of another declaration or by the end of the file) by
  the grammar's ``END`` character; lengths are unchanged, so positions are too.
* A leading byte-order mark is replaced by a space (again keeping positions).

Nesting depth costs no Python frames here: lark's LALR parser keeps its own
stack, ``;``, ``[]``, ``<>``, ``||`` and ``|||`` chains are flat repetitions in the
grammar (one node for n operands), and the transformer is lark's
``Transformer_NonRecursive``. Time is what bounds the input (lark reads a token
at a steady but slow pace, docs/decisions/2026-12-16-parse-limits.md), so before
it runs a pre-scan (one regular-expression pass, :func:`scan` and
:func:`mark_definition_ends`) refuses
a text of more than :data:`MAX_TOKENS` tokens or nested more than
:data:`MAX_NESTING` levels, at the token past the limit. A literal list of plain
numbers is one token (``INT_LIST``), and so is a run of them inside a longer or
broken list (``INT_RUN``): a typo in a 10,000-cell table is reported as fast as
the intact table parses.

The parse keeps an open :mod:`~gravitas_smt.budget`'s time limit: every 64th token
of the pre-scan, token lark reads and node the transformer builds is a
:func:`~gravitas_smt.budget.tick`
(the clock is read every 256 of them, about 4 ms of parsing), so a ``--timeout``
stops a parse of any length at the limit with
:class:`~gravitas_smt.budget.LimitReached`; without an open budget a tick is
one comparison.

Syntax errors become :class:`~gravitas_smt.errors.ParseError` with a span,
the offending line with a caret, and the expected tokens in plain words.
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path

from lark import Lark, Transformer
from lark.exceptions import (
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)

from .. import budget
from ..errors import GravitasError, ParseError, Span, source_context
from ..lang.ast import Block, Expr
from .ast import LTL
from .raw import SourceFile
from .transform import END_MARK, REPLICA_VAR, ToAst

GRAMMAR = Path(__file__).with_name("grammar.lark")


class _Ticks:
    """lark's post-lexer hook: a :func:`budget.tick` every 64 tokens, the tokens unchanged."""

    always_accept = ()

    def process(self, stream):
        tick = budget.tick
        for i, tok in enumerate(stream):
            if not i & 63:
                tick("parsing", every=4)  # the clock read every 256 tokens
            yield tok


def load_grammar() -> Lark:
    """The CSP# parser, loaded once per process (~0.04 s from lark's cache); later calls return it."""
    return _lark()


@cache
def _lark() -> Lark:
    lark = Lark(
        GRAMMAR.read_text(encoding="utf-8"),
        parser="lalr",
        start=["start", "expr_entry", "block_entry", "ltl_entry"],
        propagate_positions=True,
        maybe_placeholders=True,
        postlex=_Ticks(),
        cache=True,  # the compiled tables are kept in the temp folder: ~10x faster start
    )
    _pass_single_children(lark)
    return lark


def _pass_single_children(lark: Lark) -> int:
    """Reduce each ``?rule: one_symbol`` alternative to its child at once; the number of rules so reduced.

    The precedence ladder (``expr`` → ``expr_or`` → … → ``expr_atom``, and the process and LTL ones) makes
    an operand pass ten one-child reductions: three of every four reductions of a generated model. lark's
    callback for one keeps the child (``ExpandSingleChild``) and then recomputes that child's own
    positions from itself (``PropagatePositions``: its ``line``… already set, and ``container_*`` set to what
    every reader of them takes when they are absent): nothing any reader sees changes, so the child is
    passed on as it is (``children[0]``). Rules that filter a token (``"(" expr ")"``, whose positions do
    change) or carry an alias keep lark's callback. Where lark's internals are not as expected nothing is
    changed. The AST of every corpus model is the same either way (``tests/csp/test_parse_speedups.py``).
    """
    from operator import itemgetter

    from lark.parse_tree_builder import ExpandSingleChild, PropagatePositions

    try:
        callbacks = lark.parser.parser.parser.callbacks
    except AttributeError:
        return 0
    first = itemgetter(0)
    n = 0
    for rule, f in list(callbacks.items()):
        if (len(rule.expansion) == 1 and rule.options.expand1 and not rule.alias
                and type(f) is PropagatePositions and type(f.node_builder) is ExpandSingleChild):
            callbacks[rule] = first
            n += 1
    return n


# ------------------------------------------------------------------ pre-scan

#: the most tokens one text may have (a literal list of plain numbers is one token, as the
#: grammar's INT_LIST); checked before lark runs: 15 times the largest corpus model
MAX_TOKENS = 100_000
#: the deepest nesting one text may have (see :func:`mark_definition_ends`); checked before
#: lark runs: the corpus nests 11 deep at most, the deep-model tests 2,000
MAX_NESTING = 3_000

_SCAN = re.compile(
    r'//[^\n]*|/\*.*?\*/|"[^"\n]*"'
    r"|\[\s*-?\d+(?:\s*,\s*-?\d+)+\s*\]"  # a literal list of numbers, one token as INT_LIST
    r"|[A-Za-z_$][\w$]*|\d+|\s+"
    r"|->|\|\|\|?|&&|\[\]|<>|[=!<>]=|\+\+|--|[-+*/%]=|\.\.|.",
    re.S,
)
_ITEM_KEYWORDS = frozenset({"var", "hvar", "channel", "enum"})
_OPEN, _CLOSE = frozenset("([{"), frozenset(")]}")
_LINKS = frozenset({"->", "@"})
#: tokens after which a prefix chain at the same bracket level starts afresh
_CHAIN_BREAKS = frozenset({",", "[]", "<>", "||", "|||", "interrupt", "\\"})


def _limit_error(text: str, pos: int, filename: str | None, message: str) -> ParseError:
    line = text.count("\n", 0, pos) + 1
    column = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return ParseError(message, Span(filename, line, column), source_context(text, line, column))


def _tokens(text: str) -> tuple[list[tuple[str, int]], int | None]:
    """Up to :data:`MAX_TOKENS` tokens with their offsets, and the offset of the next one if any."""
    toks: list[tuple[str, int]] = []
    tick = budget.tick
    for i, m in enumerate(_SCAN.finditer(text)):
        if not i & 63:
            tick("parsing", every=4)
        tok = m.group()
        if tok.isspace() or tok.startswith(("//", "/*")):
            continue
        if len(toks) == MAX_TOKENS:
            return toks, m.start()
        toks.append((tok, m.start()))
    return toks, None


def _too_large(text: str, pos: int, filename: str | None) -> ParseError:
    return _limit_error(
        text, pos, filename,
        f"model too large: more than {MAX_TOKENS:,} tokens (a list of plain numbers counts as one); "
        "the rest is not read",
    )  # fmt: skip


def scan(text: str, filename: str | None = None) -> list[tuple[str, int]]:
    """The text's tokens (comments and blanks left out) with their offsets.

    Raises :class:`ParseError` at the first token past :data:`MAX_TOKENS`; the
    scan stops there, so a huge text is refused in the time of reading that many.

    >>> [t for t, _ in scan("P() = a -> [x >= 1] Skip; // done")]
    ['P', '(', ')', '=', 'a', '->', '[', 'x', '>=', '1', ']', 'Skip', ';']
    """
    toks, past = _tokens(text)
    if past is not None:
        raise _too_large(text, past, filename)
    return toks


def mark_definition_ends(
    text: str, toks: list[tuple[str, int]] | None = None, filename: str | None = None,
    whole_file: bool = True,
) -> str:  # fmt: skip
    """Replace the ``;`` ending each process definition by :data:`END_MARK`; check the nesting.

    ``toks`` is :func:`scan`'s list for ``text`` (scanned here when not given).
    Raises :class:`ParseError` at the first token that nests past
    :data:`MAX_NESTING`, before any parsing (lark would take seconds on 20,000
    levels). A level is an open bracket, or a link of a chain at one bracket
    level: ``->`` (a prefix nests the rest), ``@`` (a replication), and, in a
    process outside braces, the ``;`` of a sequence (nested to the right in the
    AST). ``whole_file`` false (an expression or a block) marks nothing.

    >>> mark_definition_ends("P = a -> Skip; b -> Skip; Q = P;").count(END_MARK)
    2
    >>> try:
    ...     mark_definition_ends("var x = " + "(" * 5000 + "1" + ")" * 5000 + ";", None, "deep.csp")
    ... except ParseError as exc:
    ...     print(str(exc).splitlines()[0][:46])
    deep.csp:1:3009: nested more than 3,000 levels
    """
    if toks is None:
        toks = scan(text, filename)
    marks: list[int] = []
    depth = 0
    at_start = whole_file
    in_proc = False
    n = len(toks)
    opened: list[str] = []  # the open brackets
    saved: list[tuple[int, int]] = []  # the chains of each enclosing bracket level
    chain = seq = 0  # at the current level: the links of a prefix chain, of a sequence
    nesting = 0  # open brackets plus every open level's chains
    tick = budget.tick
    for k, (tok, pos) in enumerate(toks):
        if not k & 63:
            tick("parsing", every=4)
        if at_start:
            in_proc = _is_name(tok) and tok not in _ITEM_KEYWORDS
            at_start = False
        if tok in _OPEN:
            depth += 1
            opened.append(tok)
            saved.append((chain, seq))
            chain = seq = 0
            nesting += 1
        elif tok in _CLOSE:
            depth = max(depth - 1, 0)
            nesting -= chain + seq
            chain = seq = 0
            if opened:
                opened.pop()
                nesting -= 1
                chain, seq = saved.pop()
        elif tok in _LINKS:
            chain += 1
            nesting += 1
        elif tok == ";":
            nesting -= chain
            chain = 0
            if whole_file and depth == 0 and (not in_proc or _starts_item(toks, k + 1, n)):
                if in_proc:
                    marks.append(pos)
                at_start = True
                nesting = seq = 0  # a declaration ends: nothing is open at depth 0
            elif in_proc and (not opened or opened[-1] != "{"):
                seq += 1  # sequencing (P; Q nests Q)
                nesting += 1
        elif tok in _CHAIN_BREAKS:  # looser than ';' and '->': both chains end
            nesting -= chain + seq
            chain = seq = 0
        if nesting > MAX_NESTING:
            raise _limit_error(
                text, pos, filename,
                f"nested more than {MAX_NESTING:,} levels deep (each open bracket is a level, and "
                "so is each '->' prefix, '@' replication or ';' of a sequence in a chain)",
            )  # fmt: skip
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


def prepare(text: str, filename: str | None = None, start: str = "start") -> str:
    """Text ready for the grammar from rule ``start``: BOM blanked, within the limits of
    :func:`scan`, and (for a whole file) definition ends marked; positions kept."""
    if text.startswith("\ufeff"):
        text = " " + text[1:]
    toks, past = _tokens(text)
    # the nesting first: past the token limit, a text often breaks it earlier (50,000 brackets)
    ready = mark_definition_ends(text, toks, filename, whole_file=start == "start")
    if past is not None:
        raise _too_large(text, past, filename)
    return ready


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
    "INT_RUN": "a number",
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


_EXPR_START = {
    "'!'",
    "'-'",
    "'+'",
    "'('",
    "a name",
    "a number",
    "'true'",
    "'false'",
    "'call'",
    "'&&'",
    "'||'",
}
_PROC_START = {
    "'Skip'", "'Stop'", "'('", "'['", "'[]'", "'<>'", "'||'", "'|||'", "';'", "'{'", "a name",
    "'atomic'", "'if'", "'ifa'", "'ifb'", "'case'",
}  # fmt: skip


def _expected_words(expected: set[str] | frozenset[str]) -> str:
    """The expected tokens in plain words; where an expression or a process may start, says so."""
    words = {_readable(t) for t in expected}
    words.discard("int_list")
    if {"a name", "'['", "'('", "'|||'"} <= words or {"'Skip'", "'Stop'", "a name"} <= words:
        words = (words - _PROC_START) | {"a process"}
    elif {"a name", "a number", "'('"} <= words:
        words = (words - _EXPR_START) | {"an expression"}
    ordered = sorted(words, key=lambda w: (not w[0].isalpha(), w))
    if len(ordered) > 14:
        ordered = ordered[:14] + ["..."]
    return ", ".join(ordered)


def _syntax_error(exc: UnexpectedInput, text: str, filename: str | None) -> ParseError:
    line, column = exc.line, exc.column
    at_end = isinstance(exc, UnexpectedEOF) or (
        isinstance(exc, UnexpectedToken) and exc.token.type == "$END"
    )
    if at_end or line is None or line < 1:
        lines = text.rstrip().splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
    if isinstance(exc, UnexpectedCharacters):
        found = repr(text[exc.pos_in_stream]) if exc.pos_in_stream < len(text) else "end of input"
        msg = f"unexpected character {found}"
        if exc.allowed:
            msg += f"; expected {_expected_words(exc.allowed)}"
    elif isinstance(exc, UnexpectedToken):
        tok = exc.token
        found = "end of input" if tok.type == "$END" else repr(str(tok).replace(END_MARK, ";"))
        if tok.type == "$END" and "END" in exc.expected:
            msg = "unexpected end of input: a ';' ending the definition (or a bracket) is missing"
        else:
            msg = f"unexpected {found}; expected {_expected_words(exc.expected)}"
    else:
        msg = "unexpected end of input"
        if getattr(exc, "expected", None):
            msg += f"; expected {_expected_words(exc.expected)}"
    span = Span(filename, line, column)
    return ParseError(f"syntax error: {msg}", span, source_context(text, line, column))


def run_parser(text: str, start: str, filename: str | None, transformer: Transformer, ready: str | None = None):
    """Parse ``text`` from rule ``start`` and transform it; errors become ParseError.

    ``ready`` is ``prepare(text, filename, start)`` when the caller has it already.
    """
    if ready is None:
        ready = prepare(text, filename, start)
    lark = _lark()  # loaded once per process (~0.04 s)
    budget.tick("parsing", every=1)  # the grammar's load (once per process): checked after it
    try:
        tree = lark.parse(ready, start=start)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, text, filename) from None
    try:
        return transformer.transform(tree)
    except VisitError as exc:
        inner = exc.orig_exc
        if isinstance(inner, budget.LimitReached):
            raise inner from None
        if isinstance(inner, GravitasError):
            if inner.span is not None and not inner.context:
                inner.context = source_context(text, inner.span.line, inner.span.column)
                inner.args = (inner.render(),)
            raise inner from None
        if isinstance(inner, ValueError):  # e.g. an integer literal past Python's 4,300 digits
            meta = getattr(exc.obj, "meta", None)
            line, column = getattr(meta, "line", None), getattr(meta, "column", None)
            span = Span(filename, line, column) if line is not None else None
            context = source_context(text, line, column) if line is not None else ""
            what = (
                f"a number longer than {sys.get_int_max_str_digits():,} digits"
                if "integer string conversion" in str(inner)
                else str(inner)
            )
            raise ParseError(f"unreadable literal: {what}", span, context) from None
        raise


def grammar_rule_names() -> set[str]:
    """Every rule or alias of the grammar that reaches the transformer (each needs a method).

    Rules named ``_x`` are inlined by lark, and so is a ``?rule`` alternative
    that keeps a single child.
    """
    out: set[str] = set()
    for rule in _lark().rules:
        origin = str(rule.origin.name)
        if rule.alias:
            out.add(str(rule.alias))
            continue
        if origin.startswith("_"):
            continue
        keep_all = rule.options.keep_all_tokens
        kept = [s for s in rule.expansion if not (s.is_term and s.filter_out and not keep_all)]
        if rule.options.expand1 and len(kept) == 1:
            continue
        out.add(origin)
    return out


def parse_items(text: str, filename: str | None = None) -> SourceFile:
    """Parse one file's text into its declarations (no includes followed, nothing resolved).

    >>> f = parse_items("var x = 0; P() = a{x++} -> P();")
    >>> [type(i).__name__ for i in f.items]
    ['RawVar', 'ProcDef']
    """
    ready = prepare(text, filename)
    items = run_parser(text, "start", filename, ToAst(filename, ready), ready)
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
    "END_MARK",
    "REPLICA_VAR",
    "SourceFile",
    "ToAst",
    "grammar_rule_names",
    "load_grammar",
    "parse_items",
    "parse_expr_raw",
    "parse_block_raw",
    "parse_ltl_raw",
]
