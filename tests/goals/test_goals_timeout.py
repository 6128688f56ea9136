"""``gravitas goals --timeout S`` and ``timeout=`` of the Goals Manager's API: the whole command keeps the limit.

The slow model is the pipeline family at 14 segments, one seed: its default run (both methods, the
explicit search of every state, the completeness bound, goal selection) takes 20 s and more of wall time on
the shared machine (docs/decisions/2026-12-18-goals-timeout.md). Under ``--timeout 1`` every method answers
within the limit plus a generous margin for the loaded machine, says the time limit stopped it, claims
nothing it did not prove and exits 1, as ``check`` answers INCONCLUSIVE. A run that finishes within its
limit answers exactly as without one.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st
from test_goals_random_csp import conditions, models

from gravitas_smt import budget
from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.goals.manager import minimal_conflicts, problem_of, select_goals
from gravitas_smt.result import Status

SLOW = str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(14, 1)"
REPORT = str(EXAMPLES / "goals" / "report.csp")
PIPE4 = str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(4, 0)"
PIPE4_GOALS = "inspected[1] == 1,inspected[2] == 1,inspected[3] == 1,inspected[4] == 1,sent == 1"
#: the wall margin over the limit: the machine is shared by several test runs at once
MARGIN = 4.0


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _slow_problem():
    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn.pipeline import gtn_model_and_names

    gtn = load_gtn(SLOW)
    model, _ = gtn_model_and_names(gtn)
    return model, list(gtn.goals), list(gtn.critical)


@pytest.mark.parametrize("method", ["both", "minimise", "core"])
def test_the_limit_holds_for_each_method(capsys, method):
    t = time.monotonic()
    code, out, err = run(capsys, "goals", SLOW, "--method", method, "--timeout", "1", "--quiet", "--format", "json")
    assert time.monotonic() - t < 1 + MARGIN
    assert code == 1 and "Traceback" not in err
    d = json.loads(out)
    assert d["status"] == "limit" and d["limit"].startswith("timeout of 1.0 s reached while")
    assert d["timeout"] == 1.0
    assert d["selection"]["status"] == "unknown" and d["selection"]["plan"] is None
    for m in d["engines"]:  # nothing claimed that was not proven: a method stopped is undecided
        assert (m in d["conflicts"]) != (m in d["undecided"])
    if d["achievable"] is None:
        assert not d["conflicts"]


def test_the_text_says_what_stopped_and_what_is_not_proven(capsys):
    t = time.monotonic()
    code, out, _ = run(capsys, "goals", SLOW, "--timeout", "1", "--quiet")
    assert time.monotonic() - t < 1 + MARGIN and code == 1
    assert "time limit: timeout of 1.0 s reached while" in out
    assert "not proven:" in out and "optimal" not in out and "pursue:" not in out
    # past the GTN's load (on a loaded machine the limit can fall in it: "nothing decided ... any goal selection")
    assert "the goal selection (no goal set is chosen as the best)" in out or "any goal selection" in out


def test_the_api_keeps_the_limit():
    model, goals, critical = _slow_problem()
    for method in ("both", "minimise", "core"):
        t = time.monotonic()
        r = minimal_conflicts(model, goals, critical=critical, method=method, timeout=1.0)
        assert time.monotonic() - t < 1 + MARGIN
        assert r.limit is not None and r.limit.startswith("timeout of 1.0 s reached while")
        assert set(r.undecided) | set(r.conflicts) == set(r.engines)
    t = time.monotonic()
    s = select_goals(model, goals, critical=critical, timeout=1.0)
    assert time.monotonic() - t < 1 + MARGIN
    assert s.status is Status.UNKNOWN and s.plan is None and "timeout of 1.0 s reached" in s.reason


def test_the_command_limit_wins_over_a_larger_core_timeout():
    """``--core-timeout 60 --timeout 1``: the smaller holds, and the core is stopped by the run's limit (the
    problem built before, so that the limit falls in the core's own work)."""
    model, goals, critical = _slow_problem()
    problem = problem_of(model, goals, critical=critical)
    t = time.monotonic()
    r = minimal_conflicts(problem, method="core", core_timeout=60.0, timeout=1.0)
    assert time.monotonic() - t < 1 + MARGIN
    assert r.limit is not None and r.achievable is None and "the time limit stopped it" in r.undecided["core"]
    t = time.monotonic()
    r = minimal_conflicts(problem, method="both", core_timeout=60.0, timeout=1.0)
    assert time.monotonic() - t < 1 + MARGIN and r.limit is not None and "core" not in r.conflicts


@pytest.mark.parametrize("value", ["nan", "-1", "0", "-0.5"])
def test_bad_timeouts_are_exit_2(capsys, value):
    code, out, err = run(capsys, "goals", REPORT, "--goals", "goalCompleteSurvey", "--timeout", value)
    assert code == 2 and out == "" and "Traceback" not in err
    assert f"--timeout must be a positive number of seconds, got {float(value)}" in err


def _without_core_calls(report: dict) -> dict:
    """A report without the core method's call count: its unsat cores only make it fast (goals/cores.py) and
    move with the Z3 terms the process made before, limit or not (the conflict it finds does not)."""
    report["calls"].pop("core", None)
    return report


