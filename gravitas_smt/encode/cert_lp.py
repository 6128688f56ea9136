"""A potential bound for :mod:`.certificate`: one LP over the arcs of the position, solved once, checked by Z3.

Where :mod:`.arcs` finds a position cell ``p`` (every edge's change of the
objective, and of each budget ``r``, read at most ``p``; once-flags closed by
known edges), every state ``s`` at a location ``l`` gets

    B(s) = sign·v + Σ_r λ_r·r + Σ_{f open} w_f + φ[l, p]        (λ, w, φ >= 0)

and ``B`` never grows along a step when, for every edge ``e`` (``l -> l'``)
and every value ``q`` the arcs analysis lets ``p`` have when ``e`` fires (it
then leaves ``q'``), with ``gain``, ``spent``, ``refilled`` its row:

    gain - Σ_r λ_r·(spent_r - refilled_r) - Σ_{f e closes} w_f + φ[l', q'] - φ[l, q] <= 0.

Since ``r >= 0`` on every run (:mod:`.arcs`' budgets), ``B(s) >= sign·v(s)``
everywhere, so ``B`` bounds every goal value reachable from ``s``: with the
flags as the items and ``φ`` as what the position is still worth, it is the
dual of the flow relaxation of the route with the budgets priced in (each
open flag charged its entry from where a run can come, not its cheapest way in
as :class:`.certificate.Knapsack` does). ``λ, w, φ`` are the LP that makes
``B`` least at the initial state (HiGHS, once); then ``λ`` is rounded to a
fraction ``a/d``, the ``w`` rounded up to integers over ``d``, and ``φ`` is
recomputed exactly in integers as the least solution of the inequalities
above (longest paths in the graph of ``(location, value)`` pairs; none when a
cycle gains, and then no bound). Nothing of this is trusted: the certificate
proves ``P`` (``B(s) <= opt``) closed under every step with Z3, so a wrong
row, a rounding or a bug gives no proof, never a wrong one.

Why: at Level 1 with 12 survey areas the certificate's search with the
knapsack's bound expanded 54-78 thousand states
(``docs/decisions/2026-12-17-certificate-search.md``).
"""

from __future__ import annotations

import math
from fractions import Fraction

import z3

#: the largest denominator of a multiplier ``λ`` (the integers of Z3's terms grow with it)
DENOMINATOR = 16
#: at most this many rounds of the longest-path fixpoint over the (location, value) pairs per pair
ROUNDS_PER_NODE = 2


class PotentialBound:
    """``B`` of the module docstring in integers scaled by ``q``: ``q·sign·v + Σ a_r·r + Σ_open W_f + Φ[l, p]``."""

    def __init__(self, gb, q: int, vcell: int, budgets: list, flags: list, pos: tuple, pcell: int,
                 phi: dict, root: Fraction) -> None:
        self.gb, self.q, self.vcell = gb, q, vcell
        self.budgets = budgets  # [(name, flat index, cell, a)]
        self.flags = flags  # [(cell, open value, W)]
        self.pos, self.pcell = pos, pcell  # (name, flat index), cell
        self.phi = phi  # location -> {value: Φ}
        self.root = root
        self._scale = [(c, a) for _, _, c, a in budgets if a]
        self._open = [(c, o, w) for c, o, w in flags if w]
        self._top = {x: max(row.values(), default=0) for x, row in phi.items()}  # as :func:`.potential.by_location`

    def floor_at(self, state) -> int | None:
        """``⌊B(state)⌋`` (an integer objective cannot lie between); None where ``Φ`` has no entry (a location
        from which no goal is reachable)."""
        loc, values = state
        row = self.phi.get(loc)
        if row is None:
            return None
        t = self.q * self.gb.sign * values[self.vcell] + row.get(values[self.pcell], self._top[loc])
        for c, a in self._scale:
            t += a * values[c]
        for c, o, w in self._open:
            if values[c] == o:
                t += w
        return t // self.q

    def form(self, limit: int = 0):
        """``q·B`` as a :class:`.cert_rows.Form` with the limit ``limit`` (the formula of :meth:`terms`)."""
        from .cert_rows import Form

        cells = self.gb.gains.cells.decl
        flags = [(cells[c][0], cells[c][1], c, o, w) for c, o, w in self._open]
        return Form(self.q, limit, [(name, idx, c, a) for name, idx, c, a in self.budgets if a], flags,
                    (self.pos[0], self.pos[1], self.pcell, self.phi), None)

    def terms(self, u, j: int, signed_v) -> z3.ArithRef:
        """``q·B`` at step ``j`` of ``u`` (``signed_v``: ``sign * v`` there)."""
        return self.form().term(u, j, signed_v)

    def floors(self, u, j: int) -> list[z3.BoolRef]:
        """Each budget priced in stays at least 0 at step ``j`` (checked with the rest of the base)."""
        return [u.var(name, j, idx) >= 0 for name, idx, _, a in self.budgets if a]


