"""Minimal conflicts from Z3's native unsat cores, one assumption literal per goal.

Z3 reports, for an unsatisfiable query under assumptions, a subset of the
assumed goal literals that is still unsatisfiable: an unsat core, small but
not necessarily minimal. :func:`core_conflict` shrinks it to a *minimal*
unsatisfiable core by deletion: drop one goal, ask again; while it stays
unsatisfiable, continue from the (often smaller) new core Z3 returns, else
keep the goal. Every goal left is then necessary, so each proper subset is
achievable. Goals of ``background`` are assumed throughout and never part of
the answer; the cases are those of :func:`~.minimise.minimal_conflict`
(empty conflict when the background alone is unachievable, ``None`` when
everything is achievable).

Any checker that sets ``last_core`` after a negative answer can be used; the
:class:`~.smt_checker.SmtChecker` does.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import InternalError, PreconditionError
from .checker import Checker, conflict_by


def core_conflict(checker: Checker, goals: Iterable[str], background: Iterable[str] = ()) -> frozenset[str] | None:
    """A minimal subset of ``goals`` unachievable with ``background``, from unsat cores; or None.

    >>> from gravitas_smt.goals.checker import Answer
    >>> from gravitas_smt.goals.goal import Goal, GoalSet
    >>> from gravitas_smt.lang.ast import TRUE
    >>> class Loose(Checker):   # {a, b} conflict; reports every assumed goal as its core
    ...     def query(self, names):
    ...         ok = not {"a", "b"} <= names
    ...         self.last_core = None if ok else names
    ...         return Answer(ok, () if ok else None)
    >>> sorted(core_conflict(Loose(GoalSet(tuple(Goal(n, TRUE) for n in "abcd"))), "abcd"))
    ['a', 'b']
    """
    return conflict_by(_shrunk, checker, goals, background)


def _shrunk(checker: Checker, asked: Iterable[str], background: frozenset[str]) -> frozenset[str]:
    """The last (unachievable) query's core, shrunk until every goal in it is necessary."""
    return _deletion(checker, _core(checker, asked, background), background)


def _deletion(checker: Checker, core: frozenset[str], background: frozenset[str]) -> frozenset[str]:
    """Shrink an unachievable ``core`` until every goal in it is necessary."""
    for g in checker.goals.ordered(core):
        if g not in core:  # already dropped by a smaller core
            continue
        if not checker.achievable(core - {g}, background):
            core = _core(checker, core - {g}, background)
    return core


def _core(checker: Checker, asked: Iterable[str], background: frozenset[str]) -> frozenset[str]:
    core = getattr(checker, "last_core", None)
    if core is None:
        raise PreconditionError("core_conflict", f"{type(checker).__name__} does not report unsat cores")
    core = frozenset(core) - background
    if not core <= frozenset(asked):
        raise InternalError(f"the unsat core names goals that were not assumed: {sorted(core - frozenset(asked))}")
    return core


def shrink_core(checker: Checker, seed: tuple[str, ...], background: frozenset[str]) -> frozenset[str]:
    """A MARCO ``shrink`` by unsat cores (the seed must be unachievable with an achievable background)."""
    if checker.achievable(seed, background):
        raise PreconditionError("shrink_core", "the seed must be unachievable")
    return _shrunk(checker, seed, background)


__all__ = ["core_conflict", "shrink_core"]
