"""Limits hold from the first moment: ``--timeout`` and ``--max-states`` while loading, compiling,
building the Büchi automaton and searching (gravitas_smt/budget.py).

Each case runs the CLI in a fresh process and asks only that it answers
INCONCLUSIVE (exit 1) with the limit it met; the subprocess timeout is a
generous bound, not a measurement of speed.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import CORPUS

from gravitas_smt import budget
from gravitas_smt.csp import parse_model
from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.explicit.store import Limits
from gravitas_smt.result import Verdict

ROOT = Path(__file__).resolve().parents[1]

CASES = {
    "interleave-replication": "P() = |||i:{0..99999999}@a.i -> Skip;\n#assert P() deadlockfree;\n",
    "choice-replication": "P() = []i:{0..99999999}@a.i -> Skip;\n#assert P() deadlockfree;\n",
    "nested-always": "P() = a -> P();\n#assert P() |= " + "[] " * 300 + "a;\n",
    "chained-until": "P() = a -> b -> P();\n#assert P() |= " + " U ".join(["a"] * 200) + ";\n",
    "array-size": "var a[100000000];\nP() = x -> P();\n#assert P() deadlockfree;\n",
    "array-range": "var a = [1..99999999];\nP() = x -> P();\n#assert P() deadlockfree;\n",
}


def gravitas(*argv: str) -> subprocess.CompletedProcess:
    code = "import sys; from gravitas_smt.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *argv], cwd=ROOT, capture_output=True, text=True, timeout=120,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("no_state_limit", [False, True])
def test_timeout_holds_from_the_first_moment(name, no_state_limit, tmp_path):
    model = tmp_path / f"{name}.csp"
    model.write_text(CASES[name])
    extra = ["--max-states", "0"] if no_state_limit else []
    done = gravitas("check", str(model), "--timeout", "1", *extra)
    assert done.returncode == 1, done.stderr
    assert "NEITHER PROVED NOR DISPROVED" in done.stdout
    assert ("timeout of 1.0 s" in done.stdout) or ("state limit" in done.stdout and not no_state_limit)


@pytest.mark.slow
def test_corpus_model_answers_inconclusive_at_its_timeout():
    model = CORPUS / "binhnguyennus+cs4211-nus" / "main.csp"
    done = gravitas("check", str(model), "--assert", "1", "--timeout", "1")
    assert done.returncode == 1, done.stderr
    assert "NEITHER PROVED NOR DISPROVED" in done.stdout and "timeout of 1.0 s" in done.stdout


def test_replication_past_the_state_limit_is_inconclusive_in_process():
    m = parse_model(CASES["choice-replication"])
    r = check_assertion(m, m.assertions[0], limits=Limits(max_states=1000))
    assert r.verdict is Verdict.INCONCLUSIVE and "state limit 1000" in r.reason


def test_replication_under_a_timeout_is_inconclusive_in_process():
    m = parse_model(CASES["interleave-replication"])
    r = check_assertion(m, m.assertions[0], limits=Limits(max_states=None, timeout=0.2))
    assert r.verdict is Verdict.INCONCLUSIVE and "timeout of 0.2 s" in r.reason


def test_a_search_stopped_by_its_timeout_names_the_limit_asked(monkeypatch):
    """The search gets what building the system left of the limit; its answer names the limit asked,
    not that remainder (it printed "timeout of 0.0432… s")."""
    import gravitas_smt.explicit.check as explicit_check

    real = explicit_check.build_system

    def slow_build(*a, **kw):  # building takes a known share of the limit
        import time

        time.sleep(0.05)
        return real(*a, **kw)

    monkeypatch.setattr(explicit_check, "build_system", slow_build)
    from gravitas_smt.gtn import to_csp
    from tests.gtn.pipeline_oracle import family

    m = parse_model(to_csp(family.pipeline(12, 0)))  # built in ~0.1 s, searched in seconds
    r = check_assertion(m, m.assertions[0], limits=Limits(max_states=None, timeout=0.3))
    assert r.verdict is Verdict.INCONCLUSIVE and r.reason.startswith("timeout of 0.3 s reached"), r.reason


def test_array_past_the_state_limit_is_reported_while_loading():
    with budget.limited(max_states=1000), pytest.raises(budget.LimitReached, match="cells of array a"):
        parse_model("var a[5000];\nP() = x -> P();")
    assert parse_model("var a[5000];\nP() = x -> P();").variables[0].init == (0,) * 5000  # no budget: no limit


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_cli_reports_a_limit_met_while_loading(tmp_path, capsys, fmt):
    from gravitas_smt.cli import main

    model = tmp_path / "wide.csp"
    model.write_text("var a[5000];\nP() = x -> P();\n#assert P() deadlockfree;\n")
    assert main(["check", str(model), "--max-states", "1000", "--format", fmt]) == 1
    out = capsys.readouterr().out
    assert "state limit 1000 reached (5000 cells of array a)" in out
    assert ("NEITHER PROVED NOR DISPROVED" in out) if fmt == "text" else ('"INCONCLUSIVE"' in out)


def test_a_budget_is_the_opening_threads_own():
    """A budget opened in one thread stops that thread's ticks and no other's (the replay model of a plan
    run in a worker thread is built under its own budget while another thread parses without one)."""
    import threading

    opened, other_done = threading.Event(), threading.Event()
    seen: dict[str, object] = {}

    def limited_thread():
        with budget.limited(0.0):
            opened.set()
            other_done.wait(30)
            try:
                budget.tick("parsing", every=1)
            except budget.LimitReached as exc:
                seen["limited"] = exc.reason

    def free_thread():
        opened.wait(30)
        for _ in range(1000):
            budget.tick("parsing", every=1)  # the other thread's budget, long past, is not this one's
        seen["free"] = budget.remaining()
        other_done.set()

    threads = [threading.Thread(target=limited_thread), threading.Thread(target=free_thread)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert seen == {"limited": "timeout of 0.0 s reached while parsing", "free": None}
    budget.tick("parsing", every=1)  # every budget is closed again


def test_exhausted_only_under_a_time_limit_with_no_time_left():
    import time

    from gravitas_smt import budget

    assert not budget.exhausted()  # no budget open
    with budget.limited(max_states=10):
        assert not budget.exhausted()  # a budget without a time limit
    with budget.limited(timeout=60):
        assert not budget.exhausted()
    with budget.limited(timeout=1e-6):
        time.sleep(0.01)
        assert budget.exhausted()
