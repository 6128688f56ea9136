"""The SMT oracle: joint achievability over the bounded Z3 unrolling, one assumption literal per goal.

One Z3 solver holds ``init`` and ``trans(0..K-1)`` of the
:class:`~gravitas_smt.encode.unroll.Unrolling` once; each goal ``g`` gets a
literal ``a_g`` with ``a_g -> g@K``. Because the unrolling stutters (a done
step repeats the state), the goals holding at step ``K`` covers every
execution of at most ``K`` steps. A query assumes the literals of its goals
in one fixed order (:meth:`SmtChecker._assumptions`; pyPMT's trick: the solver,
its learnt clauses and the unrolling are reused by every query), and an unsatisfiable answer leaves Z3's unsat core over
those literals in :attr:`SmtChecker.last_core`, which :mod:`.cores` shrinks to
a minimal one.

A negative answer means "not within K steps". It is proven over all
executions only when ``K`` reaches a completeness bound of the system
(``bound``, with the argument that gave it); :attr:`complete` says which.
Every witness is replayed on the explicit semantics before it is returned,
and cut at the first state where its goals hold (:func:`~.checker.first_hold`;
the model may run on to step ``K``).

The system may be a large-block system (:mod:`gravitas_smt.ts.blocks`): the
horizon then counts block steps, witnesses are the original's events and are
replayed on the original, and a condition or objective that reads a name the
block system does not observe is refused (its answer could differ).

Two things make the queries fast without changing an answer (measured:
docs/decisions/2026-12-17-goals-horizon-core.md). They run on the slice of the
system for the goals (:mod:`gravitas_smt.encode.slicing`: Λ, and whatever else
no guard, index or goal needs, dropped, steps unchanged);
:meth:`SmtChecker.optimise`, which reads the objective, runs on the whole
system. And with ``solver="fd"`` (the default), where
:mod:`gravitas_smt.encode.ranges` bounds every integer of the unrolling at
every step, each to at most :data:`FD_MAX_VALUES` values, the solver is Z3's
finite-domain one (bit-blasting to SAT; assumptions and unsat cores as in the
arithmetic one) with those bounds added, invariants of every run; otherwise,
or when it gives up, Z3's default solver.

Two time limits reach a query, both read when it is asked and never stored in
the solver past it (a checker is built once per problem and serves the
conflicts, the core method and the selection): :attr:`SmtChecker.deadline`, the
core method's own (``--core-timeout``; past it :class:`CheckerTimeout`), and the
open :mod:`gravitas_smt.budget`, the run's (``goals --timeout``; past it
:class:`~gravitas_smt.budget.LimitReached`, which stops the whole run). Z3 gets
the nearer of the two as its timeout, and no limit when there is none.
"""

from __future__ import annotations

import time

import z3

from .. import budget
from ..encode.ranges import bounds, step_ranges
from ..encode.slicing import slice_system
from ..encode.task_smt import _ran_out
from ..encode.unroll import Unrolling
from ..errors import InternalError, OptionError, SolverError
from ..explicit.store import kernel
from ..lang.ast import Expr
from ..lang.interp import evaluate
from ..ts.blocks import BlockSystem, base_system
from ..ts.replay import replay
from ..ts.system import TransitionSystem
from .checker import Answer, Checker, Optimum, StoppedWithBest, first_hold
from .goal import GoalSet

#: ``fd``: Z3's finite-domain solver where every integer is bounded narrowly enough (else ``lia``);
#: ``lia``: Z3's default solver
SOLVERS = ("fd", "lia")
#: Z3's "no timeout" (its parameter's default), set again where an earlier query had a limit
NO_TIMEOUT_MS = 4294967295
#: what a time limit met in a query says the run was doing
STAGE = "asking Z3 whether the goals are jointly achievable"
#: the same for goal selection's optimisation
SELECTING = "maximising Λ with Z3 Optimize (goal selection)"
#: the finite-domain solver only where no integer of the unrolling ranges over more values than this: its
#: bit-blasted arithmetic grows with the width (survey missions, energy 0..60000: 2-3x slower than lia)
FD_MAX_VALUES = 1 << 12


class CheckerTimeout(SolverError):
    """A query ran past the checker's :attr:`SmtChecker.deadline`: not decided, neither yes nor no."""


