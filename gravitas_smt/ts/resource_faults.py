"""Range faults under dominance: which resources a declared range makes unsafe to prune on.

Part of the resource analysis (:mod:`.resources`, whose docstring states the
rules): a write past a resource's *worse* bound must be proven impossible
(never a move the worse way, a guard ``r >= e`` before ``r -= e``, or a
potential against a proven resource); one past the *better* bound is
allowed only where the search is exhaustive. Also the small syntactic
helpers both modules use.
"""

from __future__ import annotations

import itertools

from ..budget import tick
from ..errors import ModelError
from ..lang.ast import Assign, Binary, Block, Const, Expr, Name, Op
from ..lang.build import conjuncts
from ..lang.interp import evaluate
from ..lang.subst import names as _names
from ..lang.subst import written_names
from .system import TransitionSystem

#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
WHERE = "analysing the model's resources"

#: at most this many valuations are enumerated to bound an expression
MAX_VALUATIONS = 4096
#: a written variable's declared range is enumerated only up to this width
MAX_DOMAIN = 256


def _show(e: Expr) -> str:
    from ..lang.show import show

    return show(e)


def _increment(s: Assign) -> tuple[int, Expr] | None:
    """``(sign, e)`` when ``s`` is ``r += e`` (+1), ``r -= e`` (-1) in any spelling or ``r = e`` (0), else None.

    A reset ``r = e`` (``e`` free of resources, which the caller checks) gives
    both states the same value: the order still holds, and a fault is one of both.
    """
    r = s.target
    if s.op == "+=":
        return 1, s.value
    if s.op == "-=":
        return -1, s.value
    if s.op == "=" and isinstance(s.value, Binary):
        v = s.value
        if v.op is Op.ADD and v.left == r:
            return 1, v.right
        if v.op is Op.ADD and v.right == r:
            return 1, v.left
        if v.op is Op.SUB and v.left == r:
            return -1, v.right
    if s.op == "=":
        return 0, s.value
    return None


class _Domains:
    """Finite value sets of expressions free of resources, by enumerating the variables they read."""

    def __init__(self, ts: TransitionSystem, written: set[str]) -> None:
        self.ts, self.written = ts, written
        init = ts.initial()[1]
        self.base = list(init)

    def positions(self, e: Expr) -> list[tuple[int, tuple]] | None:
        """(flat position, its possible values) for every written variable ``e`` reads; None when too wide."""
        lay = self.ts.layout
        out = {}
        for n in _names(e):
            if n not in lay or n not in self.written:
                continue
            slot = lay[n]
            d = slot.decl
            if d.is_bool:
                dom: tuple = (False, True)
            elif d.lo is None or d.hi is None or d.hi - d.lo >= MAX_DOMAIN:
                return None
            else:
                dom = tuple(range(d.lo, d.hi + 1))
            for i in range(slot.offset, slot.offset + d.size):
                out[i] = dom
        return list(out.items())

    def values(self, exprs: tuple[Expr, ...]) -> list[tuple] | None:
        """Every joint value of ``exprs`` over the valuations of what they read; None when unknown."""
        pos: dict[int, tuple] = {}
        for e in exprs:
            p = self.positions(e)
            if p is None:
                return None
            pos.update(p)
        n = 1
        for dom in pos.values():
            n *= len(dom)
            if n > MAX_VALUATIONS:
                return None
        keys = list(pos)
        out = []
        vals = list(self.base)
        for combo in itertools.product(*(pos[k] for k in keys)):
            tick(WHERE)
            for k, v in zip(keys, combo, strict=True):
                vals[k] = v
            try:
                out.append(tuple(evaluate(e, self.ts.env, vals) for e in exprs))
            except (ModelError, ArithmeticError, IndexError, TypeError):
                continue  # this valuation faults in the guard or the update itself: no write happens
        return out


def _top_writes(block: Block, pol: dict[str, int]) -> tuple[dict[str, tuple[int, Expr]], bool, set[str]]:
    """Resource writes at the top of ``block`` (first one each), whether each is clean, and names written before."""
    firsts: dict[str, tuple[int, Expr]] = {}
    clean = True
    before: set[str] = set()
    nested: set[str] = set()
    for s in block.stmts:
        if isinstance(s, Assign) and isinstance(s.target, Name) and s.target.name in pol:
            n = s.target.name
            inc = _increment(s)
            if n in firsts or inc is None or _names(inc[1]) & (before | {n}):
                clean = False
            if inc is not None:
                firsts.setdefault(n, inc)
            before.add(n)
        else:
            w = written_names(s, locals=True)
            if w & set(pol):
                clean = False
                nested |= w & set(pol)
            before |= w
    return firsts, clean and not nested, before


