"""Substitution, free names and written names: the one implementation every front end and engine uses.

:func:`substitute` replaces free names by expressions; a fold variable
shadows a definition of the same name inside its body. With
``recursive=True`` a definition is itself substituted (named goal conditions
that use each other; the definitions must then be acyclic). In statements,
``locals_shadow=True`` makes a block's ``var x`` hide a definition of ``x``
in the statements after it (GTN effects); CSP# macro expansion is textual, as
in PAT, and keeps it off. A node the language does not have raises
:class:`~gravitas_smt.lang.walk.UnknownNode`. :func:`free_names` is the set of
names an expression or statement reads that no fold binds. Both run on the
explicit-stack walker, so depth is limited by memory, not by recursion.
:func:`names` is every name that occurs (fold variables included: a cheap
superset of the free names, for passes that only need "may read").
:func:`assignments` lists the assignments of a statement in source order,
:func:`index_chain` what an index chain indexes and its indices,
:func:`target_name` the variable an assignment target writes and
:func:`written_names` the variables a statement may assign.

>>> from .ast import Binary, Const, Fold, Op
>>> from .show import show
>>> e = Binary(Op.ADD, Name("x"), Fold(Op.ADD, "x", Const(0), Const(2), Name("x")))
>>> show(substitute(e, {"x": Const(7)}))
'(7 + (+ x:{0..2}@x))'
>>> sorted(free_names(Binary(Op.AND, Name("g"), Fold(Op.AND, "i", Const(0), Name("n"), Name("i")))))
['g', 'n']
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

from .ast import Assign, Block, Expr, If, Index, Local, Name, Stmt, While
from .walk import EXPR_NODES, STMT_NODES, Rebuild, Walker, children, nodes

_NONE: frozenset[str] = frozenset()


class Substitution(Rebuild):
    """The substitution walker; context: the names bound at a point (they are not replaced).

    Front ends extend it to their own binders (CSP# processes).
    """

    def __init__(self, defs: Mapping[str, Expr], recursive: bool = False, locals_shadow: bool = False) -> None:
        self.defs = defs
        self.recursive = recursive
        self.locals_shadow = locals_shadow

    def Name(self, e, bound):
        if e.name in self.defs and e.name not in bound:
            d = self.defs[e.name]
            return (yield (d, _NONE)) if self.recursive else d
        return e

    def Fold(self, e, bound):
        lo = yield e.lo
        hi = yield e.hi
        body = yield (e.body, bound | {e.var})
        if lo is e.lo and hi is e.hi and body is e.body:
            return e
        return type(e)(e.op, e.var, lo, hi, body, e.span)

    def Block(self, s, bound):
        out = []
        for t in s.stmts:
            out.append((yield (t, bound)))
            if self.locals_shadow and isinstance(t, Local):
                bound = bound | {t.name}
        return Block(tuple(out), s.span)


def substitute(
    e: Expr, defs: Mapping[str, Expr], bound: frozenset[str] = _NONE, *, recursive: bool = False
) -> Expr:
    """``e`` with every free name in ``defs`` (and not in ``bound``) replaced by its definition."""
    if not defs:
        return e
    return Substitution(defs, recursive, False).run(e, frozenset(bound))


def substitute_stmt(
    s: Stmt,
    defs: Mapping[str, Expr],
    bound: frozenset[str] = _NONE,
    *,
    recursive: bool = False,
    locals_shadow: bool = False,
) -> Stmt:
    """:func:`substitute` over every expression of a statement (see the module docstring)."""
    if not defs:
        return s
    return Substitution(defs, recursive, locals_shadow).run(s, frozenset(bound))


class _FreeNames(Walker):
    """Adds the free names to ``self.out``; context: the fold variables bound here."""

    nodes = EXPR_NODES + STMT_NODES

    def __init__(self) -> None:
        self.out: set[str] = set()

    def Const(self, e, bound):
        return None

    def Name(self, e, bound):
        if e.name not in bound:
            self.out.add(e.name)

    def Fold(self, e, bound):
        yield e.lo
        yield e.hi
        yield (e.body, bound | {e.var})

    def _children(self, e, bound):
        for c in children(e):  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield c

    Index = Unary = Binary = Cond = Call = _children
    Assign = Local = If = While = ExprStmt = Block = _children


def free_names(x: Expr | Stmt) -> set[str]:
    """The names ``x`` reads that no fold inside it binds (assignment targets included)."""
    w = _FreeNames()
    w.run(x, _NONE)
    return w.out


def index_chain(e: Expr) -> tuple[Expr, list[Expr]]:
    """What an index chain indexes and its indices in source order: ``a[i][j]`` is ``(a, [i, j])``.

    Not an index: ``(e, [])``. The one walk down ``Index.base`` every pass that names an element uses
    (the base is a :class:`~.ast.Name` in a well-formed model; the caller checks).

    >>> from .show import show
    >>> base, idx = index_chain(Index(Index(Name("a"), Name("i")), Name("j")))
    >>> show(base), [show(i) for i in idx]
    ('a', ['i', 'j'])
    """
    idx: list[Expr] = []
    while type(e) is Index:
        idx.append(e.index)  # type: ignore[attr-defined]
        e = e.base  # type: ignore[attr-defined]
    idx.reverse()
    return e, idx


def target_name(target: Expr) -> str | None:
    """The variable an assignment target writes (``a[i][j]`` writes ``a``); None for a non-variable.

    >>> target_name(Index(Index(Name("a"), Name("i")), Name("j")))
    'a'
    """
    base, _ = index_chain(target)
    return base.name if type(base) is Name else None  # type: ignore[attr-defined]


def names(x: Expr | Stmt) -> set[str]:
    """Every name that occurs in ``x`` as a :class:`~.ast.Name` (fold variables included), without recursion.

    >>> from .ast import Const, Fold, Op
    >>> sorted(names(Fold(Op.ADD, "i", Const(0), Name("n"), Name("i"))))
    ['i', 'n']
    """
    return {n.name for n in nodes(x) if type(n) is Name}  # type: ignore[attr-defined]


def statements(s: Stmt) -> Iterator[Stmt]:
    """``s`` and every statement inside it (loop bodies and both branches), pre-order, in source order."""
    todo = [s]
    while todo:
        t = todo.pop()
        yield t
        if type(t) is Block:
            todo.extend(reversed(t.stmts))  # type: ignore[attr-defined]
        elif type(t) is If:
            if t.orelse is not None:  # type: ignore[attr-defined]
                todo.append(t.orelse)  # type: ignore[attr-defined]
            todo.append(t.then)  # type: ignore[attr-defined]
        elif type(t) is While:
            todo.append(t.body)  # type: ignore[attr-defined]


def assignments(s: Stmt) -> Iterator[Assign]:
    """Every assignment in ``s`` (loop bodies and both branches included), in source order."""
    return (t for t in statements(s) if type(t) is Assign)  # type: ignore[misc]


def written_names(s: Stmt, *, locals: bool = False) -> set[str]:
    """The variables ``s`` may assign; with ``locals=True`` also the names its ``var`` declarations bind.

    >>> from .ast import Const
    >>> sorted(written_names(Block((Local("t", Const(0)), Assign(Index(Name("a"), Name("t")), "=", Const(1))))))
    ['a']
    """
    out: set[str] = set()
    for t in statements(s):
        if type(t) is Assign:
            n = target_name(t.target)  # type: ignore[attr-defined]
            if n is not None:
                out.add(n)
        elif locals and type(t) is Local:
            out.add(t.name)  # type: ignore[attr-defined]
    return out
