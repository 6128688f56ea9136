"""MARCO enumeration against brute force over every subset."""

from __future__ import annotations

from goals_testlib import MusChecker, PropChecker, brute_force
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.goals.enumerate import enumerate_all
from gravitas_smt.goals.goal import Goal, GoalSet
from gravitas_smt.lang.ast import Name
from gravitas_smt.lang.build import conj, disj, neg


def test_everything_achievable_is_one_mss():
    c = MusChecker("abc", [])
    e = enumerate_all(c)
    assert e.muses == () and e.msses == (frozenset("abc"),) and e.mcses == (frozenset(),)


def test_unachievable_background():
    c = MusChecker("abc", [{"a"}])
    e = enumerate_all(c, "bc", background=["a"])
    assert e.muses == (frozenset(),) and e.msses == ()


def test_counts_calls():
    c = MusChecker("abcd", [{"a", "b"}, {"c"}])
    before = c.calls
    e = enumerate_all(c)
    assert e.calls == c.calls - before > 0
    assert set(e.muses) == {frozenset("ab"), frozenset("c")}
    assert set(e.mcses) == {frozenset("ac"), frozenset("bc")}


@settings(max_examples=100, deadline=None)
@given(st.lists(st.frozensets(st.sampled_from("abcde"), min_size=1, max_size=3), max_size=4))
def test_marco_equals_brute_force_on_monotone_oracles(family):
    c = MusChecker("abcde", family)
    muses, msses = brute_force(c, "abcde")
    e = enumerate_all(c)
    assert set(e.muses) == muses and set(e.msses) == msses
    assert len(e.muses) == len(muses) and len(e.msses) == len(msses)


literal = st.tuples(st.sampled_from("pqr"), st.booleans()).map(lambda t: Name(t[0]) if t[1] else neg(t[0]))
clause = st.lists(literal, min_size=1, max_size=2).map(lambda ls: disj(*ls))
formula = st.lists(clause, min_size=1, max_size=2).map(lambda cs: conj(*cs))


@settings(max_examples=60, deadline=None)
@given(st.lists(formula, min_size=1, max_size=5))
def test_marco_equals_brute_force_on_propositional_goals(formulas):
    gs = GoalSet(tuple(Goal(f"g{i}", f) for i, f in enumerate(formulas)))
    c = PropChecker(gs, ("p", "q", "r"))
    muses, msses = brute_force(c, gs.names)
    e = enumerate_all(c)
    assert set(e.muses) == muses and set(e.msses) == msses
