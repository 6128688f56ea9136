"""Location invariants of flag variables, to strengthen k-induction.

A property that holds in every reachable state may still fail the inductive
step from an *unreachable* state: the hostile lemma, for instance, from a
state that is surfaced (``surfaced == 1``) while the control is still in the
survey phase, where a transit may move the vehicle next to a hostile. Such a
state is unreachable because ``surfaced`` is only ever 1 between ``surface``
and ``dive``; the lemma alone cannot say so, and k-induction then needs a
depth of the whole survey phase to close.

:func:`flag_invariant` computes, by a forward data-flow fixpoint over the
control graph, the set of values each *flag* (a variable that edges only ever
assign constants to, at the top level of their update) can have at each
location, and returns it as one Z3 constraint per step:
``loc == l -> flag in values[l]`` for every location and flag. By
construction it is preserved by every edge (the fixpoint contains each edge's
image), so it is 1-inductive; the verifier does not rely on that argument but
proves it by k-induction before using it as a strengthening, which is sound
because a proven invariant holds in every reachable state.

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
>>> lay = Layout([VarDecl("up", (0,), lo=0, hi=1)])
>>> set1 = Block((Assign(Name("up"), "=", Const(1)),))
>>> set0 = Block((Assign(Name("up"), "=", Const(0)),))
>>> ts = TransitionSystem(lay, Env(lay), (Location("A"), Location("B")),
...                       (Edge(0, 1, "surface", update=set1), Edge(1, 0, "dive", update=set0)))
>>> flag_values(ts)
{'up': {0: frozenset({0}), 1: frozenset({1})}}
"""

from __future__ import annotations

from collections.abc import Callable

import z3

from ..encode.unroll import written_names
from ..lang.ast import Assign, Binary, Block, Const, Expr, Name, Op, Stmt, Value
from ..lang.build import conjuncts
from ..ts.system import TransitionSystem


def _constant_writes(stmt: Stmt) -> tuple[dict[str, Value], set[str]]:
    """The top-level ``name = constant`` writes of an update, and every other name it may write."""
    consts: dict[str, Value] = {}
    other: set[str] = set()
    todo = list(stmt.stmts) if isinstance(stmt, Block) else [stmt]
    while todo:
        s = todo.pop(0)
        if isinstance(s, Block):
            todo[:0] = list(s.stmts)
        elif (
            isinstance(s, Assign)
            and s.op == "="
            and isinstance(s.target, Name)
            and isinstance(s.value, Const)
        ):
            consts[s.target.name] = s.value.value
        else:
            written_names(s, other)
    return consts, other


def _guard_equalities(guard: Expr) -> dict[str, Value]:
    """``name -> constant`` for the top-level conjuncts ``name == constant`` of a guard."""
    out: dict[str, Value] = {}
    for g in conjuncts(guard):
        if isinstance(g, Binary) and g.op is Op.EQ:
            a, b = (g.left, g.right) if isinstance(g.left, Name) else (g.right, g.left)
            if isinstance(a, Name) and isinstance(b, Const):
                out.setdefault(a.name, b.value)  # the leftmost of two, as the old walk (right first) left it
    return out


def flag_values(ts: TransitionSystem) -> dict[str, dict[int, frozenset[Value]]]:
    """For each flag, the values it can have at each location reachable in the control graph."""
    writes = [_constant_writes(e.update) for e in ts.edges]
    scalars = {d.name for d in ts.layout.decls if not d.shape}
    flags = {n for c, _ in writes for n in c} & scalars
    for _, other in writes:
        flags -= other  # written in some other way somewhere: not a flag
    loc0, values0 = ts.initial()
    at: dict[int, dict[str, set]] = {loc0: {f: {values0[ts.layout[f].offset]} for f in flags}}  # type: ignore[index]
    todo = [loc0]
    while todo:
        src = todo.pop()
        for i in ts.out[src]:  # type: ignore[index]
            e, (c, _) = ts.edges[i], writes[i]
            need = _guard_equalities(e.guard)
            pre = {f: (vals & {need[f]} if f in need else vals) for f, vals in at[src].items()}
            if any(not vals for vals in pre.values()):
                continue  # the guard cannot hold here
            fresh = e.dst not in at
            cur = at.setdefault(e.dst, {f: set() for f in flags})
            grown = False
            for f, vals in pre.items():
                new = {c[f]} if f in c else vals
                if not new <= cur[f]:
                    cur[f] |= new
                    grown = True
            if fresh or grown:
                todo.append(e.dst)
    return {f: {loc: frozenset(v[f]) for loc, v in sorted(at.items())} for f in sorted(flags)}


def flag_invariant(ts: TransitionSystem) -> tuple[Callable, tuple[str, ...]] | None:
    """The flags' location invariant as a property of :class:`~.symbolic.SystemUnrolling`, or None.

    The property is a callable ``(unrolling, k) -> z3.BoolRef``; locations the
    control graph never reaches get ``False`` (no reachable state is there).
    """
    table = flag_values(ts)
    if not table:
        return None

    def prop(u, k: int) -> z3.BoolRef:
        loc = u.u.loc(k)
        parts = []
        for loc_i in range(len(ts.locations)):
            options = []
            for f, per_loc in table.items():
                vals = per_loc.get(loc_i)
                if vals is None:
                    options = None
                    break
                var = u.u.var(f, k)
                options.append(
                    z3.Or([var == (z3.BoolVal(v) if isinstance(v, bool) else v) for v in vals])
                )
            parts.append(
                z3.Implies(loc == loc_i, z3.BoolVal(False) if options is None else z3.And(options))
            )
        return z3.And(parts)

    return prop, tuple(table)
