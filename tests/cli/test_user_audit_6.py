"""Regressions of the sixth user audit (docs/decisions/2026-12-18-user-audit-6.md), one test per defect."""

from __future__ import annotations

import json
import time

import pytest

from tests._clock import timed
from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

TWO = str(EXAMPLES / "gtn" / "two_tasks.toml")

#: a Python GTN whose function spins for 30 s (its own ``except Exception`` in the loop) before it returns one
SLOW = '''import time
from gravitas_smt.gtn import make_gtn, make_task

def mission():
    t0 = time.monotonic()
    while time.monotonic() - t0 < 30:
        try:
            sum(range(1000))
        except Exception:
            pass
    return make_gtn([make_task("a", reward=1), make_task("main", subtasks=["a"], ordered=True)], "main")
'''


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_the_time_limit_covers_the_loading_of_a_python_gtn(capsys, tmp_path, fmt):
    # before: `plan slow.py --timeout 1` ran the file's 30 s, then planned with a fresh second: "optimal", exit 0
    f = tmp_path / "slow.py"
    f.write_text(SLOW)
    with timed() as took:
        code, out, err = run(capsys, "plan", str(f), "--timeout", "1", "--format", fmt,
                             "--out", str(tmp_path / "r.json"))
    assert took.kept(1.0, allowance=9.0, cap=25.0), str(took)  # 10 s wall quiet; never the loader's 30 s
    said = f"time limit of 1 s reached while loading the GTN {f}"
    assert code == 1 and "Traceback" not in err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["status"] == "unknown" and report["plan"] is None and report["reason"].startswith(said)
    if fmt == "json":
        assert json.loads(out) == report
    else:
        assert out.startswith(f"GTN {f}, engine explicit: unknown\n  ({said}")


#: a GTN the explicit engine searches until its limit (a counter without a range, each step worth 1), loaded in 2.5 s
ENDLESS = """import time
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.lang.decl import VarDecl

time.sleep(2.5)
mission = make_gtn([make_task("a", effect="n = n + 1;", reward=1), make_task("main", subtasks=["a"])], "main",
                   [VarDecl("n", (0,))])
"""


def test_the_planner_gets_what_the_load_left_of_the_limit(capsys, tmp_path):
    # before: a file that took 2.5 s of a 3 s limit left the search the whole 3 s again (5.5 s in all)
    f = tmp_path / "endless.py"
    f.write_text(ENDLESS)
    code, out, _ = run(capsys, "plan", str(f), "--timeout", "3", "--format", "json")
    r = json.loads(out)
    assert r["status"] in ("unknown", "feasible") and r["reason"].startswith("time limit of 3 s reached"), r["reason"]
    assert r["seconds"] < 2.5, r["seconds"]  # the planning call: about the 0.5 s left (before: 3 s and more)


#: a task with its own event label go.x (CSP# event go_x) and one whose name is no identifier (u_v__1), the second
#: faulting at its second run
EVENTS = {"format": "gravitas-gtn/1", "root": "main",
          "variables": [{"name": "s", "init": 0, "lo": 0, "hi": 1}, {"name": "d", "init": 0, "lo": 0, "hi": 1}],
          "tasks": [{"name": "go", "event": "go.x", "guard": "d == 0", "effect": "d = 1;"},
                    {"name": "u-v #1", "effect": "s = s + 1;"}, {"name": "main", "subtasks": ["go", "u-v #1"]}],
          "goal": "s >= 0"}


@pytest.mark.parametrize("argv", [("--engine", "explicit"), ("--engine", "smt", "--horizon", "4"),
                                  ("--engine", "maxsat", "--horizon", "4"),
                                  ("--engine", "heuristic"), ("validate",)])
def test_a_gtn_fault_trace_uses_the_csp_events_the_plan_trace_uses(capsys, tmp_path, argv):
    # before: "trace: <init -> u-v #1 -> u-v #1>" (the GTN's labels) where a plan's trace says u_v__1, go_x
    g = tmp_path / "ev.json"
    g.write_text(json.dumps(EVENTS))
    (tmp_path / "p.json").write_text(json.dumps(["go", "u-v #1", "u-v #1"]))
    cmd = ("validate", str(g), str(tmp_path / "p.json")) if argv == ("validate",) else ("plan", str(g), *argv)
    code, _, err = run(capsys, *cmd)
    trace = "<init -> go_x -> u_v__1 -> u_v__1>" if argv == ("validate",) else "<init -> u_v__1 -> u_v__1>"
    assert code == 2 and f"{g}: tasks[1].effect: 1:1: s = 2 is outside its range {{0..1}}\n    trace: {trace}" in err


