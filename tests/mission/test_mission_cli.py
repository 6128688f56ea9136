"""``gravitas plan|validate|mission``: output formats, exit codes, files."""

from __future__ import annotations

import json

from conftest import EXAMPLES

from gravitas_smt.cli import main
from gravitas_smt.mission import load_mission, mission_from_dict
from gravitas_smt.planning import plan

CS = str(EXAMPLES / "missions" / "case-study.json")
SPEC_FIELDS = ("status", "lambda", "energy_used", "plan", "trace", "engine", "seconds")


def run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_plan_case_study_level2_text(capsys):
    rc, out, _ = run(capsys, "plan", CS, "--level", "2")
    assert rc == 0
    assert "engine explicit: optimal" in out
    assert "1. LL (entry" in out and "4. rendezvous" in out
    assert "lambda: 70650" in out and "energy used: 45388 of 60000" in out
    assert "trace: <init -> go.0." in out and "-> rend>" in out


def check_report(rep, level, status):
    for key in SPEC_FIELDS:
        assert key in rep
    assert rep["status"] == status
    assert isinstance(rep["lambda"], int) and isinstance(rep["energy_used"], int)
    assert isinstance(rep["seconds"], float) and rep["engine"] == "explicit"
    assert all(isinstance(e, str) for e in rep["trace"])
    for step in rep["plan"]:
        if step["area"] == "rendezvous":
            assert step == {"area": "rendezvous"}
        elif level == 1:
            assert set(step) == {"area"}
        else:
            assert set(step) == {"area", "entry", "orientation"}
            assert step["entry"] in range(4) and step["orientation"] in ("EW", "NS")


def test_plan_json_follows_the_spec_and_validates(capsys, tmp_path):
    for level in (1, 2):
        out_file = tmp_path / f"plan{level}.json"
        rc, out, _ = run(capsys, "plan", CS, "--level", str(level), "--format", "json", "--out", str(out_file))
        assert rc == 0
        rep = json.loads(out)
        assert json.loads(out_file.read_text()) == rep
        check_report(rep, level, "optimal")
        rc, out, _ = run(capsys, "validate", CS, str(out_file))
        assert rc == 0 and "plan validates" in out and f"lambda {rep['lambda']}" in out
        rc, out, _ = run(capsys, "validate", CS, str(out_file), "--format", "json")
        v = json.loads(out)
        assert v["ok"] and v["lambda"] == rep["lambda"] and v["energy_used"] == rep["energy_used"]


def test_validate_names_the_failing_step(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps([{"area": "LL"}, {"area": "UR"}, {"area": "rendezvous"}]))
    rc, out, _ = run(capsys, "validate", CS, str(bad))
    assert rc == 1 and "step 1 (UR)" in out and "clearance" in out
    rc, out, _ = run(capsys, "validate", CS, str(bad), "--format", "json")
    v = json.loads(out)
    assert rc == 1 and not v["ok"] and v["failed_step"] == 1 and v["guard"] == "clearance"
    bad.write_text(json.dumps([{"area": "LL", "entry": 7, "orientation": "EW"}]))
    rc, _, err = run(capsys, "validate", CS, str(bad))
    assert rc == 2 and "plan[0].entry" in err
    bad.write_text(json.dumps([{"area": "XX"}]))
    rc, _, err = run(capsys, "validate", CS, str(bad))
    assert rc == 2 and "plan[0].area" in err and "XX" in err


def test_infeasible_plan_exit_1(capsys, tmp_path):
    d = load_mission(CS).to_dict()
    d["energy"] = 10
    f = tmp_path / "poor.json"
    f.write_text(json.dumps(d))
    rc, out, _ = run(capsys, "plan", str(f), "--level", "1", "--format", "json")
    rep = json.loads(out)
    assert rc == 1 and rep["status"] == "infeasible" and rep["plan"] is None and rep["lambda"] is None


def test_unknown_engine_and_bad_timeout(capsys):
    rc, _, err = run(capsys, "plan", CS, "--level", "1", "--engine", "oracle-of-delphi")
    assert rc == 2 and "unknown engine" in err
    rc, _, err = run(capsys, "plan", CS, "--level", "1", "--timeout", "-1")
    assert rc == 2 and "timeout" in err
    # as every other command (cli/limits.py): nan answered "time limit of nan s reached", inf was an OverflowError
    rc, out, err = run(capsys, "plan", CS, "--level", "1", "--timeout", "nan")
    assert rc == 2 and "--timeout must be a positive number of seconds" in err and out == ""
    rc, out, _ = run(capsys, "plan", CS, "--level", "1", "--engine", "smt", "--timeout", "inf")
    assert rc == 0 and "engine smt: optimal" in out


def test_a_file_that_is_not_a_mission_says_so_before_asking_for_level(capsys, tmp_path):
    rc, _, err = run(capsys, "plan", str(tmp_path / "nosuch.json"))
    assert rc == 2 and "nosuch.json" in err and "no such file" in err and "--level" not in err
    broken = tmp_path / "broken.json"
    broken.write_text('{"areas": [')
    rc, _, err = run(capsys, "plan", str(broken))
    assert rc == 2 and "broken.json" in err and "not JSON" in err and "--level" not in err
    rc, _, err = run(capsys, "plan", CS)
    assert rc == 2 and "--level 1|2 is required" in err


