"""The large-block system's proofs and the encoding keep the run's time limit (the third audit's hang).

``data/grid_walk.csp`` is a walk on an 8x8 grid in the style of a PAT
student model (``return_home.csp``): its choices compile to 731 locations
and 14,826 edges, whose large blocks took minutes past ``--timeout``.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import z3

from gravitas_smt import budget
from gravitas_smt.api import check, load_model
from gravitas_smt.encode import blocks
from gravitas_smt.encode.blocks import derive, exhaustive
from gravitas_smt.encode.query import compile_query
from gravitas_smt.lang.ast import Binary, Const, Name, Op
from gravitas_smt.result import Verdict
from tests._clock import timed

GRID = Path(__file__).parent / "data" / "grid_walk.csp"


@pytest.fixture(scope="module")
def grid():
    return load_model(GRID)


# maxsat refuses this model once its blocks are derived (the objective's block update is no single += ), which a
# quiet machine reaches within 1 s since the blocks' cap weighs their size: its limit is set below that
@pytest.mark.parametrize("engine, timeout", [("smt", 1.0), ("maxsat", 0.1)])
def test_the_engines_answer_at_the_time_limit_naming_the_stage(grid, engine, timeout):
    with timed() as took:
        r = check(grid, 0, engine=engine, timeout=timeout)
    assert r.verdict is Verdict.INCONCLUSIVE
    assert r.reason.startswith(f"time limit: timeout of {timeout} s reached while ")
    assert r.stats.extra["stage"] in r.reason
    # within 10 CPU seconds of work past the limit (10 s wall quiet); before: minutes
    assert took.kept(timeout, allowance=10.0, cap=120.0), str(took)


def test_derive_ticks_the_open_budget(grid):
    q = compile_query(grid, grid.assertions[0])
    with budget.limited(0.0), pytest.raises(budget.LimitReached):
        derive(q.ts, [q.goal, q.objective], blocks=True)


def test_each_guard_set_is_proven_once(grid, monkeypatch):
    q = compile_query(grid, grid.assertions[0])
    x = Name("x")
    guards = [Binary(Op.LT, x, Const(3)), Binary(Op.GE, x, Const(3))]
    cache = blocks.Proofs()
    assert exhaustive(q.ts, guards, cache)
    calls = []
    monkeypatch.setattr(z3, "Solver", lambda: calls.append(1))  # a second proof would call it
    assert exhaustive(q.ts, list(reversed(guards)), cache)
    assert not calls


def test_guards_past_the_size_bound_are_not_proven_exhaustive(grid, monkeypatch):
    q = compile_query(grid, grid.assertions[0])
    wall = Binary(Op.EQ, _cell(), Const(2))  # world[x][y]: an If chain over the cells
    guards = [wall, Binary(Op.NE, _cell(), Const(2))]
    assert exhaustive(q.ts, guards, blocks.Proofs())
    monkeypatch.setattr(blocks, "EXHAUSTIVE_MAX_TERMS", 3)
    assert not exhaustive(q.ts, guards, blocks.Proofs())


def _cell():
    from gravitas_smt.lang.ast import Index

    return Index(Index(Name("world"), Name("x")), Name("y"))
