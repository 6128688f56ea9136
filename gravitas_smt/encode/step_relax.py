"""Per-valuation summaries of a step system: each action's exact effect, and what bounds the resources.

Generic over the :class:`~.window_dominance.Step` list of :mod:`.window_dominance` (the task
automaton's edges, or a transition system's block edges) and derived from the steps' guards,
effects and the declared ranges alone. :class:`StepSummary` reads, per action and per
valuation ``σ`` of the discrete cells it reads, the exact resource and Λ effect of one
execution (:meth:`~.window_dominance._Analysis.transfer`: guard atoms ``r >= c``, updates
``r + c`` or a reset ``r = c``), the values each action writes, and which actions can run
after which (from the control automaton). Two invariants of every fault-free run come out of
it, and the relaxation of :mod:`.step_arcs` and the finite-domain bounds of
:meth:`~.task_smt.TaskSMT.finite_bounds` rest on them:

- ``floor_r`` (:meth:`StepSummary._floor`), a lower bound on resource ``r`` in every
  reachable state: the declared range, the initial value, the resets, and every decreasing
  update's own guard (``r >= need`` before ``r - d``: at least ``need - d`` after);
- :meth:`StepSummary.step_range`, the range of ``r`` (or Λ) after ``j`` steps: every
  execution adds an offset or sets a constant, so by induction ``r`` stays within the initial
  value and the constants, widened by ``j`` times the largest offset either way.

Anything not read exactly (an unknown transfer, a slope other than 0 or 1, an unbounded cell)
gives no bound (``-inf``, None), never a tighter one. Soundness is tested against exhaustive
runs (tests/encode/test_step_relax.py). (Until 2026-12-17 the module also bounded Λ by
execution counts, used as cuts and as a branch and bound over once-only tasks; both were
measured slower and removed: docs/decisions/2026-12-17-gtn-relaxation.md, 2026-12-17-task-arcs.md.)

>>> from gravitas_smt.lang.build import ge
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import VarDecl
>>> def go(c, gain):  # costs c of e, adds gain - c to Lambda
...     return Block((Assign(Name("e"), "-=", Const(c)), Assign(Name("Lambda"), "+=", Const(gain - c))))
>>> steps = [Step(0, 0, ge(Name("e"), Const(3)), go(3, 10), "a"), Step(0, 0, ge(Name("e"), Const(4)), go(4, 2), "b")]
>>> rel = StepSummary(steps, [VarDecl("e", (5,)), VarDecl("Lambda", (0,))], {}, {}, "Lambda", ["e"])
>>> rel.floor[("e", 0)], rel.step_range(("e", 0)), rel.step_range(("Lambda", 0))
(0, (5, -4, 5, 0), (0, -2, 0, 7))
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence

from ..errors import GravitasError
from ..lang.decl import VarDecl
from .window_dominance import CUBE_LIMIT, NEG, Cell, Step, _Analysis, _Transfer

INF = float("inf")


class StepSummary:
    """The per-valuation summaries of ``steps`` (see the module docstring).

    ``ok`` is False (with ``reason``) when the steps could not be analysed at all. ``actions``
    are the steps' action names; ``entries[a]`` the enabled valuations of the discrete cells
    ``a`` reads, each with its transfer (or ``"?"``: not read exactly); ``init`` the discrete
    cells' initial values; ``after[a]`` the actions that can run after ``a``; ``floor[r]``.
    """

    def __init__(self, steps: Sequence[Step], variables: Sequence[VarDecl], consts, funcs,
                 objective: str, resources: Iterable[str], *, cap: int = CUBE_LIMIT) -> None:
        from ..lang.ast import TRUE

        self.actions = sorted({s.action for s in steps})
        self.ok, self.reason = True, "analysed"
        try:
            an = _Analysis(steps, variables, consts, funcs, TRUE, objective, resources)
        except GravitasError as exc:
            self.ok, self.reason = False, f"not analysed: {exc}"
            return
        self.an = an
        self.lam = an.lam
        decls = an.decls
        self.res = [c for c in an.R if c != an.lam]
        # per action: its enabled valuations (sigma over written discrete reads, transfer or "?")
        self.entries: dict[str, list[tuple[dict, _Transfer | str]]] = {}
        D = set(an.D)
        for a in self.actions:
            kinds = sorted({an.kind_of[i] for i, s in enumerate(steps) if s.action == a})
            out: list[tuple[dict, _Transfer | str]] = []
            for k in kinds:
                fixed = {c: decls[c[0]].init[c[1]] for c in an.reads(k) - D}  # no step writes them
                reads = sorted(an.reads(k) & D)
                vals = [an.values(c) for c in reads]
                if any(v is None for v in vals) or math.prod(len(v) for v in vals) > cap:
                    out.append(({}, "?"))
                    continue
                for combo in itertools.product(*vals):
                    sigma = dict(zip(reads, combo, strict=True))
                    tr = an.transfer(k, {**fixed, **sigma})
                    if tr is not None:
                        out.append((sigma, tr))
            self.entries[a] = out
        self.init = {c: decls[c[0]].init[c[1]] for c in D}
        # the actions that can run after one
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


def task_summary(prob, *, cap: int = CUBE_LIMIT) -> StepSummary:
    """The summaries of a :class:`~.task_level.TaskProblem`'s edges, its resources and Λ."""
    from .window_dominance import task_steps

    g = prob.gtn
    return StepSummary(task_steps(prob), g.variables, g.consts, g.funcs, g.objective,
                          [r.name for r in g.resources], cap=cap)
