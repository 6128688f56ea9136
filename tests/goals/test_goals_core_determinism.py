"""The core method's conflict is the same every run: deletion in goal-set order, Z3's cores only for speed.

Caught: ``gravitas goals 'pipeline(4, 2)' ... --method core`` printed three different minimal cores in
four fresh processes (``PYTHONHASHSEED`` 0-3), because the answer was shrunk from whatever core Z3 chose.
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
from pathlib import Path

import pytest
from goals_testlib import MusChecker, brute_force, goal_sets, systems
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.goals.checker import Answer, Checker, is_minimal_conflict
from gravitas_smt.goals.cores import core_conflict, shrink_core
from gravitas_smt.goals.minimise import minimal_conflict
from gravitas_smt.goals.smt_checker import SmtChecker
from tests._twins import slow_twin

REPO = Path(__file__).resolve().parents[2]
GOALS = "inspected[1] == 1,inspected[2] == 1,inspected[3] == 1,inspected[4] == 1,sent == 1"


def plain_deletion(checker: Checker, names) -> frozenset[str] | None:
    """The reference: drop each goal in goal-set order while the rest stays unachievable, no cores."""
    keep = frozenset(checker.goals.ordered(names))
    if checker.achievable(keep):
        return None
    for g in checker.goals.ordered(keep):
        if not checker.achievable(keep - {g}):
            keep -= {g}
    return keep


class RandomCores(MusChecker):
    """A monotone oracle (its MUS list) whose unsat core is any conflict inside the query, chosen at random."""

    def __init__(self, names, muses, rng: random.Random, loose: float = 0.5) -> None:
        super().__init__(names, muses)
        self.rng = rng
        self.loose = loose  # the chance that a goal outside the chosen MUS is in the core too
        self.last_core = None

    def query(self, names):
        inside = [m for m in self.muses if m <= names]
        if not inside:
            self.last_core = None
            return Answer(True, ())
        mus = self.rng.choice(inside)
        extra = [n for n in sorted(names - mus) if self.rng.random() < self.loose]  # not always minimal
        self.last_core = mus | frozenset(extra)
        return Answer(False)


_NAMES = "abcdefg"
muses = st.lists(
    st.frozensets(st.sampled_from(_NAMES), min_size=1, max_size=4), min_size=1, max_size=5
)


@settings(max_examples=60, deadline=None)
@given(muses, st.integers(0, 2**32 - 1), st.integers(0, 2**32 - 1))
def test_the_conflict_does_not_depend_on_the_cores(found, seed1, seed2):
    """Whatever cores the oracle reports, the conflict is plain deletion's, and a minimal one."""
    a = core_conflict(RandomCores(_NAMES, found, random.Random(seed1)), _NAMES)
    b = core_conflict(RandomCores(_NAMES, found, random.Random(seed2)), _NAMES)
    truth = MusChecker(_NAMES, found)
    assert a == b == plain_deletion(truth, _NAMES)
    assert is_minimal_conflict(truth, a)
    seed = tuple(sorted(set().union(*found)))
    assert shrink_core(RandomCores(_NAMES, found, random.Random(seed1)), seed, frozenset()) == a


test_the_conflict_does_not_depend_on_the_cores_many = slow_twin(
    test_the_conflict_does_not_depend_on_the_cores, max_examples=300
)


def test_cores_save_queries():
    """Goals outside the known cores are dropped without a query: 7 goals, one pair in conflict."""
    c = RandomCores(_NAMES, [{"f", "g"}], random.Random(0), loose=0.0)
    assert core_conflict(c, _NAMES) == {"f", "g"}
    assert c.calls == 2 + 2  # background, everything; then f and g (a..e go free, inside no query)


@settings(max_examples=15, deadline=None)
@given(systems, goal_sets)
def test_smt_core_is_plain_deletion_and_minimal(system, goals):
    """On random systems, Z3's cores give plain deletion's conflict, a MUS; Minimise's is a MUS too."""
    smt = SmtChecker(system, goals, 4)
    by_core = core_conflict(smt, goals.names)
    assert by_core == plain_deletion(SmtChecker(system, goals, 4), goals.names)
    if by_core is None:
        return
    muses, _ = brute_force(smt, goals.names)
    assert by_core in muses
    assert minimal_conflict(smt, goals.names) in muses


def _goals_json(hash_seed: int, *argv: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONHASHSEED": str(hash_seed)}
    p = subprocess.run(
        [sys.executable, "-m", "gravitas_smt.cli", "goals", *argv, "--format", "json", "--quiet"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=300,
    )
    assert p.returncode in (0, 1), p.stderr
    return json.loads(p.stdout)


@pytest.mark.slow
def test_same_core_in_fresh_processes():
    """The same call in three fresh processes, each with its own hash order, prints one core (the base printed
    ``{inspected[2], inspected[3]}`` with seed 0 and ``{inspected[4], recovered_ok}`` with seed 2); with
    ``--method both`` the same core, verified minimal and cross-checked against Minimise's."""
    pipeline = ("examples/gtn/pipeline.py:pipeline(4, 2)", "--goals", GOALS)
    cores = {json.dumps(_goals_json(seed, *pipeline, "--method", "core")["conflicts"]) for seed in range(3)}
    assert len(cores) == 1, cores
    both = _goals_json(3, *pipeline, "--method", "both")["conflicts"]
    assert json.loads(cores.pop())["core"] == both["core"]
    # plain deletion in goal-set order (the critical recovery goal last) keeps the last goals it can;
    # Minimise prefers the first half: two of the goal set's MUSes
    assert both == {
        "core": ["inspected[4] == 1", "recovered_ok"], "minimise": ["inspected[2] == 1", "inspected[3] == 1"],
    }
