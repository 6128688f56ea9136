"""Real (not mocked) oracles for the black-box goal algorithms, and brute force to check them.

``PropChecker``: goals are propositional formulas (lang expressions over a few
Boolean variables); a set is achievable when some assignment satisfies all of
them, decided by trying every assignment with the reference interpreter.
``MusChecker``: a monotone oracle given by its minimal conflicts.
"""

from __future__ import annotations

from itertools import combinations, product

from gravitas_smt.goals.checker import Answer, Checker
from gravitas_smt.goals.goal import Goal, GoalSet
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
                return Answer(True, tuple(f"{v}={int(x)}" for v, x in zip(self.layout.slots, values, strict=True)))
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


# ------------------------------------------------------- random small systems

from hypothesis import strategies as st  # noqa: E402

from gravitas_smt.lang.ast import Assign, Block, Const, Name  # noqa: E402
from gravitas_smt.lang.build import conj, eq, ge, le, ne  # noqa: E402
from gravitas_smt.ts.system import Edge, Location, TransitionSystem  # noqa: E402

VARS = ("x", "y")


def small_system(edges) -> TransitionSystem:
    """Two variables in 0..3, locations 0..2, edges (src, dst, guard, var, op, amount).

    Each guard also keeps the update inside the range, so no step is faulty (the
    explicit engine reports a faulty step as a model error; the unrolling excludes it).
    """
    layout = Layout([VarDecl("x", (0,), lo=0, hi=3), VarDecl("y", (0,), lo=0, hi=3)])
    out = []
    for i, (src, dst, guard, var, op, amount) in enumerate(edges):
        update = Block((Assign(Name(var), op, Const(amount)),))
        safe = {"=": conj(), "+=": le(Name(var), 3 - amount), "-=": ge(Name(var), amount)}[op]
        out.append(Edge(src, dst, f"e{i}", guard=conj(guard, safe), update=update))
    return TransitionSystem(layout, Env(layout), tuple(Location(f"L{i}") for i in range(3)), tuple(out))


atom = st.builds(
    lambda f, v, c: f(Name(v), c), st.sampled_from([eq, ne, le, ge]), st.sampled_from(VARS), st.integers(0, 3)
)
condition = st.lists(atom, min_size=1, max_size=2).map(lambda xs: conj(*xs))
edge = st.tuples(
    st.integers(0, 2), st.integers(0, 2), condition, st.sampled_from(VARS), st.sampled_from(["=", "+=", "-="]),
    st.integers(0, 2),
)
systems = st.lists(edge, min_size=1, max_size=5).map(small_system)
goal_sets = st.lists(condition, min_size=1, max_size=5).map(
    lambda cs: GoalSet(tuple(Goal(f"g{i}", c) for i, c in enumerate(cs)))
)


def reachable_by_depth(system: TransitionSystem) -> dict:
    """Every reachable state (faulty steps excluded) with its BFS depth."""
    from gravitas_smt.errors import ModelError

    start = system.initial()
    depth = {start: 0}
    frontier = [start]
    while frontier:
        nxt = []
        for s in frontier:
            try:
                succ = list(_safe_successors(system, s, ModelError))
            except ModelError:
                succ = []
            for _, t in succ:
                if t not in depth:
                    depth[t] = depth[s] + 1
                    nxt.append(t)
        frontier = nxt
    return depth


def _safe_successors(system, state, error):
    from gravitas_smt.lang.interp import evaluate, execute

    loc, values = state
    for e in system.outgoing(loc):
        try:
            if evaluate(e.guard, system.env, values):
                new = list(values)
                execute(e.update, system.env, new)
                yield e.label, (e.dst, tuple(new))
        except error:
            continue


class DepthChecker(Checker):
    """Ground truth by exhaustive BFS: achievable within ``horizon`` steps (or ever)."""

    engine = "bfs"

    def __init__(self, system, goals, horizon=None):
        super().__init__(goals, horizon)
        self.depth = reachable_by_depth(system)
        self.env = system.env

    def query(self, names):
        cond = self.goals.condition(names)
        for s, d in self.depth.items():
            if (self.horizon is None or d <= self.horizon) and evaluate(cond, self.env, s[1]):
                return Answer(True, ())
        return Answer(False)
