"""Per-step value ranges of a system's runs: the bounds Z3's finite-domain solver needs.

Z3's finite-domain solver (``QF_FD``: bounded integers bit-blasted to SAT) answers the goal
checker's queries many times faster than its arithmetic solver (the pipeline family:
docs/decisions/2026-12-17-goals-horizon-core.md), but it takes only integers with bounds, and a
CSP# model leaves its resources and Λ undeclared (``var energy = 57;``). Within ``K`` steps they
are bounded all the same. :func:`step_ranges` gives, for every integer cell, an interval ``R_k``
that holds its value in every state reachable within ``k`` steps of the system given (block
steps of a large-block system): interval abstract interpretation, insensitive to locations,
``R_0`` the initial values and ``R_{k+1} = R_k ⊔ post(R_k)`` over every edge; a bounded ``k``
needs no widening.

``post`` runs each part of an edge in turn. Its guard refines a cell compared with an
expression (``x >= e`` raises ``x``'s low end to ``e``'s; an empty interval: the edge cannot
fire); its update runs on intervals (``If``: both branches, joined; ``While``: every cell it
writes unknown; a symbolic index: every element it may reach, joined) and a written cell is cut
to its declared range (a write outside it is a fault, a step no run takes). One relational fact
is kept, a resource's: a guard conjunct ``x >= e`` and then ``x -= e`` or ``x = x - e``, nothing
in between writing ``x`` or a name ``e`` reads, leaves ``x >= 0``.

A cell nothing bounds (a division, a call, a loop) is ``None`` from then on; the caller then
keeps the arithmetic solver. Every range is an invariant of every run, so adding it to an
unrolling removes no solution.

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.build import ge
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
>>> lay = Layout([VarDecl("e", (5,))])
>>> spend = Edge(0, 0, "spend", guard=ge("e", 2), update=Block((Assign(Name("e"), "-=", Const(2)),)))
>>> [r["e"] for r in step_ranges(TransitionSystem(lay, Env(lay), (Location("P"),), (spend,)), 3)]
[[(5, 5)], [(3, 5)], [(1, 5)], [(0, 5)]]
"""

from __future__ import annotations

from itertools import product

from ..lang.ast import Assign, Binary, Block, Const, Expr, If, Index, Local, Name, Op, Stmt, While
from ..lang.build import conjuncts
from ..lang.interp import Env
from ..lang.intervals import Interval, IntervalWalker, join, minus, plus, times
from ..lang.subst import index_chain, names, written_names
from ..ts.blocks import chain

#: variable name -> one interval (or None: unknown) per element; bool variables are left out
Ranges = dict[str, list[Interval | None]]
#: more elements than this behind one symbolic index are read as the whole array's join
MAX_CELLS = 4096


def step_ranges(system, horizon: int) -> list[Ranges]:
    """``R_0 .. R_horizon`` (module docstring) over every integer variable of ``system``."""
    env: Env = system.env
    _, values = system.initial()
    r: Ranges = {}
    for d in env.layout.decls:
        if not d.is_bool:
            off = env.layout[d.name].offset
            r[d.name] = [(int(v), int(v)) for v in values[off : off + d.size]]
    chains = [chain(system, i) for i in range(len(system.edges))]
    tables: dict = {}
    out = [r]
    while len(out) <= horizon:
        cur = out[-1]
        nxt = {n: list(v) for n, v in cur.items()}
        for parts in chains:
            st = IntervalState(env, {n: list(v) for n, v in cur.items()}, tables)
            if all(st.guard(e.guard) and st.run(e.update) for e in parts):
                _join_into(nxt, st.vals)
        if nxt == cur:  # a fixpoint: every later step has the same ranges
            out += [cur] * (horizon + 1 - len(out))
        else:
            out.append(nxt)
    return out


def _join_into(dst: Ranges, src: Ranges) -> None:
    for n, vs in src.items():
        d = dst[n]
        for i, v in enumerate(vs):
            d[i] = join(d[i], v)


#: ``x op= e`` as the interval operation it runs (``-=`` keeps a resource's fact: :meth:`IntervalState._spend`)
_UPDATES = {"+=": plus, "*=": times}
_FLIP = {Op.LT: Op.GT, Op.LE: Op.GE, Op.GT: Op.LT, Op.GE: Op.LE, Op.EQ: Op.EQ}


