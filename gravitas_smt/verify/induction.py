"""k-induction: proving an invariant ``[] p`` on the unrolled transition relation with Z3.

For ``k = 0, 1, 2, ...`` two questions are put to Z3 (Een and Sörensson,
"Temporal induction by incremental SAT solving", 2003):

* **base case** (bounded model checking): is there a path
  ``I(s0) ∧ T(s0,s1) ∧ … ∧ T(s_{k-1},s_k)`` with ``p`` true in ``s0..s_{k-1}``
  and false in ``s_k``? If so, that path is a shortest counterexample; it is
  decoded into states and events and replayed on the explicit semantics
  before it is reported.
* **inductive step**: is there a *simple* path (all states pairwise distinct)
  ``T(s0,s1) ∧ … ∧ T(s_k,s_{k+1})`` from an arbitrary state, with ``p`` in
  ``s0..s_k`` and not in ``s_{k+1}``? If not, ``p`` is k-inductive and, with the
  base cases up to ``k``, holds in every reachable state.

A third check closes the loop on systems with a short recurrence diameter:
when no simple path of length ``k`` leaves the initial states at all, every
reachable state has been checked by a base case (proof by exhaustion). The
simple-path constraints make the method complete for finite systems; the
``max_k`` bound makes it terminate, with an INCONCLUSIVE answer that says so.

``strengthen`` takes invariants already proven (for example a lemma proven
earlier, or one proven here first): they are assumed in every state of the
inductive step, which is sound because they hold in every reachable state,
and can turn a true but non-inductive property into an inductive one.

The algorithm talks to the encoding only through :class:`Unrolling`, so it
runs on the project's Z3 encoder (:mod:`gravitas_smt.verify.unrolling` adapts
it) and on small hand-built systems (:mod:`gravitas_smt.verify.symbolic`) alike.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import z3

from ..result import Verdict


class Unrolling(Protocol):
    """A transition system as per-step Z3 terms (state variables keyed by step)."""

    def state(self, k: int) -> Sequence[z3.ExprRef]:
        """Every state variable of step ``k`` (control location included)."""
        ...

    def init(self) -> z3.BoolRef:
        """The initial-state constraint on step 0."""
        ...

    def trans(self, k: int) -> z3.BoolRef:
        """The transition relation from step ``k`` to step ``k + 1`` (with range constraints)."""
        ...

    def prop(self, p: Any, k: int) -> z3.BoolRef:
        """The state property ``p`` evaluated at step ``k``."""
        ...

    def bounds(self, k: int) -> z3.BoolRef:
        """What every reachable state satisfies by construction (declared ranges, location domain).

        Assumed of the arbitrary first state of the inductive step.
        """
        ...

    def decode(self, model: z3.ModelRef, k: int) -> tuple[tuple[Hashable, ...], tuple[str, ...]]:
        """The states ``s0..sk`` and the events of the ``k`` steps between them."""
        ...


@dataclass(frozen=True, slots=True)
class InductionResult:
    """The answer of k-induction.

    VALID: ``k`` is the depth at which the step case (or exhaustion, see
    ``reason``) closed the proof. NOT_VALID: ``states``/``trace`` are a
    shortest counterexample of ``k`` steps. INCONCLUSIVE: ``reason`` says which
    limit was hit.
    """

    verdict: Verdict
    k: int
    reason: str
    seconds: float
    states: tuple[Hashable, ...] | None = None
    trace: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if (self.verdict is Verdict.NOT_VALID) != (self.trace is not None):
            raise ValueError("a counterexample trace comes with NOT VALID, and only with it")


def _distinct(u: Unrolling, i: int, j: int) -> z3.BoolRef:
    return z3.Or([a != b for a, b in zip(u.state(i), u.state(j), strict=True)])


def k_induction(
    u: Unrolling,
    p: Any,
    *,
    max_k: int = 40,
    timeout: float | None = None,
    strengthen: Sequence[Any] = (),
) -> InductionResult:
    """Prove or refute the invariant ``[] p`` on ``u`` by k-induction (see the module docstring).

    >>> from gravitas_smt.verify.symbolic import counter
    >>> r = k_induction(counter(5), lambda v: v["x"] != 7); r.verdict.value, r.k
    ('VALID', 0)
    """
    t0 = time.perf_counter()
    base, step, path = z3.Solver(), z3.Solver(), z3.Solver()
    if timeout is not None:
        for s in (base, step, path):
            s.set("timeout", max(1, int(timeout * 1000)))
    base.add(u.init())
    path.add(u.init())

    def elapsed() -> float:
        return time.perf_counter() - t0

    def unknown(what: str, k: int, s: z3.Solver) -> InductionResult:
        return InductionResult(
            Verdict.INCONCLUSIVE, k, f"{what} at k={k}: z3 {s.reason_unknown()}", elapsed()
        )

    for k in range(max_k + 1):
        if timeout is not None and elapsed() > timeout:
            return InductionResult(
                Verdict.INCONCLUSIVE, k, f"time limit {timeout}s before k={k}", elapsed()
            )
        # base case: a violation exactly k steps from an initial state
        base.push()
        base.add(z3.Not(u.prop(p, k)))
        answer = base.check()
        if answer == z3.sat:
            states, trace = u.decode(base.model(), k)
            return InductionResult(
                Verdict.NOT_VALID, k, f"violated after {k} steps", elapsed(), states, trace
            )
        if answer == z3.unknown:
            return unknown("base case", k, base)
        base.pop()
        base.add(u.prop(p, k), u.trans(k))
        # exhaustion: no simple path of k+1 steps from the initial states
        path.add(u.trans(k), *[_distinct(u, i, k + 1) for i in range(k + 1)])
        answer = path.check()
        if answer == z3.unsat:
            return InductionResult(
                Verdict.VALID,
                k,
                f"every reachable state lies within {k} steps (no simple path longer)",
                elapsed(),
            )
        if answer == z3.unknown:
            return unknown("path check", k, path)
        # inductive step: p in s0..sk on a simple path forces p in s_{k+1}
        if k == 0:
            step.add(u.bounds(0))
        step.add(u.prop(p, k), u.trans(k), *[u.prop(q, k) for q in strengthen])
        step.add(*[_distinct(u, i, k + 1) for i in range(k + 1)])
        step.push()
        step.add(z3.Not(u.prop(p, k + 1)), *[u.prop(q, k + 1) for q in strengthen])
        answer = step.check()
        if answer == z3.unsat:
            return InductionResult(
                Verdict.VALID, k, f"the property is {k + 1}-inductive (simple paths)", elapsed()
            )
        if answer == z3.unknown:
            return unknown("inductive step", k, step)
        step.pop()
    return InductionResult(
        Verdict.INCONCLUSIVE, max_k, f"neither proven nor refuted up to k={max_k}", elapsed()
    )
