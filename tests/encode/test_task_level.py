"""The task-level form of a GTN: automaton, plan-length bound (checked exhaustively), Z3 encoding."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace

import pytest

from gravitas_smt.encode.task_bound import task_bound
from gravitas_smt.encode.task_level import task_automaton, task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import ModelError, OptionError
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.gtn.semantics import executions, resolve
from gravitas_smt.lang.ast import TRUE
from gravitas_smt.lang.decl import VarDecl
from tests.gtn.pipeline_oracle import family
from tests.gtn.test_example import EX


def _longest_attempts(g, horizon):
    """Every attempt of the root, enumerated to a length no attempt reaches (checked)."""
    cap = horizon + len(g.tasks) + 1
    traces = executions(g, cap, complete=False)
    assert max(map(len, traces)) < cap  # the enumeration saw every attempt
    return traces


@pytest.mark.parametrize("g", [family.pipeline(2, 0), family.pipeline(2, 3), EX.auv_gtn()], ids=str)
def test_bound_covers_every_attempt(g):
    r = resolve(g)
    b = task_bound(r)
    labels = {t.label: n for n, t in r.tasks.items()}
    trivial = {n for n, t in r.tasks.items() if not t.effect.stmts and t.guard == TRUE}
    for tr in _longest_attempts(g, b.horizon):
        counts = Counter(labels[e] for e in tr)
        assert sum(c for n, c in counts.items() if n not in trivial) <= b.horizon
        for n, c in counts.items():
            assert c <= b.executions[n], (n, tr)


def test_a_bound_one_too_small_is_caught():
    """A claimed-complete horizon one below the true bound: the solver finds a longer attempt.

    (With energy to spare every survey fits, so the survey's bound is reached by a plan.)
    """
    prob = task_problem(EX.auv_gtn(energy=1000))
    assert TaskSMT(prob).verify_bound() is True
    wrong = replace(prob, horizon=prob.horizon - 1)
    assert TaskSMT(wrong, counts=False).verify_bound() is False


def test_no_bound_needs_a_horizon_and_is_then_not_complete():
    inc = make_task("inc", "x < 100", "x += 1;")  # a counter: at most 100 executions
    grow = make_task("grow", effect="y += 1;")
    g = make_gtn([inc, grow, make_task("main", subtasks=["inc", "grow"])], "main",
                 [VarDecl("x", (0,)), VarDecl("y", (0,))])
    b = task_bound(resolve(g))
    assert b.executions["inc"] == 100 and b.executions["grow"] is None and b.horizon is None
    with pytest.raises(OptionError, match="give a horizon"):
        task_problem(g)
    assert task_problem(g, 3).complete is False


def test_automaton_folds_trivial_transitions():
    aut = task_automaton(resolve(family.pipeline(2, 0)))
    rec = [e for e in aut.edges if e.task == "recover"]
    assert rec and all(e.before == ("inspection",) for e in rec)
    assert "main" not in {e.task for e in aut.edges}  # a trivial tail never takes a step


def test_a_reachable_fault_is_reported_with_its_trace():
    bad = make_task("bump", "x < 3", "x += 2;")  # x:{0..3}: 2 + 2 = 4 is out of range
    g = make_gtn([bad, make_task("main", subtasks=["bump"])], "main", [VarDecl("x", (0,), lo=0, hi=3)])
    enc = TaskSMT(task_problem(g))
    with pytest.raises(ModelError, match="outside its range") as exc:
        enc.check_faults()
    assert exc.value.trace[-1] == "bump"


# ------------------------------------------------------------------ the loop's solver (2026-12-17)
def test_the_finite_domain_and_default_solvers_agree_with_the_oracle():
    from tests.gtn.pipeline_oracle import optimum as oracle

    prob = task_problem(family.pipeline(2, 3))
    want = oracle(family.instance(2, 3))[0]
    for solver in ("fd", "lia"):
        enc = TaskSMT(prob, solver=solver)
        best, proven, st = enc.solve()
        assert proven and best[1] == want
        assert st["solver"] == ("finite domain (sat)" if solver == "fd" else "lia")


def test_the_finite_domain_bounds_cover_every_integer_and_hold_at_the_start():
    import z3

    enc = TaskSMT(task_problem(family.pipeline(2, 0)))
    bounds, why = enc.finite_bounds()
    assert bounds is not None, why
    s = z3.Solver()
    s.add(enc.core + bounds)
    assert s.check() == z3.sat  # the initial state and some run satisfy them


def test_an_unbounded_constraint_falls_back_to_the_default_solver():
    import z3

    enc = TaskSMT(task_problem(family.pipeline(1, 3)))
    free = z3.Int("free")  # a caller's constraint over an integer no bound covers
    enc.extra = [free >= enc.lam]
    best, proven, st = enc.solve()
    assert proven and st["solver"].startswith("lia (the finite-domain solver gave up")


def test_an_unknown_solver_is_refused():
    from gravitas_smt.gtn_plan import plan_gtn

    with pytest.raises(OptionError):
        plan_gtn(family.pipeline(1, 0), "smt", solver="maybe")
    with pytest.raises(OptionError):
        plan_gtn(family.pipeline(1, 0), "smt", relax=True)  # removed on 2026-12-17: an unknown option


def test_a_gtn_whose_every_task_is_folded_away_has_no_edge_to_choose():
    # found by the slow arc-rows property (2026-12-17): TaskSMT built AtMost over no edge literal at all
    g = make_gtn([make_task("t0"), make_task("t1", subtasks=["t0"])], "t1",
                 [VarDecl("v0", (0,), lo=0, hi=2)])
    prob = task_problem(g, 3)
    assert not task_automaton(g).edges
    best, proven = TaskSMT(prob, window=False, solver="lia").solve()[:2]
    assert proven and best is not None and best[1] == 0


def test_a_horizon_above_the_proven_bound_is_capped_at_it():
    """No plan is longer than the proven bound: unrolling 100000 steps (it ran for minutes) only costs time."""
    from gravitas_smt.gtn.load import load_gtn
    from tests.conftest import EXAMPLES

    g = load_gtn(str(EXAMPLES / "gtn" / "harbour.toml"))
    bound = task_problem(g).horizon
    for h in (bound, bound + 1, 100_000):
        p = task_problem(g, h)
        assert p.complete and p.horizon == bound, h
        assert ("capped at the proven bound" in p.bound_reason) is (h > bound)
