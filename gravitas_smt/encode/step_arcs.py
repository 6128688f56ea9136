"""An arc (assignment) relaxation of Λ over the position-like cells of a step system.

Generic over the :class:`~.window_dominance.Step` list (the task automaton's edges, or block
edges), read off the steps' guards, effects and declared ranges by the same per-valuation
summaries as :mod:`.step_relax` (nothing here knows a mission family). What it adds to a
count relaxation: the *order* of the executions, through the cells whose value costs read.

**Arc cells.** A *position-like* cell ``c``: discrete, a finite range, every action either
writes it on every execution or never, and the objective or a resource change of some action
depends on its value (``pos``, read by tables ``cost[pos][k]``). A *phase* cell ``d`` of a
resource ``r``: the one action that sets ``r`` to a constant (its *reset*) is the only writer
of ``d``, needs ``d`` at its initial value and writes another, so the reset runs at most once
and ``d`` tells the executions before it from those after (``docked``). An arc cell is a
position-like cell together with the phase cells, its values the tuples of their values; the
value an action writes must be determined by the tuple before. ``x[a, σ]`` counts the
executions of ``a`` with the arc cell at ``σ`` (for an action that writes no component, a
*reader*, ``σ`` fixes only the components it reads or whose phase splits a resource it
uses); ``n[a]`` counts all executions of ``a``, ``end[σ]`` is 1 when the cell is ``σ`` at
the end, ``hi[a]`` is the caller's bound on ``n[a]``.

**Why every row holds on every fault-free run**, so that adding them to an unrolling removes
no run. Cut a run at the executions of the cell's writers: the pieces (*visits*) number ``1 +``
(writer executions); the first has the initial tuple, the ``k``-th the tuple the ``k``-th writer
execution wrote; each writer execution ends the visit current, whose tuple it read; the last
visit is ended by none. Per tuple ``σ``:

- ``[init = σ] + (writer executions writing σ) - (writer executions at σ) = end[σ]``,
  ``Σ end = 1`` (an identity: flow conservation over the tuples);
- a writer that runs at most once never leaves a visit it made itself: ``x[a, σ] <= [init = σ]
  + (executions of the other writers writing σ)``;
- a reader runs during a visit of a matching tuple, at most ``hi[a]`` times in all, and when
  no writer can run after it (from the control automaton), during the last visit:
  ``x[a, σ] <= hi[a] · (visits of tuples matching σ)``, or ``<= hi[a] · Σ end``;
- ``Σ_σ x[a, σ] = n[a] <= hi[a]``.

Each action has at most one *primary* arc cell; ``gain(a, σ)`` is the most one execution adds to
Λ over the valuations matching ``σ`` (over the action's enabled valuations), ``use(a, σ, r)``
the least it takes of ``r`` (``-Δ`` of an update ``r + Δ``). Then ``Λ_end - Λ_0 <= Σ gain ·
x`` (``gain(a) · n[a]`` without a primary cell), and per resource ``r`` with a floor ``f``
(:meth:`~.step_relax.StepSummary._floor`: no reachable state has less), the uses between
the start and a reset, or a reset and the next, or to the end, add up to at most what ``r`` held
at the piece's start minus what it holds at its end (at least ``max(need, f)`` before a reset
that needs ``r >= need``, ``f`` at the end): with a phase cell, one row per phase
(``Σ_{before} use · x + (max(need, f) - f) · x[reset] <= r0 - f`` and ``Σ_{after} use · x <=
(k - f) · n[reset]`` for a reset ``r = k``); without, ``Σ use · x <= r0 - f + Σ (k -
max(need, f)) · x[reset]``.

The value of ``max Λ`` under these rows is the assignment relaxation of a routing problem over
the cell's values, with the resources split at the reset: each entry into a value is left by at
most one execution, which a bound on execution counts alone does not see. Anything not read
exactly (an unknown transfer, an update of slope other than 0 or 1, a written value that depends
on more than the tuple) leaves the cell, or the resource's rows, or (for Λ) the whole relaxation
out: never a smaller bound. Tested on exhaustive runs and by the optimum with and without the
rows (tests/encode/test_step_arcs.py); measured in docs/decisions/2026-12-17-task-arcs.md.
Its own loops tick the run's open budget (:func:`gravitas_smt.budget.tick`): a time limit stops them.

>>> from gravitas_smt.lang.build import ge
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Index, Name
>>> from gravitas_smt.lang.decl import VarDecl
>>> def go(k, gain):  # from pos to k: Lambda += gain - cost[pos][k], pos = k
...     c = Index(Index(Name("cost"), Name("pos")), Const(k))
...     return Block((Assign(Name("Lambda"), "+=", Const(gain)), Assign(Name("Lambda"), "-=", c),
...                   Assign(Name("pos"), "=", Const(k))))
>>> steps = [Step(0, 0, ge(Name("e"), Const(0)), go(k, 10), f"go{k}") for k in (1, 2)]
>>> vs = [VarDecl("pos", (0,), lo=0, hi=2), VarDecl("Lambda", (0,)), VarDecl("e", (5,))]
>>> arcs = StepArcs(steps, vs, {"cost": ((9, 1, 5), (9, 9, 1), (9, 1, 9))}, {}, "Lambda", ["e"])
>>> arcs.reason, arcs.gain["go2"]
('arcs over pos', {(0,): 5, (1,): 9, (2,): 1})
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from ..budget import tick
from ..lang.decl import VarDecl
from .step_relax import INF, StepSummary
from .window_dominance import CUBE_LIMIT, Cell, Step

#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing (the summaries
#: themselves tick as :mod:`.step_relax`'s analysis)
_WHERE = "analysing the arcs of the steps (the arcs rows)"
#: most tuples an arc cell may take (more: the cell is left out; the rows grow with it)
VALUE_LIMIT = 256

Key = tuple  # ("n", a) | ("x", cells, a, σ) | ("end", cells, σ) | ("lam",)


@dataclass(frozen=True)
class ArcCell:
    """Components, their tuples, the initial tuple, writers (tuple before -> after), readers' keys."""

    cells: tuple[Cell, ...]
    values: tuple[tuple, ...]
    init: tuple
    writers: Mapping[str, Mapping[tuple, tuple]]
    readers: Mapping[str, tuple[tuple, ...]]  # keys: None where the reader is not keyed by a component
    last: frozenset[str]  # readers after which no writer of the cell can run

    def arcs(self) -> list[tuple[str, tuple]]:
        """``(action, σ)`` of every arc variable ``x[a, σ]``."""
        out = [(a, v) for a, m in sorted(self.writers.items()) for v in m]
        out += [(a, k) for a, ks in sorted(self.readers.items()) for k in ks]
        return out

    def name(self) -> str:
        return ", ".join(n if k == 0 else f"{n}[{k}]" for n, k in self.cells)


