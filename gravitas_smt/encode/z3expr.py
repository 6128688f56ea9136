"""Expressions and statement blocks of :mod:`gravitas_smt.lang` as Z3 terms.

A block is encoded by symbolic execution: the encoder walks the statements
with a :class:`SymState` that maps every variable to its current Z3 term, so
each assignment creates a new version of the variable (SSA over the block)
and ``if``/``else`` merges the two versions with ``If``. Nothing here is an
approximation; what cannot be expressed exactly is an
:class:`~gravitas_smt.errors.EncodingError` naming the construct:

- arrays are flattened to one term per element; constant indices are
  resolved first (``T[i][3]`` picks column 3 before anything is built), a
  symbolic index reads through an ``If`` chain over the positions it can
  reach (nested row-then-column chains for several symbolic indices; other
  read encodings are options of :class:`Z3Encoder`, measured in
  :mod:`.unroll`) and writes only those positions, each under its
  ``index == position`` conditions (this keeps the problem in QF_LIA);
- constant tables (``Env.consts`` tuples, and array variables no step
  writes) are read the same way, so they cost nothing when their index is
  known;
- user functions are tabulated over the finite range of their arguments
  (from declared variable ranges, at most :data:`TABLE_LIMIT` argument
  tuples), otherwise EncodingError naming the function;
- ``while`` is unrolled only while its test is decided by the known values
  (a static bound), otherwise EncodingError;
- ``/`` and ``%`` follow C# (truncation toward zero, sign of the dividend).

Whatever would make the interpreter raise (division by zero, an index out of
bounds, a write outside a declared ``{lo..hi}``, a failing user function) is
recorded as a *fault*: a Z3 condition under which the step goes wrong, which
the unrolling excludes or reports.

The terms are built through z3's low-level interface where the arguments are
already Bool or Int terms of one context (``_ite``, ``_cmp``, ``_arith``, ...):
Z3 shares equal terms, so they are z3py's very terms, at a quarter of the
Python per term (docs/decisions/2026-12-18-gtn-smt-fixed-cost.md).

>>> from gravitas_smt.lang.ast import Binary, Const, Name, Op
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> enc = Z3Encoder(Env(Layout([VarDecl("x", (0,))])))
>>> st = SymState({"x": [z3.IntVal(-7)]})
>>> z3.simplify(enc.expr(Binary(Op.DIV, Name("x"), Const(2)), st))
-3
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Mapping, Sequence

import z3
from z3.z3consts import Z3_INT_SORT
from z3.z3core import (
    Z3_get_sort,
    Z3_get_sort_kind,
    Z3_mk_add,
    Z3_mk_and,
    Z3_mk_eq,
    Z3_mk_ge,
    Z3_mk_gt,
    Z3_mk_int64,
    Z3_mk_ite,
    Z3_mk_le,
    Z3_mk_lt,
    Z3_mk_mul,
    Z3_mk_not,
    Z3_mk_or,
    Z3_mk_sub,
)

from .. import budget
from ..errors import EncodingError, OptionError, UnsupportedError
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
from ..lang.interp import Env
from ..lang.intervals import interval
from ..lang.walk import EXPR_NODES, STMT_NODES, Walker

#: most argument tuples a user function is tabulated over
TABLE_LIMIT = 4096
#: most iterations a statically bounded ``while`` is unrolled
LOOP_LIMIT = 10_000
#: how an array read with a symbolic index is encoded (see :class:`Z3Encoder`)
TABLE_MODES = ("ite", "tree", "array", "lambda")

Term = z3.ExprRef


class SymState:
    """Current Z3 term of every global (flat element list) and local; faults seen so far.

    ``faults`` collects ``(condition, message)`` pairs: the block goes wrong
    whenever a condition holds.
    """

    __slots__ = ("vals", "local", "faults")

    def __init__(self, vals: dict[str, list[Term]], local: dict | None = None, faults=None) -> None:
        self.vals = vals
        self.local = local if local is not None else {}
        self.faults: list[tuple[z3.BoolRef, str]] = faults if faults is not None else []

    def copy(self) -> SymState:
        loc = {k: (list(v) if isinstance(v, list) else v) for k, v in self.local.items()}
        return SymState({k: list(v) for k, v in self.vals.items()}, loc, list(self.faults))

    def fault(self) -> z3.BoolRef:
        """The disjunction of every fault condition (False when there is none)."""
        return z3.Or([c for c, _ in self.faults]) if self.faults else z3.BoolVal(False)


def as_int(t: Term) -> z3.ArithRef:
    if type(t) in _ARITH_TYPES:  # the usual case, without asking Z3 for the sort
        return t
    return _ite(t, _int_val(1), _int_val(0)) if z3.is_bool(t) else t  # type: ignore[return-value]


def as_bool(t: Term) -> z3.BoolRef:
    if type(t) is z3.BoolRef:
        return t
    return t if z3.is_bool(t) else t != 0  # type: ignore[return-value]


# ------------------------------------------------ terms through z3's low-level interface
# The encoder's terms are built here where z3py's wrappers would check and coerce arguments that are already
# Z3 terms of one sort (Bool, or Int, within one context): the same Z3 terms (Z3 shares equal terms), 4-8x
# less Python per term (a survey GTN's templates: docs/decisions/2026-12-18-gtn-smt-fixed-cost.md). Anything
# else (a Python value, a Real, another class) goes through z3py as before.

#: small integer constants of the main context, built once (a table read compares its index with every position)
_INTS: dict[int, z3.IntNumRef] = {}
_INTS_CTX: list = [None, None]  # the context, its Int sort
_INT_CACHE = 1 << 16
_INT64 = 1 << 62


def _int_val(v: int) -> z3.IntNumRef:
    ctx = z3.main_ctx()
    if _INTS_CTX[0] is not ctx:  # a new main context: the cached terms belong to the old one
        _INTS.clear()
        _INTS_CTX[:] = [ctx, z3.IntSort(ctx)]
    t = _INTS.get(v)
    if t is None:
        if not -_INT64 < v < _INT64:
            return z3.IntVal(v)
        t = z3.IntNumRef(Z3_mk_int64(ctx.ref(), v, _INTS_CTX[1].ast), ctx)
        if len(_INTS) < _INT_CACHE:
            _INTS[v] = t
    return t


class IntTerm(z3.ArithRef):
    """An Int term built here (or declared Int by a caller): its sort known without asking Z3."""


_ARITH_TYPES = (z3.ArithRef, z3.IntNumRef, IntTerm)


def _ints(*ts) -> bool:
    """Whether every ``t`` is an Int term of one context (a numeral or not), so Z3 may take them as they are."""
    ctx = ts[0].ctx if isinstance(ts[0], z3.ExprRef) else None
    for t in ts:
        k = type(t)
        if k is z3.IntNumRef or k is IntTerm:
            if t.ctx is not ctx:
                return False
        elif k is not z3.ArithRef or t.ctx is not ctx or \
                Z3_get_sort_kind(ctx.ref(), Z3_get_sort(ctx.ref(), t.as_ast())) != Z3_INT_SORT:
            return False
    return True


def _bools(*ts) -> bool:
    ctx = ts[0].ctx if isinstance(ts[0], z3.ExprRef) else None
    return all(type(t) is z3.BoolRef and t.ctx is ctx for t in ts)


def _and(a, b) -> z3.BoolRef:
    """``z3.And(a, b)``."""
    if not _bools(a, b):
        return z3.And(a, b)
    arr = (z3.Ast * 2)(a.as_ast(), b.as_ast())
    return z3.BoolRef(Z3_mk_and(a.ctx.ref(), 2, arr), a.ctx)


def _or(args: list) -> z3.BoolRef:
    """``z3.Or(args)`` of one or more terms."""
    if not _bools(*args):
        return z3.Or(args)
    arr = (z3.Ast * len(args))(*(t.as_ast() for t in args))
    return z3.BoolRef(Z3_mk_or(args[0].ctx.ref(), len(args), arr), args[0].ctx)


def _not(a) -> z3.BoolRef:
    """``z3.Not(a)``."""
    if type(a) is not z3.BoolRef:
        return z3.Not(a)
    return z3.BoolRef(Z3_mk_not(a.ctx.ref(), a.as_ast()), a.ctx)


_CMP = {"<": Z3_mk_lt, "<=": Z3_mk_le, ">": Z3_mk_gt, ">=": Z3_mk_ge, "==": Z3_mk_eq}


def _cmp(a, op: str, b) -> z3.BoolRef:
    """``a op b`` for an Int term ``a`` and an Int term or Python int ``b`` (``op`` of :data:`_CMP`)."""
    if isinstance(b, int) and not isinstance(b, bool) and _ints(a):
        b = _int_val(b)
    if not _ints(a, b):
        return {"<": a.__lt__, "<=": a.__le__, ">": a.__gt__, ">=": a.__ge__, "==": a.__eq__}[op](b)
    return z3.BoolRef(_CMP[op](a.ctx.ref(), a.as_ast(), b.as_ast()), a.ctx)


_ARITH = {"+": Z3_mk_add, "-": Z3_mk_sub, "*": Z3_mk_mul}


def _arith(a, op: str, b) -> z3.ArithRef:
    """``a op b`` (``+``, ``-``, ``*``) for Int terms ``a``, ``b``."""
    if not _ints(a, b):
        return {"+": a.__add__, "-": a.__sub__, "*": a.__mul__}[op](b)
    arr = (z3.Ast * 2)(a.as_ast(), b.as_ast())
    return IntTerm(_ARITH[op](a.ctx.ref(), 2, arr), a.ctx)


def _ite(t, x, y):
    """``z3.If(t, x, y)`` for terms ``x``, ``y`` of one sort."""
    if type(t) is z3.BoolRef and (_bools(x, y) or _ints(x, y)) and t.ctx is x.ctx:
        kind = z3.BoolRef if type(x) is z3.BoolRef else IntTerm
        return kind(Z3_mk_ite(t.ctx.ref(), t.as_ast(), x.as_ast(), y.as_ast()), t.ctx)
    return z3.If(t, x, y)


def value_term(v) -> Term:
    """A Python bool/int as a Z3 constant."""
    return z3.BoolVal(v) if isinstance(v, bool) else _int_val(int(v))


def concrete(t: Term):
    """The Python value of ``t`` when Z3 simplifies it to a constant, else None."""
    if type(t) is z3.IntNumRef:
        return int(t.as_string())
    s = t if z3.is_int_value(t) or z3.is_true(t) or z3.is_false(t) else z3.simplify(t)
    if z3.is_int_value(s):
        return s.as_long()
    if z3.is_true(s):
        return True
    if z3.is_false(s):
        return False
    return None


#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
ENCODING = "encoding the model as Z3 terms"


def term_size(terms: Sequence[Term], cap: int | None = None) -> int:
    """How many distinct ``If`` nodes ``terms`` have (a DAG count), counting stops past ``cap``.

    >>> x = z3.Int("x")
    >>> t = z3.If(x > 0, z3.If(x > 1, 2, 1), 0)
    >>> term_size([t, t + 1])
    2
    """
    seen: set[int] = set()
    todo = [t for t in terms if z3.is_expr(t)]
    n = 0
    while todo:
        t = todo.pop()
        h = t.get_id()
        if h in seen:
            continue
        seen.add(h)
        if z3.is_app_of(t, z3.Z3_OP_ITE):
            n += 1
            if cap is not None and n > cap:
                return n
        todo.extend(t.children())
    return n


def free_constants(t: z3.ExprRef) -> Iterator[z3.ExprRef]:
    """The uninterpreted constants ``t`` reads, each once (a walk over the term's DAG, no recursion).

    >>> x, y = z3.Ints("x y")
    >>> sorted(str(v) for v in free_constants(z3.If(x > 0, x + y, 3)))
    ['x', 'y']
    """
    seen, todo = set(), [t]
    while todo:
        x = todo.pop()
        if x.get_id() in seen:
            continue
        seen.add(x.get_id())
        if z3.is_const(x) and x.decl().kind() == z3.Z3_OP_UNINTERPRETED:
            yield x
        else:
            todo.extend(x.children())


def c_div_term(a: z3.ArithRef, b: z3.ArithRef) -> z3.ArithRef:
    """C# ``a / b`` (truncating); Z3's ``/`` on integers rounds toward -inf for b > 0."""
    bv = concrete(b)
    if isinstance(bv, int) and not isinstance(bv, bool) and bv > 0:
        return z3.If(a >= 0, a / bv, -((-a) / bv))
    q = z3.Abs(a) / z3.Abs(b)
    return z3.If((a >= 0) == (b >= 0), q, -q)


def _select(items: list, idx: Sequence[Term], st: SymState, path, what: str, mode: str = "ite"):
    """``items[i0][i1]...`` for nested Python lists of terms and Z3 indices.

    Constant indices are resolved first and pick their sub-table directly;
    only the symbolic ones branch: as nested ``If`` chains (``mode="ite"``:
    row, then column, so ``T[i][3]`` costs one chain over the rows and
    ``T[2][j]`` one over the columns; a chain skips an element equal to the
    one after it), as balanced ``If`` trees on ``index < middle``
    (``mode="tree"``), or as a ``Select`` from a ``Store`` chain over the
    positions the symbolic indices reach, flattened row-major
    (``mode="array"``). Every index out of range adds a fault (under
    ``path``) and then reads position 0 (a constant index) or some position
    (a symbolic one); the value read under a fault is irrelevant. Tables are
    taken as rectangular (the sizes of the first element at every depth).

    >>> t = [[value_term(10 * r + c) for c in range(3)] for r in range(2)]
    >>> st = SymState({})
    >>> _select(t, [z3.Int("i"), z3.IntVal(2)], st, z3.BoolVal(True), "T")
    If(i == 0, 2, 12)
    >>> len(st.faults)
    1
    >>> _select(t, [z3.IntVal(1), z3.Int("j")], st, z3.BoolVal(True), "T", "tree")
    If(j < 1, 10, If(j < 2, 11, 12))
    >>> _select(t, [z3.IntVal(1), z3.Int("j")], st, z3.BoolVal(True), "T", "array")
    Store(Store(K(Int, 10), 1, 11), 2, 12)[j]
    """
    return _pick(items, _picks(items, idx, st, path, what), mode)


def _pick(items: list, picks: list, mode: str):
    """The read of :func:`_select` once its indices are resolved (``picks``: :func:`_picks`'s)."""
    if mode == "array":
        sub, flat = _flatten(items, picks)
        if flat is None:
            return sub[0]
        return z3.Select(_store_chain(sub), flat)

    return _pick_at(items, 0, picks, mode)


def _pick_at(node, k: int, picks: list, mode: str):
    """The read of ``node`` at the indices ``picks[k:]`` (a module function, not a closure: a recursive closure
    refers to itself, a cycle that keeps its Z3 terms until the collector runs, and Z3 reuses a freed term's id)."""
    if k == len(picks):
        return node
    p = picks[k]
    if isinstance(p, int):
        return _pick_at(node[p], k + 1, picks, mode)
    if mode == "tree":
        return _tree(p, [_pick_at(x, k + 1, picks, mode) for x in node])
    out = _pick_at(node[-1], k + 1, picks, mode)
    for i in range(len(node) - 2, -1, -1):
        x = _pick_at(node[i], k + 1, picks, mode)
        if not x.eq(out):
            out = _merge(_cmp(p, "==", i), x, out)
    return out


def _picks(items: list, idx: Sequence[Term], st: SymState, path, what: str) -> list:
    """Each index as a Python int (resolved, 0 when out of range) or its Z3 term; range faults recorded."""
    picks: list = []
    node = items
    for ix in idx:
        n = len(node)
        v = concrete(ix)
        if v is None:
            st.faults.append(
                (_and(path, _or([_cmp(ix, "<", 0), _cmp(ix, ">=", n)])), f"index out of bounds of {what}")
            )
            picks.append(ix)
        elif not 0 <= v < n:
            st.faults.append((path, f"index {v} out of bounds 0..{n - 1} of {what}"))
            picks.append(0)
        else:
            picks.append(v)
        node = node[0]
    return picks


def _flatten(items: list, picks: list) -> tuple[list, z3.ArithRef | None]:
    """The elements the symbolic picks reach, row-major, and their flat index (None: no symbolic pick)."""
    out: list = []
    flat = None

    def walk(node, k: int):
        if k == len(picks):
            out.append(node)
        elif isinstance(picks[k], int):
            walk(node[picks[k]], k + 1)
        else:
            for x in node:
                walk(x, k + 1)

    walk(items, 0)
    node = items
    for p in picks:
        n = len(node)
        if not isinstance(p, int):
            flat = p if flat is None else flat * n + p
        node = node[0]
    return out, flat


def _uniform(values: list) -> list:
    """Terms of one sort: all Bool, or all Int (Bools lifted to 0/1)."""
    if all(z3.is_bool(v) for v in values):
        return values
    return [as_int(v) for v in values]


def _store_chain(values: list) -> z3.ArrayRef:
    """``Store(...Store(K(sort, d), i, v_i)...)`` with ``d`` the most frequent value of ``values``."""
    values = _uniform(values)
    counts: dict = {}
    for v in values:
        counts[v.get_id()] = counts.get(v.get_id(), 0) + 1
    default = max(values, key=lambda v: counts[v.get_id()])
    arr = z3.K(z3.IntSort(), default)
    for i, v in enumerate(values):
        if not v.eq(default):
            arr = z3.Store(arr, i, v)
    return arr


def _tree(p: Term, leaves: list, lo: int = 0, hi: int | None = None) -> Term:
    """A balanced ``If`` tree on ``p < middle`` over ``leaves[lo:hi]`` (equal halves share one node)."""
    hi = len(leaves) if hi is None else hi
    if hi - lo == 1:
        return leaves[lo]
    mid = (lo + hi) // 2
    a, b = _tree(p, leaves, lo, mid), _tree(p, leaves, mid, hi)
    return a if a.eq(b) else _merge(p < mid, a, b)


def _depth(items) -> int:
    d = 0
    while isinstance(items, list):
        d, items = d + 1, items[0]
    return d


def _nest(flat: list, shape: tuple[int, ...]) -> list:
    if len(shape) <= 1:
        return flat
    step = len(flat) // shape[0]
    return [_nest(flat[i * step : (i + 1) * step], shape[1:]) for i in range(shape[0])]


def _lift_table(v):
    if isinstance(v, tuple | list):
        return [_lift_table(x) for x in v]
    return value_term(v)


class Z3Encoder(Walker):
    """Translate lang expressions and blocks over one layout and environment.

    ``tables`` chooses how an array read with a symbolic index is encoded
    (:data:`TABLE_MODES`): ``ite`` (an ``If`` chain over the positions),
    ``tree`` (a balanced ``If`` tree), ``array`` (``Select`` from a
    ``Store`` chain; constant tables built once), ``lambda`` (constant
    tables as a ``Lambda`` built once, variable arrays as ``ite``). Writes
    with a symbolic index always rewrite the reachable positions. Instances
    cache lifted constant tables and their arrays, so build one per model
    and reuse it for every step.
    """

    nodes = EXPR_NODES + STMT_NODES

    def __init__(self, env: Env, tables: str = "ite", frozen: Mapping[str, Sequence] | None = None) -> None:
        if tables not in TABLE_MODES:
            raise OptionError(f"tables must be one of {', '.join(TABLE_MODES)}, not {tables!r}")
        self.env = env
        self.layout = env.layout
        self.tables = tables
        #: array variables no step writes, with their (flat) values: read like constant tables
        self.frozen = dict(frozen or {})
        self._tables: dict[str, list] = {}
        self._arrays: dict[tuple, z3.ArrayRef] = {}
        #: constant table reads with ``ite``/``tree`` (name, resolved indices) -> (the indices, the term): the
        #: one-step relation reads the same table at the same terms many times (a third of its cost on a survey)
        self._reads: dict[tuple, tuple] = {}

    # ------------------------------------------------------------ expressions
    def expr(self, e: Expr, st: SymState, path: z3.BoolRef | None = None) -> Term:
        """The Z3 term of ``e`` in ``st``; faults met under ``path`` go into ``st.faults``."""
        budget.tick(ENCODING, every=64)
        return self.run(e, (st, z3.BoolVal(True) if path is None else path))

    def unknown(self, node, ctx):
        kind = "expression" if isinstance(node, Expr) else "statement"
        raise EncodingError(f"cannot encode {kind} {type(node).__name__}", getattr(node, "span", None))

    def Const(self, e: Const, ctx) -> Term:
        return value_term(e.value)

    def Name(self, e: Name, ctx) -> Term:
        st = ctx[0]
        n = e.name
        if n in st.local:
            v = st.local[n]
            if isinstance(v, list):
                raise EncodingError(f"array {n} used as a value", e.span)
            return v
        if n in self.env.bound:
            return value_term(self.env.bound[n])
        if n in st.vals:
            if self.layout[n].decl.shape:
                raise EncodingError(f"array {n} used as a value", e.span)
            return st.vals[n][0]
        if n in self.env.consts:
            v = self.env.consts[n]
            if isinstance(v, tuple | list):
                raise EncodingError(f"constant table {n} used as a value", e.span)
            return value_term(v)
        raise EncodingError(f"undeclared name {n}", e.span)

    def Unary(self, e: Unary, ctx):
        v = yield e.operand
        return z3.Not(as_bool(v)) if e.op is Op.NOT else -as_int(v)

    def Cond(self, e: Cond, ctx):
        st, path = ctx
        t = as_bool((yield e.test))
        a = yield (e.then, (st, _and(path, t)))
        b = yield (e.orelse, (st, _and(path, _not(t))))
        if z3.is_bool(a) != z3.is_bool(b):
            a, b = as_int(a), as_int(b)
        return _ite(t, a, b)

    def Binary(self, e: Binary, ctx):
        st, path = ctx
        op = e.op
        if op in (Op.AND, Op.OR, Op.IMPLIES):
            a = as_bool((yield e.left))
            # short circuit: faults of the right operand count only when it is evaluated
            rpath = _and(path, _not(a)) if op is Op.OR else _and(path, a)
            b = as_bool((yield (e.right, (st, rpath))))
            return _and(a, b) if op is Op.AND else _or([a, b]) if op is Op.OR else z3.Implies(a, b)
        a = yield e.left
        b = yield e.right
        if op in (Op.XOR, Op.BAND, Op.BOR):
            if not (z3.is_bool(a) and z3.is_bool(b)):
                raise UnsupportedError(f"the bitwise operator {op.value} on integers in the smt engine", e.span)
            return {Op.XOR: z3.Xor, Op.BAND: z3.And, Op.BOR: z3.Or}[op](a, b)
        if op in (Op.EQ, Op.NE):
            if z3.is_bool(a) != z3.is_bool(b):
                a, b = as_int(a), as_int(b)
            if op is Op.EQ:
                return _cmp(a, "==", b) if not z3.is_bool(a) else a == b
            return a != b
        a, b = as_int(a), as_int(b)
        if op in _ARITH_OPS:
            return _arith(a, _ARITH_OPS[op], b)
        if op in (Op.DIV, Op.MOD):
            st.faults.append((_and(path, _cmp(b, "==", 0)), f"division by zero in {e.op.value}"))
            q = c_div_term(a, b)
            return q if op is Op.DIV else a - b * q
        return _cmp(a, {Op.LT: "<", Op.LE: "<=", Op.GT: ">", Op.GE: ">="}[op], b)

    def _path_of(self, e: Expr):
        """The variable an index chain names and its index terms (a sub-generator)."""
        idx: list[Term] = []
        while isinstance(e, Index):
            idx.append(as_int((yield e.index)))
            e = e.base
        if not isinstance(e, Name):
            raise EncodingError("only variables can be indexed", getattr(e, "span", None))
        idx.reverse()
        return e, idx

    def Index(self, e: Index, ctx):
        st, path = ctx
        base, idx = yield from self._path_of(e)
        n = base.name
        if n in st.local:
            arr = st.local[n]
            if not isinstance(arr, list) or len(idx) != 1:
                raise EncodingError(f"{n} is not a one-dimensional local array", e.span)
            return _select(arr, idx, st, path, f"local array {n}")
        if n in st.vals and n not in self.frozen:
            shape = self.layout[n].decl.shape
            if len(idx) != len(shape):
                raise EncodingError(
                    f"{n} has {len(shape)} dimensions, got {len(idx)} indices", e.span
                )
            items = _nest(st.vals[n], shape)
        elif n in self.env.consts or n in self.frozen:
            if n not in self._tables:
                if n in self.frozen:
                    shape = self.layout[n].decl.shape
                    if len(idx) != len(shape):
                        raise EncodingError(f"{n} has {len(shape)} dimensions, got {len(idx)} indices", e.span)
                    self._tables[n] = _nest([value_term(v) for v in self.frozen[n]], shape)
                else:
                    self._tables[n] = _lift_table(self.env.consts[n])
            items = self._tables[n]
            self._check_depth(n, items, idx, e)
            if self.tables in ("array", "lambda"):
                return self._const_read(n, items, idx, st, path)
            picks = _picks(items, idx, st, path, n)  # the faults of this read, under its own path
            key = (n, tuple((True, p) if isinstance(p, int) else (False, p.get_id()) for p in picks))
            hit = self._reads.get(key)
            if hit is None:  # the same constant table at the same indices: the same term (kept with its indices,
                # so that their ids are not reused)
                hit = self._reads[key] = (picks, _pick(items, picks, self.tables))
            return hit[1]
        else:
            raise EncodingError(f"undeclared array {n}", e.span)
        self._check_depth(n, items, idx, e)
        return _select(items, idx, st, path, n, "ite" if self.tables == "lambda" else self.tables)

    @staticmethod
    def _check_depth(n: str, items: list, idx: list, e: Index) -> None:
        depth = _depth(items)
        if len(idx) > depth:
            raise EncodingError(f"too many indices for {n}", e.span)
        if len(idx) < depth:
            raise EncodingError(f"array {n} used as a value (too few indices)", e.span)

    def _const_read(self, n: str, items: list, idx: list, st: SymState, path) -> Term:
        """A constant table read as one ``Select`` from a Z3 array built once per table and constant picks.

        ``tables="array"``: the array is a ``Store`` chain over ``K`` (the
        most frequent value); ``tables="lambda"``: a ``Lambda`` over the
        ``If`` chain, which Z3 beta-reduces inside the solver. Either way the
        Python side builds the table once, not once per read.
        """
        picks = _picks(items, idx, st, path, n)
        key = (n, tuple(p if isinstance(p, int) else None for p in picks))
        arr = self._arrays.get(key)
        sub, flat = _flatten(items, picks)
        if flat is None:
            return sub[0]
        if arr is None:
            if self.tables == "array":
                arr = _store_chain(sub)
            else:
                x = z3.Int(f"@{n}!index")
                arr = z3.Lambda([x], _select(sub, [x], SymState({}), z3.BoolVal(True), n))
            self._arrays[key] = arr
        return z3.Select(arr, flat)

    def Call(self, e: Call, ctx):
        st, path = ctx
        f = self.env.funcs.get(e.func)
        if f is None:
            raise EncodingError(f"unknown function {e.func}", e.span)
        args = []
        for a in e.args:
            args.append((yield a))
        vals = [concrete(a) for a in args]
        if all(v is not None for v in vals):
            try:
                return value_term(f(*vals))
            except Exception as exc:
                st.faults.append((path, f"function {e.func}{tuple(vals)} failed: {exc}"))
                return z3.IntVal(0)
        ranges = [interval(a, self.env) for a in e.args]
        if any(r is None for r in ranges):
            raise EncodingError(
                f"function {e.func}: an argument has no finite range, cannot tabulate it", e.span
            )
        size = 1
        for lo, hi in ranges:  # type: ignore[misc]
            size *= hi - lo + 1
        if size > TABLE_LIMIT:
            raise EncodingError(
                f"function {e.func}: {size} argument tuples exceed the table limit {TABLE_LIMIT}",
                e.span,
            )
        out: Term | None = None
        bad = []
        for combo in itertools.product(*(range(lo, hi + 1) for lo, hi in ranges)):  # type: ignore[misc]
            hit = z3.And([as_int(a) == v for a, v in zip(args, combo, strict=True)])
            try:
                r = value_term(f(*combo))
            except Exception:
                bad.append(hit)
                continue
            if out is None:
                out = r
            else:
                if z3.is_bool(out) != z3.is_bool(r):
                    out, r = as_int(out), as_int(r)
                out = z3.If(hit, r, out)
        if bad:
            st.faults.append(
                (z3.And(path, z3.Or(bad)), f"function {e.func} fails on some arguments")
            )
        return out if out is not None else z3.IntVal(0)

    def Fold(self, e: Fold, ctx):
        st = ctx[0]
        lo, hi = concrete((yield e.lo)), concrete((yield e.hi))
        if lo is None or hi is None:
            raise EncodingError(f"fold over {e.var}: bounds are not static", e.span)
        saved = st.local.get(e.var, _MISSING)
        parts = []
        try:
            for i in range(int(lo), int(hi) + 1):
                st.local[e.var] = z3.IntVal(i)
                parts.append((yield e.body))
        finally:
            if saved is _MISSING:
                st.local.pop(e.var, None)
            else:
                st.local[e.var] = saved
        if e.op is Op.AND:
            return z3.And([as_bool(p) for p in parts]) if parts else z3.BoolVal(True)
        if e.op is Op.OR:
            return z3.Or([as_bool(p) for p in parts]) if parts else z3.BoolVal(False)
        if e.op is Op.ADD:
            return z3.Sum([as_int(p) for p in parts]) if parts else z3.IntVal(0)
        raise EncodingError(f"fold with operator {e.op.value}", e.span)

    # ------------------------------------------------------------ statements
    def block(self, s: Stmt, st: SymState, path: z3.BoolRef | None = None) -> SymState:
        """Run ``s`` symbolically on a copy of ``st`` and return the new state."""
        budget.tick(ENCODING, every=16)
        out = st.copy()
        self.run(s, (out, z3.BoolVal(True) if path is None else path))
        return out

    def Block(self, s: Block, ctx):
        for t in s.stmts:  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield t

    def While(self, s: While, ctx):
        for _ in range(LOOP_LIMIT):
            t = concrete(as_bool((yield s.test)))
            if t is None:
                raise EncodingError("while loop whose bound is not static", s.span)
            if not t:
                return
            yield s.body
        raise EncodingError(f"while loop runs more than {LOOP_LIMIT} times", s.span)

    def Local(self, s: Local, ctx):
        st = ctx[0]
        if s.size:
            n = concrete((yield s.size[0]))
            if n is None:
                raise EncodingError(f"local array {s.name}: size is not static", s.span)
            st.local[s.name] = [z3.IntVal(0)] * int(n)
        else:
            st.local[s.name] = (yield s.init) if s.init is not None else z3.IntVal(0)

    def ExprStmt(self, s: ExprStmt, ctx):
        yield s.expr

    def If(self, s: If, ctx):
        st, path = ctx
        t = as_bool((yield s.test))
        tv = concrete(t)
        if tv is True:
            yield s.then
            return
        if tv is False:
            if s.orelse is not None:
                yield s.orelse
            return
        a, b = st.copy(), st.copy()
        n0 = len(st.faults)
        yield (s.then, (a, _and(path, t)))
        if s.orelse is not None:
            yield (s.orelse, (b, _and(path, _not(t))))
        st.faults.extend(a.faults[n0:])
        st.faults.extend(b.faults[n0:])
        for k in st.vals:
            st.vals[k] = [
                x if x.eq(y) else _merge(t, x, y) for x, y in zip(a.vals[k], b.vals[k], strict=True)
            ]
        for k in set(a.local) | set(b.local):
            x, y = a.local.get(k, b.local.get(k)), b.local.get(k, a.local.get(k))
            if isinstance(x, list):
                st.local[k] = [p if p.eq(q) else _merge(t, p, q) for p, q in zip(x, y, strict=True)]
            else:
                st.local[k] = x if x.eq(y) else _merge(t, x, y)

    def Assign(self, s: Assign, ctx):
        st, path = ctx
        new = yield s.value
        if s.op != "=":
            old = as_int((yield s.target))
            op = {"+=": Op.ADD, "-=": Op.SUB, "*=": Op.MUL, "/=": Op.DIV, "%=": Op.MOD}[s.op]
            new = as_int(new)
            if op in (Op.DIV, Op.MOD):
                st.faults.append((z3.And(path, new == 0), "division by zero"))
                q = c_div_term(old, new)
                new = q if op is Op.DIV else old - new * q
            else:
                new = _arith(old, _ARITH_OPS[op], new)
        base, idx = yield from self._path_of(s.target)
        n = base.name
        if n in st.local:
            cur = st.local[n]
            if idx:
                _write(cur, idx, (len(cur),), new, st, path, f"local array {n}")
            else:
                st.local[n] = new
            return
        if n not in st.vals:
            if n in self.env.consts or n in self.env.bound:
                raise EncodingError(f"cannot assign to constant or parameter {n}", s.span)
            raise EncodingError(f"undeclared variable {n}", s.span)
        d = self.layout[n].decl
        if len(idx) != len(d.shape):
            raise EncodingError(
                f"{n} has {len(d.shape)} dimensions, got {len(idx)} indices", s.span
            )
        if d.is_bool:
            new = as_bool(new)
        else:
            new = as_int(new)
            out = []
            if d.lo is not None:
                out.append(_cmp(new, "<", d.lo))
            if d.hi is not None:
                out.append(_cmp(new, ">", d.hi))
            if out:
                st.faults.append(
                    (_and(path, _or(out)), f"{n} written outside its range {{{d.lo}..{d.hi}}}")
                )
        if not d.shape:
            st.vals[n][0] = new
            return
        _write(st.vals[n], idx, d.shape, new, st, path, n)


def _write(
    arr: list, idx: Sequence[Term], shape: Sequence[int], new: Term, st: SymState, path, what: str
) -> None:
    """Store ``new`` at ``arr[i0][i1]...`` (``arr`` flat, row-major over ``shape``).

    Constant indices fix their coordinate; only the elements the symbolic
    ones can reach are rewritten, each under the conjunction of its symbolic
    coordinates. An index out of range is a fault, and a constant one out of
    range writes nothing.

    >>> arr = [z3.IntVal(0)] * 6
    >>> st = SymState({})
    >>> _write(arr, [z3.IntVal(1), z3.Int("j")], (2, 3), z3.IntVal(7), st, z3.BoolVal(True), "a")
    >>> arr[:4]
    [0, 0, 0, If(j == 0, 7, 0)]
    """
    axes: list = []
    for i, (ix, size) in enumerate(zip(idx, shape, strict=True)):
        v = concrete(ix)
        if v is None:
            st.faults.append(
                (z3.And(path, z3.Or(ix < 0, ix >= size)), f"index {i} out of bounds of {what}")
            )
            axes.append([(ix == c, c) for c in range(size)])
        elif not 0 <= v < size:
            st.faults.append((path, f"index {v} out of bounds 0..{size - 1} of {what}"))
            return
        else:
            axes.append([(None, v)])
    for combo in itertools.product(*axes):
        budget.tick(ENCODING, every=1024)
        p = 0
        for (_, c), size in zip(combo, shape, strict=True):
            p = p * size + c
        conds = [h for h, _ in combo if h is not None]
        arr[p] = z3.If(z3.And(conds) if len(conds) > 1 else conds[0], new, arr[p]) if conds else new


_ARITH_OPS = {Op.ADD: "+", Op.SUB: "-", Op.MUL: "*"}


def _merge(t, x: Term, y: Term) -> Term:
    budget.tick(ENCODING, every=4096)
    kx, ky = type(x), type(y)
    if kx is not ky and not (kx in _ARITH_TYPES and ky in _ARITH_TYPES) and z3.is_bool(x) != z3.is_bool(y):
        x, y = as_int(x), as_int(y)
    return _ite(t, x, y)


_MISSING = object()
