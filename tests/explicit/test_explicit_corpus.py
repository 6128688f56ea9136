"""The explicit engine against PAT's own saved outputs in the corpus (../shared/corpus/pat).

Where PAT's output is saved, the verdict and the witness length must agree
with it, and the visited states are reported beside PAT's (printed with
``pytest -s``). The corpus README warns that the robot assignments rewrote
their world files at run time, so a saved output may belong to another world
than the one stored: each such case is an explained expectation below, not a
silent skip.
"""

from __future__ import annotations

import ast
import re

import pytest

from gravitas_smt.api import check
from gravitas_smt.csp import load_model
from gravitas_smt.errors import ModelError
from gravitas_smt.result import Verdict


def pat_output(path) -> dict:
    """The fields of one saved PAT verification output."""
    text = path.read_text(encoding="utf-8-sig")
    verdict = re.search(r"is (VALID|NOT valid|NEITHER PROVED NOR DISPROVED)", text).group(1)
    trace = re.search(r"^<(init.*)>\s*$", text, re.M)
    return {
        "assertion": re.search(r"Assertion: (.*)", text).group(1).strip(),
        "verdict": verdict,
        "witness": trace.group(1).split(" -> ")[1:] if trace else None,
        "engine": re.search(r"Search Engine: (.*)", text).group(1).strip(),
        "states": int(re.search(r"Visited States:(\d+)", text).group(1)),
        "transitions": int(re.search(r"Total Transitions:(\d+)", text).group(1)),
    }


def ours(model_path, assertion_text: str, **options):
    model = load_model(model_path)
    a = next(a for a in model.assertions if a.text == assertion_text)
    return check(model, a, **options)


def test_thiago_return_home_matches_pat_exactly(corpus_dir):
    folder = corpus_dir / "thiago-amaral+3806ict-assignment" / "pat"
    pat = pat_output(folder / "pat_output.txt")
    assert "Breadth First Search" in pat["engine"]
    r = ours(folder / "return_home.csp", pat["assertion"])
    print(f"\n{pat['assertion']}: states {r.stats.states} (PAT {pat['states']}), "
          f"transitions {r.stats.transitions} (PAT {pat['transitions']})")
    assert r.verdict is Verdict.VALID and pat["verdict"] == "VALID"
    assert len(r.witness) == len(pat["witness"]) == 10
    assert list(r.witness) == pat["witness"]
    # the same world as PAT's: even the exploration agrees state for state
    assert (r.stats.states, r.stats.transitions) == (pat["states"], pat["transitions"]) == (20201, 39345)


def test_omar_validator_matches_pat(corpus_dir):
    folder = corpus_dir / "omar-thompson+3806ICT_Final_Assignment" / "pat"
    pat = pat_output(folder / "pat_output.txt")
    assert "Depth First Search" in pat["engine"]
    r = ours(folder / "validator.csp", pat["assertion"], search="dfs")
    print(f"\n{pat['assertion']}: states {r.stats.states} (PAT {pat['states']})")
    assert r.verdict is Verdict.VALID and pat["verdict"] == "VALID"
    assert r.witness == () and pat["witness"] == []
    assert r.stats.states == pat["states"] == 1


def test_jfernando_return_home_is_an_error_as_in_pat(corpus_dir):
    """PAT answered NEITHER PROVED NOR DISPROVED with 0 visited states (and 618 transitions):
    its exploration stopped on an error. In the stored world robot 0 stands in the last
    column, and the guard of MoveRightIfVisitedWeightedByHome (path.csp line 111) reads
    world[xpos[i]][ypos[i]+1] without checking the column: the index is out of bounds while
    the initial state's steps are computed, so we report that model error with an empty trace.
    (PAT's 618 transitions would be the steps it generated before the exception.)"""
    folder = corpus_dir / "jfernando02+3806ict_assignment_3" / "pat"
    pat = pat_output(folder / "pat_output.txt")
    assert pat["verdict"] == "NEITHER PROVED NOR DISPROVED" and pat["states"] == 0
    with pytest.raises(ModelError, match="out of bounds") as err:
        ours(folder / "return_home.csp", pat["assertion"])
    assert err.value.span is not None and err.value.span.line == 111
    assert err.value.trace == ()


