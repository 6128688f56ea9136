"""The large-block system as the symbolic engines take it (:mod:`gravitas_smt.ts.blocks`).

:func:`derive` is what ``check --engine smt``, the goals checker and
k-induction call: the large-block system of a transition system for the
names a property reads, with the guards of a location proven exhaustive by
Z3 where they are not syntactically so, or the system itself when large
blocks are turned off (:func:`gravitas_smt.ts.blocks.large_blocks_enabled`)
or nothing can be merged.

The proofs run under the run's time limit: ``derive(..., timeout=)`` opens a
:mod:`~gravitas_smt.budget` (inside any open one) and every location's proof
ticks it, so a system of thousands of locations stops at the limit with
:class:`~gravitas_smt.budget.LimitReached` naming this stage, which the
engines answer INCONCLUSIVE (:func:`timed_out`). Each guard is encoded once
and each set of guards proven once (a compiled CSP# process repeats the same
guards at many locations: 1463 locations, 1460 guard sets but a dozen guards
in ``return_home.csp``), and a location whose guard terms pass
:data:`EXHAUSTIVE_MAX_TERMS` ``If`` nodes is not proven exhaustive (the safe
answer: it is kept, or eliminated backward).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import z3

from .. import budget
from ..errors import GravitasError
from ..lang.ast import Expr
from ..result import CheckResult, Stats, Verdict, peak_rss_bytes
from ..ts.blocks import BlockSystem, enabled, large_blocks, read_names, syntactically_exhaustive
from ..ts.system import TransitionSystem
from .z3expr import as_bool, term_size

#: what the budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
STAGE = "proving the guards of the large-block system's locations exhaustive"

#: milliseconds Z3 may take to prove one location's guards exhaustive
EXHAUSTIVE_TIMEOUT_MS = 2000
#: distinct ``If`` nodes one location's guard terms may have before its proof is given up
EXHAUSTIVE_MAX_TERMS = 20_000


def derive(ts: TransitionSystem, properties: Iterable[Expr | None], *, blocks: bool | None = None,
           timeout: float | None = None):
    """The large-block system of ``ts`` for ``properties`` (their names are observed), or ``ts``.

    ``blocks`` overrides :func:`~gravitas_smt.ts.blocks.enabled` when given. Raises
    :class:`~gravitas_smt.budget.LimitReached` when ``timeout`` seconds (or an open budget) run out.

    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> from gravitas_smt.lang.build import eq
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, Location
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=3)])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"), Location("Q")),
    ...     (Edge(0, 1, "a", update=inc), Edge(1, 0, "tau", tau=True)))
    >>> len(derive(ts, [eq("x", 2)]).edges), derive(ts, [eq("x", 2)], blocks=False) is ts
    (1, True)
    """
    if not (enabled() if blocks is None else blocks):
        return ts
    names: set[str] = set()
    for p in properties:
        if p is not None:
            read_names(p, names)
    cache = Proofs()
    with budget.limited(timeout):
        bs = large_blocks(ts, names, exhaustive=lambda guards: exhaustive(ts, guards, cache))
    return ts if not bs.eliminated else bs


@dataclass
class Proofs:
    """What :func:`exhaustive` keeps for one system: its unrolling and first state, each guard's term and each
    guard set's answer."""

    unrolling: Any = None
    state: Any = None
    terms: dict = field(default_factory=dict)
    answers: dict = field(default_factory=dict)


def exhaustive(ts: TransitionSystem, guards: list[Expr], _cache: Proofs | None = None) -> bool:
    """True when one of ``guards`` holds in every state within the declared ranges.

    ``_cache`` (one :class:`Proofs` per system) keeps the unrolling, each guard's term and each
    guard set's answer. False when the terms pass :data:`EXHAUSTIVE_MAX_TERMS` or Z3
    gives up.
    """
    if syntactically_exhaustive(guards):
        return True
    budget.tick(STAGE, every=1)
    memo = Proofs() if _cache is None else _cache
    try:
        key = frozenset(guards)
    except TypeError:  # an unhashable guard: prove it without the memo
        key = None
    if key is not None and key in memo.answers:
        return memo.answers[key]
    from .unroll import Unrolling

    try:
        if memo.unrolling is None:
            memo.unrolling = Unrolling(ts, stutter=False, prefix="@exh:", build="encode")
            memo.state = memo.unrolling.state(0)
        u, st = memo.unrolling, memo.state
        terms = []
        for g in guards:
            t = memo.terms.get(g) if key is not None else None
            if t is None:
                t = as_bool(u.enc.expr(g, st.copy()))
                if key is not None:
                    memo.terms[g] = t
            terms.append(t)
    except GravitasError:
        terms = None
    ok = False
    if terms is not None and term_size(terms, EXHAUSTIVE_MAX_TERMS) <= EXHAUSTIVE_MAX_TERMS:
        s = z3.Solver()
        left = budget.remaining()
        ms = EXHAUSTIVE_TIMEOUT_MS if left is None else max(1, min(EXHAUSTIVE_TIMEOUT_MS, int(left * 1000)))
        s.set("timeout", ms)
        s.add(*u.ranges(0), z3.Not(z3.Or(terms)))
        ok = s.check() == z3.unsat
        budget.tick(STAGE, every=1)  # a proof cut short by the run's limit is no answer
    if key is not None:
        memo.answers[key] = ok
    return ok


def grace(timeout: float | None) -> float | None:
    """The budget an engine opens for a run of ``timeout`` s: its own deadlines come first (they answer
    with the incumbent), the budget's ticks stop a stage that does not check them (:func:`timed_out`)."""
    return None if timeout is None else timeout + GRACE_SHARE * timeout + GRACE_SECONDS


#: the budget of :func:`grace`: this share of the timeout and these seconds past it
GRACE_SHARE, GRACE_SECONDS = 0.05, 0.25


def timed_out(text: str, engine: str, exc: budget.LimitReached, seconds: float, timeout: float | None = None,
              ) -> CheckResult:
    """The INCONCLUSIVE answer of an engine stopped by its budget after ``seconds`` of CPU (the stage named)."""
    where = exc.where or STAGE
    stats = Stats(engine=engine, seconds=seconds, peak_memory_bytes=peak_rss_bytes(), extra={"stage": where})
    why = f"timeout of {timeout} s reached while {where}" if timeout is not None else exc.reason
    return CheckResult(text, Verdict.INCONCLUSIVE, stats, reason=f"time limit: {why}")


def is_blocks(system) -> bool:
    """True for a large-block system."""
    return isinstance(system, BlockSystem)
