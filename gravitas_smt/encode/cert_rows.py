"""The certificate's bound cases per edge by one effect lemma each and the bounds' arithmetic in Python.

The bound part of the invariant is ``P = excluded(loc) ∨ ⋁_k B_k(s) <= L_k``
(:mod:`.certificate`: the gains bound, the knapsack's multipliers, the
potentials of :mod:`.cert_lp`). Each ``B_k`` is a :class:`Form`, one Python
description from which its Z3 term in ``P`` is built (so that the arithmetic
below is about the very formula Z3 checks elsewhere):

    B(s) = c_v·sign·v + Σ_r c_r·r + Σ_f [f == open_f]·W_f(loc) + Φ(loc, p) + C(loc)

(``W_f``, ``C``: per location, by :func:`.potential.by_location`'s rule;
``Φ``: a table over the location and a position cell ``p``).

The step case of ``P`` for edge ``i`` (``Base ∧ P ∧ T ∧ edge = i ∧ Base' ∧
¬P'``, :mod:`.cert_cases`) is closed without ``P`` in the query when

1. Z3 proves the edge's *effect* (:class:`Effect`, from the arcs rows of
   :mod:`.arcs`, independent of ``opt`` and of the bounds): ``Base ∧ T ∧ edge
   = i`` implies ``loc = src``, ``loc' = dst``, each flag cell's pre- and
   post-value where the edge's chain fixes them (or ``f' = f`` where it does
   not write ``f``), and for one row ``q`` of the table ``p = q``, ``p' =
   q'``, ``sign·(v' - v) <= G_q`` and ``r' - r <= D_{r,q}`` for each budget;
2. in Python, for every form ``k`` and every row, the largest change of
   ``B_k`` that the row allows is ``<= 0`` (each flag's part at its worst over
   what the effect leaves open about it), or ``dst`` is excluded, and ``src``
   is excluded only where ``dst`` is.

Then from ``s`` in ``P`` either ``s'`` is at an excluded location or the
``B_k`` that is at most ``L_k`` at ``s`` is at most ``L_k`` at ``s'``: ``P'``.
An edge where either fails keeps its query (the verdict is the same either
way; a wrong row fails the lemma, a bound that grows fails the arithmetic).

Why: at Level 2 with 8 survey areas the 64 block edges out of the hub took
50-120 ms each with ``P`` in the query, 5.3 s of the proof
(``docs/decisions/2026-12-17-certificate-fixed-costs.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import z3

from ..lang.ast import Assign, Const
from ..ts.gains import stmts
from .cert_cases import and_all, or_any
from .potential import by_location
from .z3expr import as_int


def _by(values, key):
    """:func:`.potential.by_location`'s value at ``key``: ``values[key]``, the largest value for any other key (0
    when there is none); an int ``values`` is that constant everywhere."""
    if isinstance(values, int):
        return values
    if not values:
        return 0
    hit = values.get(key)
    return max(values.values()) if hit is None else hit


def _const(t, v) -> z3.BoolRef:
    return t == (z3.BoolVal(bool(v)) if z3.is_bool(t) else z3.IntVal(int(v)))


@dataclass
class Form:
    """One bound ``B`` of the module docstring and its limit ``L`` (``B <= L`` the disjunct of ``P``).

    ``res``: ``[(name, index, cell, coefficient)]``; ``flags``: ``[(name, index, cell, open value, W)]`` with
    ``W`` an int or a location -> int map; ``table``: ``(name, index, cell, {location: {value: Φ}})`` (a
    location outside it reads the last location's row), or None; ``const``: a location -> int map or None."""

    v: int
    limit: int
    res: list = field(default_factory=list)
    flags: list = field(default_factory=list)
    table: tuple | None = None
    const: dict | None = None

    def term(self, u, j: int, signed_v) -> z3.ArithRef:
        """``B`` at step ``j`` of ``u`` (``signed_v``: ``sign * v`` there)."""
        loc = u.loc(j)
        parts = [self.v * signed_v if self.v != 1 else signed_v]
        if self.const is not None:
            parts.append(by_location(loc, self.const))
        for name, idx, _, a in self.res:
            if a:
                parts.append(a * u.var(name, j, idx))
        for name, idx, _, o, w in self.flags:
            parts.append(z3.If(_const(u.var(name, j, idx), o), w if isinstance(w, int) else by_location(loc, w), 0))
        if self.table is not None:
            name, idx, _, phi = self.table
            p = u.var(name, j, idx)
            items = sorted(phi.items())
            t = by_location(p, items[-1][1]) if items else z3.IntVal(0)
            for x, row in items[:-1]:
                t = z3.If(loc == x, by_location(p, row), t)
            parts.append(t)
        return z3.Sum(parts)

    def _phi(self, loc: int, p) -> int:
        phi = self.table[3]
        if not phi:
            return 0
        row = phi.get(loc)
        return _by(phi[max(phi)] if row is None else row, p)

    def value(self, state, sign: int, vcell: int) -> int:
        """``B`` at a concrete state (for the tests: the formula's value there)."""
        loc, values = state
        out = self.v * sign * values[vcell] + (_by(self.const, loc) if self.const is not None else 0)
        out += sum(a * values[c] for _, _, c, a in self.res)
        out += sum(_by(w, loc) for _, _, c, o, w in self.flags if values[c] == o)
        if self.table is not None:
            out += self._phi(loc, values[self.table[2]])
        return out

    def growth(self, eff: Effect, row: tuple, positions) -> int | None:
        """The most ``B`` can grow along ``eff``'s edge in ``row`` (``positions``: the position's declared values,
        for a row that does not fix it), None when the effect does not say enough (a budget without a bound)."""
        fixed = self.edge_growth(eff)
        part = None if fixed is None else self.row_growth(eff, row, positions)
        return None if part is None else fixed + part

    def edge_growth(self, eff: Effect) -> int | None:
        """The part of :meth:`growth` that no row changes: the locations' constants and the flags at their worst."""
        src, dst = eff.src, eff.dst
        if self.v < 0:
            return None
        out = 0
        if self.const is not None:
            out += _by(self.const, dst) - _by(self.const, src)
        for _, _, c, o, w in self.flags:
            before, after = _by(w, src), _by(w, dst)
            pre, post = eff.flags.get(c, (None, None))
            was = None if pre is None else (pre == o)  # known open (True), known closed (False), unknown (None)
            if post == "same":
                out += (after - before) if was else (0 if was is False else max(0, after - before))
            else:
                now = None if post is None else (post[1] == o)
                up = after if now else (0 if now is False else max(0, after))
                down = -before if was else (0 if was is False else max(0, -before))
                out += up + down
        return out

    def row_growth(self, eff: Effect, row: tuple, positions) -> int | None:
        """The part of :meth:`growth` that the row gives: the objective's gain, the budgets' changes, the table."""
        q0, q1, gain, dres = row
        out = self.v * gain
        for _, _, c, a in self.res:
            if a:
                if a < 0 or c not in dres:
                    return None
                out += a * dres[c]
        if self.table is not None:
            src, dst = eff.src, eff.dst
            if self.table[2] != eff.pcell:
                return None
            if q0 is None:  # the position unchanged, any declared value
                if not positions:
                    return None
                out += max(self._phi(dst, x) - self._phi(src, x) for x in positions)
            else:
                out += self._phi(dst, q0 if q1 is None else q1) - self._phi(src, q0)
        return out


@dataclass
class Effect:
    """What edge ``i`` does (module docstring, 1.): its locations, per flag cell ``(pre value or None, "same" |
    ("set", value) | None)``, and its rows ``(p, p' (None: unchanged), largest sign·(v' - v), {budget cell: the
    largest r' - r})`` (``p`` None: any value, unchanged)."""

    i: int
    src: int
    dst: int
    pcell: int | None
    flags: dict
    rows: list

    def claim(self, terms: _Terms) -> z3.BoolRef:
        """The effect as a formula over steps 0 and 1 (``terms``: their shared terms; the lemma's conclusion)."""
        out = [terms.loc(0, self.src), terms.loc(1, self.dst)]
        for c, (pre, post) in sorted(self.flags.items()):
            if pre is not None:
                out.append(terms.eq(c, 0, pre))
            if post == "same":
                out.append(terms.same(c))
            elif post is not None:
                out.append(terms.eq(c, 1, post[1]))
        alts = []
        for q0, q1, gain, dres in self.rows:
            conj = [terms.dv <= gain]
            if self.pcell is not None:
                if q0 is not None:
                    conj.append(terms.eq(self.pcell, 0, q0))
                conj.append(terms.same(self.pcell) if q1 is None else terms.eq(self.pcell, 1, q1))
            conj += [terms.diff(c) <= d for c, d in dres.items()]
            alts.append(and_all(conj))
        out.append(or_any(alts) if alts else z3.BoolVal(False))
        return and_all(out)


class _Terms:
    """The terms the effects' claims share, built once: ``loc@j == x``, ``cell@j == value``, ``cell@1 ==
    cell@0``, ``cell@1 - cell@0`` and ``sign·(v@1 - v@0)``."""

    def __init__(self, u, sign: int, objective) -> None:
        self.u = u
        lay = u.system.layout
        self.names = {lay[d.name].offset + k: (d.name, k) for d in lay.decls for k in range(d.size)}
        self.dv = sign * (as_int(u.prop(objective, 1)) - as_int(u.prop(objective, 0)))
        self._memo: dict = {}

    def _var(self, c: int, j: int):
        name, k = self.names[c]
        return self.u.var(name, j, k)

    def loc(self, j: int, x: int) -> z3.BoolRef:
        key = ("loc", j, x)
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = self.u.loc(j) == x
        return hit

    def eq(self, c: int, j: int, v) -> z3.BoolRef:
        key = ("eq", c, j, v)
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = _const(self._var(c, j), v)
        return hit

    def same(self, c: int) -> z3.BoolRef:
        key = ("same", c)
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = self._var(c, 1) == self._var(c, 0)
        return hit

    def diff(self, c: int) -> z3.ArithRef:
        key = ("diff", c)
        hit = self._memo.get(key)
        if hit is None:
            hit = self._memo[key] = self._var(c, 1) - self._var(c, 0)
        return hit


def _last_const(chain, cells, cell: int):
    """``("set", value)`` of the chain's last write of ``cell`` when it writes a constant, "same" when it does not
    write it, None otherwise."""
    post = "same"
    for e in chain:
        for s in stmts(e.update):
            if isinstance(s, Assign) and cells.element(s.target) == cell:
                post = ("set", s.value.value) if s.op == "=" and type(s.value) is Const else None
    return post


def effects(system, arcs, flag_cells: set, cells) -> dict:
    """:class:`Effect` per edge of ``system`` from its arcs analysis (``arcs``: :func:`.arcs.analyse_arcs`'s), the
    flag cells ``flag_cells`` followed through each edge's chain; an edge without a row is left out."""
    lay = system.layout
    pname, pidx = arcs.pos
    pcell = lay[pname].offset + pidx
    bcells = [lay[name].offset + idx for name, idx, _ in arcs.budgets]
    closing = {e: (c, a) for c, a, edges in arcs.flags for e in edges}
    chain = getattr(system, "chain", None)
    out = {}
    for i, e in enumerate(system.edges):
        links = chain(i) if chain is not None else (e,)
        flags = {}
        for c in flag_cells:
            pre = closing[i][1] if i in closing and closing[i][0] == c else None
            flags[c] = (pre, _last_const(links, cells, c))
        rows = []
        if i in arcs.tabled:
            for q0, (gain, spent, refilled) in sorted(arcs.tabled[i].items()):
                q1 = arcs.writes.get(i)
                rows.append((q0, q1, gain, {c: refilled[r] - spent[r] for r, c in enumerate(bcells)}))
        elif i in arcs.fixed:
            gain, spent, refilled = arcs.fixed[i]
            rows.append((None, None, gain, {c: refilled[r] - spent[r] for r, c in enumerate(bcells)}))
        if rows:
            out[i] = Effect(i, e.src, e.dst, pcell, flags, rows)
    return out


class EdgeRows:
    """The bound's step case of each edge closed by its effect lemma and the forms' arithmetic (module docstring).

    ``forms``: the disjuncts of ``P`` besides the excluded locations ``excluded``; ``effects``: :func:`effects`'s;
    ``split``: the unrolling's :class:`.cert_edges.EdgeSteps`; ``positions``: the position's declared values."""

    def __init__(self, u, split, forms: list, excluded: set, effects: dict, sign: int, objective,
                 positions, solver) -> None:
        self.u, self.split, self.forms, self.excluded, self.effects = u, split, forms, excluded, effects
        self.sign, self.objective, self.positions, self.solver = sign, objective, positions, solver
        self._terms: _Terms | None = None
        self.stats = {"rows_closed": 0, "rows_lemma_failed": 0, "rows_grow": 0, "rows_missing": 0}

    def _shared(self) -> _Terms:
        if self._terms is None:
            self._terms = _Terms(self.u, self.sign, self.objective)
        return self._terms

    def arithmetic(self, eff: Effect) -> bool:
        """Step 2 of the module docstring for ``eff``."""
        if eff.dst in self.excluded:
            return True
        if eff.src in self.excluded:
            return False
        for f in self.forms:
            fixed = f.edge_growth(eff)
            if fixed is None:
                return False
            for row in eff.rows:
                g = f.row_growth(eff, row, self.positions)
                if g is None or fixed + g > 0:
                    return False
        return True

    def closes(self, i: int, b0: list, b1: list, deadline) -> bool:
        """Whether edge ``i``'s bound case is closed: its effect lemma proven by Z3 and the arithmetic."""
        eff = self.effects.get(i)
        split = self.split
        if eff is None or split.ends(i) != (eff.src, eff.dst):
            self.stats["rows_missing"] += 1
            return False
        if not self.arithmetic(eff):
            self.stats["rows_grow"] += 1
            return False
        if eff.dst not in self.excluded:
            s = self.solver(deadline)
            if s is None:
                return False
            s.add(split.at(and_all(b0), 0, eff.src), *split.step(i),
                  z3.Not(eff.claim(self._shared())))
            if s.check() != z3.unsat:
                self.stats["rows_lemma_failed"] += 1
                return False
        self.stats["rows_closed"] += 1
        return True


def gains_form(gb, system, limit: int) -> tuple[Form, set]:
    """:class:`.potential.GainsBound`'s ``sign·v + ahead(loc)`` as a :class:`Form` (the same formula as its
    :meth:`~.potential.GainsBound.ahead`), and its excluded locations."""
    g = gb.gains
    locs = gb._locations(system)
    flags = []
    for f in g.flags:
        vals = {x: max(0, gb._value(f, x)) for x in locs}
        if any(vals.values()):
            name, idx = gb._cell[f.cell]
            flags.append((name, idx, f.cell, f.open, vals))
    const = {x: g.ahead[x] for x in locs if g.ahead[x] is not None}
    return Form(1, limit, [], flags, None, const), {x for x in locs if g.ahead[x] is None}