class IntervalState:
    """One abstract state while an edge runs: the ranges, the locals, and the ``x >= e`` facts."""

    def __init__(self, env: Env, vals: Ranges, tables: dict | None = None) -> None:
        self.env = env
        self.vals = vals
        #: constant table name -> its shape and flat values (shared by the states of one analysis)
        self.tables = {} if tables is None else tables
        self.local: dict[str, Interval | None] = {}
        self.facts: dict[tuple[str, int], set[Expr]] = {}
        self._walker = _Value(self)

    def copy(self) -> IntervalState:
        s = IntervalState(self.env, {n: list(v) for n, v in self.vals.items()}, self.tables)
        s.local = dict(self.local)
        s.facts = {c: set(es) for c, es in self.facts.items()}
        return s

    # ------------------------------------------------------------ expressions
    def value(self, e: Expr) -> Interval | None:
        """A sound interval of ``e``'s values (None: unknown): the language's interval walker, with names
        and elements valued by this state."""
        return self._walker.run(e)

    def element(self, e: Index) -> Interval | None:
        """The join of the elements ``e`` may name (a table's values, a variable's ranges)."""
        cells = self.cells(e)
        if cells is None:
            return None
        name, offs, table = cells
        if table is not None:  # the least and greatest entry named (None: none, or one not an integer)
            xs = [table[o] for o in offs]
            if not xs or not all(isinstance(x, int) for x in xs):
                return None
            return (int(min(xs)), int(max(xs)))
        if name in self.vals:
            vs = [self.vals[name][o] for o in offs]
        else:  # a bool array
            return (0, 1)
        out = vs[0] if vs else None
        for v in vs[1:]:
            out = join(out, v)
        return out

    def _name(self, n: str) -> Interval | None:
        if n in self.local:
            return self.local[n]
        env = self.env
        if n in env.layout:
            d = env.layout[n].decl
            if d.is_bool:
                return (0, 1)
            return self.vals[n][0] if not d.shape else None
        b = env.bound.get(n)
        if isinstance(b, int):
            return (int(b), int(b))
        c = env.consts.get(n)
        return (int(c), int(c)) if isinstance(c, int | bool) else None

    def cells(self, e: Expr) -> tuple[str, list[int], tuple | None] | None:
        """The variable (or constant table), the flat offsets ``e`` may name within bounds, the table's values.

        An index outside the bounds is a fault, a step no run takes, so only offsets within them count.
        """
        base, idx = index_chain(e)
        if type(base) is not Name or base.name in self.local:  # type: ignore[attr-defined]
            return None
        name = base.name  # type: ignore[attr-defined]
        env = self.env
        table = None
        if name in env.layout:
            shape = env.layout[name].decl.shape
        else:
            shape, table = self.table(name)
            if shape is None:
                return None
        if len(idx) != len(shape):
            return None
        ranges = []
        count = 1
        for i, n in zip(idx, shape, strict=True):
            v = (i.value, i.value) if type(i) is Const and type(i.value) is int else self.value(i)
            lo, hi = (0, n - 1) if v is None else (max(v[0], 0), min(v[1], n - 1))
            ranges.append(range(lo, hi + 1))
            count *= max(hi - lo + 1, 0)
        if count > MAX_CELLS:
            ranges = [range(n) for n in shape]
        if len(shape) == 1:  # the usual case: the offsets are the index's range itself
            return name, list(ranges[0]), table
        offs = []
        for pos in product(*ranges):
            flat = 0
            for p, n in zip(pos, shape, strict=True):
                flat = flat * n + p
            offs.append(flat)
        return name, offs, table

    def table(self, name: str) -> tuple[tuple[int, ...] | None, tuple | None]:
        """The shape and flat values of the constant table ``name`` (``(None, None)``: not one)."""
        hit = self.tables.get(name)
        if hit is None:
            hit = self.tables[name] = _table_shape(self.env.consts.get(name))
        return hit

    # ------------------------------------------------------------ guards
    def guard(self, g: Expr, facts: bool = True) -> bool:
        """Refine by the conjuncts of ``g``; False when the guard cannot hold."""
        for c in conjuncts(g):
            if type(c) is Const and c.value is False:  # type: ignore[attr-defined]
                return False
            elif type(c) is Binary and c.op in _FLIP:  # type: ignore[attr-defined]
                for x, op, y in ((c.left, c.op, c.right), (c.right, _FLIP[c.op], c.left)):  # type: ignore[attr-defined]
                    if not self._compare(x, op, y, facts):
                        return False
        return True

    def _compare(self, x: Expr, op: Op, y: Expr, facts: bool) -> bool:
        cell = self._scalar_cell(x)
        if cell is None:
            return True
        name, off = cell
        if facts and op in (Op.GE, Op.GT):
            self.facts.setdefault(cell, set()).add(y)
        cur, v = self.vals[name][off], self.value(y)
        if cur is None or v is None:
            return True
        lo, hi = cur
        if op in (Op.GE, Op.EQ):
            lo = max(lo, v[0])
        if op is Op.GT:
            lo = max(lo, v[0] + 1)
        if op in (Op.LE, Op.EQ):
            hi = min(hi, v[1])
        if op is Op.LT:
            hi = min(hi, v[1] - 1)
        if lo > hi:
            return False
        self.vals[name][off] = (lo, hi)
        return True

    def _scalar_cell(self, x: Expr) -> tuple[str, int] | None:
        """``(name, offset)`` when ``x`` names one integer element of a variable."""
        if type(x) is Name:
            n = x.name  # type: ignore[attr-defined]
            if n in self.local or n not in self.vals or self.env.layout[n].decl.shape:
                return None
            return (n, 0)
        if type(x) is Index:
            cells = self.cells(x)
            if cells is not None and cells[2] is None and cells[0] in self.vals and len(cells[1]) == 1:
                return (cells[0], cells[1][0])
        return None

    # ------------------------------------------------------------ statements
    def run(self, s: Stmt) -> bool:
        """Run ``s`` on intervals; False when it can only fault."""
        t = type(s)
        if t is Block:
            return all(self.run(x) for x in s.stmts)  # type: ignore[attr-defined]
        if t is Assign:
            return self._assign(s)  # type: ignore[arg-type]
        if t is Local:
            self.local[s.name] = None if s.size or s.init is None else self.value(s.init)  # type: ignore[attr-defined]
            self._forget(s.name)  # type: ignore[attr-defined]
            return True
        if t is If:
            other = self.copy()
            ok = self.guard(s.test, facts=False) and self.run(s.then)  # type: ignore[attr-defined]
            ok2 = other.run(s.orelse) if s.orelse is not None else True  # type: ignore[attr-defined]
            if not ok:
                self.vals, self.local, self.facts = other.vals, other.local, other.facts
                return ok2
            if ok2:
                _join_into(self.vals, other.vals)
                for n in set(self.local) | set(other.local):
                    self.local[n] = join(self.local.get(n), other.local.get(n))
                self.facts = {c: es & other.facts.get(c, set()) for c, es in self.facts.items()}
            return True
        if t is While:
            for n in written_names(s, locals=True):
                if n in self.local:
                    self.local[n] = None
                elif n in self.vals:
                    d = self.env.layout[n].decl
                    self.vals[n] = [_cut(None, d)] * d.size
                self._forget(n)
            return True
        return True  # an expression statement writes nothing

    def _assign(self, s: Assign) -> bool:
        return self.assign(s)[0]

    def assign(self, s: Assign) -> tuple[bool, dict[int, Interval | None]]:
        """Run the assignment ``s`` (False: it can only fault) and say what it wrote: per flat offset of the
        variable it may write, the interval before the cut to the declared range (:meth:`combine`; empty for a
        local or a bool variable)."""
        target = s.target
        if type(target) is Name and target.name in self.local:  # type: ignore[attr-defined]
            old = self.local[target.name]  # type: ignore[attr-defined]
            self.local[target.name] = self.combine(s, old, None)  # type: ignore[attr-defined]
            self._forget(target.name)  # type: ignore[attr-defined]
            return True, {}
        base, _ = index_chain(target)
        name = base.name  # type: ignore[attr-defined]
        if name in self.local or name not in self.vals:  # a local array, or a bool variable
            self._forget(name)
            return True, {}
        d = self.env.layout[name].decl
        if type(target) is Name:
            offs = list(range(d.size)) if d.shape else [0]
        else:
            cells = self.cells(target)
            offs = list(range(d.size)) if cells is None else cells[1]
            if not offs:
                return False, {}  # every index is out of bounds
        cur = self.vals[name]
        strong = len(offs) == 1 and not (type(target) is Name and d.shape)
        written = {o: self.combine(s, cur[o], (name, o)) for o in offs}
        self._forget(name)
        for o, w in written.items():
            v = _cut(w, d)
            if strong:
                if v == ():
                    return False, written
                cur[o] = v
            elif v != ():
                cur[o] = join(cur[o], v)
        return True, written

    def combine(self, s: Assign, old: Interval | None, cell) -> Interval | None:
        """The interval ``s`` writes into a cell holding ``old`` (``cell``: its ``(name, offset)``, for the
        ``x >= e`` facts; None for a local), before the cut to the declared range; None when unbounded."""
        v = self.value(s.value)
        if s.op == "=":
            if type(s.value) is Binary and s.value.op is Op.SUB and s.value.left == s.target:  # type: ignore[attr-defined]
                return self._spend(cell, self.value(s.value.left), s.value.right)  # type: ignore[attr-defined]
            return v
        if old is None or v is None:
            return None
        if s.op == "-=":
            return self._spend(cell, old, s.value)
        f = _UPDATES.get(s.op)
        return None if f is None else f(old, v)

    def _spend(self, cell, old: Interval | None, amount: Expr) -> Interval | None:
        """``x - e``, at least 0 when the guard said ``x >= e`` (and nothing wrote either since)."""
        v = self.value(amount)
        if old is None or v is None:
            return None
        lo, hi = minus(old, v)
        if cell is not None and amount in self.facts.get(cell, ()):
            lo = max(lo, 0)
        return (lo, hi) if lo <= hi else (hi, hi)

    def _forget(self, name: str) -> None:
        """Drop the facts about ``name`` and those whose expression reads it."""
        for c in list(self.facts):
            if c[0] == name:
                del self.facts[c]
            else:
                self.facts[c] = {e for e in self.facts[c] if name not in names(e)}


