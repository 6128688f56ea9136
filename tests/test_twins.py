"""slow_twin (tests/_twins.py): a twin runs the fast test's property, on its own count of examples.

The properties below are module-level names that do not start with ``test``, so pytest does not
collect them; each test calls them (or their twins) directly.
"""

from __future__ import annotations

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests._twins import slow_twin

_seen: list[int] = []


@pytest.mark.parametrize("limit", [10, 20])
@settings(max_examples=3, deadline=None, database=None)
@given(x=st.integers())
@example(x=-1)
def _counted(limit, x):
    _seen.append(x)


@settings(max_examples=2, deadline=None, database=None)
@given(x=st.integers(0, 10**6))
def _below(limit, x):
    assert x < limit


def test_a_twin_of_a_false_property_fails():
    twin = slow_twin(_below, max_examples=20)
    twin(limit=10**7)  # true for every x drawn
    with pytest.raises(AssertionError):
        twin(limit=5)  # false for most x, and the twin runs it


def test_a_twin_draws_its_own_count_and_runs_the_explicit_examples():
    twin = slow_twin(_counted, max_examples=25)
    _seen.clear()
    twin(limit=10)
    assert len(_seen) == 25 + 1 and _seen[0] == -1  # the @example first, then 25 drawn
    _seen.clear()
    _counted(limit=10)
    assert len(_seen) == 3 + 1  # the fast test is unchanged


def test_a_twin_keeps_the_strategies_marks_and_settings():
    twin = slow_twin(_counted, max_examples=25)
    assert twin.__name__ == "_counted_many"
    assert slow_twin(_counted, max_examples=25, name="test_other").__name__ == "test_other"
    assert twin.hypothesis._given_kwargs == _counted.hypothesis._given_kwargs
    assert [(m.name, m.args) for m in twin.pytestmark] == [("parametrize", ("limit", [10, 20])), ("slow", ())]
    assert [m.name for m in _counted.pytestmark] == ["parametrize"]
    fast, slow = _counted._hypothesis_internal_use_settings, twin._hypothesis_internal_use_settings
    assert (fast.max_examples, slow.max_examples) == (3, 25)
    assert (slow.deadline, slow.database, slow.derandomize) == (fast.deadline, fast.database, fast.derandomize)


def test_slow_twin_refuses_what_is_no_fast_property_test():
    with pytest.raises(TypeError):
        slow_twin(lambda: None, max_examples=5)
    with pytest.raises(ValueError, match="already in the slow tier"):
        slow_twin(slow_twin(_counted, max_examples=25), max_examples=50)
    with pytest.raises(ValueError, match="must draw more"):
        slow_twin(_counted, max_examples=3)
