"""The explicit oracle: one exhaustive breadth-first exploration, then every query is a lookup.

The explicit engine's :class:`~gravitas_smt.explicit.store.Search` explores
every reachable state once; for each state it records which goals hold (a
bit mask) and keeps, per distinct mask, the first state reached with it (so
in breadth-first order a nearest one). A set ``S`` of goals is jointly
achievable exactly when some recorded mask contains ``S``; the witness is the
store's trace to that state. With ``horizon=k`` only states at most ``k``
steps deep are expanded and count, and a negative answer says "not within k
steps" (unless ``k`` reaches the depth of the whole search, which the states
one step deeper tell); without a horizon the search is exhaustive and a
negative answer is proven.

The system may be a large-block system (:mod:`gravitas_smt.ts.blocks`), as
:func:`~.problem.make_checker` gives it (with or without a horizon): the search then takes
one block per step (:class:`BlockSteps`), so ``k`` counts block steps as the
SMT checker's horizon does, and a witness is the original's events, cut at the
first state where the goals hold (:func:`~.checker.first_hold`): that state may
lie inside the last block, never before it (a state inside an earlier block has
the observed values of a kept state before it, which the breadth-first order
would have found first), so only the last block is followed again.

A search limit (``max_states``, ``timeout``) leaves the checker undecided,
which is an error (:class:`~gravitas_smt.errors.SolverError`), never a "no".
The search keeps the run's time limit too, as ``check`` does
(:meth:`~gravitas_smt.explicit.store.Limits.within_budget`): past the open
budget's deadline it raises :class:`~gravitas_smt.budget.LimitReached`
(naming :data:`STAGE` and the states explored), the run's answer to give, not
this checker's. The limit is read when the search starts, never stored: a
checker built once answers every later query (lookups) under any limit.
The same exploration answers goal selection (:meth:`ExplicitChecker.optimise`),
as ``reaches`` with ``max`` over the recorded states would.
"""

from __future__ import annotations

from .. import budget
from ..errors import SolverError
from ..explicit.store import LimitHit, Limits, Search, kernel
from ..lang.ast import Expr
from ..lang.codegen import compile_expr
from ..ts.blocks import BlockSystem
from ..ts.system import State, System
from .checker import Answer, Checker, Optimum, first_hold
from .goal import GoalSet

#: what a time limit met in the checker's search says the run was doing
STAGE = "exploring every state for the explicit goal checker"


