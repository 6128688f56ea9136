"""Wall-clock bounds for tests that check a time limit is kept, robust to a loaded machine.

A limit is kept on the wall clock (``budget`` and ``deadline`` read it), so these tests time the call on
the wall clock. What a kept limit allows past it is a little *work*: the stage running when the clock
passed it goes on to its next tick, the answer is built and replayed. On a quiet machine that work
takes its CPU seconds of wall time; on a machine loaded k-fold it takes about k times as long, and a
fixed wall bound flaked (at load 16 a 1 s limit answered after 4.4 s, against a bound of 4 s).

So the allowance past the limit is stated in CPU seconds and turned into wall seconds by the share of a
core the call got (its process CPU time over its wall time, measured around the call itself): a call
past its limit by ``over`` wall seconds did about ``over x share`` CPU seconds of work there, and that
must stay within the allowance. A limit that is not kept still fails at any load: the work done past it
is the work of the whole remaining search, whatever share of the machine ran it. The share is floored
(:data:`MIN_SHARE`), so a call that waits instead of working gets at most ``1 / MIN_SHARE`` times the
allowance, and a hard wall cap may be given on top.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

#: the smallest share of a core a call is taken to have had (load 20 on 2 cores is 0.1)
MIN_SHARE = 0.05


@dataclass
class Timed:
    """The wall and process CPU seconds of the block timed by :func:`timed` (set when it ends)."""

    wall: float = 0.0
    cpu: float = 0.0

    @property
    def share(self) -> float:
        """The share of one core the block got, within [MIN_SHARE, 1]."""
        if self.wall <= 0.0:
            return 1.0
        return min(1.0, max(MIN_SHARE, self.cpu / self.wall))

    def kept(self, limit: float, allowance: float, cap: float | None = None) -> bool:
        """The block ended within ``allowance`` CPU seconds of work past ``limit`` (wall seconds), and within
        ``cap`` wall seconds in all when given."""
        over = self.wall - limit
        return over * self.share <= allowance and (cap is None or self.wall <= cap)

    def __str__(self) -> str:
        return f"{self.wall:.2f} s wall, {self.cpu:.2f} s CPU (share {self.share:.2f})"


@contextmanager
def timed() -> Iterator[Timed]:
    """Time a block on the wall clock and in process CPU time: ``with timed() as t: ...``, then ``t.kept(...)``."""
    t = Timed()
    w0, c0 = time.monotonic(), time.process_time()
    try:
        yield t
    finally:
        t.wall, t.cpu = time.monotonic() - w0, time.process_time() - c0
