"""A time limit that falls inside the survey smt's prefix tree answers the best plan found so far.

The limit is a count of the tree's nodes here, not seconds (no wall clock in tests): a
:class:`~gravitas_smt.deadline.Deadline` whose check fails after ``n`` checks, passed to one
:func:`prefix_tree` call of the engine. The tree checks its deadline once a node, so the limit falls
right after the node where the tree met a better plan than the start; the answer must be that plan
(replayed by :func:`gravitas_smt.planning.plan`), ``feasible``, never ``optimal``, with an upper bound on
Λ that the oracle's optimum does not exceed. On its own, a stopped tree's best plan must be the last
it had met by then, in the order of the full tree.
"""

from __future__ import annotations

import pytest
from oracle import oracle

from gravitas_smt.deadline import NEVER, Deadline, TimeUp
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.planning import plan
from gravitas_smt.result import Status
from gravitas_smt.survey import smt
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import FIRST_LABELS, LabelSearch
from gravitas_smt.survey.walk_tree import TreeStopped, prefix_tree

# missions whose start plan the prefix tree raises (found by a scan of generate_mission's seeds)
RAISED = [(1, 10, 8), (1, 9, 0), (2, 6, 0), (2, 6, 21)]


class _Checks(Deadline):
    """A deadline that falls at its ``n + 1``-th check: a limit in tree nodes."""

    def __init__(self, n: int) -> None:
        super().__init__(None)
        self.n = n

    def check(self) -> None:
        self.n -= 1
        if self.n < 0:
            raise TimeUp("time limit of 600 s reached")


def _trees(monkeypatch, limit: tuple[int, int] | None = None) -> list:
    """Record every tree the engine grows; ``limit``: (call, n) gives that call a deadline of ``n`` checks."""
    grown = []

    def recorded(*args, **kw):
        if limit is not None and len(grown) == limit[0]:
            kw["deadline"] = _Checks(limit[1])
        try:
            tree = prefix_tree(*args, **kw)
        except TreeStopped as stop:
            grown.append(stop.tree)
            raise
        grown.append(tree)
        return tree

    monkeypatch.setattr(smt, "prefix_tree", recorded)
    return grown


@pytest.mark.parametrize(("level", "n", "seed"), RAISED)
def test_a_limit_inside_the_tree_answers_the_plan_the_tree_found(monkeypatch, level, n, seed):
    m = generate_mission(n, seed)
    _, value, _ = oracle(m, level)
    trees = _trees(monkeypatch)
    full = plan(m, level, engine="smt", timeout=600)
    start = full.stats.extra["incumbent"]
    assert full.status is Status.OPTIMAL and full.lambda_ == value and start < value
    call = next(k for k, t in enumerate(trees) if t.raised)
    expanded, raised = trees[call].raised[0]
    assert raised > start

    trees = _trees(monkeypatch, (call, expanded))  # the limit falls at the node after the first raise
    r = plan(m, level, engine="smt", timeout=600)
    assert trees[call].best is not None and trees[call].best[2] == raised
    assert r.status is Status.FEASIBLE and r.lambda_ == raised  # plan() replayed it on the model
    assert "reached in the prefix tree" in r.reason and "the prefix tree, replayed" in r.reason
    bound = r.stats.extra["lambda_upper_bound"]
    assert bound >= value and f"proves lambda <= {bound}" in r.reason


@pytest.mark.parametrize(("level", "n", "seed"), RAISED[:2])
def test_a_limit_before_the_tree_met_a_better_plan_answers_the_start(monkeypatch, level, n, seed):
    m = generate_mission(n, seed)
    _, value, _ = oracle(m, level)
    trees = _trees(monkeypatch)
    start = plan(m, level, engine="smt", timeout=600).stats.extra["incumbent"]
    call = next(k for k, t in enumerate(trees) if t.raised)
    _trees(monkeypatch, (call, 0))
    r = plan(m, level, engine="smt", timeout=600)
    assert r.status is Status.FEASIBLE and r.lambda_ == start < value
    assert "reached in the prefix tree" in r.reason and r.stats.extra["lambda_upper_bound"] >= value


@pytest.mark.parametrize(("level", "n", "seed"), RAISED)
def test_a_stopped_tree_keeps_what_the_full_tree_had_met_by_then(level, n, seed):
    prob = decision_problem(generate_mission(n, seed), level)
    s = LabelSearch(prob)
    first = s.run(NEVER, limit=FIRST_LABELS)
    low = (first.lambda_ or 0) - 1000  # far below: the tree raises it several times
    full = prefix_tree(s, None, low, prob.horizon, 10**6, improve=True)
    assert full.raised and full.best[2] == full.raised[-1][1] == oracle(prob.mission, level)[1]
    for k in sorted({0, 1, *(e for e, _ in full.raised), *(e + 1 for e, _ in full.raised), full.expanded - 1}):
        with pytest.raises(TreeStopped) as stop:
            prefix_tree(s, None, low, prob.horizon, 10**6, improve=True, deadline=_Checks(k))
        tree = stop.value.tree
        assert tree.expanded == k and tree.raised == [r for r in full.raised if r[0] <= k]
        assert (tree.best is None) == (not tree.raised)
        if tree.best is not None:
            assert tree.best[2] == tree.raised[-1][1]
