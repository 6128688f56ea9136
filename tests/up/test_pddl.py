"""``gravitas plan DOMAIN.pddl PROBLEM.pddl``: the framework's reader, integer retyping, validation, exit codes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from unified_planning.shortcuts import OneshotPlanner, PlanValidator, get_environment

from gravitas_smt.cli import main
from gravitas_smt.errors import OptionError, UnsupportedError
from gravitas_smt.up import MISSING, register, require
from gravitas_smt.up.pddl import PDDLError, integer_problem, plan_for, read_pddl

PDDL = Path(__file__).parent / "pddl"
ROVER = str(PDDL / "rover-domain.pddl")
SURVEY = (str(PDDL / "survey-domain.pddl"), str(PDDL / "survey-problem.pddl"))

get_environment().credits_stream = None
register()


def plan_json(capsys, *argv) -> tuple[int, dict]:
    code = main(["plan", *argv, "--format", "json"])
    return code, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_rover_min_cost(capsys, engine):
    code, r = plan_json(capsys, ROVER, str(PDDL / "rover-cost.pddl"), "--engine", engine)
    assert code == 0 and r["status"] == "optimal" and r["metric"] == "cost"
    # any optimal plan: the smt engine's complete-horizon search may add a free `look`
    moves = [a for a in r["plan"] if a.startswith("(move")]
    assert moves == ["(move a b)", "(move b c)"] and r["plan"][-1] == "(look c)" and r["value"] == 7
    assert r["validated"].endswith("VALID") and r["replayed"]


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_rover_max_reward_back_home(capsys, engine):
    code, r = plan_json(capsys, ROVER, str(PDDL / "rover-reward.pddl"), "--engine", engine)
    # 10 energy: a -> b -> a (6) sees a and b (1 + 2); c (5) is 7 away and no way back
    assert code == 0 and r["status"] == "optimal" and r["value"] == 3


@pytest.mark.slow  # a few seconds: the fast tier keeps its cheaper twins
def test_survey_as_pddl_oversubscription(capsys):
    answers = {}
    for engine in ("explicit", "smt"):
        code, r = plan_json(capsys, *SURVEY, "--engine", engine)
        assert code == 0 and r["status"] == "optimal"
        answers[engine] = r["value"]
        assert "(survey c)" not in r["plan"]  # c (9) is 7 away: out and back is 15 > 14
    assert answers == {"explicit": 9, "smt": 9}


def test_text_output_names_the_checks(capsys):
    assert main(["plan", *SURVEY]) == 0
    out = capsys.readouterr().out
    assert "optimal" in out and "replayed on the transition system: ok" in out
    assert "validated by sequential_plan_validator on the problem as read: VALID" in out


def test_plan_of_the_retyped_problem_validates_on_the_problem_as_read():
    original = read_pddl(*SURVEY)
    assert "REAL_FLUENTS" in original.kind.features
    problem = integer_problem(original)
    assert "REAL_FLUENTS" not in problem.kind.features and "INT_FLUENTS" in problem.kind.features
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(problem)
    mine = plan_for(original, r.plan)
    with PlanValidator(problem_kind=original.kind) as v:
        checked = v.validate(original, mine)
    assert checked.status.name == "VALID" and checked.metric_evaluations[original.quality_metrics[0]] == 9


def test_undefined_static_values_make_an_action_inapplicable(capsys):
    # rover-cost.pddl has no (dist a c): move a c must not be taken even though there is no road check on it
    original = read_pddl(ROVER, PDDL / "rover-cost.pddl")
    assert "UNDEFINED_INITIAL_NUMERIC" in original.kind.features
    problem = integer_problem(original)
    assert "UNDEFINED_INITIAL_NUMERIC" not in problem.kind.features
    with OneshotPlanner(name="gravitas") as planner:
        r = planner.solve(problem)
    assert all(str(a) != "move(a, c)" for a in r.plan.actions)


def test_non_integer_numbers_are_rejected(capsys):
    with pytest.raises(UnsupportedError, match="non-integer number 21/2"):
        integer_problem(read_pddl(ROVER, PDDL / "real-problem.pddl"))
    assert main(["plan", ROVER, str(PDDL / "real-problem.pddl")]) == 2
    assert "non-integer" in capsys.readouterr().err


def test_bad_pddl_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.pddl"
    bad.write_text("(define (domain broken) (:action", encoding="utf-8")
    assert main(["plan", str(bad), str(PDDL / "rover-cost.pddl")]) == 2
    err = capsys.readouterr().err
    assert "PDDL reader rejects it" in err and "Traceback" not in err
    with pytest.raises(PDDLError):
        read_pddl(bad, PDDL / "rover-cost.pddl")
    assert main(["plan", ROVER, str(tmp_path / "missing.pddl")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["plan", ROVER]) == 2  # one .pddl file: a problem is missing
    assert "two files" in capsys.readouterr().err
    assert main(["plan", ROVER, str(PDDL / "rover-cost.pddl"), "--engine", "maxsat"]) == 2
    assert not list(tmp_path.glob("*.json"))


def test_out_writes_the_report(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["plan", *SURVEY, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["value"] == 9


def test_mission_plan_still_needs_a_level(capsys):
    assert main(["plan", str(Path(__file__).parents[2] / "examples" / "missions" / "case-study.json")]) == 2
    assert "--level" in capsys.readouterr().err


def test_without_the_framework_the_message_says_install_the_extra(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "unified_planning", None)  # import now raises ImportError
    with pytest.raises(OptionError, match=r"install the \[up\] extra"):
        require()
    assert main(["plan", *SURVEY]) == 2
    assert MISSING in capsys.readouterr().err


def test_enhsp_agrees_on_the_minimum_cost():
    """Where ENHSP is installed (up-enhsp and a Java runtime), its optimal cost is this engine's."""
    pytest.importorskip("up_enhsp")
    original = read_pddl(ROVER, PDDL / "rover-cost.pddl")
    with OneshotPlanner(name="enhsp-opt") as peer:
        theirs = peer.solve(original)
    with OneshotPlanner(name="gravitas") as planner:
        mine = planner.solve(integer_problem(original))
    assert theirs.status.name == mine.status.name == "SOLVED_OPTIMALLY"
    assert len(theirs.plan.actions) == len(mine.plan.actions) == 3
    assert mine.metrics["value"] == "7"


@pytest.mark.parametrize(
    "extra",
    [("--level", "2"), ("--horizon", "3"), ("--no-warm-start",), ("--no-dominance",), ("--no-certificate",),
     ("--no-branch-and-bound",), ("--reference", "smt"), ("--timeout", "-1"), ("--timeout", "nan"), ("--timeout", "0")],
)
def test_an_option_pddl_does_not_use_is_exit_2(capsys, extra):
    """Audit 2: these were accepted and silently ignored (``--timeout nan``: no limit at all)."""
    code = main(["plan", ROVER, str(PDDL / "rover-cost.pddl"), *extra])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and extra[0].replace("--no-b", "--[no-]b") in err and "Traceback" not in err


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_an_optimal_pddl_plan_says_how_it_was_proven(capsys, engine):
    """Audit 2: ``optimal`` was printed with no word of the proof (smt: a bare ``horizon: 1``)."""
    code, r = plan_json(capsys, ROVER, str(PDDL / "rover-reward.pddl"), "--engine", engine)
    assert code == 0 and r["status"] == "optimal" and r["proof"]
    assert main(["plan", ROVER, str(PDDL / "rover-reward.pddl"), "--engine", engine]) == 0
    assert f"proof: {r['proof']}" in capsys.readouterr().out
