"""Algorithm 1 of the GRAVITAS paper, ``Minimise(S, S0)``: a minimal conflict with a black-box checker.

The paper's recursion, with ``Achievable`` any :class:`~.checker.Checker`::

    Minimise(S, S0):
        if |S| = 1: return S
        split S into halves S', S''
        if not Achievable(S0 ∧ S'):  return Minimise(S', S0)
        if not Achievable(S0 ∧ S''): return Minimise(S'', S0)
        S'_min  = Minimise(S', S0 ∧ S'')
        S''_min = Minimise(S'', S0 ∧ S'_min)
        return S'_min ∪ S''_min

The second recursive call takes the *minimised* first half as its
background. That makes it QuickXplain (Junker 2004) and correct: with the
unminimised half ``S'`` there instead, the union can be achievable (the
tests show such a case). Why the real one is right, for a monotone oracle
(dropping goals never makes a set harder to reach), given the invariant
``S0`` achievable and ``S0 ∧ S`` not:

* each recursive call receives the same invariant (``S0 ∧ S''`` and
  ``S0 ∧ S'_min ⊆ S0 ∧ S'`` are achievable; ``S0 ∧ S'' ∧ S'`` and, by the first
  call's guarantee, ``S0 ∧ S'_min ∧ S''`` are not);
* the result ``M = S'_min ∪ S''_min`` is not achievable with ``S0`` (second
  call's guarantee), dropping a goal of ``S''_min`` makes it achievable (second
  call's minimality), and dropping a goal ``x`` of ``S'_min`` does too, because
  ``S0 ∧ S'' ∧ (S'_min − x)`` is achievable and ``S''_min ⊆ S''``.

So :func:`minimise` guarantees: given ``S0`` achievable and ``S0 ∧ S`` not, it
returns ``M ⊆ S`` with ``S0 ∧ M`` not achievable and ``S0 ∧ (M − x)``
achievable for every ``x`` in ``M`` (a minimal conflict relative to ``S0``).
``|S| = 1`` is never split again; odd sizes put the extra goal in ``S''``.
The cases the paper leaves open are handled by :func:`minimal_conflict`:
``S0`` already unachievable gives the empty conflict (the background alone
conflicts), an achievable ``S0 ∧ S`` gives ``None`` (there is no conflict).
A checker that cannot decide raises; ``unknown`` is never read as achievable.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from .checker import Checker, conflict_by


def minimise(checker: Checker, s: Sequence[str], s0: Iterable[str] = ()) -> frozenset[str]:
    """``Minimise(S, S0)`` exactly as the paper states it (precondition in the module docstring).

    >>> from gravitas_smt.goals.checker import Answer
    >>> class Pairs(Checker):   # achievable unless it contains both a and b
    ...     def query(self, names):
    ...         return Answer(not {"a", "b"} <= names, () if not {"a", "b"} <= names else None)
    >>> from gravitas_smt.goals.goal import Goal, GoalSet
    >>> from gravitas_smt.lang.ast import TRUE
    >>> c = Pairs(GoalSet(tuple(Goal(n, TRUE) for n in "abcde")))
    >>> sorted(minimise(c, list("abcde")))
    ['a', 'b']
    """
    s = tuple(s)
    s0 = frozenset(s0)
    if len(s) == 0:
        raise ValueError("Minimise needs a non-empty S (S0 ∧ S unachievable, S0 achievable)")
    if len(s) == 1:
        return frozenset(s)
    half = len(s) // 2
    s1, s2 = s[:half], s[half:]
    if not checker.achievable(s1, s0):
        return minimise(checker, s1, s0)
    if not checker.achievable(s2, s0):
        return minimise(checker, s2, s0)
    s1_min = minimise(checker, s1, s0 | frozenset(s2))
    s2_min = minimise(checker, s2, s0 | s1_min)
    return s1_min | s2_min


def minimal_conflict(checker: Checker, s: Iterable[str], s0: Iterable[str] = ()) -> frozenset[str] | None:
    """A minimal subset of ``s`` that cannot be achieved together with ``s0``, or None.

    Checks the cases Algorithm 1 leaves open first (two counted calls):
    ``s0`` alone unachievable gives ``frozenset()``; ``s0 ∧ s`` achievable
    gives ``None`` (:func:`~.checker.conflict_by`). Otherwise the result of :func:`minimise`.
    """
    return conflict_by(minimise, checker, s, s0)


__all__ = ["minimal_conflict", "minimise"]
