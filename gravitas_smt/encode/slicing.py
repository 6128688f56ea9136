"""The slice of a system that decides some conditions: the writes of variables nothing needs, dropped.

Cone of influence, as model checkers slice before unrolling. A variable is *needed* when a
condition (a goal) reads it, when a guard, an ``if`` or ``while`` test, a local's initial value,
an expression statement or an index (of a read or of a written element) reads it, or when the
value written to a needed variable reads it; the rest, typically Λ, which every task changes and
no guard tests, is *dropped* when no write of it can go wrong: it has no declared range, every
write is to it whole (a scalar) with ``=``, ``+=``, ``-=`` or ``*=``, and every value written
reads no call, no fold, no division or modulo, and no element of a table or array at an index
whose range (declared, or a constant) can leave the bounds. Where one write does not qualify the
variable stays, and with it what it reads.

Then the dropped writes decide no guard, no index and no needed value, and never fault: every
run of the system is a run of its slice with the same values of the needed variables, and
conversely, step for step. A condition over needed names holds within ``k`` steps in one exactly
when in the other, and a trace of the slice replays on the system. A large-block system is
sliced part by part and keeps its blocks, so its step count is the system's.

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.build import eq, le
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
>>> lay = Layout([VarDecl("x", (0,), lo=0, hi=3), VarDecl("cost", (0,))])
>>> up = Block((Assign(Name("x"), "+=", Const(1)), Assign(Name("cost"), "+=", Name("x"))))
>>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "up", guard=le("x", 2), update=up),))
>>> sliced, dropped = slice_system(ts, [eq("x", 3)])
>>> sorted(dropped), len(sliced.edges[0].update.stmts)
(['cost'], 1)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

from ..lang.ast import Assign, Binary, Block, Cond, Const, Expr, If, Index, Local, Name, Op, Stmt, Unary, While
from ..lang.subst import index_chain, names, statements, target_name
from ..ts.blocks import BlockSystem, base_system
from ..ts.system import TransitionSystem
from .ranges import IntervalState


def slice_system(system, conditions: Iterable[Expr]):
    """``(the slice of system for conditions, the names dropped)``; the system itself when none is."""
    ts: TransitionSystem = base_system(system)
    if not isinstance(ts, TransitionSystem):
        return system, frozenset()
    dropped = droppable(ts, conditions)
    if not dropped:
        return system, frozenset()
    edges = tuple(replace(e, update=_without(e.update, dropped)) for e in ts.edges)
    sliced = TransitionSystem(ts.layout, ts.env, ts.locations, edges, ts.initial_location, ts.initial_values, ts.name)
    if isinstance(system, BlockSystem):
        sliced = BlockSystem(sliced, system.edges, system.eliminated, system.observed)
    return sliced, dropped


def droppable(ts: TransitionSystem, conditions: Iterable[Expr]) -> frozenset[str]:
    """The variables whose writes a slice for ``conditions`` drops (module docstring)."""
    layout = ts.layout
    needed: set[str] = set()
    for c in conditions:
        needed |= names(c)
    writes: dict[str, list[tuple[Assign, bool]]] = {}  # variable -> (write, may it be dropped)
    safe = _Safe(ts)
    for e in ts.edges:
        needed |= names(e.guard)
        for s in statements(e.update):
            t = type(s)
            if t is If or t is While:
                needed |= names(s.test)  # type: ignore[attr-defined]
            elif t is Local:
                needed |= names(s)
            elif t is Assign:
                target = s.target  # type: ignore[attr-defined]
                n = target_name(target)
                if type(target) is Index:
                    needed |= names(target) - {n}
                if n is not None:
                    writes.setdefault(n, []).append((s, safe.write(s)))  # type: ignore[arg-type]
            elif t is not Block:
                needed |= names(s)
    for n, ws in writes.items():
        d = layout[n].decl if n in layout else None
        if d is None or d.is_bool or d.lo is not None or d.hi is not None or not all(ok for _, ok in ws):
            needed.add(n)
    changed = True
    while changed:  # a needed variable needs what its values read
        changed = False
        for n, ws in writes.items():
            if n in needed:
                for s, _ in ws:
                    more = names(s.value) - needed
                    if more:
                        needed |= more
                        changed = True
    return frozenset(n for n in writes if n not in needed)


class _Safe:
    """Whether a write cannot fault, from the declared ranges and the never-written variables' values."""

    def __init__(self, ts: TransitionSystem) -> None:
        env = ts.env
        written = {target_name(s.target) for e in ts.edges for s in statements(e.update) if type(s) is Assign}
        _, values = ts.initial()
        vals = {}
        for d in env.layout.decls:
            if d.is_bool:
                continue
            off = env.layout[d.name].offset
            if d.name not in written:
                vals[d.name] = [(int(v), int(v)) for v in values[off : off + d.size]]
            else:
                full = (d.lo, d.hi) if d.lo is not None and d.hi is not None else None
                vals[d.name] = [full] * d.size
        self.state = IntervalState(env, vals)

    def write(self, s: Assign) -> bool:
        return type(s.target) is Name and s.op in ("=", "+=", "-=", "*=") and self.ok(s.value)

    def ok(self, e: Expr) -> bool:
        """``e`` reads no call, fold, division or modulo, and every index it reads stays within bounds.

        Iterative, as the walkers are: a deep expression needs no deep Python stack.
        """
        todo = [e]
        while todo:
            x = todo.pop()
            t = type(x)
            if t is Unary:
                todo.append(x.operand)  # type: ignore[attr-defined]
            elif t is Binary:
                if x.op in (Op.DIV, Op.MOD):  # type: ignore[attr-defined]
                    return False
                todo += (x.left, x.right)  # type: ignore[attr-defined]
            elif t is Cond:
                todo += (x.test, x.then, x.orelse)  # type: ignore[attr-defined]
            elif t is Index:
                base, idx = index_chain(x)
                if type(base) is not Name or not self._within(base.name, idx):  # type: ignore[attr-defined]
                    return False
                todo += idx
            elif t is not Const and t is not Name:
                return False  # a call, a fold
        return True

    def _within(self, name: str, idx: list[Expr]) -> bool:
        """Every index of ``name[idx[0]]...[idx[-1]]`` ranges within the array's or table's bounds."""
        env = self.state.env
        shape = env.layout[name].decl.shape if name in env.layout else self.state.table(name)[0]
        if not shape or len(shape) != len(idx):
            return False
        for i, size in zip(idx, shape, strict=True):
            v = self.state.value(i)
            if v is None or v[0] < 0 or v[1] >= size:
                return False
        return True


def _without(s: Stmt, dropped: frozenset[str]) -> Stmt:
    """``s`` without its assignments to ``dropped`` variables."""
    t = type(s)
    if t is Block:
        kept = [_without(x, dropped) for x in s.stmts if not _drops(x, dropped)]  # type: ignore[attr-defined]
        return replace(s, stmts=tuple(kept))
    if t is If:
        return replace(s, then=_without(s.then, dropped),  # type: ignore[attr-defined]
                       orelse=None if s.orelse is None else _without(s.orelse, dropped))  # type: ignore[attr-defined]
    if t is While:
        return replace(s, body=_without(s.body, dropped))  # type: ignore[attr-defined]
    return s


def _drops(s: Stmt, dropped: frozenset[str]) -> bool:
    return type(s) is Assign and target_name(s.target) in dropped  # type: ignore[attr-defined]


__all__ = ["droppable", "slice_system"]