def _guarded(guard: Expr, r: str, p: int, amount: Expr, bound: int, dom: _Domains | None = None) -> bool:
    """Whether ``guard`` implies that moving ``r`` the worse way by ``amount`` stays within ``bound``."""
    for c in conjuncts(guard):
        if not isinstance(c, Binary):
            continue
        # normalise to  r >= g  (p = +1)  or  r <= g  (p = -1)
        if c.op in (Op.GE, Op.GT) and c.left == Name(r):
            rel, g, strict = 1, c.right, c.op is Op.GT
        elif c.op in (Op.LE, Op.LT) and c.right == Name(r):
            rel, g, strict = 1, c.left, c.op is Op.LT
        elif c.op in (Op.LE, Op.LT) and c.left == Name(r):
            rel, g, strict = -1, c.right, c.op is Op.LT
        elif c.op in (Op.GE, Op.GT) and c.right == Name(r):
            rel, g, strict = -1, c.left, c.op is Op.GT
        else:
            continue
        if rel != p:
            continue
        slack = 1 if strict else 0  # r > g means r >= g + 1
        if g == amount and p == 1:  # r >= e, then r -= e: r is at least slack afterwards
            if slack >= bound:
                return True
        elif isinstance(g, Const) and isinstance(amount, Const):
            if p == 1 and g.value + slack - amount.value >= bound:
                return True
            if p == -1 and g.value - slack + amount.value <= bound:
                return True
        elif dom is not None:  # e.g. energy >= cost[i] + RDV before energy -= cost[i]: enumerate g -/+ e
            vals = dom.values((Binary(Op.SUB if p == 1 else Op.ADD, g, amount),))
            if vals:
                if p == 1 and min(v[0] for v in vals) + slack >= bound:
                    return True
                if p == -1 and max(v[0] for v in vals) - slack <= bound:
                    return True
    return False


def unsafe_bounds(ts: TransitionSystem, pol: dict[str, int], written: set[str], exhaustive: bool) -> dict[str, str]:
    """Resources whose declared range a larger (or smaller) value could break unseen; see the docstring."""
    why: dict[str, str] = {}
    lay = ts.layout
    dom = _Domains(ts, written)
    init = ts.initial()[1]
    unproven: list[str] = []
    for r, p in pol.items():
        d = lay[r].decl
        worse = d.lo if p == 1 else d.hi
        better = d.hi if p == 1 else d.lo
        if worse is None and (better is None or exhaustive):
            continue  # no fault can hide in a pruned state
        safe = True
        for e in ts.edges:
            tick(WHERE, every=16)
            firsts, clean, _ = _top_writes(e.update, pol)
            if r not in firsts and r not in written_names(e.update, locals=True):
                continue
            inc = firsts.get(r) if clean else None
            if inc is None:
                safe = False
                if better is not None and not exhaustive:
                    why[r] = "written inside a statement and bounded: a run that stops early could fault unseen"
                break
            s, amount = inc
            if s == 0:
                continue  # a reset: the same value, the same fault, in both states
            vals = dom.values((amount,))
            moves = {p * s * v[0] for v in vals} if vals is not None else None
            if better is not None and not exhaustive and (moves is None or any(m > 0 for m in moves)):
                why[r] = f"a write {r} {'+' if s > 0 else '-'}= {_show(amount)} can pass its bound {better}: " \
                         "refused where the search stops early"
                break
            if worse is None or (moves is not None and all(m >= 0 for m in moves)):
                continue
            if p * s < 0 and _guarded(e.guard, r, p, amount, worse, dom):
                continue
            safe = False
        if r in why:
            continue
        if not safe:
            unproven.append(r)
    proven = {r: p for r, p in pol.items() if r not in why and r not in unproven}
    for r in unproven:
        if not _potential(ts, r, pol, proven, dom, init):
            d = lay[r].decl
            side = "below its lower" if pol[r] == 1 else "above its upper"
            why[r] = (
                f"a write could take {r} {side} bound {d.lo if pol[r] == 1 else d.hi} where no guard rules it out "
                "(the error could hide in a pruned state)"
            )
    return why


def _potential(ts, r: str, pol: dict[str, int], proven: dict[str, int], dom: _Domains, init) -> bool:
    """Whether ``p·r - q·w`` never decreases for some proven resource ``w``, keeping ``r`` within its worse bound."""
    lay = ts.layout
    p = pol[r]
    d = lay[r].decl
    worse = d.lo if p == 1 else d.hi
    r0 = init[lay[r].offset]
    for w, q in proven.items():
        wd = lay[w].decl
        wworse = wd.lo if q == 1 else wd.hi
        if wworse is None:
            continue
        w0 = init[lay[w].offset]
        # the potential's floor: p·r >= p·r0 + q·(w_worse - w0)
        if p * r0 + q * (wworse - w0) < p * worse:
            continue
        ok = True
        for e in ts.edges:
            tick(WHERE, every=16)
            firsts, clean, _ = _top_writes(e.update, pol)
            if r not in firsts and w not in firsts:
                if r in written_names(e.update, locals=True) or w in written_names(e.update, locals=True):
                    ok = False
                    break
                continue
            if not clean:
                ok = False
                break
            terms = []
            for v, c in ((r, p), (w, -q)):
                if v in firsts:
                    s, amount = firsts[v]
                    terms.append((c * s, amount))
            if any(c == 0 for c, _ in terms):  # a reset breaks the potential
                ok = False
                break
            vals = dom.values(tuple(a for _, a in terms))
            if vals is None or any(sum(c * x for (c, _), x in zip(terms, v, strict=True)) < 0 for v in vals):
                ok = False
                break
        if ok:
            return True
    return False
