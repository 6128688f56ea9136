"""The run's time and size budget, visible to every stage from the first moment.

``--timeout`` and ``--max-states`` must hold while a model is parsed, its
arrays initialised, its process compiled and its Büchi automaton built, not
only in the search: a replication over 10^8 indices or a formula of 200
chained ``U`` can spend minutes before the first state is stored. A caller
opens a budget with :func:`limited`; long loops of any stage call :func:`tick`
(cheap: it reads the clock every few hundred calls) and :func:`count` for
sizes that stand for states; both raise :class:`LimitReached`, which the
caller turns into an INCONCLUSIVE answer with what was done. Without an open
budget they never raise. Budgets are per thread: a budget opened in one thread
never stops the work of another (``plan()`` may run in a worker thread), and
no signal or timer is involved, so any thread can open one.

>>> with limited(timeout=0.0):
...     try:
...         tick("parsing", every=1)
...     except LimitReached as exc:
...         print(exc.reason)
timeout of 0.0 s reached while parsing
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass


class LimitReached(Exception):
    """A budget ran out; ``reason`` says which limit and in which stage, ``where`` the stage (the time limit's)."""

    def __init__(self, reason: str, where: str | None = None) -> None:
        self.reason = reason
        self.where = where
        super().__init__(reason)


@dataclass(slots=True)
class _Budget:
    deadline: float | None
    timeout: float | None
    max_states: int | None
    calls: int = 0


class _Stacks(threading.local):
    def __init__(self) -> None:
        self.budgets: list[_Budget] = []


_local = _Stacks()
#: budgets open in all threads: while none is, :func:`tick` returns at once, with no thread-local lookup
_open = 0
_open_lock = threading.Lock()


@contextmanager
def limited(timeout: float | None = None, max_states: int | None = None) -> Iterator[None]:
    """Within the block, :func:`tick` and :func:`count` enforce these limits (None: no limit)."""
    deadline = time.perf_counter() + timeout if timeout is not None else None
    stack = _local.budgets
    if stack:  # an inner budget never outlasts the outer one
        outer = stack[-1]
        if outer.deadline is not None and (deadline is None or outer.deadline < deadline):
            deadline, timeout = outer.deadline, outer.timeout
        if outer.max_states is not None and (max_states is None or outer.max_states < max_states):
            max_states = outer.max_states
    global _open
    stack.append(_Budget(deadline, timeout, max_states))
    with _open_lock:
        _open += 1
    try:
        yield
    finally:
        stack.pop()
        with _open_lock:
            _open -= 1


def remaining() -> float | None:
    """Seconds left in the innermost budget (None: no time limit)."""
    stack = _local.budgets
    if not stack or stack[-1].deadline is None:
        return None
    return max(stack[-1].deadline - time.perf_counter(), 0.0)


def exhausted(margin: float = 0.01) -> bool:
    """Whether the innermost budget has a time limit and at most ``margin`` seconds of it are left: a Z3
    ``unknown`` then is the run's limit (Z3 got the time left as its timeout), not a give-up of the query's own."""
    left = remaining()
    return left is not None and left <= margin


def query_ms(where: str, default_ms: int) -> int:
    """A Z3 query's timeout in ms under the innermost budget: ``default_ms``, lowered to the time left.

    Z3 is not interrupted by :func:`tick`, so a query started near the deadline would run its whole
    timeout past it. Raises :class:`LimitReached` (naming ``where``) when no time is left at all.
    """
    left = remaining()
    if left is None:
        return default_ms
    tick(where, every=1)
    return max(1, min(default_ms, int(left * 1000)))


def tick(where: str, every: int = 256) -> None:
    """Raise :class:`LimitReached` when the time is up (the clock is read every ``every`` calls)."""
    if not _open:
        return
    stack = _local.budgets
    if not stack:
        return
    b = stack[-1]
    b.calls += 1
    if b.deadline is None or b.calls % every:
        return
    if time.perf_counter() > b.deadline:
        raise LimitReached(f"timeout of {b.timeout} s reached while {where}", where)


def count(n: int, what: str) -> None:
    """Raise :class:`LimitReached` when ``n`` items of ``what`` (each one a state or more) pass the state limit."""
    stack = _local.budgets
    if stack and stack[-1].max_states is not None and n > stack[-1].max_states:
        raise LimitReached(f"state limit {stack[-1].max_states} reached ({n} {what})")