class ExplicitChecker(Checker):
    """Joint achievability by exhaustive breadth-first search of ``system``."""

    engine = "explicit"

    def __init__(
        self, system: System, goals: GoalSet, horizon: int | None = None, limits: Limits | None = None
    ) -> None:
        super().__init__(goals, horizon, complete=horizon is None)
        self.system = system
        tests = [compile_expr(g.condition, system.env) for g in goals]
        steps = BlockSteps(system) if isinstance(system, BlockSystem) else None
        search = Search(steps or system, (limits or Limits()).within_budget(), "bfs")
        depth: list[int] = []
        masks: list[int] = []

        def before(i: int, state) -> bool:
            parent = search.store.parent[i]
            depth.append(depth[parent] + 1 if parent >= 0 else 0)
            values = state[1]
            masks.append(sum(1 << b for b, t in enumerate(tests) if t(values)))
            return False

        expand = None if horizon is None else (lambda i: depth[i] <= horizon)
        try:
            search.run(lambda i, s, nxt: False, before=before, expand=expand)
        except LimitHit as exc:
            try:  # the run's time limit, not this checker's: the run answers it
                budget.tick(STAGE, every=1)
            except budget.LimitReached as stop:
                raise budget.LimitReached(f"{stop.reason} ({len(masks)} states explored)", STAGE) from None
            hint = "" if horizon is not None else "; --horizon K answers within K steps"
            raise SolverError(f"the explicit goal search could not explore every state: {exc.reason}{hint}") from None
        self.search = search
        self.tests = tests
        self._steps = steps
        self.depth = depth
        self.masks = masks
        self.bit = {g.name: 1 << b for b, g in enumerate(goals)}
        first: dict[int, int] = {}
        for i, m in enumerate(masks):
            if horizon is None or depth[i] <= horizon:
                first.setdefault(m, i)
        self.first = first
        # a horizon at least as deep as the search went cuts nothing off
        self.complete = horizon is None or horizon >= max(depth)

    def state_of(self, names: frozenset[str]) -> int | None:
        """The id of a nearest state where all of ``names`` hold, or None."""
        want = sum(self.bit[n] for n in names)
        best = None
        for m, i in self.first.items():
            if m & want == want and (best is None or i < best):
                best = i
        return best

    def query(self, names: frozenset[str]) -> Answer:
        i = self.state_of(names)
        if i is None:
            return Answer(False)
        tests = [t for g, t in zip(self.goals, self.tests, strict=True) if g.name in names]
        return Answer(True, self._trace_to(i, lambda values: all(t(values) for t in tests))[0])

    def optimise(self, required: Expr, objective: Expr) -> Optimum | None:
        """The nearest state maximising ``objective`` among the explored states where ``required`` holds."""
        env = self.system.env
        f, ok = compile_expr(objective, env), compile_expr(required, env)
        best: tuple[int, int] | None = None
        states = self.search.store.states
        for i, (_, values) in enumerate(states):
            budget.tick("choosing the best explored state (goal selection)", every=4096)
            if (self.horizon is not None and self.depth[i] > self.horizon) or not ok(values):
                continue
            v = int(f(values))
            if best is None or v > best[0]:
                best = (v, i)
        if best is None:
            return None
        trace, values = self._trace_to(best[1], lambda values: ok(values) and int(f(values)) == best[0])
        return Optimum(best[0], trace, values)

    def _trace_to(self, i: int, holds) -> tuple[tuple[str, ...], tuple]:
        """The events to state ``i``, cut at the first state where ``holds`` (module docstring), and its values."""
        store = self.search.store
        trace, parent = store.trace(i), store.parent[i]
        if self._steps is None or parent < 0:
            return trace, store.states[i][1]
        head = store.trace(parent)
        last = trace[len(head):]
        n, values = first_hold(self.system, last, holds, store.states[parent], self._steps.original_successors)
        return head + last[:n], values


class BlockSteps:
    """A large-block system as the explicit search takes it: one step per block, labelled by its events.

    A block's steps are the original's, taken with its compiled successor function through the
    eliminated locations (every guard of each location on the way evaluated, as a search of the
    original does, so a fault is the same model error) to the next kept location: exactly the
    blocks of :func:`~gravitas_smt.ts.blocks.large_blocks`. The label is the tuple of events,
    which the store's traces expand.
    """

    def __init__(self, blocks: BlockSystem) -> None:
        self.blocks = blocks
        self.layout = blocks.layout
        self.env = blocks.env
        self.name = blocks.name
        #: the original system's compiled successor function (a block's steps, one by one)
        self.original_successors = kernel(blocks.original)
        self._elim = blocks.eliminated

    def initial(self) -> State:
        return self.blocks.initial()

    def successors(self, state: State) -> list[tuple[tuple[str, ...], State]]:
        out = []
        stack = [((), iter(self.original_successors(state)))]  # depth first, in model order
        while stack:
            events, steps = stack[-1]
            step = next(steps, None)
            if step is None:
                stack.pop()
                continue
            label, t = step
            if t[0] in self._elim:
                stack.append((events + (label,), iter(self.original_successors(t))))
            else:
                out.append((events + (label,), t))
        return out

    def terminated(self, state: State) -> bool:
        return self.blocks.terminated(state)

    def key(self, state: State):
        return self.blocks.key(state)

    def describe(self, state: State) -> str:
        return self.blocks.describe(state)


__all__ = ["BlockSteps", "ExplicitChecker"]
