"""The command line's numeric options, checked before any work starts.

A user types ``--timeout 0``, ``-1``, ``nan`` or ``1e309`` as easily as ``30``;
each must be an answer (exit 2 naming the flag and the value) or a limit that
means what it says, never a Python exception from deep inside a solver
(``int(nan * 1000)``) or a run that silently has no limit (NaN compares false
with everything). A timeout is a positive number of seconds, ``inf`` (or a
number too large for a float) meaning no limit; counts and seeds are integers
from a stated minimum (numpy's generators take no negative seed).

>>> seconds("--timeout", 2.5), seconds("--timeout", float("inf")), seconds("--timeout", None)
(2.5, None, None)
>>> seconds("--timeout", 0.0)
Traceback (most recent call last):
...
gravitas_smt.errors.OptionError: --timeout must be a positive number of seconds, got 0.0
>>> at_least("--seed", -1, 0)
Traceback (most recent call last):
...
gravitas_smt.errors.OptionError: --seed must be an integer of at least 0, got -1
"""

from __future__ import annotations

from ..errors import OptionError
from ..options import time_limit


def seconds(flag: str, value: float | None) -> float | None:
    """``value`` as a time limit: None for no limit (absent or infinite); exit 2 unless positive (NaN too)."""
    return time_limit(flag, value)


def at_least(flag: str, value: int | None, minimum: int) -> int | None:
    """``value`` unchanged when it is at least ``minimum`` (or absent); exit 2 otherwise."""
    if value is not None and value < minimum:
        raise OptionError(f"{flag} must be an integer of at least {minimum}, got {value}")
    return value
