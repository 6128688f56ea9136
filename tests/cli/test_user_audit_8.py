"""Regressions of the eighth user audit (docs/decisions/2026-12-18-user-audit-8.md), one test per defect.

The tests of R10 and R13 were strict xfails until their patches (P1, P2 in the record) were applied to
``gtn_plan.py`` by the coordinator.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import textwrap

import pytest
import z3

from tests.conftest import EXAMPLES
from tests.test_cli_check import run  # (code, stdout, stderr) of one ``gravitas`` call

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_ctrl_c_that_z3_caught_is_interrupted_not_an_answer(capsys, monkeypatch):
    # R1. before: Ctrl-C during `check p4.csp --engine smt` fell in Z3's check, which answers unknown
    # ("interrupted from keyboard"): NEITHER PROVED NOR DISPROVED, exit 1, an answer to a question not finished
    monkeypatch.setattr(z3.Solver, "check", lambda self, *a, **k: z3.unknown)
    monkeypatch.setattr(z3.Optimize, "check", lambda self, *a, **k: z3.unknown)
    monkeypatch.setattr(z3.Solver, "reason_unknown", lambda self: "interrupted from keyboard")
    monkeypatch.setattr(z3.Optimize, "reason_unknown", lambda self: "interrupted from keyboard")
    code, out, err = run(capsys, "check", str(EXAMPLES / "csp" / "coins.csp"), "--assert", "1", "--engine", "smt",
                         "--no-certificate")
    assert (code, out, err.strip()) == (130, "", "interrupted")
    plain = z3.Solver()  # the wrapper is gone after the command: a library caller still gets Z3's unknown
    assert plain.check() == z3.unknown


def test_ctrl_c_inside_a_ctypes_call_is_interrupted_not_a_bug(capsys, monkeypatch):
    # R1. before: Ctrl-C in a Z3 call's argument conversion ended in "ctypes.ArgumentError: argument 1:
    # KeyboardInterrupt", a traceback and exit 3 ("a bug in gravitas_smt")
    import gravitas_smt.cli.csp_cmds as csp_cmds

    def interrupted(args):
        raise ctypes.ArgumentError("argument 1: KeyboardInterrupt: ")

    monkeypatch.setattr(csp_cmds, "run_parse", interrupted)
    code, out, err = run(capsys, "parse", str(EXAMPLES / "csp" / "coins.csp"))
    assert (code, out, err.strip()) == (130, "", "interrupted")


HARD = textwrap.dedent("""
    import sys, z3
    import gravitas_smt.cli as cli, gravitas_smt.cli.csp_cmds as csp_cmds

    def hard(args):  # pigeonhole 14 -> 13: minutes of Z3's SAT search
        n = 14
        p = [[z3.Bool(f"p{i}_{j}") for j in range(n - 1)] for i in range(n)]
        s = z3.Solver()
        for row in p:
            s.add(z3.Or(row))
        for j in range(n - 1):
            for i in range(n):
                for k in range(i):
                    s.add(z3.Not(z3.And(p[i][j], p[k][j])))
        print("started", file=sys.stderr, flush=True)
        r = s.check()
        print(f"answered {r}: {s.reason_unknown()}")
        return 1

    csp_cmds.run_parse = hard
    sys.exit(cli.main(["parse", "x.csp"]))
