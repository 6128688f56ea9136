"""Window dominance on a transition system's (block) edges, as a :class:`~.bmc.StepConstraints` hook.

The adapter of :mod:`.window_dominance` to the systems :mod:`.bmc` unrolls: every edge of
``u.system`` (a :class:`~gravitas_smt.ts.system.Edge`, or a large-block
:class:`~gravitas_smt.ts.blocks.BlockEdge` and its chain) becomes a :class:`~.window_dominance.Step`
from its source to its target location, and each forbidden window ``W`` with cube ``σ`` becomes,
at every step ``j`` where ``W`` would end, ``Not(And(takes(j-n+1, w_1), ..., takes(j, w_n),
σ at step j-n+1))``; a cell ``(name, k)`` is element ``k`` (flat, row-major) of ``name``.

Why it keeps an optimal plan (the hook's contract, :class:`~.bmc.StepConstraints`): the window
analysis proves that every step and the goal are monotone in the resources and Λ, and that the
first best plan in its order ("higher Λ, then lexicographically smaller edge sequence") contains
no forbidden window; the alternative has the same length and the same control locations around
the window, so every horizon keeps an optimal plan. A block is one step only when the guards of
its later parts read nothing its earlier parts write (then its guard is the conjunction of its
parts' guards and its effect their updates in sequence, which is what the unrolling encodes);
one block that is not so, an objective that is not ``max`` of a plain variable, or no resource
that :mod:`gravitas_smt.ts.resources` proves, and there is no hook at all. Faults: the hook
excludes only steps the unrolling keeps; a faulty step of an alternative starts from a
reachable state within the horizon, which the hook-free fault check of :mod:`.bmc` reports as
the model's error before any answer.
"""

from __future__ import annotations

from collections.abc import Iterable

import z3

from ..deadline import NEVER, Deadline
from ..lang.ast import Block, Expr, Name
from ..lang.build import conj
from ..lang.subst import names, written_names
from ..ts.blocks import BlockSystem
from ..ts.resources import analyse
from ..ts.system import TAU, TransitionSystem
from .window_dominance import CUBE_LIMIT, WINDOW_LIMIT, Dominance, Step, grouped, window_dominance


def system_steps(system) -> list[Step] | None:
    """The edges of ``system`` (index = edge index) as steps; None when a block is not one step."""
    out: list[Step] = []
    if isinstance(system, BlockSystem):
        for i, b in enumerate(system.edges):
            parts = system.chain(i)
            guards: list[Expr] = []
            written: set[str] = set()
            for e in parts:
                if names(e.guard) & written:
                    return None
                guards.append(e.guard)
                written |= written_names(e.update)
            effect = Block(tuple(e.update for e in parts))
            action = " ".join(t for t in b.trace if t != TAU) or TAU
            out.append(Step(b.src, b.dst, conj(*guards), effect, action))
    else:
        for e in system.edges:
            out.append(Step(e.src, e.dst, e.guard, e.update, e.label))
    return out


def dominance_of(system, goal: Expr, objective: Expr | None, sense: str | None, *,
                 sizes=(2, 3), cap: int = CUBE_LIMIT, max_windows: int = WINDOW_LIMIT,
                 deadline: Deadline = NEVER) -> Dominance:
    """The window dominance of ``system`` for ``reaches goal with sense(objective)`` (not sound: none)."""
    if sense != "max" or not isinstance(objective, Name):
        return Dominance(False, "the objective is not max of a variable")
    base: TransitionSystem = system.original if isinstance(system, BlockSystem) else system
    lay = base.layout
    if objective.name not in lay or lay[objective.name].decl.shape:
        return Dominance(False, f"{objective.name} is not a scalar variable")
    if base.initial_values is not None and tuple(base.initial_values) != tuple(lay.initial()):
        return Dominance(False, "the initial values are not the declared ones")
    res = [r.name for r in analyse(base, goal, objective, sense).resources if r.polarity > 0]
    if not res:
        return Dominance(False, "no resources")
    steps = system_steps(system)
    if steps is None:
        return Dominance(False, "a block's later guard reads what its earlier parts write")
    # variables no edge writes are constants (tables): the analysis then never branches on them
    written: set[str] = set()
    for e in base.edges:
        written |= written_names(e.update)
    consts = dict(base.env.consts)
    for d in lay.decls:
        if d.name not in written:
            consts[d.name] = _nest(tuple(d.init), d.shape) if d.shape else d.init[0]
    variables = [d for d in lay.decls if d.name in written]
    return window_dominance(steps, variables, consts, base.env.funcs, goal, objective.name, res,
                            sizes=sizes, cap=cap, max_windows=max_windows, deadline=deadline)


class WindowHook:
    """A :class:`~.bmc.StepConstraints` hook: the forbidden windows of ``u.system``, once per system.

    ``used`` (the analysis was sound and forbids something), ``windows`` (forbidden cubes after
    grouping) and ``constraints`` (added so far) are for the statistics.
    """

    def __init__(self, goal: Expr, objective: Expr | None, sense: str | None, **options) -> None:
        self.goal, self.objective, self.sense, self.options = goal, objective, sense, options
        self._system = None
        self.dominance: Dominance | None = None
        self._groups: list = []
        self.constraints = 0

    @property
    def used(self) -> bool:
        return bool(self.dominance is not None and self.dominance.sound and self._groups)

    @property
    def windows(self) -> int:
        return len(self._groups)

    def __call__(self, u, j: int) -> Iterable[z3.BoolRef]:
        if self._system is not u.system:
            self._system = u.system
            self.dominance = dominance_of(u.system, self.goal, self.objective, self.sense, **self.options)
            self._groups = grouped(self.dominance) if self.dominance.sound else []
        out = []
        for chain, fixed, cell, values in self._groups:
            s = j - len(chain) + 1
            if s < 0:
                continue
            lits = [u.takes(s + i, e) for i, e in enumerate(chain)]
            lits += [_is(u.var(n, s, k), v) for (n, k), v in fixed]
            if cell is not None:
                t = u.var(cell[0], s, cell[1])
                lits.append(z3.Or(*[_is(t, v) for v in values]))
            out.append(z3.Not(z3.And(*lits)))
        self.constraints += len(out)
        return out

    def stats(self) -> dict:
        d = self.dominance
        return {"window_dominance": self.used, "forbidden_windows": self.windows,
                "window_constraints": self.constraints,
                **({"window_dominance_reason": d.reason if not d.sound else "nothing to forbid"}
                   if d is not None and not self.used else {})}


def _nest(flat: tuple, shape: tuple[int, ...]) -> tuple:
    if len(shape) == 1:
        return flat
    step = len(flat) // shape[0]
    return tuple(_nest(flat[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0]))


def _is(t: z3.ExprRef, v) -> z3.BoolRef:
    if z3.is_bool(t):
        return t == z3.BoolVal(bool(v))
    return t == z3.IntVal(int(v))