def test_goals_with_a_horizon_past_the_proven_bound_unrolls_only_to_the_bound(tmp_path):
    # before: `goals two_tasks.toml --horizon 100000000000000000000` built Z3's unrolling step by step for ever
    # (--core-timeout does not cover the build), where the proven bound (4 steps) answers the same question
    import subprocess
    import sys

    try:
        p = subprocess.run([sys.executable, "-m", "gravitas_smt", "goals", TWO, "--horizon", str(10**20), "--method",
                            "core", "--format", "json"], capture_output=True, text=True, timeout=40,
                           cwd=EXAMPLES.parent)
    except subprocess.TimeoutExpired:
        pytest.fail("still unrolling after 40 s")
    d = json.loads(p.stdout)
    assert p.returncode == 0 and d["qualifier"] == "proven" and d["horizon"] < 10, d


def test_validate_of_a_plan_off_the_hierarchy_is_not_a_model_fault(capsys, tmp_path):
    # before: EVENTS with an ordered root (go, then u-v #1 once) and the plan [go, u-v #1, u-v #1] was "error: ...
    # s = 2 is outside its range", exit 2 (bad input): the GTN semantics fired u-v #1 twice before the transition
    # system said that the hierarchy allows it once; the plan is what is wrong, as for [u-v #1, go]
    doc = dict(EVENTS, tasks=[*EVENTS["tasks"][:2], {"name": "main", "subtasks": ["go", "u-v #1"], "ordered": True}])
    g = tmp_path / "ev.json"
    g.write_text(json.dumps(doc))
    for plan, step in ((["go", "u-v #1", "u-v #1"], 3), (["u-v #1", "go"], 1)):
        (tmp_path / "p.json").write_text(json.dumps(plan))
        code, out, err = run(capsys, "validate", str(g), str(tmp_path / "p.json"))
        assert code == 1 and out.startswith(f"plan does not validate: step {step} (u-v #1): the transition system: "
                                            "event 'u_v__1' is not enabled"), (out, err)


@pytest.mark.parametrize("engine", ["explicit", "smt", "maxsat"])
@pytest.mark.parametrize("timeout", [float("nan"), 0, -1])
def test_api_check_refuses_a_time_limit_that_is_not_one(engine, timeout):
    # before: check(..., timeout=nan) was a bare ValueError (smt, maxsat: int(nan * 1000)) or VALID as if no limit
    # (explicit); 0 and -1 an INCONCLUSIVE "timeout of -1 s reached" instead of the CLI's refusal
    from gravitas_smt.api import check
    from gravitas_smt.csp import load_model
    from gravitas_smt.errors import OptionError

    model = load_model(EXAMPLES / "csp" / "coins.csp")
    with pytest.raises(OptionError, match="timeout must be a positive number of seconds"):
        check(model, 0, engine=engine, timeout=timeout)


def test_api_check_takes_an_infinite_time_limit_as_none():
    from gravitas_smt.api import check
    from gravitas_smt.csp import load_model

    model = load_model(EXAMPLES / "csp" / "coins.csp")
    assert check(model, 0, engine="smt", timeout=float("inf")).verdict == check(model, 0, engine="smt").verdict


def test_load_gtn_refuses_a_time_limit_that_is_not_one():
    from gravitas_smt.errors import OptionError
    from gravitas_smt.gtn.load import load_gtn

    for t in (float("nan"), 0, -2):
        with pytest.raises(OptionError, match="timeout must be a positive number of seconds"):
            load_gtn(TWO, timeout=t)
    assert load_gtn(TWO, timeout=float("inf")).root == "main"


