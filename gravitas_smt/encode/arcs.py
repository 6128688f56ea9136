"""The arc (assignment) relaxation over a position-like cell: a route-aware bound for the objective.

For ``reaches goal with max(v)`` (``min``: the same for ``-v``) on a system
searched by :mod:`.bmc` (its large-block system or the original), find a
*position*: a small-range cell ``p`` that every edge writes only as ``p = k``
(a constant) and that the objective's changes read (tables ``ie[p][k]``). Each
edge ``e`` of the system (a block edge: its chain of original edges) then has
a gain ``G(q, e)``, the largest change of ``v`` when ``e`` fires with
``p == q``: its chain's ``v += expr`` / ``v -= expr`` with every ``expr``
over ``p`` and constants, ``p`` followed through the chain's constant writes.
Only values ``q`` that the projections of :mod:`gravitas_smt.ts.gains` allow
at the edge's source, with the guards of its chain, count (so that inspecting
``k`` never starts from ``k`` itself, which the flag ``inspected[k]`` rules
out). With ``b[j, q, e] = [step j takes e and p_j == q]`` (0/1 terms) and the
arcs ``x[q, e] = Σ_j b[j, q, e]``, ``n(e) = Σ_q x[q, e]``:

- ``Σ_{q, e} b[j, q, e] <= 1`` at every step (one edge a step);
- every execution of an edge that writes ``p`` leaves the value ``p`` held,
  which was *entered* before, by the initial state or by an execution of an
  edge that writes it, and each entry is left at most once (by the next
  writer): ``Σ_{e writes p} x[q, e] <= [p_0 == q] + Σ_{e writes q} n(e)``;
- an edge that reads ``p`` without writing it and fires at most once runs at
  some entered value: ``x[q, e] <= entries(q)``;
- a *once-flag* ``f`` (a cell written only constants, that its closing edges
  find at ``a`` and leave at ``b != a``, with ``a`` never written):
  ``Σ_{e closes f} n(e) <= [f_0 == a]``; an edge that leaves a component of
  the location graph fires at most once: ``Σ_{e leaves C} n(e) <= 1``;
- ``v_K <= v_0 + Σ G(q, e) x[q, e]``.

Every constraint holds on every run of at most ``K`` steps that ends at the
goal: the first four count what the run does, the last adds each step's change
at most (a step whose chain faults is no step of an answered run: :mod:`.bmc`
reports a reachable fault before any answer). So adding them removes no plan
and no optimum; they are redundant, stated once, independent of the best value.
The analysis ticks the run's open budget (:func:`gravitas_smt.budget.tick`, as :mod:`gravitas_smt.ts.gains`'
projections do): on a large GTN it takes seconds, and a caller's time limit must stop it.
Why it can help: the objective's tables are ``If`` chains the simplex cannot
see through before the search fixes the steps; the arc terms give it the
assignment problem of the route (totally unimodular: its LP is integral), which
the per-step gains bound (:class:`.potential.GainsBound`: the cheapest way into
each open flag, every flag on its own) does not see.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import z3

from ..budget import tick
from ..lang.ast import TRUE, Assign, Binary, Const, Expr, Name, Op
from ..lang.build import conjuncts
from ..ts.gains import Cells, NoBound, Projections, delta, objective_cell, stmts, writes

#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
_WHERE = "analysing the arcs of the position (the arcs bound)"


@dataclass(frozen=True)
class Arcs:
    """The analysis of one query on one system: the position cell, and per edge its gains, costs and role."""

    pos: tuple[str, int]  # (variable, flat index) of the position
    init_pos: int
    #: edges that read or write the position: {its value at the edge's start: (gain, spent, refilled)}
    tabled: dict[int, dict[int, tuple]]
    fixed: dict[int, tuple]  # the other edges: (gain, spent, refilled), wherever they fire
    writes: dict[int, int]  # edge -> the value it leaves in the position
    groups: tuple[tuple[tuple[int, ...], int], ...]  # (edges, cap): Σ n(e) <= cap
    once: frozenset[int]  # edges that fire at most once
    sign: int
    budgets: tuple[tuple[str, int, int], ...] = ()  # (variable, flat index, initial value), each at least 0
    flags: tuple[tuple[int, object, tuple[int, ...]], ...] = ()  # (cell, open value, the edges that close it)

    def constraints(self, u, horizon: int, obj_0: z3.ArithRef, obj_k: z3.ArithRef) -> list[z3.BoolRef]:
        """The constraints of the module docstring over steps ``0..horizon - 1`` of the unrolling ``u``."""
        name, idx = self.pos
        out: list[z3.BoolRef] = []
        x: dict[tuple[int, int], list] = {}
        n: dict[int, list] = {}
        for j in range(horizon):
            tick(_WHERE, every=1)
            p = u.var(name, j, idx)
            step: list = []
            for e, table in self.tabled.items():
                for q in table:
                    b = z3.If(z3.And(u.takes(j, e), p == q), 1, 0)
                    x.setdefault((q, e), []).append(b)
                    step.append(b)
            for e in self.fixed:
                b = z3.If(u.takes(j, e), 1, 0)
                n.setdefault(e, []).append(b)
                step.append(b)
            if len(step) > 1:
                out.append(z3.Sum(step) <= 1)
        arc = {k: z3.Sum(v) for k, v in x.items()}
        count = {e: z3.Sum(v) for e, v in n.items()}
        for e, table in self.tabled.items():
            count[e] = z3.Sum([arc[(q, e)] for q in table]) if table else z3.IntVal(0)
        values = sorted({q for t in self.tabled.values() for q in t} | set(self.writes.values()) | {self.init_pos})
        entries = {q: z3.Sum([z3.IntVal(int(q == self.init_pos))]
                             + [count[e] for e, w in self.writes.items() if w == q]) for q in values}
        for q in values:
            leave = [arc[(q, e)] for e in self.writes if (q, e) in arc]
            if leave:
                out.append(z3.Sum(leave) <= entries[q])
        for e, table in self.tabled.items():
            if e not in self.writes and e in self.once:
                out.extend(arc[(q, e)] <= entries[q] for q in table)
        for edges, cap in self.groups:
            out.append(z3.Sum([z3.IntVal(0)] + [count[e] for e in edges]) <= cap)

        def total(k: int, r: int = 0) -> list:
            """The terms of the objective's gain (k = 0), a budget's spending (1) or refills (2)."""
            terms = []
            for e, table in self.tabled.items():
                for q, row in table.items():
                    a = row[0] if k == 0 else row[k][r]
                    if a:
                        terms.append(a * arc[(q, e)])
            for e, row in self.fixed.items():
                a = row[0] if k == 0 else row[k][r]
                if a:
                    terms.append(a * count[e])
            return terms

        for r, (_, _, r0) in enumerate(self.budgets):
            spent = total(1, r)
            if spent:
                out.append(z3.Sum(spent) <= z3.Sum([z3.IntVal(r0)] + total(2, r)))
        gain = z3.Sum([z3.IntVal(0)] + total(0))
        out.append(obj_k <= obj_0 + gain if self.sign > 0 else obj_k >= obj_0 - gain)
        return out


def _chain(system, i: int) -> tuple:
    """The original edges that edge ``i`` of ``system`` runs (itself, off large blocks)."""
    chain = getattr(system, "chain", None)
    return chain(i) if chain is not None else (system.edges[i],)


def _original(system):
    return getattr(system, "original", system)


def analyse_arcs(system, goal: Expr | None, objective: Expr | None, sense: str | None) -> Arcs:
    """The arc analysis of the query on ``system`` (module docstring); raises :class:`NoBound` with the reason."""
    ts = _original(system)
    sign, vcell = objective_cell(ts, objective, sense)
    cells = Cells(ts)
    proj = Projections(ts, cells)
    n_edges = len(system.edges)
    chains = [_chain(system, i) for i in range(n_edges)]

    # cells written only constants (flags and positions), and every cell the objective's changes read
    const_writes: dict[int, set] = {}
    other: set[int] = set()
    for e in ts.edges:
        for s in stmts(e.update):
            if isinstance(s, Assign) and s.op == "=" and type(s.value) is Const and cells.element(s.target) is not None:
                const_writes.setdefault(cells.element(s.target), set()).add(s.value.value)
            else:
                other |= writes(s, cells)
    deltas = {}
    read_by_gain: dict[int, int] = {}
    for k, e in enumerate(ts.edges):
        tick(_WHERE, every=16)
        d = delta(e, vcell, cells)
        if d is None:
            raise NoBound(f"edge {e.label}: {objective.name} is not moved by v += e / v -= e")
        deltas[k] = d
        for _, y in d:
            for c in cells.reads(y):
                read_by_gain[c] = read_by_gain.get(c, 0) + 1
    index = {id(e): k for k, e in enumerate(ts.edges)}
    candidates = [c for c in read_by_gain if c in const_writes and c not in other and cells.domain(c) is not None
                  and not cells.decl[c][2].is_bool]
    if not candidates:
        raise NoBound("no position: no cell written only constants that the objective's changes read")
    pc = max(candidates, key=lambda c: (read_by_gain[c], -c))
    if any(set(cells.reads(y)) - {pc} for d in deltas.values() for _, y in d):
        raise NoBound(f"the objective's changes read more than the position {cells.decl[pc][0]}")
    base = proj.base

    def run(i: int, track: tuple[int, ...]) -> set:
        """The start tuples over ``track`` at the edge's source from which its chain can run (projections)."""
        fns = [proj.transfer(e, track) for e in chains[i]]
        ok = set()
        for tup in proj.at(track)[system.edges[i].src]:
            tick(_WHERE)
            cur = [tup]
            for f in fns:
                if f is not None:
                    cur = [o for t in cur for o in f(t)]
                if not cur:
                    break
            if cur:
                ok.add(tup)
        return ok

    def guard_cells(i: int) -> set[int]:
        out: set[int] = set()
        for e in chains[i]:
            if e.guard != TRUE:
                for part in conjuncts(e.guard):
                    r = cells.reads(part)
                    if len(r) == 1 and cells.domain(next(iter(r))) is not None:
                        out |= r
        return out

    def start_values(i: int) -> set:
        vals = {t[0] for t in run(i, (pc,))}
        for c in sorted(guard_cells(i) - {pc}):
            track = (pc, c) if pc < c else (c, pc)
            at = track.index(pc)
            vals &= {t[at] for t in run(i, track)}
        return vals

    budgets = _budgets(ts, cells, vcell, pc)
    tabled: dict[int, dict[int, tuple]] = {}
    fixed: dict[int, tuple] = {}
    leaves: dict[int, int] = {}
    for i in range(n_edges):
        tick(_WHERE, every=4)
        reads_p = False
        last = None
        for e in chains[i]:
            incs = [d for _, d in deltas[index[id(e)]]] + [y for b in budgets for _, y in b.steps.get(index[id(e)], ())]
            reads_p = reads_p or any(pc in cells.reads(y) for y in incs)
            for s in stmts(e.update):
                if isinstance(s, Assign) and cells.element(s.target) == pc:
                    last = s.value.value
        if last is not None:
            leaves[i] = last
        starts = sorted(start_values(i)) if reads_p or last is not None else [None]
        table = {}
        for q in starts:
            tick(_WHERE)
            row = _simulate(chains[i], index, deltas, budgets, pc, q, base, proj, cells)
            if row is not None:
                table[q] = (sign * row[0], row[1], row[2])
        if reads_p or last is not None:
            tabled[i] = table
        else:
            fixed[i] = table.get(None, (0, (0,) * len(budgets), (0,) * len(budgets)))
    # once-flags and crossings: the edges that fire at most once, in groups
    groups: list[tuple[tuple[int, ...], int]] = []
    once: set[int] = set()
    init = ts.initial()[1]
    flag_of: dict[tuple[int, object], list[int]] = {}
    for i in range(n_edges):
        tick(_WHERE, every=4)
        for c, vs in const_writes.items():
            if c in other or c == pc or cells.domain(c) is None:
                continue
            last = None
            for e in chains[i]:
                for s in stmts(e.update):
                    if isinstance(s, Assign) and cells.element(s.target) == c:
                        last = s.value.value
            if last is None:
                continue
            firing = {t[0] for t in run(i, (c,))}
            if len(firing) == 1:
                (a,) = firing
                if a != last and a not in vs:
                    flag_of.setdefault((c, a), []).append(i)
    for (c, a), edges in flag_of.items():
        groups.append((tuple(edges), int(init[c] == a)))
        once |= set(edges)
    g = nx.MultiDiGraph()
    g.add_nodes_from(range(len(ts.locations)))
    for i, e in enumerate(system.edges):
        g.add_edge(e.src, e.dst, key=i)
    comp = {v: k for k, scc in enumerate(nx.strongly_connected_components(g)) for v in scc}
    leaving: dict[int, list[int]] = {}
    for i, e in enumerate(system.edges):
        if comp[e.src] != comp[e.dst]:
            leaving.setdefault(comp[e.src], []).append(i)
    for edges in leaving.values():
        groups.append((tuple(edges), 1))
        once |= set(edges)
    name, k, _ = cells.decl[pc]
    res = tuple((b.name, b.index, init[b.cell]) for b in budgets)
    flags = tuple((c, a, tuple(edges)) for (c, a), edges in flag_of.items())
    return Arcs((name, k), init[pc], tabled, fixed, leaves, tuple(groups), frozenset(once), sign, res, flags)