def test_mellic_output_is_empty(corpus_dir):
    """mellic03's pat/out.txt is empty: there is no PAT answer to compare with."""
    assert (corpus_dir / "mellic03+3806ICT-a3planner" / "pat" / "out.txt").read_text() == ""


def test_gamernato_results_belong_to_other_worlds(corpus_dir):
    """Results.txt lists 30 traces PAT returned during the robot's runs, one per maze; the
    stored mazes were rewritten afterwards with the robot's last position, next to the goal
    (mazesoriginal/ keeps the first positions, without the processes). So PAT's lengths (1 to
    131 moves) cannot be reproduced on the stored worlds: we check instead that every stored
    maze is answered VALID with a shortest witness of at most one move, and that PAT's traces
    are move sequences over the same four events."""
    folder = corpus_dir / "GamerNato+2022-3806ICT-Group-Assignment"
    results = [ast.literal_eval("(" + line + ")") for line in (folder / "Results.txt").read_text().split("\n") if line.strip()]
    assert len(results) == 30 and all(ok for _, ok in results)
    assert {m for trace, _ in results for m in trace} <= {"up", "down", "left", "right"}
    pat_lengths = sorted(len(t) for t, _ in results)
    lengths = []
    for maze in sorted((folder / "mazes").glob("*.csp")):
        model = load_model(maze)
        r = check(model, 0)
        assert r.verdict is Verdict.VALID
        lengths.append(len(r.witness))
    print(f"\nGamerNato: our witness lengths {sorted(lengths)}; PAT's (other worlds) {pat_lengths}")
    assert max(lengths) <= 1 < max(pat_lengths)


GRID_MODELS = [
    ("GamerNato+2022-3806ICT-Group-Assignment/Code/Part2.csp", 0, Verdict.VALID, 12),
    ("GamerNato+2022-3806ICT-Group-Assignment/Code/Part2.csp", 1, Verdict.VALID, 12),
    ("jfernando02+3806ict_assignment_3/pat/explore.csp", 0, Verdict.VALID, 6),
    ("jfernando02+3806ict_assignment_3/pat/collect_survivors.csp", 0, Verdict.VALID, 0),
    ("thiago-amaral+3806ict-assignment/pat/collect_survivors.csp", 0, Verdict.VALID, 0),
    ("omar-thompson+3806ICT_Final_Assignment/pat/validator.csp", 0, Verdict.VALID, 0),
    ("omar-thompson+3806ICT_Final_Assignment/pat/return_home.csp", 0, Verdict.VALID, 0),
    ("mellic03+3806ICT-a3planner/pat/rescue.csp", 0, Verdict.VALID, 0),
    ("mellic03+3806ICT-a3planner/pat/search.csp", 0, Verdict.VALID, 0),
    ("mellic03+3806ICT-a3planner/pat/target.csp", 0, Verdict.VALID, 0),
]


@pytest.mark.parametrize(
    "path,index,verdict,length",
    [  # return_home is the largest (20,201 states, 10 s here), then explore: the slow tier checks them
        pytest.param(*m, marks=[pytest.mark.slow] if "return_home" in m[0] or "explore" in m[0] else [],
                     id=f"{m[0]}#{m[1] + 1}")
        for m in GRID_MODELS
    ],
)
def test_grid_planning_models_answered_within_default_limits(corpus_dir, path, index, verdict, length):
    model = load_model(corpus_dir / path)
    r = check(model, index)
    assert r.verdict is verdict
    assert len(r.witness) == length


@pytest.mark.slow
def test_omar_collect_survivors_is_answered_within_the_default_budget(corpus_dir):
    """About 1.2 million states: no plan reaches the goal (PAT's output for it is not saved).

    Counted without dominance pruning, which would store fewer (the same verdict: tests/explicit/test_dominance.py).
    """
    model = load_model(corpus_dir / "omar-thompson+3806ICT_Final_Assignment/pat/collect_survivors.csp")
    r = check(model, 0, dominance=False)
    print(f"\ncollect_survivors: {r.verdict.value}, {r.stats.states} states, {r.stats.seconds:.1f} s")
    assert r.verdict is Verdict.NOT_VALID and r.stats.states > 1_000_000
