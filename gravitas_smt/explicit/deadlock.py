"""``deadlockfree``: no reachable state without a move that has not terminated."""

from __future__ import annotations

from ..result import CheckResult, Verdict
from ..ts.system import System
from .store import LimitHit, Limits, Search


def deadlock_free(system: System, text: str = "deadlockfree", limits: Limits | None = None, order: str = "bfs"):
    """VALID when no deadlock is reachable; else NOT VALID with the (shortest, under BFS) trace to one.

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout
    >>> from gravitas_smt.lang.interp import Env
    >>> lay = Layout([])
    >>> ts = TransitionSystem(lay, Env(lay), (Location("a -> Stop"), Location("Stop")), (Edge(0, 1, "a"),))
    >>> r = deadlock_free(ts)
    >>> r.verdict.value, r.witness
    ('NOT VALID', ('a',))
    """
    search = Search(system, limits, order)
    terminated = system.terminated
    try:
        hit = search.run(lambda i, s, nxt: not nxt and not terminated(s))
    except LimitHit as exc:
        return CheckResult(text, Verdict.INCONCLUSIVE, search.stats(), reason=exc.reason)
    if hit is None:
        return CheckResult(text, Verdict.VALID, search.stats())
    return CheckResult(text, Verdict.NOT_VALID, search.stats(), witness=search.store.trace(hit))
