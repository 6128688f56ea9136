"""The declarations of one CSP# file as parsed, before resolution.

Processes, expressions and statements inside them are already the AST nodes of
:mod:`gravitas_smt.csp.ast` and :mod:`gravitas_smt.lang.ast`; what is still
"raw" is what needs the whole model to decide: array sizes and initialisers
(constant expressions), ``#define`` (constant or named condition), macros,
includes, imports and LTL atoms.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import Span
from ..lang.ast import Block, Expr
from .ast import Assertion, EventRef, ProcCall, ProcDef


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
    """An array literal, as its items.

    Items are ``("one", e)``, ``("repeat", e, n)``, ``("range", a, b)`` and
    ``("nested", RawArray)``: ``[0(3)]`` repeats, ``3..6`` ranges (also
    decreasing), ``[[1, 2], [3, 4]]`` nests.
    """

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


Raw = (
    RawVar
    | RawDefine
    | RawMacro
    | RawEnum
    | RawChannel
    | RawImport
    | RawInclude
    | RawAlphabet
    | RawAssert
    | ProcDef
)


@dataclass(frozen=True, slots=True)
class SourceFile:
    """One parsed file: its name, text (as read) and declarations in order."""

    filename: str | None
    text: str
    items: tuple[Raw, ...] = field(default=())
