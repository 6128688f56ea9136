"""Engines declare their options; a caller's option that no engine declares is an error.

An engine's options are its keyword-only parameters (``def engine(mission,
level, *, timeout=None, seed=0)``). :func:`check_options` compares what a
caller passes with what the engine declares before the engine runs, so a
misspelt option (``max_sates=10``) is an
:class:`~gravitas_smt.errors.UnknownOptionError` instead of a default silently
taken or a bare ``TypeError``. An engine that takes ``**options`` declares
that it accepts any.

>>> def engine(mission, level, *, timeout=None, seed=0): ...
>>> declared_options(engine)
('timeout', 'seed')
>>> check_options("engine 'x'", engine, {"sed": 1})
Traceback (most recent call last):
...
gravitas_smt.errors.UnknownOptionError: engine 'x' has no option 'sed'; its options: timeout, seed
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

from .errors import OptionError, UnknownOptionError


def declared_options(fn: Callable[..., Any]) -> tuple[str, ...] | None:
    """The keyword-only parameters of ``fn``; None when it takes ``**options`` (any)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return None
    return tuple(p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY)


def check_options(owner: str, fn: Callable[..., Any], options: Mapping[str, Any]) -> None:
    """Raise :class:`~gravitas_smt.errors.UnknownOptionError` for an option ``fn`` does not declare."""
    accepted = declared_options(fn)
    if accepted is None:
        return
    unknown = [k for k in options if k not in accepted]
    if unknown:
        raise UnknownOptionError(owner, unknown, accepted)


def time_limit(name: str, value: float | None) -> float | None:
    """``value`` as a time limit in seconds: None for none (absent or infinite); an :class:`OptionError` naming
    ``name`` unless it is a positive number (NaN compares false with everything, so a NaN limit never fell, or
    fell at once, by engine; ``int(nan * 1000)`` and ``int(inf)`` raised inside the solvers' set-up).

    >>> time_limit("timeout", 2.5), time_limit("timeout", float("inf")), time_limit("timeout", None)
    (2.5, None, None)
    >>> time_limit("--timeout", float("nan"))
    Traceback (most recent call last):
    ...
    gravitas_smt.errors.OptionError: --timeout must be a positive number of seconds, got nan
    """
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise OptionError(f"{name} must be a positive number of seconds, got {value!r}")
    return None if value == float("inf") else value


def state_limit(name: str, value: int | None) -> int | None:
    """``value`` as a limit on explored states: None for none; an :class:`OptionError` naming ``name`` unless it
    is a positive integer (``-1`` had been taken as given and answered "state limit -1 reached", and ``True``
    as a limit of one state).

    >>> state_limit("max_states", 1000), state_limit("max_states", None)
    (1000, None)
    >>> state_limit("max_states", -1)
    Traceback (most recent call last):
    ...
    gravitas_smt.errors.OptionError: max_states must be a positive integer (None: no limit), got -1
    """
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 1):
        raise OptionError(f"{name} must be a positive integer (None: no limit), got {value!r}")
    return value
