"""The SMT oracle: joint achievability over the bounded Z3 unrolling, one assumption literal per goal.

One :class:`z3.Solver` holds ``init`` and ``trans(0..K-1)`` of the
:class:`~gravitas_smt.encode.unroll.Unrolling` once; each goal ``g`` gets a
literal ``a_g`` with ``a_g -> g@K``. Because the unrolling stutters (a done
step repeats the state), the goals holding at step ``K`` covers every
execution of at most ``K`` steps. A query assumes the literals of its goals
(pyPMT's trick: the solver, its learnt clauses and the unrolling are reused
by every query), and an unsatisfiable answer leaves Z3's unsat core over
those literals in :attr:`SmtChecker.last_core`, which :mod:`.cores` shrinks to
a minimal one.

A negative answer means "not within K steps". It is proven over all
executions only when ``K`` reaches a completeness bound of the system
(``bound``, with the argument that gave it); :attr:`complete` says which.
Every witness is replayed on the explicit semantics before it is returned.

The system may be a large-block system (:mod:`gravitas_smt.ts.blocks`): the
horizon then counts block steps, witnesses are the original's events and are
replayed on the original, and a condition or objective that reads a name the
block system does not observe is refused (its answer could differ).
"""

from __future__ import annotations

import time

import z3

from ..encode.unroll import Unrolling
from ..errors import InternalError, SolverError
from ..lang.ast import Expr
from ..lang.interp import evaluate
from ..ts.blocks import BlockSystem, base_system
from ..ts.replay import replay
from ..ts.system import TransitionSystem
from .checker import Answer, Checker, Optimum
from .goal import GoalSet


class CheckerTimeout(SolverError):
    """A query ran past the checker's :attr:`SmtChecker.deadline`: not decided, neither yes nor no."""


class SmtChecker(Checker):
    """Z3 over the bounded unrolling of ``system`` to ``horizon`` steps.

    ``bound`` is a proven completeness bound (every reachable state is reachable
    within ``bound`` steps), or None when no argument is known.
    """

    engine = "smt"

    def __init__(
        self,
        system: TransitionSystem | BlockSystem,
        goals: GoalSet,
        horizon: int,
        bound: int | None = None,
        bound_reason: str | None = None,
        timeout_ms: int | None = None,
    ) -> None:
        super().__init__(goals, horizon, complete=bound is not None and horizon >= bound)
        self.system = system
        self.bound = bound
        self.bound_reason = bound_reason
        self.unrolling = Unrolling(system)
        self.solver = z3.Solver()
        if timeout_ms is not None:
            self.solver.set("timeout", timeout_ms)
        self.timeout_ms = timeout_ms
        self.base = [self.unrolling.init()]
        for k in range(horizon):
            self.base.extend(self.unrolling.trans(k))
        self.solver.add(*self.base)
        self.literal: dict[str, z3.BoolRef] = {}
        for i, g in enumerate(goals):
            lit = z3.Bool(f"@goal{i}")
            self.literal[g.name] = lit
            self.solver.add(z3.Implies(lit, self.unrolling.prop(g.condition, horizon)))
        self._by_literal = {str(lit): name for name, lit in self.literal.items()}
        self.last_core: frozenset[str] | None = None
        #: a ``time.monotonic()`` instant after which a query raises :class:`CheckerTimeout` (None: no limit)
        self.deadline: float | None = None

    def query(self, names: frozenset[str]) -> Answer:
        if self.deadline is not None:
            left_ms = int((self.deadline - time.monotonic()) * 1000)
            if left_ms <= 0:
                raise CheckerTimeout(f"no time left for goals {sorted(names)}")
            self.solver.set("timeout", left_ms if self.timeout_ms is None else min(left_ms, self.timeout_ms))
        result = self.solver.check(*(self.literal[n] for n in names))
        if result == z3.unknown and self.deadline is not None and time.monotonic() >= self.deadline - 0.01:
            raise CheckerTimeout(f"Z3 ran out of time for goals {sorted(names)}")
        if result == z3.unknown:
            raise SolverError(f"Z3 answered unknown ({self.solver.reason_unknown()}) for goals {sorted(names)}")
        if result == z3.unsat:
            self.last_core = frozenset(self._by_literal[str(lit)] for lit in self.solver.unsat_core())
            return Answer(False)
        self.last_core = None
        decoded = self.unrolling.decode(self.solver.model(), self.horizon)
        if not _replays(self.system, decoded, self.goals.condition(names)):
            raise InternalError(f"the SMT witness {decoded.trace} for {sorted(names)} does not replay")
        return Answer(True, decoded.trace)

    def optimise(self, required: Expr, objective: Expr) -> Optimum | None:
        """``z3.Optimize`` maximising ``objective`` at step K with the ``required`` goals there."""
        sys_ = self.system
        if isinstance(sys_, BlockSystem) and not (sys_.covers(required) and sys_.covers(objective)):
            raise InternalError("the large-block system was derived for other names than this objective reads")
        opt = z3.Optimize()
        if self.timeout_ms is not None:
            opt.set("timeout", self.timeout_ms)
        opt.add(*self.base)
        cond = required
        opt.add(self.unrolling.prop(cond, self.horizon))
        value = self.unrolling.prop(objective, self.horizon)
        if z3.is_bool(value):
            value = z3.If(value, 1, 0)
        opt.maximize(value)
        result = opt.check()
        if result == z3.unknown:
            raise SolverError(f"Z3 Optimize answered unknown ({opt.reason_unknown()})")
        if result == z3.unsat:
            return None
        model = opt.model()
        decoded = self.unrolling.decode(model, self.horizon)
        if not _replays(self.system, decoded, cond):
            raise InternalError(f"the SMT optimum {decoded.trace} does not replay")
        best = model.eval(value, model_completion=True).as_long()
        values = decoded.states[-1][1]
        if int(evaluate(objective, self.system.env, values)) != best:
            raise InternalError(f"the SMT optimum {best} differs from its replayed state's value")
        return Optimum(best, decoded.trace, values)


def _replays(system, decoded, goal) -> bool:
    """The decoded trace replays on the explicit semantics to the decoded last state, which meets ``goal``."""
    system = base_system(system)
    result = replay(system, decoded.trace)
    last = decoded.states[-1]
    return result.ok and last in result.states and bool(evaluate(goal, system.env, last[1]))


__all__ = ["CheckerTimeout", "SmtChecker"]
