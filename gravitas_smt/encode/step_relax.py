"""An admissible upper bound on Λ from how often each action runs: a relaxation of a step system.

Generic over the :class:`~.window_dominance.Step` list of :mod:`.window_dominance` (the task
automaton's edges, or a transition system's block edges) and derived from the steps' guards,
effects and the declared ranges alone. The question it answers: given a box of execution
counts, ``lo[a] <= n[a] <= hi[a]`` per action, how large can the final Λ be? The answer
(:meth:`StepRelaxation.bound`) is an upper bound over every fault-free run whose counts lie in
the box, so a caller may drop a box whose bound does not beat a plan it holds
(:meth:`~.task_smt.TaskSMT.solve`'s ``cubes`` method does, between Z3 calls), or add the
implied cuts of :meth:`StepRelaxation.cut` and :meth:`StepRelaxation.coefficients` to an
unrolling (``TaskSMT(relax=...)``). Why it exists: the proof that no better plan exists is
where the task-level engine spends its time, and a relaxation lets a proof skip what cannot
win; what it bought is measured in docs/decisions/2026-12-17-gtn-relaxation.md (off by default).

**Per execution, its cheapest way in.** An action's effect on the resources and Λ, for each
valuation ``σ`` of the discrete cells it reads, is read off exactly as the window analysis
does (:meth:`~.window_dominance._Analysis.transfer`: guard atoms ``r >= c``, updates ``r + c``
or a reset ``r = c``). Which ``σ`` an execution of ``a`` can meet is bounded by *who can have
written* each cell it reads: the cell's initial value, or a value some action with ``hi > 0``
writes (any of its enabled valuations), excluding ``a`` itself when ``hi[a] <= 1`` (an action
that runs at most once is not its own predecessor). Over the ``σ`` left, ``g[a]`` is the most
one execution adds to Λ and ``Δ[a, r]`` the most it adds to resource ``r`` (a reset ``r = c``
adds at most ``c - max(floor_r, need)``).

**Budgets.** ``floor_r``, a lower bound on ``r`` in every state a fault-free run reaches, comes
from the declared range, the initial value, the resets and every decreasing update's own guard
(``r >= need`` before ``r - d``: at least ``need - d`` after). Then ``r_end = r0 + Σ changes >=
floor_r`` gives ``Σ n[a]·(-Δ[a, r]) <= r0 - floor_r``. The bound is the Lagrangian dual of
``max Σ n[a]·g[a]`` under these budgets and the box, at multipliers found by coordinate descent
over each resource's breakpoints: any multipliers ``μ >= 0`` give an upper bound, so its
soundness does not rest on the descent. Anything not read exactly (an unknown transfer, a
slope other than 0 or 1, an unbounded cell) makes the affected quantity unbounded (``+inf``),
never smaller. Soundness is property-tested against exhaustive runs (tests/encode/test_step_relax.py).

>>> from gravitas_smt.lang.build import ge
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import VarDecl
>>> def go(c, gain):  # costs c of e, adds gain - c to Lambda
...     return Block((Assign(Name("e"), "-=", Const(c)), Assign(Name("Lambda"), "+=", Const(gain - c))))
>>> steps = [Step(0, 0, ge(Name("e"), Const(3)), go(3, 10), "a"), Step(0, 0, ge(Name("e"), Const(4)), go(4, 6), "b")]
>>> rel = StepRelaxation(steps, [VarDecl("e", (5,)), VarDecl("Lambda", (0,))], {}, {}, "Lambda", ["e"])
>>> rel.bound({}, {"a": 1, "b": 0}), rel.bound({}, {"a": 1, "b": 1})  # the LP takes half of b
(7, 8)
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction

from ..errors import GravitasError
from ..lang.decl import VarDecl
from .window_dominance import CUBE_LIMIT, NEG, Cell, Step, _Analysis, _Transfer

INF = float("inf")
#: coordinate-descent rounds over the resources' multipliers
ROUNDS = 3


class StepRelaxation:
    """The execution-count relaxation of ``steps`` (see the module docstring).

    ``ok`` is False (with ``reason``) when the steps could not be analysed at all; :meth:`bound`
    then answers ``+inf``. ``actions`` are the steps' action names.
    """

    def __init__(self, steps: Sequence[Step], variables: Sequence[VarDecl], consts, funcs,
                 objective: str, resources: Iterable[str], *, cap: int = CUBE_LIMIT) -> None:
        from ..lang.ast import TRUE

        self.actions = sorted({s.action for s in steps})
        self.ok, self.reason = True, "analysed"
        self._memo: dict[tuple, tuple] = {}
        try:
            an = _Analysis(steps, variables, consts, funcs, TRUE, objective, resources)
        except GravitasError as exc:
            self.ok, self.reason = False, f"not analysed: {exc}"
            return
        self.an = an
        self.lam = an.lam
        decls = an.decls
        self.lam0 = int(decls[objective].init[0]) if objective in decls else 0
        self.res = [c for c in an.R if c != an.lam]
        # per action: its enabled valuations (sigma over written discrete reads, transfer or "?")
        self.entries: dict[str, list[tuple[dict, _Transfer | str]]] = {}
        self.writes: dict[str, dict[Cell, set | None]] = {}  # cell -> values written (None: any)
        D = set(an.D)
        for a in self.actions:
            kinds = sorted({an.kind_of[i] for i, s in enumerate(steps) if s.action == a})
            out: list[tuple[dict, _Transfer | str]] = []
            wv: dict[Cell, set | None] = {}
            for k in kinds:
                fixed = {c: decls[c[0]].init[c[1]] for c in an.reads(k) - D}  # no step writes them
                reads = sorted(an.reads(k) & D)
                vals = [an.values(c) for c in reads]
                if any(v is None for v in vals) or math.prod(len(v) for v in vals) > cap:
                    out.append(({}, "?"))
                    for c in an.info[k][3] & D:
                        wv[c] = None
                    continue
                for combo in itertools.product(*vals):
                    sigma = dict(zip(reads, combo, strict=True))
                    tr = an.transfer(k, {**fixed, **sigma})
                    if tr is None:
                        continue
                    out.append((sigma, tr))
                    if tr == "?":
                        for c in an.info[k][3] & D:
                            wv[c] = None
                    else:
                        for c, v in tr.d_after.items():
                            if c in wv and wv[c] is None:
                                continue
                            wv.setdefault(c, set()).add(v)
            self.entries[a] = out
            self.writes[a] = wv
        self.init = {c: decls[c[0]].init[c[1]] for c in D}
        # the cells every execution of an action writes, and the actions that can run after one
        self.always = {a: set.intersection(*(set(tr.d_after) for _, tr in es)) if es and "?" not in
                       [tr for _, tr in es] else set() for a, es in self.entries.items()}
        succ: dict[int, set[int]] = {}
        for st in steps:
            succ.setdefault(st.src, set()).add(st.dst)
        acts_at: dict[int, set[str]] = {}
        for st in steps:
            acts_at.setdefault(st.src, set()).add(st.action)
        self.after: dict[str, set[str]] = {}
        for a in self.actions:
            seen, todo = set(), [st.dst for st in steps if st.action == a]
            while todo:
                q = todo.pop()
                if q not in seen:
                    seen.add(q)
                    todo.extend(succ.get(q, ()))
            self.after[a] = set().union(*(acts_at.get(q, set()) for q in seen))
        self.floor = {r: self._floor(r) for r in self.res}

    # ---------------------------------------------------------------- static parts
    def _floor(self, r: Cell) -> float:
        """A lower bound on ``r`` in every state a fault-free run reaches (``-inf``: none)."""
        d = self.an.decls[r[0]]
        lo = NEG if d.lo is None else d.lo
        f = float(d.init[r[1]])
        for entries in self.entries.values():
            for _, tr in entries:
                if tr == "?":
                    return lo
                s, o = tr.r_after.get(r, (1, 0))
                if s == 0:
                    f = min(f, o)
                elif s == 1 and o < 0:
                    need = tr.needs.get(r)
                    if need is None:
                        return lo
                    f = min(f, need + o)
                elif s not in (0, 1):
                    return lo
        return max(f, lo)

    def step_range(self, r: Cell) -> tuple[int, int, int, int] | None:
        """``(lo, dlo, hi, dhi)``: after ``j`` steps of any fault-free run, ``lo + j·dlo <= r <= hi + j·dhi``.

        For a resource or the objective: every execution adds an offset ``o`` to ``r`` or sets
        it to a constant ``k`` (anything else: None), so by induction over the steps ``r`` stays
        within ``[min(r0, k..) + j·min(0, o..), max(r0, k..) + j·max(0, o..)]``, further held
        below by the floor (:meth:`_floor`). An unused step keeps ``r``.
        """
        if not self.ok:
            return None
        r0 = int(self.an.decls[r[0]].init[r[1]])
        lo = hi = r0
        dlo = dhi = 0
        for entries in self.entries.values():
            for _, tr in entries:
                if tr == "?":
                    return None
                s, o = tr.r_after.get(r, (1, 0))
                if s == 1:
                    dlo, dhi = min(dlo, o), max(dhi, o)
                elif s == 0:
                    lo, hi = min(lo, o), max(hi, o)
                else:
                    return None
        return lo, dlo, hi, dhi

    # ---------------------------------------------------------------- per box
    def _coeffs(self, a: str, possible: Mapping[Cell, frozenset | None]) -> tuple | None:
        """``(g, {r: Δ})`` of ``a`` over the valuations ``possible`` allows; None: it cannot run."""
        key = (a, tuple(sorted((c, v) for c, v in possible.items())))
        hit = self._memo.get(key)
        if hit is not None or key in self._memo:
            return hit
        g = NEG
        delta = {r: NEG for r in self.res}
        any_entry = False
        for sigma, tr in self.entries[a]:
            if any(possible.get(c) is not None and v not in possible[c] for c, v in sigma.items()):
                continue
            any_entry = True
            if tr == "?":
                g = INF
                delta = {r: INF for r in self.res}
                break
            if self.lam is not None:
                s, o = tr.r_after.get(self.lam, (1, 0))
                g = max(g, o if s == 1 else INF)
            else:
                g = max(g, 0)
            for r in self.res:
                s, o = tr.r_after.get(r, (1, 0))
                if s == 1:
                    dr = o
                elif s == 0:
                    base = max(self.floor[r], tr.needs.get(r, NEG))
                    dr = o - base
                else:
                    dr = INF
                delta[r] = max(delta[r], dr)
        out = (g, delta) if any_entry else None
        self._memo[key] = out
        return out

    def _forced(self, lo, active, hi, ways) -> set[str] | None:
        """Actions that must run (``lo`` 0 so far): the only writer of a value a running action needs.

        For an action ``a`` with ``lo[a] >= 1`` and a cell ``c`` it reads, the values of ``c``
        where ``a`` is enabled (``ways[a]`` when given); when the initial value is not among them,
        some execution before ``a`` wrote one: if only one active action writes such values, it
        runs. None: no action can (the box has no run).
        """
        out: set[str] = set()
        for a in active:
            if lo[a] < 1:
                continue
            need: dict[Cell, set] = {}
            for sg, _ in self.entries[a]:
                if any(sg.get(c, v) != v for c, v in ways.get(a, {}).items()):
                    continue
                for c, v in sg.items():
                    need.setdefault(c, set()).add(v)
            for c, vals in need.items():
                if self.init[c] in vals and self._init_possible(a, c, active, lo):
                    continue
                ws = [w for w in active if (w != a or (hi[a] is None or hi[a] > 1))
                      and (self.writes[w].get(c, set()) is None or self.writes[w].get(c, set()) & vals)]
                if not ws:
                    return None
                if len(ws) == 1 and lo[ws[0]] < 1:
                    out.add(ws[0])
        return out

    def _init_possible(self, a: str, c: Cell, active, lo) -> bool:
        """Whether ``c`` can still hold its initial value when ``a`` runs: not when an action that
        must run, writes ``c`` every time and never runs after ``a`` has run before it."""
        return not any(w != a and lo[w] >= 1 and c in self.always[w] and w not in self.after[a]
                       for w in active)

    def _possible(self, a: str, active: set[str], hi: Mapping[str, int | None],
                  lo: Mapping[str, int]) -> dict[Cell, frozenset | None]:
        out: dict[Cell, frozenset | None] = {}
        reads: set[Cell] = set()
        for sigma, _ in self.entries[a]:
            reads |= sigma.keys()
        for c in reads:
            vals: set | None = {self.init[c]} if self._init_possible(a, c, active, lo) else set()
            for w in active:
                if w == a and (hi[a] is not None and hi[a] <= 1):
                    continue
                wv = self.writes[w].get(c, set())
                if wv is None:
                    vals = None
                    break
                vals |= wv
            out[c] = None if vals is None else frozenset(vals)
        return out

    def resets(self) -> list[str]:
        """The actions that set some resource to a constant (their way in decides what they give)."""
        return [a for a in self.actions
                if any(tr != "?" and any(tr.r_after.get(r, (1, 0))[0] == 0 for r in self.res)
                       for _, tr in self.entries[a])]

    def ways(self, a: str) -> list[dict[Cell, object]]:
        """The distinct valuations of the cells ``a`` reads that vary over its enabled ones."""
        sigmas = [sg for sg, _ in self.entries[a]]
        vary = sorted({c for sg in sigmas for c in sg if len({x.get(c) for x in sigmas}) > 1})
        out: dict[tuple, dict] = {}
        for sg in sigmas:
            key = tuple(sg.get(c) for c in vary)
            out.setdefault(key, {c: sg[c] for c in vary if c in sg})
        return list(out.values())

    def bound(self, lo: Mapping[str, int], hi: Mapping[str, int | None],
              ways: Mapping[str, Mapping[Cell, object]] | None = None) -> float:
        """An upper bound on the final Λ of every fault-free run with ``lo[a] <= n[a] <= hi[a]``.

        Actions missing from ``lo``/``hi`` default to 0 and unbounded; ``-inf`` when no run has
        counts in the box, ``+inf`` when nothing bounds it. An integer otherwise. ``ways[a]``
        (for an action that runs at most once) restricts the valuation its cells have when it
        runs: the bound is then over the runs where it runs so, or not at all.
        """
        return self._solve(lo, hi, ways)[0]

    def cut(self, hi: Mapping[str, int | None]) -> tuple[int, dict[Cell, int], dict[str, int]] | None:
        """``(D, m, coef)``, integers, for a *suffix cut* that holds from every reachable state.

        From any reachable state ``u``, every fault-free run on from it with at most ``hi[a]``
        executions of each ``a`` ends with ``D·Λ_end <= D·Λ(u) + Σ_r m[r]·(u[r] - floor_r) +
        Σ_a max(0, coef[a])·(executions of a from u on)``: the Lagrangian bound with (rational)
        multipliers ``m[r] / D`` near those of the box ``[0, hi]``, budgets read in ``u``
        (``coef[a] = D·g[a] + Σ_r m[r]·Δ[a, r]``). Valid for any multipliers, so for these.
        None: no finite cut.
        """
        v, mu, items, cons = self._solve({}, hi, None)
        if v in (INF, NEG) or mu is None:
            return None
        if any(g in (INF, NEG) or any(abs(u[k]) == INF for k in cons) for _, _, g, u in items.values()):
            return None
        # exact rational multipliers, then everything times their common denominator: integers
        fr = {k: Fraction(mu[k]).limit_denominator(64) for k in cons}
        den = math.lcm(*(f.denominator for f in fr.values())) if fr else 1
        coef = {a: int(den * (g - sum(fr[k] * int(u[k]) for k in cons))) for a, (_, _, g, u) in items.items()}
        return den, {self.res[k]: int(den * fr[k]) for k in cons}, coef

    def coefficients(self, hi: Mapping[str, int | None]) -> dict[str, tuple[float, dict[Cell, float]]]:
        """Per action that can run in the box ``[0, hi]``: ``(g, {r: use})``, the most one execution
        adds to Λ and the least of ``r`` it uses (``-Δ``), over its ways in (module docstring)."""
        _, _, items, _ = self._solve({}, hi, None)
        return {a: (g, dict(zip(self.res, u, strict=True))) for a, (_, _, g, u) in items.items()}

    def _solve(self, lo, hi, ways):
        if not self.ok:
            return INF, None, {}, []
        ways = ways or {}
        lo = {a: lo.get(a, 0) for a in self.actions}
        hi = {a: hi.get(a) for a in self.actions}
        if any(h is not None and lo[a] > h for a, h in hi.items()):
            return NEG, None, {}, []
        active = {a for a in self.actions if hi[a] is None or hi[a] > 0}
        coef: dict[str, tuple] = {}
        while True:  # drop the actions that cannot run; their writes no longer count
            coef = {}
            dead = set()
            for a in active:
                pos = self._possible(a, active, hi, lo)
                for c, v in ways.get(a, {}).items():
                    pos[c] = frozenset({v}) if pos.get(c) is None or v in pos[c] else frozenset()
                c = self._coeffs(a, pos)
                if c is None:
                    dead.add(a)
                else:
                    coef[a] = c
            if any(lo[a] > 0 for a in dead):
                return NEG, None, {}, []
            forced = self._forced(lo, active - dead, hi, ways)
            if forced is None:
                return NEG, None, {}, []
            if not dead and not forced:
                break
            active -= dead
            for w in forced:
                lo[w] = 1
        named = {a: (lo[a], hi[a], coef[a][0], [-coef[a][1][r] for r in self.res]) for a in sorted(active)}
        items = list(named.values())
        budgets = [self.an.decls[r[0]].init[r[1]] - self.floor[r] for r in self.res]
        cons = [k for k, b in enumerate(budgets) if b != INF and all(u[k] != -INF for *_, u in items)]
        for k in cons:  # the least use the box allows already exceeds the budget
            least = sum(min(l_ * u[k], (h if h is not None else INF) * u[k]) if u[k] < 0 else l_ * u[k]
                        for l_, h, _, u in items)
            if least > budgets[k]:
                return NEG, None, {}, []
        mu = {k: 0.0 for k in cons}

        def dual(m: dict[int, float]) -> float:
            tot = sum(m[k] * budgets[k] for k in cons)
            for l_, h, g, u in items:
                c = g - sum(m[k] * u[k] for k in cons)
                if c > 0:
                    if h is None or c == INF:
                        return INF
                    tot += h * c
                elif c < 0:
                    tot += l_ * c
            return tot

        best = dual(mu)
        if len(cons) == 2:  # exact: the dual's minimum lies on a vertex of its lines c_a(μ) = 0, μ_k = 0
            k1, k2 = cons
            lines = [(u[k1], u[k2], g) for *_, g, u in items if g not in (INF, NEG) and (u[k1] or u[k2])]
            lines += [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
            for (a1, b1, c1), (a2, b2, c2) in itertools.combinations(lines, 2):
                det = a1 * b2 - a2 * b1
                if det == 0:
                    continue
                x, y = (c1 * b2 - c2 * b1) / det, (a1 * c2 - a2 * c1) / det
                if x >= 0 and y >= 0:
                    v = dual({k1: x, k2: y})
                    if v < best:
                        best, mu = v, {k1: x, k2: y}
        for _ in range(ROUNDS if len(cons) not in (0, 2) else 0):
            before = best
            for k in cons:
                cands = {0.0}
                for *_, g, u in items:
                    if u[k] != 0 and g not in (INF, NEG):
                        rest = g - sum(mu[q] * u[q] for q in cons if q != k)
                        x = rest / u[k]
                        if x > 0:
                            cands.add(x)
                for x in sorted(cands):
                    trial = {**mu, k: x}
                    v = dual(trial)
                    if v < best:
                        best, mu = v, trial
            if best >= before:
                break
        if best in (INF, NEG):
            return best, None, named, cons
        return self.lam0 + math.floor(best + 1e-6), mu, named, cons


def task_relaxation(prob, *, cap: int = CUBE_LIMIT) -> StepRelaxation:
    """The relaxation of a :class:`~.task_level.TaskProblem`'s edges, its resources and Λ."""
    from .window_dominance import task_steps

    g = prob.gtn
    return StepRelaxation(task_steps(prob), g.variables, g.consts, g.funcs, g.objective,
                          [r.name for r in g.resources], cap=cap)
