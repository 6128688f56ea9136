"""Slow many-example twins of fast property tests, made from the fast test itself.

The fast tier runs a property test on a few examples; the slow tier (`-m slow`) runs the same
property on more. ``slow_twin(test_x, max_examples=N)`` is that twin: the same body, strategies,
``@example`` cases, ``parametrize`` marks and settings as ``test_x``, but ``max_examples=N`` and
``@pytest.mark.slow``. Bind it to a module-level name (pytest collects it under that name)::

    test_x_many = slow_twin(test_x, max_examples=40)

so a change to the fast test's strategies or body reaches its twin, which a copied decorator
stack did not guarantee. It reads three attributes Hypothesis sets on a ``@given`` test (the
handle's strategies, the settings, the explicit examples); ``tests/test_twins.py`` checks them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import given, settings


def slow_twin(test: Callable[..., Any], *, max_examples: int, name: str | None = None) -> Callable[..., Any]:
    """A slow-tier copy of the ``@given`` test ``test`` that draws ``max_examples`` examples.

    ``name`` is the twin's ``__name__`` (Hypothesis's reports use it); by default ``test``'s name
    with ``_many`` after it. Refuses a test that is not a Hypothesis test, one that is already
    slow, and a count that is not larger than the fast test's.
    """
    handle = getattr(test, "hypothesis", None)
    if not getattr(test, "is_hypothesis_test", False) or handle is None:
        raise TypeError(f"slow_twin: {test!r} is not a @given test")
    marks = list(getattr(test, "pytestmark", []))
    if any(m.name == "slow" for m in marks):
        raise ValueError(f"slow_twin: {test.__name__} is already in the slow tier")
    fast = test._hypothesis_internal_use_settings
    if max_examples <= fast.max_examples:
        raise ValueError(
            f"slow_twin: {test.__name__} already draws {fast.max_examples} examples;"
            f" its twin must draw more, not {max_examples}"
        )
    inner = handle.inner_test

    def body(*args: Any, **kwargs: Any) -> Any:
        return inner(*args, **kwargs)

    body.__name__ = body.__qualname__ = name or f"{test.__name__}_many"
    body.__module__ = test.__module__
    body.__doc__ = inner.__doc__
    # the signature (fixtures, parametrized and drawn arguments) and the source location are the fast test's
    body.__wrapped__ = inner  # type: ignore[attr-defined]
    twin = settings(fast, max_examples=max_examples)(given(**handle._given_kwargs)(body))
    twin.hypothesis_explicit_examples = list(getattr(test, "hypothesis_explicit_examples", ()))
    twin.pytestmark = marks
    return pytest.mark.slow(twin)