class _Value(IntervalWalker):
    """The interval walker of one :class:`IntervalState`: names and elements valued by its ranges and locals."""

    def __init__(self, state: IntervalState) -> None:
        self.state = state

    def Name(self, e: Name, ctx) -> Interval | None:
        return self.state._name(e.name)

    def Index(self, e: Index, ctx) -> Interval | None:
        return self.state.element(e)


def _cut(v: Interval | None, d) -> Interval | None | tuple[()]:
    """``v`` cut to ``d``'s declared range; ``()`` when nothing is left (the write always faults)."""
    lo, hi = d.lo, d.hi
    if v is None:
        return (lo, hi) if lo is not None and hi is not None else None
    a = v[0] if lo is None else max(v[0], lo)
    b = v[1] if hi is None else min(v[1], hi)
    return () if a > b else (a, b)


def _table_shape(v) -> tuple[tuple[int, ...] | None, tuple | None]:
    """The shape and flat values of a (nested, rectangular) constant table; ``(None, None)`` for none."""
    if not isinstance(v, tuple | list) or not v:
        return None, None
    if all(type(x) is int for x in v):  # a vector of integers (most tables): no walk
        return (len(v),), tuple(v)
    if all(isinstance(r, tuple | list) and len(r) == len(v[0]) and r and all(type(x) is int for x in r) for r in v):
        return (len(v), len(v[0])), tuple(x for r in v for x in r)  # a rectangular matrix of integers, row by row
    shape: list[int] = []
    x = v
    while isinstance(x, tuple | list):
        if not x:
            return None, None
        shape.append(len(x))
        x = x[0]
    flat: list = []
    todo = [(v, 0)]
    while todo:  # depth first, in order
        x, depth = todo.pop()
        if depth < len(shape):
            if not isinstance(x, tuple | list) or len(x) != shape[depth]:
                return None, None
            todo.extend((y, depth + 1) for y in reversed(x))
        elif isinstance(x, tuple | list):
            return None, None
        else:
            flat.append(x)
    return tuple(shape), tuple(flat)


def bounds(unrolling, ranges: list[Ranges]) -> tuple[list, int] | None:
    """``lo <= v@k <= hi`` for every written integer element of ``unrolling`` at every step, and the
    widest range's number of values; None when one is unknown."""
    layout = unrolling.layout
    out = []
    widest = 1
    for name in unrolling.written:
        d = layout[name].decl
        if d.is_bool:
            continue
        for k, r in enumerate(ranges):
            for i, v in enumerate(r[name]):
                if v is None:
                    return None
                t = unrolling.var(name, k, i)
                out += [t >= v[0], t <= v[1]]
                widest = max(widest, v[1] - v[0] + 1)
    return out, widest


__all__ = ["IntervalState", "Ranges", "bounds", "step_ranges"]