class SmtChecker(Checker):
    """Z3 over the bounded unrolling of ``system`` to ``horizon`` steps.

    ``bound`` is a proven completeness bound (every reachable state is reachable
    within ``bound`` steps), or None when no argument is known. ``slicing`` and
    ``solver`` (module docstring) are for comparisons: the answers are the same.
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
        *,
        slicing: bool = True,
        solver: str = "fd",
    ) -> None:
        super().__init__(goals, horizon, complete=bound is not None and horizon >= bound)
        if solver not in SOLVERS:
            raise OptionError(f"unknown smt solver {solver!r}; choose one of {', '.join(SOLVERS)}")
        self.system = system
        self.bound = bound
        self.bound_reason = bound_reason
        self.timeout_ms = timeout_ms
        self.sliced, self.dropped = slice_system(system, [g.condition for g in goals]) if slicing else (system, ())
        self.unrolling = Unrolling(self.sliced)
        self.base = _unrolled(self.unrolling, horizon)
        self.literal: dict[str, z3.BoolRef] = {}
        self.implications = []
        for i, g in enumerate(goals):
            lit = z3.Bool(f"@goal{i}")
            self.literal[g.name] = lit
            self.implications.append(z3.Implies(lit, self.unrolling.prop(g.condition, horizon)))
        self._by_literal = {str(lit): name for name, lit in self.literal.items()}
        #: which Z3 solver answers the queries, and why
        self.solver_note = "lia"
        self.finite = None
        if solver == "fd":
            found = bounds(self.unrolling, step_ranges(self.sliced, horizon))
            if found is None:
                self.solver_note = "lia (an integer of the unrolling has no bound)"
            elif found[1] > FD_MAX_VALUES:
                self.solver_note = f"lia (an integer ranges over {found[1]} values)"
            else:
                self.finite, self.solver_note = found[0], "finite domain (sat)"
        self.solver = self._new_solver()
        self.last_core: frozenset[str] | None = None
        #: a ``time.monotonic()`` instant after which a query raises :class:`CheckerTimeout` (None: no limit)
        self.deadline: float | None = None
        self._full: tuple[Unrolling, list] | None = None
        self._successors = None  # the original's compiled successor function, for cutting witnesses

    def _new_solver(self) -> z3.Solver:
        s = z3.SolverFor("QF_FD") if self.finite is not None else z3.Solver()
        if self.timeout_ms is not None:
            s.set("timeout", self.timeout_ms)
        s.add(*self.base, *self.implications, *(self.finite or ()))
        return s

    def query(self, names: frozenset[str]) -> Answer:
        while True:
            self.solver.set("timeout", self._timeout_ms(names))
            result = self.solver.check(*self._assumptions(names))
            if result != z3.unknown or self.finite is None or _ran_out(self.solver):
                break
            # the finite-domain solver gave up (a term it cannot bit-blast): the default solver, from now on
            self.solver_note = f"lia (the finite-domain solver gave up: {self.solver.reason_unknown()})"
            self.finite = None
            self.solver = self._new_solver()
        if result == z3.unknown and budget.exhausted():
            budget.tick(STAGE, every=1)  # the run's limit: it stops the run, not only this method
        if result == z3.unknown and self.deadline is not None and time.monotonic() >= self.deadline - 0.01:
            raise CheckerTimeout(f"Z3 ran out of time for goals {sorted(names)}")
        if result == z3.unknown:
            raise SolverError(f"Z3 answered unknown ({self.solver.reason_unknown()}) for goals {sorted(names)}")
        if result == z3.unsat:
            self.last_core = frozenset(self._by_literal[str(lit)] for lit in self.solver.unsat_core())
            return Answer(False)
        self.last_core = None
        decoded = self.unrolling.decode(self.solver.model(), self.horizon)
        goal = self.goals.condition(names)
        if not _replays(self.system, decoded, goal, self.dropped):
            raise InternalError(f"the SMT witness {decoded.trace} for {sorted(names)} does not replay")
        return Answer(True, self._cut(decoded.trace, lambda values: evaluate(goal, self.system.env, values))[0])

    def _timeout_ms(self, names: frozenset[str]) -> int:
        """Z3's timeout for one query: the nearest of ``timeout_ms``, :attr:`deadline` and the run's budget."""
        limits = [] if self.timeout_ms is None else [self.timeout_ms]
        if budget.remaining() is not None:  # first: past both limits, the run's stops the run
            limits.append(budget.query_ms(STAGE, NO_TIMEOUT_MS))  # none left: LimitReached
        if self.deadline is not None:
            left_ms = int((self.deadline - time.monotonic()) * 1000)
            if left_ms <= 0:
                raise CheckerTimeout(f"no time left for goals {sorted(names)}")
            limits.append(left_ms)
        return min(limits, default=NO_TIMEOUT_MS)

    def _assumptions(self, names: frozenset[str]) -> list[z3.BoolRef]:
        """The literals of ``names`` in goal-set order, the order deletion drops them in: one fixed order, so
        the same query is the same call to Z3 in every process (a set's order is not). No answer depends on
        it; the time does, by Z3's luck, and the luck moves with the Z3 terms the process made before (which
        order was faster flipped between two commits that changed nothing here: goal-set order is the faster
        on median and worst at this one, docs/decisions/2026-12-18-design-debts-10.md)."""
        return [self.literal[n] for n in self.goals.ordered(names)]

    def _cut(self, trace: tuple[str, ...], holds) -> tuple[tuple[str, ...], tuple]:
        """``trace`` to its first state where ``holds``, and that state's values (module docstring)."""
        if self._successors is None:
            self._successors = kernel(base_system(self.system))
        n, values = first_hold(self.system, trace, holds, successors=self._successors)
        return trace[:n], values

    def _whole(self) -> tuple[Unrolling, list]:
        """The unrolling of the whole (unsliced) system to the horizon, and its constraints."""
        if self.sliced is self.system:
            return self.unrolling, self.base
        if self._full is None:
            u = Unrolling(self.system)
            self._full = (u, _unrolled(u, self.horizon))
        return self._full

    def optimise(self, required: Expr, objective: Expr) -> Optimum | None:
        """``z3.Optimize`` maximising ``objective`` at step K with the ``required`` goals there."""
        sys_ = self.system
        if isinstance(sys_, BlockSystem) and not (sys_.covers(required) and sys_.covers(objective)):
            raise InternalError("the large-block system was derived for other names than this objective reads")
        unrolling, base = self._whole()
        opt = z3.Optimize()
        if self.timeout_ms is not None or budget.remaining() is not None:
            opt.set("timeout", budget.query_ms(SELECTING, self.timeout_ms or NO_TIMEOUT_MS))
        opt.add(*base)
        cond = required
        opt.add(unrolling.prop(cond, self.horizon))
        value = unrolling.prop(objective, self.horizon)
        if z3.is_bool(value):
            value = z3.If(value, 1, 0)
        opt.maximize(value)
        result = opt.check()
        if result == z3.unknown and budget.exhausted():
            self._stopped(opt, unrolling, cond, value, objective)
        if result == z3.unknown:
            raise SolverError(f"Z3 Optimize answered unknown ({opt.reason_unknown()})")
        if result == z3.unsat:
            return None
        found = self._optimum(opt.model(), unrolling, cond, value, objective)
        if isinstance(found, str):
            raise InternalError(f"the SMT optimum {found}")
        return found

    def _optimum(self, model, unrolling: Unrolling, cond: Expr, value, objective: Expr) -> Optimum | str:
        """The plan of an Optimize model, replayed and cut (module docstring), or what is wrong with it."""
        decoded = unrolling.decode(model, self.horizon)
        if not _replays(self.system, decoded, cond):
            return f"{decoded.trace} does not replay"
        best = model.eval(value, model_completion=True).as_long()
        env = self.system.env
        if int(evaluate(objective, env, decoded.states[-1][1])) != best:
            return f"{best} differs from its replayed state's value"
        trace, values = self._cut(
            decoded.trace, lambda v: bool(evaluate(cond, env, v)) and int(evaluate(objective, env, v)) == best
        )
        return Optimum(best, trace, values)

    def _stopped(self, opt: z3.Optimize, unrolling: Unrolling, cond: Expr, value, objective: Expr) -> None:
        """The run's time limit stopped Optimize: :class:`StoppedWithBest` with the best model it had found when
        that replays (its cost: one trace replayed past the limit), else the budget's ``LimitReached``."""
        try:
            best = self._optimum(opt.model(), unrolling, cond, value, objective)
        except z3.Z3Exception:  # no model yet
            best = None
        try:
            budget.tick(SELECTING, every=1)
        except budget.LimitReached as exc:
            if isinstance(best, Optimum):
                raise StoppedWithBest(exc.reason, exc.where, best) from None
            raise


def _unrolled(unrolling: Unrolling, horizon: int) -> list:
    """``init`` and ``trans(0..horizon-1)`` of ``unrolling``."""
    out = [unrolling.init()]
    for k in range(horizon):
        out.extend(unrolling.trans(k))
    return out


def _replays(system, decoded, goal, dropped=()) -> bool:
    """The decoded trace replays on the explicit semantics to the decoded last state, which meets ``goal``.

    A trace of a slice replays on the whole system to a state that agrees with the decoded one
    on every variable but the ``dropped`` ones (which the slice never wrote).
    """
    system = base_system(system)
    result = replay(system, decoded.trace)
    loc, values = decoded.states[-1]
    layout = system.layout
    skip = {i for n in dropped for i in range(layout[n].offset, layout[n].offset + layout[n].decl.size)}
    keep = [i for i in range(layout.width) if i not in skip]
    for s in result.states if result.ok else ():
        if s[0] == loc and all(s[1][i] == values[i] for i in keep) and evaluate(goal, system.env, s[1]):
            return True
    return False


__all__ = ["FD_MAX_VALUES", "SOLVERS", "CheckerTimeout", "SmtChecker"]
