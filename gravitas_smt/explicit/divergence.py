"""``divergencefree``: no reachable cycle of tau steps (an infinite internal computation)."""

from __future__ import annotations

import time

from ..result import CheckResult, Verdict
from ..ts.system import TAU, System
from .store import Limits, state_graph


def divergence_free(system: System, text: str = "divergencefree", limits: Limits | None = None):
    """VALID when no tau cycle is reachable; else the trace to it and the cycle (all ``tau``).

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout
    >>> from gravitas_smt.lang.interp import Env
    >>> lay = Layout([])
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"), Location("Q")),
    ...                       (Edge(0, 1, "a"), Edge(1, 1, "tau", tau=True)))
    >>> r = divergence_free(ts)
    >>> r.verdict.value, r.witness, r.loop
    ('NOT VALID', ('a',), ('tau',))
    """
    import networkx as nx  # imported here: it is slow to load and only this check needs it

    t0 = time.perf_counter()
    search, stopped = state_graph(system, limits, text, t0)
    if stopped is not None:
        return stopped
    taus = nx.DiGraph()
    taus.add_edges_from((i, j) for i, label, j in search.edges or () if label == TAU)
    entry = None
    for comp in nx.strongly_connected_components(taus):
        n = min(comp)
        if (len(comp) > 1 or taus.has_edge(n, n)) and (entry is None or n < entry[0]):
            entry = (n, comp)
    if entry is None:
        return CheckResult(text, Verdict.VALID, search.stats(since=t0))
    n, comp = entry
    sub = taus.subgraph(comp)
    cycle = min((nx.shortest_path(sub, s, n) for s in sub.successors(n)), key=len)
    return CheckResult(
        text, Verdict.NOT_VALID, search.stats(since=t0), witness=search.store.trace(n), loop=tuple(TAU for _ in cycle)
    )
