"""``nonterminating``: the process can always move on (it never terminates nor deadlocks)."""

from __future__ import annotations

from ..result import CheckResult, Verdict
from ..ts.system import System
from .store import LimitHit, Limits, Search


def nonterminating(system: System, text: str = "nonterminating", limits: Limits | None = None, order: str = "bfs"):
    """NOT VALID with the trace to a reachable state without moves (terminated or deadlocked).

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout
    >>> from gravitas_smt.lang.interp import Env
    >>> lay = Layout([])
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "a"),))
    >>> nonterminating(ts).verdict.value
    'VALID'
    """
    search = Search(system, limits, order)
    try:
        hit = search.run(lambda i, s, nxt: not nxt)
    except LimitHit as exc:
        return CheckResult(text, Verdict.INCONCLUSIVE, search.stats(), reason=exc.reason)
    if hit is None:
        return CheckResult(text, Verdict.VALID, search.stats())
    return CheckResult(text, Verdict.NOT_VALID, search.stats(), witness=search.store.trace(hit))
