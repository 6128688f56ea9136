"""A linear floor of the objective, proven inductive, that :mod:`.certificate` conjoins to its invariant's base.

The bound part of the invariant (``sign·v + ahead(s) <= sign·opt``) admits
states whose objective is far below any reachable one; where an edge lowers
the objective (a leg's cost ``Λ -= cost[pos][k]``), Z3 then finds a step from
such a state that writes the objective below its declared range, a fault, and
no proof is given (the survey models: ``Λ`` at -46842 of ``{-49214..28661}``).
What reachable states keep is that every loss of the objective is paid for by
a resource: with ``w = sign·v`` and a resource ``r`` (polarity ``π``,
:mod:`gravitas_smt.ts.resources`), for some ``a = p / q >= 0``

    F(s) = q·w - p·π·r  >=  F(s0)

when no step lowers ``F`` (a step's loss of ``w`` at most ``a`` times what it
spends of ``r``). With the declared range of ``r`` that bounds ``w`` from
below. :func:`floor` picks ``a`` as the least the search's own transitions
allow (per resource, the resource whose floor of ``w`` is highest), then asks
Z3 whether a step from ``base ∧ F >= F(s0)`` lowers ``F`` below; a step that
does raises ``a`` to cover it and is tried again (at most :data:`ROUNDS`
times). None of this is trusted: the certificate's own checks (initial, and
``Base ∧ T ⇒ Base'``) prove the conjunct with the rest of the base; a wrong
``a`` gives no proof, never a wrong one.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import z3

from ..lang.ast import Name
from ..lang.interp import evaluate
from .cert_cases import solver_until
from .z3expr import as_int

#: at most this many counterexample steps raise the multiplier before the floor is given up
ROUNDS = 6


@dataclass(frozen=True)
class Floor:
    """``q·sign·v - p·π·r >= k`` over the resource cell ``r`` (``name``, flat ``index``, polarity ``pol``)."""

    name: str
    index: int
    pol: int
    p: int
    q: int
    k: int

    def at(self, u, objective, sign: int, j: int) -> z3.BoolRef:
        w = sign * as_int(u.prop(objective, j))
        return self.q * w - self.p * self.pol * u.var(self.name, j, self.index) >= self.k


def _least(pairs) -> Fraction | None:
    """The least ``a >= 0`` with ``dw - a·dr >= 0`` for every ``(dw, dr)``, None when there is none."""
    a = Fraction(0)
    hi = None
    for dw, dr in pairs:
        if dr < 0:
            a = max(a, Fraction(-dw, -dr))
        elif dr > 0:
            hi = Fraction(dw, dr) if hi is None else min(hi, Fraction(dw, dr))
        elif dw < 0:
            return None
    return None if hi is not None and a > hi else a


def floor(system, u, base, objective, sign: int, resources, successors: dict, deadline) -> Floor | None:
    """The :class:`Floor` of the module docstring for the unrolling ``u`` (steps 0 and 1) of ``system``, ``base``
    its invariant's base without it (``base(j)``: a list), ``successors`` the search's transitions; None when no
    resource gives one that Z3 finds inductive relative to ``base`` in :data:`ROUNDS` rounds."""
    ts = getattr(system, "original", system)
    env, lay = ts.env, system.layout
    s0 = system.initial()

    def w(values) -> int:
        return sign * int(evaluate(objective, env, values))

    obj_cell = objective.name if isinstance(objective, Name) else None
    moves = [(s[1], w(s[1]), t[1], w(t[1])) for s, nxt in successors.items() for t in nxt]
    cands = []
    for r in resources:
        d = lay[r.name].decl
        if d.shape or r.name == obj_cell or r.name not in u.written or d.is_bool:
            continue
        o = lay[r.name].offset
        low = d.lo if r.polarity > 0 else (None if d.hi is None else -d.hi)  # the least π·r in range
        if low is None:
            continue
        a = _least({(wt - ws, r.polarity * (t[o] - s[o])) for s, ws, t, wt in moves})
        if a is not None:
            cands.append((r, o, low, a))
    # the highest floor of w first: w >= w0 - a·(π·r0 - low)
    cands.sort(key=lambda c: -(w(s0[1]) - c[3] * (c[0].polarity * s0[1][c[1]] - c[2])))
    b0 = base(0)
    trans = u.trans(0)
    for r, o, _, a in cands:
        for _ in range(ROUNDS):
            f = Floor(r.name, 0, r.polarity, a.numerator, a.denominator,
                      a.denominator * w(s0[1]) - a.numerator * r.polarity * s0[1][o])
            s = solver_until(deadline)
            if s is None:
                return None
            s.add(*b0, f.at(u, objective, sign, 0), *trans, z3.Not(f.at(u, objective, sign, 1)))
            res = s.check()
            if res == z3.unsat:
                return f
            if res != z3.sat:
                return None
            m = s.model()
            wv = [sign * m.eval(as_int(u.prop(objective, j)), model_completion=True).as_long() for j in (0, 1)]
            rv = [r.polarity * m.eval(u.var(r.name, j, 0), model_completion=True).as_long() for j in (0, 1)]
            dw, dr = wv[1] - wv[0], rv[1] - rv[0]
            if dr >= 0:  # a loss no spending pays for (or a refill): no multiplier covers it
                break
            a = max(a, Fraction(-dw, -dr))
    return None
