"""Issue 12's survey target as one figure: the best project engine's time over CP-SAT's solver time.

Contract: :func:`best_to_solver` gives, per seeded instance, the least time any
project engine took to prove it over CP-SAT's solver time on it; an instance
counts only where CP-SAT proved it and some engine did (callers pass ``None``
for a run that did not prove its answer). The benchmark script
(``experiments/bench_engines.py``) and the README's table
(``experiments/perf_table.py``) both print it through this function, so that
the two cannot disagree on what "at or below CP-SAT's solver time" means.
"""

from __future__ import annotations

import statistics
from collections.abc import Hashable, Iterable, Mapping

#: CP-SAT reports its solver time in steps of 0.1 ms and may report 0: the ratio divides by at least this
SOLVER_FLOOR = 1e-4


def best_to_solver(engines: Mapping[str, Mapping[Hashable, float | None]],
                   solver: Mapping[Hashable, float | None],
                   spent: Mapping[Hashable, float] | None = None) -> dict[Hashable, float]:
    """Per instance: ``min`` over ``engines`` of their seconds over CP-SAT's ``solver`` seconds.

    ``engines``: engine -> instance -> seconds (``None``: not proven); ``solver``: instance ->
    CP-SAT's solver seconds (``None``: not proven). One engine gives that engine's ratios.
    ``spent``: instance -> the solver seconds CP-SAT used on an instance it did *not* prove
    before its limit; its time to prove is more than that, so the ratio given for such an
    instance is an upper bound of the true one (callers say so).

    >>> best_to_solver({"labels": {1: 0.2, 2: None}, "maxsat": {1: 0.5, 2: 3.0}}, {1: 0.1, 2: 1.5, 3: 0.2})
    {1: 2.0, 2: 2.0}
    >>> best_to_solver({"labels": {1: 0.2, 2: 1.0}}, {1: 0.1, 2: None}, spent={2: 20.0})
    {1: 2.0, 2: 0.05}
    """
    out = {}
    for seed, ref in solver.items():
        if ref is None:
            ref = (spent or {}).get(seed)
        if ref is None:
            continue
        mine = [t for runs in engines.values() if (t := runs.get(seed)) is not None]
        if mine:
            out[seed] = min(mine) / max(ref, SOLVER_FLOOR)
    return out


def median_worst(ratios: Iterable[float]) -> tuple[float, float] | None:
    """The median and the largest of ``ratios`` (``None`` for none).

    >>> median_worst([0.5, 2.0, 1.0])
    (1.0, 2.0)
    """
    xs = list(ratios)
    return (statistics.median(xs), max(xs)) if xs else None
