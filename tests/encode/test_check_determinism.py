"""``check --engine smt`` is a function of its input: the same output and the same Z3 calls in every process.

Caught: ``check examples/csp/auv_energy.csp --engine smt`` printed ``Assertions:165`` or ``166`` (the Λ > best
loop's count) and one optimal trace or another, by process. Two causes, both outside the terms given to
``solver.add``: the window-dominance analysis built its monotonicity queries over a *set* of cells (hash order,
so other Z3 terms in another order), and Z3 terms held in reference cycles were freed whenever the collector
ran; Z3 reuses a freed term's id, and its search depends on the ids. Each call to ``Solver.check`` is logged
here as the solver's SMT-LIB text and the ids of its assertions, so a difference shows even where the printed
answer happens to agree (docs/decisions/2026-12-18-determinism.md).
"""

from __future__ import annotations

import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest
import z3

REPO = Path(__file__).resolve().parents[2]

#: the CLI under a logging ``Solver.check``: its output, then one line per query (SMT-LIB digest, ids digest)
_LOGGED = """
import hashlib, sys, z3
log = []
check = z3.Solver.check
def logged(self, *assumptions):
    text = hashlib.md5(self.sexpr().encode()).hexdigest()
    ids = hashlib.md5(repr([a.get_id() for a in (*self.assertions(), *assumptions)]).encode()).hexdigest()
    r = check(self, *assumptions)
    log.append(f"{text} {ids} {r}")
    return r
z3.Solver.check = logged
from gravitas_smt.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
print("-- queries", *log, sep="\\n")
"""

#: lines that report the run's time or memory, not its answer
_MEASURED = ("Time Used", "Memory Used", "States per Second")


def _run(hash_seed: int, *argv: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONHASHSEED": str(hash_seed)}
    p = subprocess.run([sys.executable, "-c", _LOGGED, *argv], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=300)
    assert "-- queries" in p.stdout, p.stderr
    return "\n".join(line for line in p.stdout.splitlines() if not any(m in line for m in _MEASURED))


def test_check_smt_is_the_same_under_two_hash_seeds():
    """The whole output and every Z3 query (text and term ids) under hash seeds 0 and 1; the base's window
    dominance asked its monotonicity queries in another order under each."""
    argv = ("check", "examples/csp/auv_energy.csp", "--engine", "smt")
    a, b = _run(0, *argv), _run(1, *argv)
    assert "Assertions:" in a
    assert a == b


def _z3_in_cycles(run) -> list[str]:
    """The Z3 objects that only the cyclic collector would free after ``run()``, by type."""
    gc.collect()
    gc.set_debug(gc.DEBUG_SAVEALL)
    try:
        run()
        gc.collect()
        found = sorted(type(o).__name__ for o in gc.garbage if isinstance(o, z3.AstRef | z3.Solver))
    finally:
        gc.set_debug(0)
        gc.garbage.clear()
    return found


def test_window_dominance_leaves_no_z3_term_in_a_cycle():
    """Its recursive closures held the analysis (and its Z3 terms) in a cycle."""
    from gravitas_smt.encode.window_dominance import window_dominance

    steps, variables = _two_steps()
    assert not _z3_in_cycles(lambda: window_dominance(steps, variables, {}, {}, _true(), "Lambda", ["e"]))


def test_check_smt_leaves_no_z3_term_in_a_cycle():
    """No Z3 term of a whole ``check --engine smt`` waits for the collector, so when it runs does not matter."""
    from gravitas_smt.api import check, load_model

    model = load_model(str(REPO / "examples/csp/auv_energy.csp"))
    assert _z3_in_cycles(lambda: [check(model, a, engine="smt") for a in model.assertions]) == []


def _true():
    from gravitas_smt.lang.ast import Const

    return Const(True)


def _two_steps():
    """The module docstring's example: two steps that cost 1 and 2 and set ``last``."""
    from gravitas_smt.encode.window_dominance import Step
    from gravitas_smt.lang.ast import Assign, Block, Const, Name
    from gravitas_smt.lang.build import ge
    from gravitas_smt.lang.decl import VarDecl

    def go(c):
        return Block((Assign(Name("e"), "-=", Const(c)), Assign(Name("Lambda"), "-=", Const(c)),
                      Assign(Name("last"), "=", Const(9))))

    steps = [Step(0, 0, ge(Name("e"), Const(1)), go(1), "a"), Step(0, 0, ge(Name("e"), Const(2)), go(2), "b")]
    return steps, [VarDecl("e", (5,)), VarDecl("Lambda", (0,)), VarDecl("last", (0,), lo=0, hi=9)]