@dataclass
class _Budget:
    """A scalar integer that stays at least 0: every write a decrement its own guard checks, or a constant >= 0.

    ``steps``: per original edge, ``[(kind, expr)]`` in order, kind -1 a decrement by ``expr``, +1 an increment
    by a constant, 0 a reset to a constant.
    """

    name: str
    index: int
    cell: int
    steps: dict[int, list]


def _budgets(ts, cells, vcell: int, pc: int) -> list[_Budget]:
    """The budgets (:class:`_Budget`) of ``ts`` whose amounts read at most the position ``pc``.

    Why ``r >= 0`` on every run: it holds initially, a reset or increment keeps
    it, and a decrement ``r -= e`` runs only where the edge's guard has the
    conjunct ``r >= e`` (the same expression, nothing written before it in the
    update, and it is the edge's first write of ``r``), so the spending between
    two resets is at most what the first left.
    """
    out = []
    init = ts.initial()[1]
    for c, (name, k, d) in sorted(cells.decl.items()):
        if c in (vcell, pc) or d.shape or d.is_bool or name not in cells.written or init[c] < 0:
            continue
        steps: dict[int, list] = {}
        ok = True
        for i, e in enumerate(ts.edges):
            tick(_WHERE, every=64)
            parts = set(conjuncts(e.guard)) if e.guard != TRUE else set()
            written: set[int] = set()
            seq = []
            for s in stmts(e.update):
                w = writes(s, cells)
                if c in w:
                    if not (isinstance(s, Assign) and cells.element(s.target) == c):
                        ok = False
                        break
                    r = cells.reads(s.value)
                    if s.op == "=" and type(s.value) is Const and isinstance(s.value.value, int) and s.value.value >= 0:
                        seq.append((0, s.value))
                    elif s.op == "+=" and type(s.value) is Const and isinstance(s.value.value, int) \
                            and s.value.value >= 0:
                        seq.append((1, s.value))
                    elif (s.op == "-=" and not seq and not (r & written) and c not in r and r <= {pc}
                          and Binary(Op.GE, Name(name), s.value) in parts and c not in written):
                        seq.append((-1, s.value))
                    else:
                        ok = False
                        break
                written |= w
            if not ok:
                break
            if seq:
                steps[i] = seq
        if ok and any(kind == -1 for seq in steps.values() for kind, _ in seq):
            out.append(_Budget(name, k, c, steps))
    return out


def _simulate(chain, index, deltas, budgets, pc: int, q, base, proj, cells):
    """(gain, spent per budget, refilled per budget) of a chain started with the position at ``q`` (None: it
    faults there, or a budget's amount reads a cell other than the position)."""
    env = list(base)
    cur = q
    g = 0
    spent = [0] * len(budgets)
    refill = [0] * len(budgets)
    try:
        for e in chain:
            k = index[id(e)]
            if cur is not None:
                env[pc] = cur
            for sg, y in deltas[k]:
                g += sg * proj.fn(y)(env)
            for j, b in enumerate(budgets):
                for kind, y in b.steps.get(k, ()):
                    v = proj.fn(y)(env)
                    if kind < 0:
                        spent[j] += v
                    else:
                        refill[j] += v
            for s in stmts(e.update):
                if isinstance(s, Assign) and cells.element(s.target) == pc:
                    cur = s.value.value
    except Exception:  # noqa: BLE001 - a chain that faults here is no step of an answered run
        return None
    return g, tuple(spent), tuple(refill)

