"""The Goals Manager: goal consistency, minimal conflicts, enumeration and goal selection.

The Python API is :mod:`.manager` (``consistent``, ``minimal_conflicts``,
``select_goals``, ``enumerate_goals``); the algorithms take any
:class:`~.checker.Checker` as a black box: :mod:`.minimise` (the paper's
Algorithm 1), :mod:`.cores` (Z3 unsat cores), :mod:`.enumerate` (MARCO),
:mod:`.select` (max Λ subject to the critical goals). The oracles are
:mod:`.explicit_checker` and :mod:`.smt_checker`; the latter asks Z3 on the
goals' slice of the system (:mod:`gravitas_smt.encode.slicing`) with per-step
value ranges (:mod:`gravitas_smt.encode.ranges`) that let Z3's finite-domain
solver take the unrolling.
"""

from .goal import Goal, GoalSet
from .manager import consistent, enumerate_goals, minimal_conflicts, select_goals

__all__ = ["Goal", "GoalSet", "consistent", "enumerate_goals", "minimal_conflicts", "select_goals"]
