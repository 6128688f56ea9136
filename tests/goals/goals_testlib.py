"""Real (not mocked) oracles for the black-box goal algorithms, and brute force to check them.

``PropChecker``: goals are propositional formulas (lang expressions over a few
Boolean variables); a set is achievable when some assignment satisfies all of
them, decided by trying every assignment with the reference interpreter.
``MusChecker``: a monotone oracle given by its minimal conflicts.
"""

from __future__ import annotations

from itertools import combinations, product

from gravitas_smt.goals.goal import Goal, GoalSet
from gravitas_smt.goals.oracle import Answer, Checker
from gravitas_smt.lang.ast import TRUE
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env, evaluate


class PropChecker(Checker):
    engine = "brute-force"

    def __init__(self, goals: GoalSet, variables: tuple[str, ...]) -> None:
        super().__init__(goals)
        self.layout = Layout([VarDecl(v, (False,), is_bool=True) for v in variables])
        self.env = Env(self.layout)
        self.assignments = list(product((False, True), repeat=len(variables)))

    def query(self, names):
        conds = [self.goals[n].condition for n in names]
        for values in self.assignments:
            if all(evaluate(c, self.env, values) for c in conds):
                return Answer(True, tuple(f"{v}={int(x)}" for v, x in zip(self.layout.slots, values)))
        return Answer(False)


class MusChecker(Checker):
    engine = "mus-list"

    def __init__(self, names: str | tuple[str, ...], muses) -> None:
        super().__init__(GoalSet(tuple(Goal(n, TRUE) for n in names)))
        self.muses = [frozenset(m) for m in muses]

    def query(self, names):
        ok = not any(m <= names for m in self.muses)
        return Answer(ok, () if ok else None)


def subsets(names):
    for k in range(len(names) + 1):
        for c in combinations(names, k):
            yield frozenset(c)


def brute_force(checker: Checker, names, background=()):
    """(MUSes, MSSes) by checking every subset."""
    names = tuple(names)
    ok = {s: checker.achievable(s, background) for s in subsets(names)}
    muses = {s for s, a in ok.items() if not a and all(ok[s - {g}] for g in s)}
    msses = {s for s, a in ok.items() if a and all(not ok[s | {g}] for g in names if g not in s)}
    return muses, msses