@pytest.mark.parametrize("engine", ["explicit", "smt", "maxsat", "heuristic"])
def test_plan_gtn_refuses_a_nan_time_limit_and_takes_inf_as_none(engine):
    # before: timeout=nan was "unknown: time limit of nan s reached" (explicit), feasible (smt), optimal (maxsat);
    # timeout=inf an OverflowError (smt; maxsat's child thread printed one)
    from gravitas_smt.errors import OptionError
    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn_plan import plan_gtn

    g = load_gtn(TWO)
    with pytest.raises(OptionError, match="timeout must be a positive number"):
        plan_gtn(g, engine=engine, timeout=float("nan"))
    assert plan_gtn(g, engine=engine, timeout=float("inf")).lambda_ == 5


#: a random model (audit 6's CSP# fuzzing, seed 103) whose maxsat encoding spends minutes finding its invariants
SLOW_MAXSAT = """var x:{0..5} = 0;
var y:{-3..8} = 2;
var L:{-40..60} = 0;
var f[4]:{0..1};
var c:{0..8} = 0;
P() = [x < 5] e0{x = x + 1; L = L + 0;} -> P()
    [] [c < 8 && x != 1] e1{if (x > 1) { L = L + 4; } else { L = L - 1; } c = c + 1;} -> P()
    [] [x < 5 && y < 3] e2{x = x + 1; L = L + 5;} -> P() [] [c < 6 && y >= 0] e3{c = c + 1; L = L + y;} -> P();
#define goal true;
#assert P() reaches goal;
"""


def test_check_maxsat_keeps_the_time_limit_while_it_finds_its_invariants(capsys, tmp_path):
    # before: `check M.csp --engine maxsat --timeout 2` spent 15-20 s of CPU in TaskMaxSAT._find_invariants (no tick)
    # and answered "could not decide within the time limit whether a task can fault" at last (89 s wall at load 20);
    # the stages before it take under a second of CPU, so 5 s (wall) reach it on a loaded machine too
    f = tmp_path / "M.csp"
    f.write_text(SLOW_MAXSAT)
    t0 = time.process_time()
    code, out, _ = run(capsys, "check", str(f), "--engine", "maxsat", "--timeout", "5", "--format", "json")
    assert code == 1 and json.loads(out)["verdict"] == "INCONCLUSIVE"
    assert time.process_time() - t0 < 10


def test_campaign_refuses_a_number_of_runs_or_workers_it_cannot_hold(capsys, tmp_path):
    # before: `campaign tiny.json --runs 100000000 --scheduler serial` filled 1.8 GB in 25 s before its first run
    from gravitas_smt.cli.bench_cmd import MAX_RUNS, MAX_WORKERS

    world = str(EXAMPLES / "worlds" / "tiny.json")
    for flag, n, most in (("--runs", 10**8, f"{MAX_RUNS:,}"), ("--workers", 10**6, f"{MAX_WORKERS}")):
        code, _, err = run(capsys, "campaign", world, flag, str(n), "--out", str(tmp_path / "c"))
        assert code == 2 and f"{flag} must be at most {most}" in err, err
    assert not (tmp_path / "c").exists()


def test_a_python_target_that_is_no_gtn_is_named_in_plain_words(capsys):
    # before: "MAX_SEGMENTS: is a int, ..."; pipeline('a', 0) "calling it failed: TypeError: '<=' not supported ..."
    py = str(EXAMPLES / "gtn" / "pipeline.py")
    code, _, err = run(capsys, "plan", py + ":MAX_SEGMENTS")
    assert code == 2 and "MAX_SEGMENTS: is an int, not a GTN" in err
    for arg in ("'a'", "4.0"):
        code, _, err = run(capsys, "plan", f"{py}:pipeline({arg}, 0)")
        assert code == 2 and f"ValueError: a pipeline has 1 to 200 segments, got {arg}" in err, err


def test_check_smt_unrolls_at_most_max_horizon_steps(capsys):
    # before: `check coins.csp --engine smt --no-certificate --max-horizon 0` unrolled the complete horizon (7) at once
    # and answered VALID "optimal value 2", Horizon 7: --max-horizon K is "unroll at most K steps" (maxsat keeps it)
    coins = str(EXAMPLES / "csp" / "coins.csp")
    for k in (0, 2):
        code, out, _ = run(capsys, "check", coins, "--engine", "smt", "--no-certificate", "--max-horizon", str(k),
                           "--assert", "1", "--format", "json")
        d = json.loads(out)
        assert d["stats"]["horizon"] <= k, d
        assert d["verdict"] == "INCONCLUSIVE" or f"up to {k} steps only" in d["reason"], d["reason"]