def matches(sigma: tuple, key: tuple) -> bool:
    """Whether the full tuple ``sigma`` agrees with ``key`` wherever ``key`` fixes a component."""
    return all(k is None or k == s for s, k in zip(sigma, key, strict=True))


@dataclass(frozen=True)
class Row:
    """``Σ coef · key  (<= or ==)  rhs`` over the keys of the module docstring; integers."""

    coef: tuple[tuple[Key, int], ...]
    sense: str  # "<=" or "=="
    rhs: int

    def holds(self, val: Mapping[Key, float]) -> bool:
        lhs = sum(c * val.get(k, 0) for k, c in self.coef)
        return lhs <= self.rhs + 1e-9 if self.sense == "<=" else abs(lhs - self.rhs) <= 1e-9


class StepArcs:
    """The arc relaxation of ``steps`` (see the module docstring).

    ``ok`` False (with ``reason``): nothing to add (no arc cell, or Λ not read exactly).
    ``cells`` the arc cells; ``primary[a]`` the arc cell of ``a``'s gain and uses (None: none);
    ``gain[a]`` per key ``{σ: gain}`` (``{None: gain}`` without a primary cell); :meth:`rows`
    the linear rows for given execution bounds, over the keys of :meth:`variables`.
    """

    def __init__(self, steps: Sequence[Step], variables: Sequence[VarDecl], consts, funcs,
                 objective: str, resources: Iterable[str], *, cap: int = CUBE_LIMIT,
                 phases: bool = True, subsets: int = 0) -> None:
        self.subsets = subsets
        rel = StepSummary(steps, variables, consts, funcs, objective, resources, cap=cap)
        self.rel = rel
        self.actions = rel.actions
        self.cells: list[ArcCell] = []
        self.primary: dict[str, ArcCell | None] = {}
        self.gain: dict[str, dict] = {}
        self.use: dict[Cell, dict[str, dict]] = {}
        self.resets: dict[Cell, dict[str, dict]] = {}
        self.phase: dict[Cell, tuple[Cell, str]] = {}  # resource -> (its phase cell, its reset)
        self.ok, self.reason = False, rel.reason
        if not rel.ok:
            return
        if rel.lam is None:
            self.reason = "the objective is not written"
            return
        es = rel.entries
        if any(tr == "?" for e in es.values() for _, tr in e):
            self.reason = "some step's effect is not read exactly"
            return
        if any(tr.r_after.get(rel.lam, (1, 0))[0] != 1 for e in es.values() for _, tr in e):
            self.reason = "some step sets the objective rather than adding to it"
            return
        writes = {a: [set(tr.d_after) for _, tr in es[a]] for a in self.actions}
        positions = [c for c in rel.an.D if self._position_like(c, writes)]
        if phases:
            for r in rel.res:
                p = self._phase_cell(r, writes)
                if p is not None and p[0] not in positions:
                    self.phase[r] = p
        comps_extra = sorted({d for d, _ in self.phase.values()})
        for c in positions:
            ac = self._arc_cell((c, *comps_extra)) or self._arc_cell((c,))
            if ac is not None:
                self.cells.append(ac)
        if not self.cells:
            self.reason = "no position-like cell"
            return
        for a in self.actions:
            mine = [ac for ac in self.cells if a in ac.writers or a in ac.readers]
            self.primary[a] = next((ac for ac in mine if self._varies(a, ac.cells[0])), mine[0] if mine else None)
            self.gain[a] = self._per_key(a, lambda tr: tr.r_after.get(rel.lam, (1, 0))[1], max)
        for r in rel.res:
            self._resource(r)
        self.ok = True
        self.reason = "arcs over " + "; ".join(ac.name() for ac in self.cells)

    # ---------------------------------------------------------------- analysis
    def _position_like(self, c: Cell, writes) -> bool:
        vals = self.rel.an.values(c)
        if vals is None or len(vals) > VALUE_LIMIT:
            return False
        kinds = [(any(c in w for w in ws), all(c in w for w in ws)) for ws in writes.values() if ws]
        if any(some and not every for some, every in kinds) or not any(every for _, every in kinds):
            return False
        return any(self._varies(a, c) for a in self.actions)

    def _varies(self, a: str, c: Cell) -> bool:
        """Whether ``a``'s change of Λ or of a resource depends on ``c``'s value."""
        by: dict = {}
        for sg, tr in self.rel.entries[a]:
            if c in sg:
                by.setdefault(sg[c], set()).add(tuple(sorted(tr.r_after.items())))
        return len({frozenset(s) for s in by.values()}) > 1

    def _phase_cell(self, r: Cell, writes) -> tuple[Cell, str] | None:
        """``(d, t)``: ``t`` is the one action resetting ``r``, and ``d`` a cell only ``t`` writes,
        on every execution, from its initial value to another (so ``t`` runs at most once)."""
        rel = self.rel
        resets = [a for a in self.actions if any(tr.r_after.get(r, (1, 0))[0] == 0 for _, tr in rel.entries[a])]
        if len(resets) != 1:
            return None
        t = resets[0]
        for d in rel.an.D:
            if rel.an.values(d) is None or any(d in w for a, ws in writes.items() if a != t for w in ws):
                continue
            e = rel.entries[t]
            if e and all(sg.get(d) == rel.init[d] and d in tr.d_after and tr.d_after[d] != rel.init[d]
                         for sg, tr in e):
                return d, t
        return None

    def _arc_cell(self, cells: tuple[Cell, ...]) -> ArcCell | None:
        rel = self.rel
        doms = [rel.an.values(c) for c in cells]
        if math.prod(len(d) for d in doms) > VALUE_LIMIT:
            return None
        values = tuple(itertools.product(*doms))
        phased = {d: r for r, (d, _) in self.phase.items()}
        writers: dict[str, dict] = {}
        readers: dict[str, tuple] = {}
        for a in self.actions:
            tick(_WHERE, every=16)
            e = rel.entries[a]
            wr = {frozenset(set(cells) & set(tr.d_after)) for _, tr in e}
            if len(wr) > 1:
                return None  # writes a component on some executions only
            if wr and next(iter(wr)):
                m: dict = {}
                for sg, tr in e:
                    for sigma in _expand(cells, doms, sg):
                        after = tuple(tr.d_after.get(c, s) for c, s in zip(cells, sigma, strict=True))
                        if m.setdefault(sigma, after) != after:
                            return None  # what it writes depends on more than the tuple
                writers[a] = m
                continue
            keyed = {c for sg, _ in e for c in sg if c in cells}
            keyed |= {d for d, r in phased.items() if d in cells and self._uses(a, r)}
            if not keyed:
                continue
            ks = set()
            for sg, _ in e:
                for sigma in _expand(cells, doms, sg):
                    ks.add(tuple(s if c in keyed else None for c, s in zip(cells, sigma, strict=True)))
            readers[a] = tuple(sorted(ks, key=repr))
        if not writers:
            return None
        last = frozenset(a for a in readers if not (rel.after[a] & writers.keys()))
        init = tuple(rel.init[c] for c in cells)
        return ArcCell(cells, values, init, writers, readers, last)

    def _uses(self, a: str, r: Cell) -> bool:
        return any(tr.r_after.get(r, (1, 0)) != (1, 0) for _, tr in self.rel.entries[a])

    def _keys(self, a: str) -> list[tuple]:
        ac = self.primary[a]
        if ac is None:
            return [None]
        return list(ac.writers[a]) if a in ac.writers else list(ac.readers[a])

    def _per_key(self, a: str, f, pick) -> dict:
        """``{key: pick of f(transfer)}`` over the entries of ``a`` matching each key."""
        ac = self.primary[a]
        out: dict = {}
        for key in self._keys(a):
            tick(_WHERE, every=64)
            vals = []
            for sg, tr in self.rel.entries[a]:
                if key is not None and not all(k is None or sg.get(c, k) == k
                                               for c, k in zip(ac.cells, key, strict=True)):
                    continue
                vals.append(f(tr))
            if vals:
                out[key] = pick(vals)
        return out

    def _resource(self, r: Cell) -> None:
        rel = self.rel
        f = rel.floor[r]
        if abs(f) == INF:
            return
        use: dict[str, dict] = {}
        reset: dict[str, dict] = {}
        for a in self.actions:
            slopes = {tr.r_after.get(r, (1, 0))[0] for _, tr in rel.entries[a]}
            if slopes == {1}:
                use[a] = self._per_key(a, lambda tr: -tr.r_after.get(r, (1, 0))[1], min)
            elif slopes == {0}:
                # (the value set, the least the reset needs before it) per key
                reset[a] = self._per_key(a, lambda tr: (tr.r_after[r][1], max(tr.needs.get(r, -INF), f)),
                                         lambda xs: (max(x for x, _ in xs), min(y for _, y in xs)))
            elif slopes:
                return
        if r in self.phase:
            d, t = self.phase[r]
            if set(reset) != {t} or any(self.primary[a] is None or d not in self.primary[a].cells
                                        for a in use if any(use[a].values())):
                del self.phase[r]
        self.use[r] = use
        self.resets[r] = reset

    # ---------------------------------------------------------------- rows
    def rows(self, hi: Mapping[str, int]) -> list[Row]:
        """The linear rows (module docstring) for execution bounds ``hi`` (every action finite)."""
        if not self.ok:
            return []
        out: list[Row] = []
        for ac in self.cells:
            tick(_WHERE, every=1)
            out += self._flow(ac, hi)
        out += [Row(((("n", a), 1),), "<=", hi[a]) for a in self.actions]
        lam: list[tuple[Key, int]] = [(("lam",), 1)]
        for a in self.actions:
            lam += [(k, -x) for k, x in self._terms(a, self.gain[a])]
        out.append(Row(tuple(lam), "<=", 0))
        for r in self.use:
            out += self._budget(r)
        return out

    def _flow(self, ac: ArcCell, hi) -> list[Row]:
        cid = ac.cells
        out: list[Row] = []
        for a, m in ac.writers.items():
            out.append(Row((*((("x", cid, a, v), 1) for v in m), (("n", a), -1)), "==", 0))
        for a, ks in ac.readers.items():
            out.append(Row((*((("x", cid, a, k), 1) for k in ks), (("n", a), -1)), "==", 0))
        into: dict = {v: [] for v in ac.values}
        for a, m in ac.writers.items():
            for u, w in m.items():
                into[w].append(("x", cid, a, u))
        for v in ac.values:
            tick(_WHERE, every=16)
            coef: dict[Key, int] = {}
            for k in into[v]:
                coef[k] = coef.get(k, 0) + 1
            for a, m in ac.writers.items():
                if v in m:
                    k = ("x", cid, a, v)
                    coef[k] = coef.get(k, 0) - 1
            coef[("end", cid, v)] = -1
            out.append(Row(tuple((k, x) for k, x in coef.items() if x), "==", -int(ac.init == v)))
            for a, m in ac.writers.items():  # a writer that runs once leaves no visit it made
                if v in m and hi[a] == 1:
                    own = [k for k in into[v] if k[2] != a]
                    out.append(Row(((("x", cid, a, v), 1), *((k, -1) for k in own)), "<=", int(ac.init == v)))
        out.append(Row(tuple((("end", cid, v), 1) for v in ac.values), "==", 1))
        for size in range(1, self.subsets + 1):  # connectivity: a set of positions is entered from outside
            for P in itertools.combinations(sorted({v[0] for v in ac.values if v[0] != ac.init[0]}, key=repr), size):
                ps = set(P)
                entry = [("x", cid, b, u) for b, m in ac.writers.items() for u, w in m.items()
                         if u[0] not in ps and w[0] in ps]
                for a, k in ac.arcs():
                    if k[0] in ps:
                        out.append(Row(((("x", cid, a, k), 1), *((e, -hi[a]) for e in entry)), "<=", 0))
        for a, ks in ac.readers.items():
            h = hi[a]
            for k in ks:
                vs = [v for v in ac.values if matches(v, k)]
                if a in ac.last:
                    out.append(Row(((("x", cid, a, k), 1), *((("end", cid, v), -h) for v in vs)), "<=", 0))
                else:
                    ins = [e for v in vs for e in into[v]]
                    out.append(Row(((("x", cid, a, k), 1), *((e, -h) for e in ins)), "<=",
                                   h * sum(int(ac.init == v) for v in vs)))
        return out

    def _budget(self, r: Cell) -> list[Row]:
        rel = self.rel
        f = rel.floor[r]
        r0 = int(rel.an.decls[r[0]].init[r[1]] - f)
        use, reset = self.use[r], self.resets[r]
        if r not in self.phase:
            terms: list[tuple[Key, int]] = []
            for a, m in use.items():
                terms += self._terms(a, m)
            for a, m in reset.items():
                terms += [(k, -x) for k, x in self._terms(a, {key: v - need for key, (v, need) in m.items()})]
            return [Row(tuple(t for t in terms if t[1]), "<=", r0)]
        d, t = self.phase[r]
        before: list[tuple[Key, int]] = []
        after: list[tuple[Key, int]] = []
        for a, m in use.items():
            ac = self.primary[a]
            i = ac.cells.index(d) if ac is not None and d in ac.cells else None
            for k, x in self._terms(a, m):
                if not x:
                    continue
                if i is None:  # uses nothing: only zero uses come here
                    raise AssertionError(f"an unphased use of {a}")
                (before if k[3][i] == rel.init[d] else after).append((k, x))
        top = max(v for v, _ in reset[t].values())
        before += [(k, x) for k, x in self._terms(t, {key: int(need - f) for key, (_, need) in reset[t].items()}) if x]
        after.append((("n", t), -int(top - f)))
        return [Row(tuple(before), "<=", r0), Row(tuple(after), "<=", 0)]

    def _terms(self, a: str, per_key: Mapping) -> list[tuple[Key, int]]:
        ac = self.primary[a]
        if ac is None:
            return [(("n", a), int(per_key[None]))] if None in per_key else []
        return [(("x", ac.cells, a, k), int(x)) for k, x in per_key.items()]

    def variables(self) -> list[Key]:
        """Every key the rows may name (for an encoder to define)."""
        out: list[Key] = [("lam",), *(("n", a) for a in self.actions)]
        for ac in self.cells:
            out += [("x", ac.cells, a, k) for a, k in ac.arcs()]
            out += [("end", ac.cells, v) for v in ac.values]
        return out


def _expand(cells, doms, sg) -> Iterable[tuple]:
    """The full tuples of ``cells`` that agree with the valuation ``sg`` (free where it reads none)."""
    return itertools.product(*([sg[c]] if c in sg else d for c, d in zip(cells, doms, strict=True)))


def task_arcs(prob, *, cap: int = CUBE_LIMIT, phases: bool = True, subsets: int = 0) -> StepArcs:
    """The arc relaxation of a :class:`~.task_level.TaskProblem`'s edges, its resources and Λ."""
    from .window_dominance import task_steps

    g = prob.gtn
    return StepArcs(task_steps(prob), g.variables, g.consts, g.funcs, g.objective,
                    [r.name for r in g.resources], cap=cap, phases=phases, subsets=subsets)
