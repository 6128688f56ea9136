"""Regressions of the seventh user audit (docs/decisions/2026-12-18-user-audit-7.md), one test per defect.

A test marked ``xfail(strict=True, reason="needs patch P<n> ...")`` is a defect in another helper's file: the
record holds the patch, which turns the test into an XPASS (so the marker goes with the patch).
"""

from __future__ import annotations

import json
import time

import pytest

from gravitas_smt.errors import SemanticError
from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

#: a counter that can always be reset: no ranking bound, a recurrence diameter far past goals' MAX_DIAMETER
COUNTER = """var c:{0..5000} = 0;
var d:{0..1} = 0;
P() = [c < 5000] inc{c = c + 1} -> P() [] reset{c = 0} -> P() [] [c == 5] mark{d = 1} -> P();
#define big (c == 4999);
#define marked (d == 1);
#assert P() reaches big;
"""


def _goals_of_the_counter(capsys, tmp_path, *options: str) -> tuple[int, str, str, float]:
    """``goals counter.csp --goals big,marked --horizon 5000 --core-timeout 1 OPTIONS``: (code, out, err, seconds)."""
    f = tmp_path / "counter.csp"
    f.write_text(COUNTER)
    t0 = time.monotonic()
    code, out, err = run(capsys, "goals", str(f), "--goals", "big,marked", "--horizon", "5000", "--core-timeout", "1",
                         *options)
    return code, out, err, time.monotonic() - t0


def test_core_timeout_covers_the_core_methods_unrolling(capsys, tmp_path):
    # R1. before: `goals counter.csp --horizon 5000 --method core --core-timeout 1` built Z3's unrolling of 5000
    # steps (and searched the recurrence diameter) outside the limit: still running at 100 s
    code, out, err, seconds = _goals_of_the_counter(capsys, tmp_path, "--method", "core")
    assert seconds < 30 and code == 1 and "Traceback" not in err and out == ""
    assert "the core method did not decide within 1 s (its Z3 unrolling and completeness bound still being built" \
        in err


def test_core_timeout_under_method_both_leaves_minimise_its_answer(capsys, tmp_path):
    # R1, the default --method both: the core's build past its time is "not decided", minimise and selection answer
    code, out, _, seconds = _goals_of_the_counter(capsys, tmp_path, "--format", "json")
    d = json.loads(out)
    assert seconds < 40 and code == 0 and d["achievable"] and d["conflicts"] == {"minimise": None}
    assert d["undecided"]["core"].startswith("not decided within 1 s (its Z3 unrolling and completeness bound")
    assert d["engines"] == {"core": "smt", "minimise": "explicit"} and d["calls"]["core"] == 0
    assert d["selection"]["status"] == "feasible"  # within 5000 steps: no completeness bound


def test_the_recurrence_diameters_query_keeps_the_open_budget(monkeypatch):
    # R1's remainder: under `goals case-study.json --method core --core-timeout 2` the recurrence diameter's query
    # (one Z3 check: 5-6 s of CPU, 20 s wall at load 14) ran on past the limit: 18-22 s wall, as Z3 is not stopped
    # by the budget's ticks. The query must get the budget's time left as its Z3 timeout (checked on a small model:
    # which timeout the solver is given, not how long it takes on a loaded machine).
    import z3

    from gravitas_smt import budget
    from gravitas_smt.csp import load_model
    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.encode.bounds import loop_free_bound

    model = load_model(EXAMPLES / "csp" / "coins.csp")
    ts = build_system(model, model.assertions[0].process)
    given = []
    real_set = z3.Solver.set

    def record(self, *args, **kw):
        if args and args[0] == "timeout":
            given.append(args[1])
        return real_set(self, *args, **kw)

    monkeypatch.setattr(z3.Solver, "set", record)
    with budget.limited(timeout=30.0):
        loop_free_bound(ts, 3)
    assert given and all(0 < ms <= 30_000 for ms in given)
    given.clear()
    loop_free_bound(ts, 3)  # no budget, no timeout asked: Z3's own
    assert given == []


def _gtn(tmp_path, body: str) -> str:
    f = tmp_path / "g.toml"
    f.write_text('format = "gravitas-gtn/1"\nroot = "main"\n' + body + """
[[variables]]
name = "d"
init = 0
lo = 0
hi = 1

[[tasks]]
name = "a"
guard = "d == 0"
effect = "d = 1;"
consumes = { energy = 4 }
reward = 9

[[tasks]]
name = "main"
subtasks = ["a"]
""")
    return str(f)


ENERGY = '[[resources]]\nname = "energy"\ninitial = 10\n'


@pytest.mark.parametrize("body, says", [
    (ENERGY + '[[resources]]\nname = "energy"\ninitial = 5\n',
     "g.toml: resources[1].name: 'energy' is declared twice (resources[0] too)"),
    ('[[variables]]\nname = "energy"\ninit = 3\n' + ENERGY,
     "g.toml: variables[0].init: 3, but resource 'energy' launches with 10"),
    ('[[resources]]\nname = "en ergy"\ninitial = 10\n',
     "g.toml: resources[0].name: 'en ergy' is not a CSP# identifier"),
    ('objective = "lamda"\n' + ENERGY, "g.toml: objective: 'lamda' is not among the variables (d)"),
])
def test_a_gtn_files_resources_and_objective_are_checked_as_its_fields(capsys, tmp_path, body, says):
    # R3. before: "resource 'energy': variable starts at 10, launch amount is 5" for a resource given twice, the same
    # for a variable declared with another init (no field named), "variable 'en ergy'" for a resource's name, and
    # a misspelt objective silently a new variable: plan optimal, Λ 5, the declared objective never read
    code, out, err = run(capsys, "plan", _gtn(tmp_path, body))
    assert code == 2 and out == "" and "Traceback" not in err
    assert says in err


