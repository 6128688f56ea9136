"""Minimal conflicts from Z3's native unsat cores, one assumption literal per goal; the same one every run.

Z3 reports, for an unsatisfiable query under assumptions, a subset of the
assumed goal literals that is still unsatisfiable: an unsat core, small but
not necessarily minimal, and *which* core depends on the solver's history
(the queries before, the order of the assumptions, the hash order of the
names in a fresh process: ``pipeline(4, 2)`` gave three different minimal
cores in four processes). So the core does not choose the answer here.
:func:`core_conflict` is deletion in the goal set's order over every goal
asked: a goal is dropped when the goals left without it stay unachievable,
else kept. That answer is a function of the yes/no answers alone, the same
for any checker that answers the same question, and minimal (a kept goal was
necessary in a superset of the result, so it is necessary in the result).
The cores only make it fast: "is the rest unachievable?" is answered
without a query when a core seen so far lies inside the rest (a superset of
an unachievable set is unachievable), which drops every goal outside the
current core for free; a query is asked only for a goal that every core
seen inside the rest contains (the goals of the current core, as the old
loop, which deleted from Z3's core and so answered by it, asked). Goals
of ``background`` are assumed throughout and never part of the answer; the
cases are those of :func:`~.minimise.minimal_conflict` (empty conflict when
the background alone is unachievable, ``None`` when everything is
achievable).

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
    """Deletion in goal-set order over ``asked``, the last (unachievable) query's goals (module docstring)."""
    return _deletion(checker, checker.goals.ordered(asked), _core(checker, asked, background), background)


def _deletion(
    checker: Checker, asked: tuple[str, ...], core: frozenset[str], background: frozenset[str]
) -> frozenset[str]:
    """Drop each goal of ``asked`` in turn while the rest stays unachievable; ``core``: one unachievable subset."""
    keep = frozenset(asked)
    cores = [core]
    for g in asked:
        rest = keep - {g}
        if any(c <= rest for c in cores):  # the rest holds a known conflict: unachievable, no query
            keep = rest
        elif not checker.achievable(rest, background):
            cores.append(_core(checker, rest, background))
            keep = rest
    return keep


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
