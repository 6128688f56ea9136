"""The incremental cap of the large-block system keeps the very locations the recount did (ts/blocks.py).

``_cap_blowup`` updates the tails of the eliminated locations a round at a
time instead of recounting them. The oracle here is the recount it replaced
(one location kept per round, every count from scratch, the blocks and their
parts, until both fit their caps): on random acyclic
eliminated sets with small caps, and on the bundled models and the corpus's
grid models, both keep the same locations, so the block systems are the same
edge for edge.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import load_model
from gravitas_smt.encode.query import compile_query
from gravitas_smt.lang.decl import Layout
from gravitas_smt.lang.interp import Env
from gravitas_smt.ts import blocks
from gravitas_smt.ts.blocks import large_blocks, read_names, syntactically_exhaustive
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin

REPO = Path(__file__).resolve().parents[2]
BUNDLED = sorted((REPO / "examples" / "csp").glob("*.csp")) + [
    REPO / "examples" / "gtn" / "auv_survey.csp", REPO / "examples" / "goals" / "report.csp",
    REPO / "tests" / "encode" / "data" / "grid_walk.csp"]
#: corpus models (relative to the corpus) whose ``reaches`` compiles, the largest of each kind; return_home's
#: recount takes half a minute
CORPUS = ["omar-thompson+3806ICT_Final_Assignment/pat/return_home.csp",
          "omar-thompson+3806ICT_Final_Assignment/pat/validator.csp",
          "omar-thompson+3806ICT_Final_Assignment/pat/collect_survivors.csp",
          "thiago-amaral+3806ict-assignment/pat/return_home.csp",
          "GamerNato+2022-3806ICT-Group-Assignment/Code/Part2.csp",
          "mellic03+3806ICT-a3planner/pat/rescue.csp"]


def recount(ts: TransitionSystem, elim: set[int]) -> None:
    """The cap by recounts: every round recounts every location's tails and their lengths and keeps the one with the
    most tails, until the blocks and their parts fit."""
    cap = max(blocks.BLOWUP * len(ts.edges), blocks.MIN_CAP)
    parts_cap = max(blocks.PARTS_BLOWUP * len(ts.edges), blocks.MIN_CAP)
    while True:
        tails: dict[int, int] = {}
        for loc in sorted(elim):
            _count(ts, elim, loc, tails)
        total = sum(1 if ts.edges[i].dst not in elim else tails[ts.edges[i].dst]
                    for loc in range(len(ts.locations)) if loc not in elim for i in ts.out[loc])
        if (total <= cap and parts(ts, elim) <= parts_cap) or not elim:
            return
        elim.discard(max(elim, key=lambda v: (tails[v], -v)))


def parts(ts: TransitionSystem, elim: set[int]) -> int:
    """The blocks' parts summed, by enumerating every tail from every kept location."""
    def tail_lengths(loc: int):  # the length of every tail from loc (eliminated)
        for i in ts.out[loc]:
            d = ts.edges[i].dst
            if d in elim:
                yield from (1 + n for n in tail_lengths(d))
            else:
                yield 1

    return sum(1 if ts.edges[i].dst not in elim else sum(1 + n for n in tail_lengths(ts.edges[i].dst))
               for loc in range(len(ts.locations)) if loc not in elim for i in ts.out[loc])


def _count(ts: TransitionSystem, elim: set[int], loc: int, tails: dict[int, int]) -> int:
    if loc not in tails:
        tails[loc] = sum(1 if ts.edges[i].dst not in elim else _count(ts, elim, ts.edges[i].dst, tails)
                         for i in ts.out[loc])
    return tails[loc]


@st.composite
def dags(draw):
    """A system and an acyclic set of eliminated locations with an edge out of each (as the cap gets them)."""
    n = draw(st.integers(2, 14))
    elim = set(draw(st.sets(st.integers(1, n - 1), max_size=n - 1)))
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=40))
    # eliminated -> eliminated edges only forwards (by number): acyclic; the rest anywhere
    edges = [(s, d) for s, d in pairs if not (s in elim and d in elim and d <= s)]
    for v in elim:
        if not any(s == v for s, _ in edges):
            edges.append((v, draw(st.sampled_from(sorted(set(range(n)) - elim) or [0]))))
    lay = Layout([])
    ts = TransitionSystem(lay, Env(lay), tuple(Location(f"L{i}") for i in range(n)),
                          tuple(Edge(s, d, "tau", tau=True) for s, d in edges))
    return ts, elim, draw(st.integers(0, 3)), draw(st.integers(0, 3)), draw(st.integers(0, 60))


@settings(max_examples=300, deadline=None)
@given(dags())
def test_the_incremental_cap_keeps_what_the_recount_keeps(case):
    ts, elim, blowup, parts_blowup, min_cap = case
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(blocks, "BLOWUP", blowup)
        mp.setattr(blocks, "PARTS_BLOWUP", parts_blowup)
        mp.setattr(blocks, "MIN_CAP", min_cap)
        new, old = set(elim), set(elim)
        blocks._cap_blowup(ts, new)
        recount(ts, old)
    assert new == old
    assert not new or parts(ts, new) <= max(parts_blowup * len(ts.edges), min_cap)


test_the_incremental_cap_keeps_what_the_recount_keeps_many = slow_twin(
    test_the_incremental_cap_keeps_what_the_recount_keeps, max_examples=3000)


def _same_blocks(path: Path, monkeypatch) -> None:
    model = load_model(path)
    for i, a in enumerate(model.assertions):
        if a.kind.value != "reaches":
            continue
        q = compile_query(model, a)
        obs = read_names(q.goal) | (read_names(q.objective) if q.objective is not None else set())
        new = large_blocks(q.ts, obs, exhaustive=syntactically_exhaustive)
        with monkeypatch.context() as mp:
            mp.setattr(blocks, "_cap_blowup", recount)
            old = large_blocks(q.ts, obs, exhaustive=syntactically_exhaustive)
        assert new.eliminated == old.eliminated, (path.name, i)
        assert new.edges == old.edges, (path.name, i)


# grid_walk (the dearest, the same path as the others) in the slow tier
@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.name == "grid_walk.csp" else p
                                  for p in BUNDLED], ids=lambda p: p.name)
def test_bundled_models_get_the_same_blocks(path, monkeypatch):
    _same_blocks(path, monkeypatch)


@pytest.mark.slow
@pytest.mark.parametrize("rel", CORPUS)
def test_corpus_models_get_the_same_blocks(corpus_dir, rel, monkeypatch):
    _same_blocks(corpus_dir / rel, monkeypatch)