def potential_bound(system, gb, goal, objective, state=None) -> PotentialBound | None:
    """The :class:`PotentialBound` of the module docstring for ``system`` (the system searched), or None where
    :mod:`.arcs` finds no position or the LP or its rounding gives none; the LP made least at ``state`` (None:
    the initial state)."""
    key = _ROWS[0]
    if key is None or key[0] is not system or key[1] is not gb or key[2:] != (goal, objective):
        _ROWS[:] = [(system, gb, goal, objective), _rows(system, gb, goal, objective)]
    if _ROWS[1] is None:
        return None
    arcs, rows, ends, live, pcell, cache = _ROWS[1]
    g = gb.gains
    lay = system.layout
    pname, pidx = arcs.pos
    nb = len(arcs.budgets)
    s0 = system.initial() if state is None else state
    nodes = sorted(ends | {(s0[0], s0[1][pcell])})
    lam, w = _solve(rows, nodes, nb, len(arcs.flags), arcs, s0, pcell, g, lay, cache=cache)
    if lam is None:
        return None
    fr = [Fraction(math.ceil(x * DENOMINATOR - 1e-9), DENOMINATOR) for x in lam]  # up: spending costs no less
    lam, w = _solve(rows, nodes, nb, len(arcs.flags), arcs, s0, pcell, g, lay, [float(f) for f in fr], cache)
    if lam is None:
        return None
    q = 1
    for f in fr:
        q = q * f.denominator // _gcd(q, f.denominator)
    a = [int(f * q) for f in fr]
    big = [-(-int(round(x * q * 1_000_000)) // 1_000_000) for x in w]  # ⌈q·w⌉ up to float noise
    # Φ: the least solution of Φ[u] >= c + Φ[v], Φ >= 0, in integers (value iteration; a gaining cycle: none)
    out: dict = {}
    for src, dst, gain, ns, fl in rows:
        c = q * gain - sum(a[r] * ns[r] for r in range(nb)) - sum(big[k] for k in fl)
        out.setdefault(src, []).append((c, dst))
    phi = {n: 0 for n in nodes}
    for _ in range(ROUNDS_PER_NODE * len(nodes) + 2):
        changed = False
        for n, arcs_out in out.items():
            best = phi[n]
            for c, m in arcs_out:
                if c + phi[m] > best:
                    best = c + phi[m]
            if best > phi[n]:
                phi[n] = best
                changed = True
        if not changed:
            break
    else:
        return None
    table: dict = {}
    for (x, v), val in phi.items():
        table.setdefault(x, {})[v] = val
    for x in live:
        table.setdefault(x, {})
    budgets = [(name, idx, lay[name].offset + idx, a[r]) for r, (name, idx, _) in enumerate(arcs.budgets)]
    flags = [(c, o, big[k]) for k, (c, o, _) in enumerate(arcs.flags)]
    pb = PotentialBound(gb, q, g.cell, budgets, flags, (pname, pidx), pcell, table, Fraction(0))
    b0 = pb.floor_at(s0)
    pb.root = Fraction(b0) if b0 is not None else Fraction(0)
    return pb


#: the last ((system, gains bound, goal, objective), answer) of :func:`_rows`: the search asks for a potential at up
#: to MAX_REFRESH states of one system, and the rows and the LP's matrix do not depend on them
_ROWS: list = [None, None]


def _rows(system, gb, goal, objective):
    """What :func:`potential_bound` needs that no state changes: ``(arcs, rows, their nodes, the live locations, the
    position's cell, a cache of the LP's matrix per node list)``, or None where there is none."""
    from .certificate import arcs_of

    arcs = arcs_of(system, goal, objective, "max" if gb.sign > 0 else "min")
    if arcs is None:
        return None
    g = gb.gains
    if g.cells is None:
        return None
    lay = system.layout
    pname, pidx = arcs.pos
    pcell = lay[pname].offset + pidx
    d = lay[pname].decl
    if d.lo is None or d.hi is None:
        return None
    values = range(d.lo, d.hi + 1)
    live = {x for x in range(len(system.locations)) if x not in getattr(system, "eliminated", ())
            and g.ahead[x] is not None}
    closes: dict[int, list[int]] = {}
    for k, (_, _, edges) in enumerate(arcs.flags):
        for e in edges:
            closes.setdefault(e, []).append(k)
    nb = len(arcs.budgets)
    rows = []  # (src node, dst node, gain, net spent per budget, flags closed)
    for e, edge in enumerate(system.edges):
        if edge.src not in live or edge.dst not in live:
            continue  # from or into a location that reaches no goal: the invariant excludes it anyway
        if e in arcs.tabled:
            table = arcs.tabled[e].items()
        elif e in arcs.fixed:
            table = [(v, arcs.fixed[e]) for v in values]
        else:
            return None
        for q0, (gain, spent, refilled) in table:
            q1 = arcs.writes.get(e, q0)
            ns = [spent[r] - refilled[r] for r in range(nb)]
            rows.append(((edge.src, q0), (edge.dst, q1), gain, ns, closes.get(e, [])))
    if not rows:
        return None
    return arcs, rows, {n for r in rows for n in (r[0], r[1])}, live, pcell, {}


def _gcd(a: int, b: int) -> int:
    while b:
        a, b = b, a % b
    return a


def _solve(rows, nodes, nb: int, nf: int, arcs, s0, pcell: int, g, lay, fixed=None, cache=None):
    """The LP of the module docstring by HiGHS: ``(λ, w)`` (floats), or ``(None, None)`` when it has no optimum;
    with ``fixed``, the ``λ`` given (the others then chosen for them); ``cache``: the matrix per node list."""
    import highspy
    import numpy as np

    index = {n: k for k, n in enumerate(nodes)}
    ncol = nb + nf + len(nodes)  # λ, w, φ
    cost = np.zeros(ncol)
    for r, (name, idx, _) in enumerate(arcs.budgets):
        cost[r] = s0[1][lay[name].offset + idx]
    for k, (c, o, _) in enumerate(arcs.flags):
        if s0[1][c] == o:
            cost[nb + k] = 1.0
    cost[nb + nf + index[(s0[0], s0[1][pcell])]] = 1.0
    key = tuple(nodes)
    hit = None if cache is None else cache.get(key)
    if hit is None:
        hit = _matrix(rows, index, nb, nf)
        if cache is not None:
            cache[key] = hit
    starts, idxs, vals, upper = hit
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = ncol, len(rows)
    lp.col_cost_ = cost
    lo, hi = np.zeros(ncol), np.full(ncol, highspy.kHighsInf)
    if fixed is not None:
        lo[:nb] = hi[:nb] = fixed
    lp.col_lower_, lp.col_upper_ = lo, hi
    lp.row_lower_, lp.row_upper_ = np.full(len(rows), -highspy.kHighsInf), upper
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = starts, idxs, vals
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    h.passModel(lp)
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None, None
    x = list(h.getSolution().col_value)
    return [max(0.0, v) for v in x[:nb]], [max(0.0, v) for v in x[nb:nb + nf]]


def _matrix(rows, index: dict, nb: int, nf: int) -> tuple:
    """The LP's rows as HiGHS takes them (row-wise starts, column indices, values, upper bounds)."""
    import numpy as np

    starts, idxs, vals, upper = [0], [], [], []
    for src, dst, gain, ns, fl in rows:
        entry: dict = {}
        for r in range(nb):
            if ns[r]:
                entry[r] = entry.get(r, 0.0) - ns[r]
        for k in fl:
            entry[nb + k] = entry.get(nb + k, 0.0) - 1.0
        i, j = nb + nf + index[dst], nb + nf + index[src]
        entry[i] = entry.get(i, 0.0) + 1.0
        entry[j] = entry.get(j, 0.0) - 1.0
        for col, v in entry.items():
            if v:
                idxs.append(col)
                vals.append(v)
        starts.append(len(idxs))
        upper.append(-float(gain))
    return (np.array(starts, dtype=np.int32), np.array(idxs, dtype=np.int32), np.array(vals),
            np.array(upper))