def test_generate_is_seeded_and_loads(capsys, tmp_path):
    rc, a, _ = run(capsys, "mission", "generate", "--areas", "5", "--seed", "3")
    rc2, b, _ = run(capsys, "mission", "generate", "--areas", "5", "--seed", "3")
    _, c, _ = run(capsys, "mission", "generate", "--areas", "5", "--seed", "4")
    assert rc == rc2 == 0 and a == b != c
    m = mission_from_dict(json.loads(a))
    assert len(m.areas) == 5 and m.name == "random-5-3"
    f = tmp_path / "m.json"
    assert main(["mission", "generate", "--areas", "2", "--seed", "1", "--critical", "1", "--out", str(f)]) == 0
    assert sum(a.critical for a in load_mission(f).areas) == 1
    rc, _, err = run(capsys, "mission", "generate", "--areas", "0", "--seed", "1")
    assert rc == 2


def test_to_csp_stdout_and_file(capsys, tmp_path):
    rc, out, _ = run(capsys, "mission", "to-csp", CS, "--level", "2")
    assert rc == 0 and "#assert main() reaches goal with max(Lambda);" in out and "go.0.1" in out
    f = tmp_path / "m.csp"
    assert main(["mission", "to-csp", CS, "--level", "1", "--out", str(f)]) == 0
    assert "survey.2{" in f.read_text()


def test_to_csp_then_gravitas_check_gives_the_planner_optimum(capsys, tmp_path):
    for level in (1, 2):
        f = tmp_path / f"m{level}.csp"
        assert main(["mission", "to-csp", CS, "--level", str(level), "--out", str(f)]) == 0
        rc, out, _ = run(capsys, "check", str(f), "--format", "json")
        answer = json.loads(out)
        rc2, out2, _ = run(capsys, "plan", CS, "--level", str(level), "--format", "json")
        assert rc == 0 and rc2 == 0
        assert answer["verdict"] == "VALID" and answer["value"] == json.loads(out2)["lambda"]


def test_heuristic_reports_its_gap_against_a_reference_engine(capsys):
    rc, out, _ = run(capsys, "plan", CS, "--level", "1", "--engine", "heuristic", "--reference", "explicit",
                     "--format", "json")
    report = json.loads(out)
    assert rc == 0 and report["status"] == "feasible"  # the heuristic never claims optimality
    optimum = plan(load_mission(CS), 1, engine="explicit").lambda_
    assert report["optimum"] == optimum
    assert report["gap"] == optimum - report["lambda"] >= 0
    rc, out, _ = run(capsys, "plan", CS, "--level", "1", "--engine", "heuristic", "--reference", "explicit")
    assert f"optimality gap: {report['gap']} " in out and f"proven optimum {optimum}" in out


def test_reference_without_the_heuristic_is_an_option_error(capsys):
    rc, _, err = run(capsys, "plan", CS, "--level", "1", "--engine", "smt", "--reference", "explicit")
    assert rc == 2 and "--reference" in err


def test_smt_text_shows_its_bound_encoding_and_warm_start(capsys):
    rc, out, _ = run(capsys, "plan", CS, "--level", "2", "--engine", "smt")
    assert rc == 0 and "engine smt: optimal" in out and "lambda: 70650" in out
    assert "horizon: 3 decisions (complete bound: each area is surveyed at most once" in out
    assert "decision variables" in out and "assertions" in out and "peak memory:" in out
    assert "search: z3 prefix tree (" in out and "from the label search's plan (Λ " in out
    rc, cold, _ = run(capsys, "plan", CS, "--level", "2", "--engine", "smt", "--no-warm-start")
    assert rc == 0 and "lambda: 70650" in cold and "search: z3 loop\n" in cold


def test_no_warm_start_is_an_option_of_the_smt_engine_only(capsys):
    rc, _, err = run(capsys, "plan", CS, "--level", "1", "--engine", "explicit", "--no-warm-start")
    assert rc == 2 and "--no-warm-start" in err


def test_explicit_text_names_its_search_order(capsys):
    rc, out, _ = run(capsys, "plan", CS, "--level", "2")
    assert rc == 0 and "engine explicit: optimal" in out
    assert "search: best first by an admissible bound (branch and bound)\n" in out
    rc, out, _ = run(capsys, "plan", CS, "--level", "2", "--no-branch-and-bound")
    assert rc == 0 and "search: breadth first\n" in out


def test_gtn_smt_text_states_its_proof(capsys):
    # the survey stage's tree closes on the case study: the task-level loop carries the proof, from the
    # stage's plan, under the complete bound it prints
    rc, out, _ = run(capsys, "plan", CS, "--level", "1", "--engine", "gtn-smt")
    assert rc == 0 and "engine gtn-smt: optimal" in out
    assert "horizon: 11 task executions (complete bound: survey decisions" in out
    assert ("search: z3 loop (lia; the step structure and the caller's constraints alone), "
            "from the front end's plan") in out
    assert "None" not in out


def test_gtn_smt_text_states_the_certificate_as_its_proof():
    # without the stage's tree the certificate proves it first: its bound is the invariant's one step,
    # printed as its proof, like a GTN's, with no horizon of "1 task executions" and no encoding line of
    # numbers it does not have
    from gravitas_smt.cli.mission_cmds import format_result

    mission = load_mission(CS)
    out = format_result(mission, plan(mission, 1, engine="gtn-smt", tree=False))
    assert "engine gtn-smt: optimal" in out
    assert "search: z3 proof of an inductive invariant (certificate)" in out
    assert "proof: an inductive invariant, proven by z3 over one step" in out
    assert "horizon:" not in out and "None" not in out
