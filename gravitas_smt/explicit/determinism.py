"""``deterministic``: after every visible trace the process accepts every event it may do.

Determinism in the failures sense (Roscoe): the states reachable by a visible
trace (closed under tau steps) form a set S; the process is nondeterministic
when some stable state of S (one without tau steps) refuses an event that
another state of S can do after the same trace, e.g. ``a -> b -> Stop [] a
-> c -> Stop`` after ``a``, or ``b -> Stop <> c -> Stop`` at once. The check
is a subset construction over the explored state graph; ``terminate`` counts
as a visible event. Divergence is left to ``divergencefree``.
"""

from __future__ import annotations

import time
from collections import deque

from ..result import CheckResult, Verdict
from ..ts.system import TAU, System
from .store import Limits, state_graph


def deterministic(system: System, text: str = "deterministic", limits: Limits | None = None):
    """VALID when deterministic; else NOT VALID with the visible trace and the event that may be refused.

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout
    >>> from gravitas_smt.lang.interp import Env
    >>> lay = Layout([])
    >>> locs = tuple(Location(str(i)) for i in range(5))
    >>> ts = TransitionSystem(lay, Env(lay), locs,
    ...     (Edge(0, 1, "a"), Edge(0, 2, "a"), Edge(1, 3, "b"), Edge(2, 4, "c")))
    >>> r = deterministic(ts)
    >>> r.verdict.value, r.witness
    ('NOT VALID', ('a', 'c'))
    """
    t0 = time.perf_counter()
    search, stopped = state_graph(system, limits, text, t0)
    if stopped is not None:
        return stopped
    n = len(search.store)
    out: list[list[tuple[str, int]]] = [[] for _ in range(n)]
    for i, label, j in search.edges or ():
        out[i].append((label, j))

    def closure(seed) -> frozenset[int]:
        seen, todo = set(seed), list(seed)
        while todo:
            i = todo.pop()
            for label, j in out[i]:
                if label == TAU and j not in seen:
                    seen.add(j)
                    todo.append(j)
        return frozenset(seen)

    start = closure([0])
    parent: dict[frozenset, tuple[frozenset | None, str | None]] = {start: (None, None)}
    queue = deque([start])
    while queue:
        s = queue.popleft()
        moves: dict[str, set[int]] = {}
        for i in s:
            for label, j in out[i]:
                if label != TAU:
                    moves.setdefault(label, set()).add(j)
        for i in sorted(s):
            if any(label == TAU for label, _ in out[i]):
                continue
            offered = {label for label, _ in out[i]}
            refused = sorted(set(moves) - offered)
            if refused:
                trace = [refused[0]]
                cur: frozenset | None = s
                while cur is not None:
                    prev, ev = parent[cur]
                    if ev is not None:
                        trace.append(ev)
                    cur = prev
                stats = search.stats(since=t0, search="subsets", subsets=len(parent))
                return CheckResult(text, Verdict.NOT_VALID, stats, witness=tuple(reversed(trace)))
        for label in sorted(moves):
            t = closure(moves[label])
            if t not in parent:
                parent[t] = (s, label)
                queue.append(t)
    return CheckResult(text, Verdict.VALID, search.stats(since=t0, search="subsets", subsets=len(parent)))