""")


def test_real_sigint_during_a_z3_check():
    # R1, the real signal: sent while Z3's check runs (after "started"), exit 130 and nothing on stdout
    p = subprocess.Popen([sys.executable, "-c", HARD], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=ROOT, env={**os.environ, "PYTHONPATH": ROOT},
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert p.stderr.readline().strip() == "started"
        import time

        time.sleep(0.5)  # inside s.check() by now (the clauses are added before "started")
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        p.kill()
    assert (p.returncode, out) == (130, ""), err
    assert err.strip().endswith("interrupted")


def test_api_check_refuses_what_is_no_assertion_nor_index():
    # R2. before: check(m, True) answered assertion 1; check(m, 1.0) and check(m, "x") were AttributeErrors
    # ("'float' object has no attribute 'kind'"); check(m, -1) said "no assertion 0"
    import pytest

    from gravitas_smt.api import check
    from gravitas_smt.csp import load_model
    from gravitas_smt.errors import OptionError

    m = load_model(str(EXAMPLES / "csp" / "dining.csp"))
    for bad in (True, 1.0, "x", None):
        with pytest.raises(OptionError, match="assertion must be one of model.assertions or its index"):
            check(m, bad)
    with pytest.raises(OptionError, match=r"no assertion of index -1: the model has 3 \(indices 0 to 2\)"):
        check(m, -1)
    assert check(m, 2).verdict.value == "VALID"  # an index still works


def test_api_check_refuses_a_state_limit_that_is_no_positive_integer():
    # R2. before: max_states=-3 or 2.5 was taken as given: INCONCLUSIVE "state limit -3 reached"
    import pytest

    from gravitas_smt.api import check
    from gravitas_smt.csp import load_model
    from gravitas_smt.errors import OptionError

    m = load_model(str(EXAMPLES / "csp" / "dining.csp"))
    for bad in (-3, 0, 2.5, True, "10"):
        with pytest.raises(OptionError, match="max_states must be a positive integer"):
            check(m, 0, max_states=bad)
    assert check(m, 0, max_states=None).verdict.value == "NOT VALID"
    assert check(m, 0, max_states=10).verdict.value == "INCONCLUSIVE"


def test_view_of_a_run_whose_log_is_broken_names_the_line(capsys, tmp_path):
    # R3. before: `gravitas view RUN` with a log line that is not UTF-8 was a UnicodeDecodeError traceback (exit 3),
    # one nested 100,000 deep a RecursionError (exit 3), and a broken line was "Expecting value: line 2 column 1",
    # the position inside the line, not the file's line
    import shutil

    from gravitas_smt.sim.run import simulate

    run_dir = tmp_path / "run"
    simulate(EXAMPLES / "worlds" / "tiny.json", 1, run_dir, pictures=False)
    lines = (run_dir / "log.jsonl").read_bytes().count(b"\n")
    for tail, said in ((b"\xff\xfe\n", "not UTF-8 text (byte 0 of the line)"),
                       (b"[" * 100_000 + b"\n", "nested deeper than 64 levels"),
                       (b'{"x":\n', "not JSON: Expecting value at column 6")):
        broken = tmp_path / f"broken{len(tail)}"
        shutil.copytree(run_dir, broken)
        with open(broken / "log.jsonl", "ab") as fh:
            fh.write(tail)
        code, out, err = run(capsys, "view", str(broken))
        assert code == 2 and "Traceback" not in err, err
        assert err.strip() == f"error: {broken / 'log.jsonl'}: line {lines + 1}: {said}", err
        assert not (broken / "view.html").exists()
    assert run(capsys, "view", str(run_dir))[0] == 0


def _world(tmp_path, name: str, change) -> str:
    import json

    d = json.loads((EXAMPLES / "worlds" / "tiny.json").read_text())
    change(d)
    f = tmp_path / f"{name}.json"
    f.write_text(json.dumps(d))
    return str(f)


def test_simulate_refuses_a_misspelt_world_field(capsys, tmp_path):
    # R4. before: a world with "simulaton": {"max_time": 10} ran with every default (200,000 s), exit 0
    f = _world(tmp_path, "typo", lambda d: d.update(simulaton={"max_time": 10}))
    code, out, err = run(capsys, "simulate", f, "--out", str(tmp_path / "run"), "--quiet", "--no-pictures")
    assert code == 2 and err.startswith(f"error: {f}: field 'simulaton': unknown field; expected one of ["), err
    assert not (tmp_path / "run").exists()
    # the mission's own fields, the sea's and a description are a world's
    ok = _world(tmp_path, "ok", lambda d: d.update(description="free text", report="none", obstacles=[]))
    assert run(capsys, "simulate", ok, "--out", str(tmp_path / "ok"), "--quiet", "--no-pictures")[0] == 0


def test_simulate_refuses_a_sonar_grid_or_swath_past_memory(capsys, tmp_path):
    # R4. before: simulation.sonar_range 1e12 was "MemoryError: Unable to allocate 5.82 TiB", exit 3; an area
    # 10^6 m away asked numpy for a 4 * 10^10-cell coverage grid
    cases = (
        (lambda d: d["simulation"].update(sonar_range=1e12), "simulation.sonar_range", "samples across the swath"),
        (lambda d: d["areas"].append({"name": "F", "origin": [10**6, 10**6], "width": 10, "height": 10,
                                      "reward": 1}), "simulation.coverage_cell", "more than 50,000,000 cells"),
    )
    for i, (change, field, said) in enumerate(cases):
        f = _world(tmp_path, f"big{i}", change)
        code, out, err = run(capsys, "simulate", f, "--out", str(tmp_path / f"run{i}"), "--quiet", "--no-pictures")
        assert code == 2 and err.startswith(f"error: {f}: field '{field}': ") and said in err, err


def test_plan_refuses_an_out_it_cannot_write_before_planning(capsys, tmp_path, monkeypatch):
    # R5. before: `plan G --out FOLDER` (or through a file) planned first, minutes on a large GTN, then failed on
    # the write: the report was lost, the run wasted
    import gravitas_smt.gtn_plan as gtn_plan
    import gravitas_smt.planning as planning

    def never(*a, **k):
        raise AssertionError("planned before --out was checked")

    monkeypatch.setattr(gtn_plan, "plan_gtn", never)
    monkeypatch.setattr(planning, "plan", never)
    (tmp_path / "afile").write_text("x")
    for target in (str(EXAMPLES / "gtn" / "two_tasks.toml"), str(EXAMPLES / "missions" / "tiny.json")):
        level = ["--level", "1"] if target.endswith(".json") else []
        code, out, err = run(capsys, "plan", target, *level, "--out", str(tmp_path))
        assert (code, out, err.strip()) == (2, "", f"error: {tmp_path}: a folder, not a file")
        code, out, err = run(capsys, "plan", target, *level, "--out", str(tmp_path / "afile" / "r.json"))
        assert (code, err.strip()) == (2, f"error: {tmp_path / 'afile' / 'r.json'}: {tmp_path / 'afile'} is a file, "
                                          "not a folder")
    code, out, err = run(capsys, "mission", "generate", "--areas", "3", "--seed", "1", "--out", str(tmp_path))
    assert (code, err.strip()) == (2, f"error: {tmp_path}: a folder, not a file")
    monkeypatch.undo()
    out_file = tmp_path / "new" / "r.json"  # a missing folder is still made, as before
    assert run(capsys, "plan", str(EXAMPLES / "gtn" / "two_tasks.toml"), "--out", str(out_file))[0] == 0
    assert out_file.is_file()


def test_pddl_report_has_the_status_words_of_every_plan_report(capsys, tmp_path):
    # R6. before: `plan DOMAIN PROBLEM --format json` said "satisficing", "unsolvable", "incomplete" or "timeout",
    # where every survey and GTN report (and the spec) says feasible, infeasible or unknown
    import json

    import pytest

    pytest.importorskip("unified_planning")
    data = EXAMPLES.parent / "tests" / "cli" / "data"
    domain = str(data / "boxes-domain.pddl")
    plain = tmp_path / "plain.pddl"  # the blocked problem's objects, a reachable goal and no metric
    plain.write_text("(define (problem p3) (:domain boxes)\n  (:objects a b - box l1 l2 - place)\n"
                     "  (:init (at a l1) (at b l2) (= (weight a) 3) (= (weight b) 1) (= (total-cost) 0))\n"
                     "  (:goal (and (at b l2))))\n")
    code, out, err = run(capsys, "plan", domain, str(plain), "--format", "json")
    assert code == 0 and json.loads(out)["status"] == "feasible", (out, err)
    code, out, _ = run(capsys, "plan", domain, str(data / "boxes-blocked.pddl"), "--format", "json")
    assert code == 1 and json.loads(out)["status"] == "infeasible"


def test_simulate_again_into_a_run_folder_the_viewer_drew(capsys, tmp_path):
    # R7. before: the README's `gravitas simulate W --seed 12 --out run12 && gravitas view run12`, run a second time,
    # was "--out run12: holds files that are not a run's (view.html)", exit 2: the page the viewer puts there
    out = tmp_path / "run"
    world = str(EXAMPLES / "worlds" / "tiny.json")
    assert run(capsys, "simulate", world, "--seed", "1", "--out", str(out), "--quiet", "--no-pictures")[0] == 0
    assert run(capsys, "view", str(out))[0] == 0 and (out / "view.html").is_file()
    code, _, err = run(capsys, "simulate", world, "--seed", "2", "--out", str(out), "--quiet", "--no-pictures")
    assert code == 0, err
    assert not (out / "view.html").exists()  # it drew the old run: replaced with it
    assert run(capsys, "view", str(out))[0] == 0


def test_up_engine_refuses_limits_that_are_no_limits():
    # R8. before: OneshotPlanner(name="gravitas", params={"max_states": -5}) answered UNSOLVABLE_INCOMPLETELY
    # "state limit -5 reached", max_horizon "x" was a TypeError, and solve(p, timeout=-1 | 0 | nan) ran with
    # 0.01 s ("timeout of 0.01 s reached")
    import pytest

    pytest.importorskip("unified_planning")
    from gravitas_smt.errors import OptionError
    from gravitas_smt.up.engine import GravitasEngine
    from gravitas_smt.up.solve import solve

    for params in ({"max_states": -5}, {"max_states": 2.5}, {"max_states": True}, {"engine": "smt", "max_horizon": 0},
                   {"engine": "smt", "max_horizon": "x"}):
        with pytest.raises(OptionError, match="must be a positive integer"):
            GravitasEngine(**params)
    for timeout in (-1, 0, float("nan")):
        with pytest.raises(OptionError, match="timeout must be a positive number of seconds"):
            solve(None, "explicit", timeout=timeout)  # refused before the problem is looked at
    assert GravitasEngine(max_states=3, max_horizon=5).max_states == 3


FUEL_DOMAIN = """(define (domain p-domain)
 (:requirements :strips :typing :negative-preconditions :equality :numeric-fluents :action-costs)
 (:types loc)
 (:predicates 
             (at ?l - loc)
             (visited ?l - loc)
 )
 (:functions 
             (fuel)
             (total-cost)
 )
 (:action move
  :parameters ( ?a - loc ?b - loc)
  :precondition (and (at ?a) (not (= ?a ?b)) (<= 3 (fuel)))
  :effect (and (not (at ?a)) (at ?b) (visited ?b) (decrease (fuel) 3) (increase (total-cost) 2)))
 (:action refuel
  :parameters ( ?a - loc)
  :precondition (and (at ?a) (<= (fuel) 10))
  :effect (and (increase (fuel) 10) (increase (total-cost) 5)))
)
"""
FUEL_PROBLEM = """(define (problem p-problem)
 (:domain p-domain)
 (:objects
   l0 l1 l2 l3 - loc
 )
 (:init
              (at l0)
              (= (fuel) 4)
              (= (total-cost) 0)
 )
 (:goal (and 
           (visited l1)
           (visited l2)
           (visited l3)
        )
 )
 (:metric minimize (total-cost))
)
"""


def test_pddl_proof_by_certificate_is_not_a_horizon_of_one(capsys, tmp_path):
    # R9. before: `plan d.pddl p.pddl --engine smt` proved a 4-step plan by the certificate and printed "proof: complete
    # bound 1: an inductive invariant ..." and "horizon: 1", the certificate's one proof step read as the plan's bound
    import json

    import pytest

    pytest.importorskip("unified_planning")
    (tmp_path / "d.pddl").write_text(FUEL_DOMAIN)
    (tmp_path / "p.pddl").write_text(FUEL_PROBLEM)
    code, out, err = run(capsys, "plan", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"), "--engine", "smt",
                         "--format", "json")
    r = json.loads(out)
    assert code == 0 and r["status"] == "optimal" and r["value"] == 11 and len(r["plan"]) == 4, (out, err)
    assert r["proof"].startswith("an inductive invariant") and r["horizon"] is None


def test_heuristic_does_not_call_the_proven_bound_a_step_cap(capsys, tmp_path):
    # R10. `plan G --engine heuristic` on a GTN whose root has no sub-tasks: "the walk stopped at its step cap (0 task
    # executions)" beside the optimal empty plan; the cap was the proven plan-length bound, which no plan exceeds
    g = tmp_path / "g.toml"
    g.write_text('format = "gravitas-gtn/1"\nroot = "main"\n[[tasks]]\nname = "main"\nsubtasks = []\n')
    code, out, err = run(capsys, "plan", str(g), "--engine", "heuristic")
    assert code == 0 and "feasible" in out
    assert "step cap" not in out
    code, out, err = run(capsys, "plan", str(g), "--engine", "heuristic", "--horizon", "0")  # a cap given: said
    assert code == 0 and "step cap (0 task executions)" in out


def test_pddl_file_that_is_a_folder_says_so(capsys, tmp_path):
    # R11. before: `plan d.pddl /tmp` was "/tmp: no such file"
    import pytest

    pytest.importorskip("unified_planning")
    (tmp_path / "d.pddl").write_text(FUEL_DOMAIN)
    code, out, err = run(capsys, "plan", str(tmp_path / "d.pddl"), str(tmp_path))
    assert (code, err.strip()) == (2, f"error: {tmp_path}: a folder")
    code, out, err = run(capsys, "plan", str(tmp_path / "d.pddl"), str(tmp_path / "none.pddl"))
    assert (code, err.strip()) == (2, f"error: {tmp_path / 'none.pddl'}: no such file")


def test_load_gtn_takes_a_path_and_refuses_what_is_no_target():
    # R12. before: load_gtn(Path("g.toml")) was "TypeError: argument of type 'PosixPath' is not iterable", and
    # load_gtn(None) or load_gtn(5) a TypeError too
    from pathlib import Path

    import pytest

    from gravitas_smt.errors import OptionError
    from gravitas_smt.gtn.load import load_gtn

    assert load_gtn(Path(EXAMPLES / "gtn" / "two_tasks.toml")).root == "main"
    for bad in (None, 5, b"g.toml"):
        with pytest.raises(OptionError, match="a GTN target is a string"):
            load_gtn(bad)


def test_plan_gtn_explicit_refuses_a_state_limit_that_is_no_positive_integer():
    # R13. plan_gtn(g, "explicit", max_states=-1) answered feasible Λ 5 "state limit -1 reached; best value found so
    # far 5 (not proven maximal)" on two_tasks.toml, as api.check did before R2
    from gravitas_smt.errors import OptionError
    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn_plan import plan_gtn

    g = load_gtn(str(EXAMPLES / "gtn" / "two_tasks.toml"))
    for bad in (-1, 0, 2.5, True):
        with pytest.raises(OptionError, match="max_states must be a positive integer"):
            plan_gtn(g, "explicit", max_states=bad)
    assert plan_gtn(g, "explicit", max_states=None).lambda_ == 5