def test_a_declared_objective_other_than_lambda_is_planned(capsys, tmp_path):
    body = 'objective = "score"\n[[variables]]\nname = "score"\ninit = 0\n' + ENERGY
    code, out, _ = run(capsys, "plan", _gtn(tmp_path, body), "--format", "json")
    assert code == 0 and json.loads(out)["lambda"] == 5


def test_the_gtn_names_a_resource_given_twice_and_its_launch_amounts():
    # R3 in Python: before, two Resource("energy", ...) of 10 and 5 said "variable starts at 10, launch amount is 5"
    from gravitas_smt.gtn import Resource, make_gtn, make_task

    tasks = [make_task("a", consumes={"energy": 4}, reward=9), make_task("main", subtasks=["a"])]
    with pytest.raises(SemanticError, match=r"resource 'energy' is declared twice \(launch amounts 10 and 5\)"):
        make_gtn(tasks, "main", resources=[Resource("energy", 10), Resource("energy", 5)])
    with pytest.raises(SemanticError, match=r"resource 'energy' is declared twice \(both launching with 10\)"):
        make_gtn(tasks, "main", resources=[Resource("energy", 10), Resource("energy", 10)])


def test_a_renamed_objective_that_no_task_changes_is_refused():
    # R3: objective "scor" beside a variable `score` the effects raise: before, planned as a constant 0, "optimal"
    # (make_gtn declares an objective it does not find; P2 refuses that earlier, so the GTN is built directly here)
    from gravitas_smt.gtn import GTN, make_gtn, make_task
    from gravitas_smt.lang.decl import VarDecl

    tasks = [make_task("a", guard="score == 0", effect="score = 5;"), make_task("main", subtasks=["a"])]
    decls = (VarDecl("score", (0,)), VarDecl("scor", (0,)))
    with pytest.raises(SemanticError, match=r"the objective 'scor' is never changed.*misspelt\? the other variables: "
                                            r"score"):
        GTN(tasks, "main", decls, objective="scor")
    assert GTN(tasks, "main", decls, objective="score").objective == "score"
    make_gtn(tasks, "main", [VarDecl("score", (0,))])  # Lambda, the default, may stay constant: any plan will do


def test_make_gtn_refuses_an_undeclared_objective_other_than_lambda():
    # R3: make_gtn(objective="lamda") with rewards: a new variable `lamda` took the rewards, a declared Lambda stayed 0
    from gravitas_smt.gtn import make_gtn, make_task
    from gravitas_smt.lang.decl import VarDecl

    tasks = [make_task("a", reward=3), make_task("main", subtasks=["a"])]
    with pytest.raises(SemanticError, match="the objective 'lamda' is not among the variables"):
        make_gtn(tasks, "main", [VarDecl("Lambda", (0,))], objective="lamda")


@pytest.mark.parametrize("command", [
    ["simulate", str(EXAMPLES / "worlds" / "case-study.json"), "--seed", "1", "--out", "{blocker}/run"],
    ["simulate", str(EXAMPLES / "worlds" / "case-study.json"), "--seed", "1", "--out", "{blocker}/a/run"],
    ["plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--out", "{blocker}/a/r.json"],
    ["mission", "generate", "--areas", "3", "--seed", "1", "--out", "{blocker}/a/m.json"],
])
def test_an_output_path_through_a_file_names_that_file(capsys, tmp_path, command):
    # R4. before: `simulate W --out FILE/run` said "FILE/run: File exists", `plan --out FILE/a/r.json` "Not a
    # directory"; now every writer says which part of the path is a file (io.make_folder), before any work
    blocker = tmp_path / "notes.txt"
    blocker.write_text("x")
    t0 = time.monotonic()
    code, out, err = run(capsys, *[c.replace("{blocker}", str(blocker)) for c in command])
    assert code == 2 and out == "" and "Traceback" not in err
    assert f"{blocker} is a file, not a folder" in err
    assert blocker.read_text() == "x" and time.monotonic() - t0 < 30


def _pipeline(n: int, seed: int):
    from gravitas_smt.gtn.load import load_gtn

    return load_gtn(f"{EXAMPLES / 'gtn' / 'pipeline.py'}:pipeline({n}, {seed})")


@pytest.mark.parametrize("engine, patch", [
    ("smt", "P3"),
    ("maxsat", "P4"),
    ("explicit", None),
    ("heuristic", None),
])
def test_plan_gtn_keeps_its_time_limit_on_a_large_gtn(engine, patch):
    # R5. `plan 'pipeline.py:pipeline(30, 1)' --timeout 2` (a wall-clock limit): smt answered after 38-97 s (window
    # dominance's analysis, the step ranges and the search's encoding built without a look at the clock), maxsat
    # after 6-26 s (its encoding's invariants before any check of the limit), at load 15; explicit and heuristic
    # kept it
    from gravitas_smt.gtn_plan import plan_gtn
    from tests._clock import timed

    gtn = _pipeline(30, 1)
    with timed() as took:
        r = plan_gtn(gtn, engine=engine, timeout=2.0)
    # within 2.5 CPU seconds of work past the limit (4.5 s wall quiet); with the patches 1.8-2.0 s (before: 6-26 s
    # maxsat, 38-97 s smt)
    assert took.kept(2.0, allowance=2.5, cap=60.0), str(took)
    assert r.status.value in ("feasible", "unknown") and (r.plan is None or r.lambda_ is not None)