@pytest.mark.parametrize("argv", [
    (REPORT, "--goals", "goalCompleteSurvey,hvContact == 0"),
    (REPORT, "--goals", "goalCompleteSurvey,hvContact == 0", "--method", "minimise", "--enumerate"),
    pytest.param((PIPE4, "--goals", PIPE4_GOALS), marks=pytest.mark.slow),  # 20 s: the core's proofs, four runs
    (PIPE4, "--goals", PIPE4_GOALS, "--method", "minimise"),
])
def test_a_run_within_its_limit_answers_as_without_one(capsys, argv):
    import re

    code, out, _ = run(capsys, "goals", *argv, "--format", "json")
    limited_code, limited_out, _ = run(capsys, "goals", *argv, "--format", "json", "--timeout", "600")
    free, limited = json.loads(out), json.loads(limited_out)
    assert limited["status"] == free["status"] == "complete" and limited["limit"] is free["limit"] is None
    assert limited["timeout"] == 600 and free["timeout"] is None
    del limited["timeout"], free["timeout"]
    assert _without_core_calls(limited) == _without_core_calls(free) and limited_code == code
    code, text, _ = run(capsys, "goals", *argv)
    limited_code, limited_text, _ = run(capsys, "goals", *argv, "--timeout", "600")
    core_calls = re.compile(r"(minimal conflict \(core, smt\): .*)\[\d+ checker calls\]")
    assert (limited_code, core_calls.sub(r"\1", limited_text)) == (code, core_calls.sub(r"\1", text))
    if "--method" in argv:  # no core method: the text byte for byte
        assert limited_text == text


@pytest.mark.slow  # 70 s: Z3 Optimize's selection, in two fresh processes
def test_a_run_on_the_smt_engine_within_its_limit_answers_as_without_one():
    """In fresh processes: Z3 Optimize picks among plans of equal Λ by its luck, which moves with the Z3
    terms the process made before (a second run in one process may pick another, with or without a limit)."""
    import os
    import subprocess
    import sys

    argv = [sys.executable, "-m", "gravitas_smt", "goals", PIPE4, "--goals", PIPE4_GOALS, "--engine", "smt",
            "--method", "minimise", "--format", "json"]
    env = {**os.environ, "PYTHONPATH": str(EXAMPLES.parent)}
    free, limited = (subprocess.run(argv + extra, capture_output=True, text=True, env=env, check=False)
                     for extra in ([], ["--timeout", "600"]))
    assert free.returncode == limited.returncode == 1
    a, b = json.loads(free.stdout), json.loads(limited.stdout)
    assert (a.pop("timeout"), b.pop("timeout")) == (None, 600) and a == b and a["status"] == "complete"


@settings(max_examples=15, deadline=None)
@given(models(), st.lists(conditions, min_size=2, max_size=4, unique=True))
def test_random_models_answer_the_same_under_a_limit_they_meet(text, goals):
    """Exactly the same report, but for the core method's calls: its unsat cores, which only make it fast
    (goals/cores.py), move with the Z3 terms the process made before, limit or not."""
    from dataclasses import replace

    m = parse_model(text)
    free = minimal_conflicts(m, goals, method="minimise")
    limited = minimal_conflicts(m, goals, method="minimise", timeout=600)
    assert limited == free and limited.limit is None
    free = minimal_conflicts(m, goals, method="both")
    limited = minimal_conflicts(m, goals, method="both", timeout=600)
    assert limited.limit is None and limited.conflicts == free.conflicts
    same = {"calls": {"minimise": free.calls["minimise"]}, "decided": {"minimise": free.decided["minimise"]}}
    assert replace(limited, calls={"minimise": limited.calls["minimise"]},
                   decided={"minimise": limited.decided["minimise"]}) == replace(free, **same)
    assert select_goals(m, goals, timeout=600) == select_goals(m, goals)


def test_a_cached_checker_does_not_keep_the_limit_it_was_built_under():
    """A problem's checkers are built once (``Problem.checker``): one built under a limit answers later
    calls without it, and a build a limit stopped leaves nothing behind."""
    model, goals, critical = _slow_problem()
    problem = problem_of(model, goals, critical=critical)
    r = minimal_conflicts(problem, method="minimise", timeout=0.2)
    assert r.limit is not None and not problem._checkers  # the stopped search was not cached
    small = problem_of(parse_model(Path(REPORT).read_text()), ["goalCompleteSurvey", "hvContact == 0"])
    with budget.limited(60):
        smt = small.checker("smt")
        smt.achievable(["goalCompleteSurvey"])
    from gravitas_smt.goals.smt_checker import NO_TIMEOUT_MS

    assert small.checker("smt") is smt and smt._timeout_ms(frozenset()) == NO_TIMEOUT_MS
    assert minimal_conflicts(small, method="both") == minimal_conflicts(small, method="both", timeout=600)


def test_optimize_stopped_by_the_limit_gives_its_best_model_only_as_feasible(monkeypatch):
    """Z3 Optimize that holds a model when the run's limit falls: the plan, replayed, as ``feasible`` (here
    Optimize is made to answer ``unknown`` after finding the optimum, past the deadline: the model is real)."""
    import z3

    problem = problem_of(parse_model(Path(REPORT).read_text()), ["goalCompleteSurvey", "hvContact == 0"])
    free = select_goals(problem, engine="smt")
    real = z3.Optimize.check

    def late(self, *assumptions):
        real(self, *assumptions)
        time.sleep(max(budget.remaining() or 0.0, 0.0) + 0.05)
        return z3.unknown

    monkeypatch.setattr(z3.Optimize, "check", late)
    s = select_goals(problem, engine="smt", timeout=0.5)
    assert s.status is Status.FEASIBLE and "not proven optimal" in s.reason and s.reason.startswith("time limit: ")
    assert (s.chosen, s.value, s.plan) == (free.chosen, free.value, free.plan)

    def empty(self, *assumptions):  # no model at all: unknown, no plan
        time.sleep(max(budget.remaining() or 0.0, 0.0) + 0.05)
        return z3.unknown

    monkeypatch.setattr(z3.Optimize, "check", empty)
    s = select_goals(problem, engine="smt", timeout=0.5)
    assert s.status is Status.UNKNOWN and s.plan is None
