"""``goals --horizon K`` counts steps of the large-block system on both checkers, which agree.

Regression (issue 12): the horizon counted the model's events, ``tau`` steps included, while
the complete horizons of the SMT checker counted block steps (one per task execution); now a
horizon is ``K`` block steps for the explicit and the SMT checker alike. On a GTN a block step
is one task execution, and one more opens the root task.

The SMT checker's speed-ups (the goals' slice, the finite-domain solver over per-step ranges)
must not change an answer: checked against Z3's arithmetic solver on the unsliced system, and
the ranges and the slice against breadth-first search of the block system.
"""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES
from goals_testlib import brute_force
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.encode.ranges import step_ranges
from gravitas_smt.encode.slicing import slice_system
from gravitas_smt.goals.checker import is_minimal_conflict
from gravitas_smt.goals.cores import core_conflict
from gravitas_smt.goals.manager import consistent, minimal_conflicts, problem_of, select_goals
from gravitas_smt.goals.minimise import minimal_conflict
from gravitas_smt.goals.problem import make_checker, model_problem
from gravitas_smt.goals.smt_checker import SmtChecker
from gravitas_smt.gtn.load import load_gtn
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import TransitionSystem
from tests._twins import slow_twin

REPORT = str(EXAMPLES / "goals" / "report.csp")


# ---------------------------------------------------------------- exact step counts
@pytest.fixture(scope="module")
def pipeline4():
    model, _ = gtn_model_and_names(load_gtn(str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(4, 0)"))
    return model


# the fewest task executions that reach each goal set, from the family's definition (the vehicle
# starts surfaced at the dock; inspecting needs a dive; recovery needs it surfaced), plus one
# block step into the root task: recover; transmit, recover; dive, inspect(1); dive, inspect(1),
# inspect(2); dive, inspect(2), surface, recover
NEEDED = [
    (["recovered_ok"], 2),
    (["sent == 1", "recovered_ok"], 3),
    (["inspected[1] == 1"], 3),
    (["inspected[1] == 1", "inspected[2] == 1"], 4),
    (["inspected[2] == 1", "recovered_ok"], 5),
]


@pytest.mark.parametrize("engine", ["explicit", "smt"])
@pytest.mark.parametrize("goals, k", NEEDED)
def test_a_horizon_of_the_needed_block_steps_finds_the_goals_and_one_less_does_not(pipeline4, engine, goals, k):
    problem = problem_of(pipeline4, goals)
    found = consistent(problem, engine=engine, horizon=k)
    assert found.achievable and found.qualifier != "proven"
    short = consistent(problem, engine=engine, horizon=k - 1)
    assert not short.achievable and short.qualifier == f"within {k - 1} steps"


def test_the_cli_horizon_counts_block_steps_on_both_methods(capsys):
    """surface -> satCom -> dive -> the end is one block step: within 1 step reports, within 0 not;
    the witness stops at satCom, where the goal holds, not at the block's end."""
    for k, code in ((1, 0), (0, 1)):
        assert main(["goals", REPORT, "--goals", "goalCompleteSurvey", "--process", "auvReportAvoiding",
                     "--horizon", str(k), "--format", "json"]) == code
        data = json.loads(capsys.readouterr().out)
        assert data["achievable"] is (k == 1) and data["horizon"] == k
        conflict = None if k == 1 else ["goalCompleteSurvey"]
        assert data["conflicts"] == {"core": conflict, "minimise": conflict}
        if k == 1:
            assert data["witness"] == ["surface", "satCom"]


def _meets_first_at_its_end(system, witness, goal) -> bool:
    """The witness replays to a state where ``goal`` holds, and no shorter prefix of it does."""
    def meets(n: int) -> bool:
        r = replay(system, witness[:n])
        return r.ok and any(evaluate(goal, system.env, s[1]) for s in r.states)

    return meets(len(witness)) and not any(meets(n) for n in range(len(witness)))


@pytest.mark.parametrize("engine", ["explicit", "smt"])
def test_a_bounded_witness_stops_where_the_goals_hold_as_the_unbounded_one_does(pipeline4, engine):
    """Regression (issue 12, item 5): ``--horizon 7`` printed ``inspection -> recover -> main -> terminate``,
    the last block's bookkeeping after the state where ``recovered_ok`` holds; without a horizon the
    witness ends at ``recover``. The selection's plan stops likewise, at its optimal state."""
    problem = problem_of(pipeline4, ["recovered_ok"])
    bounded = consistent(problem, engine=engine, horizon=7).witness
    assert _meets_first_at_its_end(problem.system, bounded, problem.goals["recovered_ok"].condition)
    assert bounded[-1] == "recover"
    if engine == "explicit":  # both breadth-first: the same nearest state
        assert bounded == consistent(problem, engine="explicit").witness == ("tau", "inspection", "recover")
    sel = select_goals(problem, engine=engine, horizon=7)
    assert sel.plan[-1] == "recover" and replay(problem.system, sel.plan).ok
    end = replay(problem.system, sel.plan).states
    assert any(problem.system.env.layout.describe(s[1]) == sel.values for s in end)


def test_the_cli_prints_the_cut_witness_and_plan_with_a_horizon(capsys):
    target = str(EXAMPLES / "gtn" / "pipeline.py") + ":pipeline(6, 0)"
    for extra in ([], ["--horizon", "7"]):
        assert main(["goals", target, *extra, "--format", "json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert data["witness"] == ["tau", "inspection", "recover"], extra
        assert data["witness_tasks"] == ["inspection", "recover"]
        assert data["selection"]["plan"][-1] == "recover" and data["selection"]["tasks"][-1] == "recover"


def test_bounded_conflicts_are_cross_checked_at_one_horizon(pipeline4):
    """Within 4 block steps {inspected[1], inspected[2], recovered} conflict (5 are needed),
    and the core (smt) and minimise (explicit) methods answer the same question. Each inspection
    with the recovery needs 5 (NEEDED), both inspections 4: two minimal conflicts, so the methods
    may name either (which one Z3's core names depends on its history in the process)."""
    goals = ["inspected[1] == 1", "inspected[2] == 1", "recovered_ok"]
    report = minimal_conflicts(pipeline4, goals, method="both", horizon=4)
    muses = {frozenset({"inspected[1] == 1", "recovered_ok"}), frozenset({"inspected[2] == 1", "recovered_ok"})}
    assert not report.achievable and set(report.conflicts.values()) <= muses
    assert report.conflicts["core"] is not None and report.qualifier == "within 4 steps"


# ---------------------------------------------------------------- random models with bookkeeping
atoms = st.builds(
    lambda v, op, c: f"{v} {op} {c}", st.sampled_from("xy"), st.sampled_from(["==", "!=", "<=", ">="]),
    st.integers(0, 3),
)
conditions = st.lists(atoms, min_size=1, max_size=2).map(" && ".join)
goal_conditions = st.one_of(conditions, st.sampled_from(["cost >= 2", "cost <= -1", "cost == 1 && x >= 1"]))


@st.composite
def event(draw, name: str) -> str:
    var = draw(st.sampled_from("xy"))
    op, amount = draw(st.sampled_from([("+", 1), ("+", 2), ("-", 1)]))
    safe = f"{var} <= {3 - amount}" if op == "+" else f"{var} >= {amount}"
    guard = draw(st.one_of(st.none(), conditions))
    cost = draw(st.sampled_from(["", " cost = cost + 1;", f" cost = cost + {var};", " cost = cost - y;",
                                 " cost = cost * 2;"]))
    return f"[{safe if guard is None else f'{safe} && {guard}'}] {name}{{{var} = {var} {op} {amount};{cost}}}"


@st.composite
def branch(draw, name: str) -> str:
    ev = draw(event(name))
    t, u = draw(st.integers(0, 2)), draw(st.integers(0, 2))
    shape = draw(st.integers(0, 3))
    if shape == 0:
        return f"({ev} -> P{t}())"
    if shape == 1:  # an internal choice: tau steps
        return f"(({ev} -> Skip <> Skip); P{t}())"
    if shape == 2:  # sequential composition: a tau step at the Skip
        return f"({ev} -> Skip; P{t}())"
    return f"(if ({draw(conditions)}) {{ {ev} -> P{t}() }} else {{ {name}e -> P{u}() }})"


@st.composite
def models(draw) -> str:
    procs = []
    for p in range(3):
        bs = [draw(branch(f"ev{p}_{j}")) for j in range(draw(st.integers(1, 2)))]
        procs.append(f"P{p}() = {' [] '.join(bs)};")
    return "var x:{0..3} = 0;\nvar y:{0..3} = 0;\nvar cost = 0;\n" + "\n".join(procs) + "\n#assert P0() deadlockfree;\n"


def block_depths(system, horizon: int) -> dict:
    """Every state within ``horizon`` steps of ``system`` (its own ``successors``), with its depth."""
    depth = {system.initial(): 0}
    frontier = [system.initial()]
    for d in range(1, horizon + 1):
        nxt = []
        for s in frontier:
            for _, t in system.successors(s):
                if t not in depth:
                    depth[t] = d
                    nxt.append(t)
        frontier = nxt
    return depth


@settings(max_examples=6, deadline=None)  # the fast tier; 60 in the slow twin below
@given(models(), st.lists(goal_conditions, min_size=2, max_size=4, unique=True), st.integers(0, 4))
def test_bounded_checkers_agree_with_block_step_search(text, goals, horizon):
    problem = model_problem(parse_model(text), goals)
    assume(isinstance(problem.system, TransitionSystem))  # not a process term that grows
    blocks = problem.blocks()
    states = block_depths(blocks, horizon)
    env = blocks.env
    names = problem.goals.names

    class Truth:  # achievable within the horizon, by breadth-first search of the block system
        goals = problem.goals
        calls = 0

        def achievable(self, asked, background=()):
            cond = problem.goals.condition(frozenset(asked) | frozenset(background))
            return any(evaluate(cond, env, s[1]) for s in states)

    truth = brute_force(Truth(), names)
    explicit = make_checker(problem, "explicit", horizon)
    # the checker make_checker gives, without its completeness bound (slow here: encode/bounds.py)
    smt = SmtChecker(blocks, problem.goals, horizon)
    plain = SmtChecker(blocks, problem.goals, horizon, slicing=False, solver="lia")
    assert brute_force(explicit, names) == truth
    assert brute_force(smt, names) == truth
    assert brute_force(plain, names) == truth
    for reached in truth[1]:  # every witness stops at the first state where its goals hold
        for checker in (explicit, smt):
            assert checker.achievable(reached)
            assert _meets_first_at_its_end(problem.system, checker.last.witness, problem.goals.condition(reached))
    muses = truth[0]
    by_core, by_minimise = core_conflict(smt, names), minimal_conflict(explicit, names)
    assert (by_core is None) == (by_minimise is None) == (not muses)
    if by_core is not None:
        assert by_core in muses and by_minimise in muses
        assert is_minimal_conflict(explicit, by_core) and is_minimal_conflict(smt, by_minimise)
    # the ranges hold every value reached, and the slice reaches the same needed values
    ranges = step_ranges(blocks, horizon)
    layout = blocks.layout
    for s, d in states.items():
        for n, rs in ranges[d].items():
            off = layout[n].offset
            assert all(r is None or r[0] <= s[1][off + i] <= r[1] for i, r in enumerate(rs))
    sliced, dropped = slice_system(blocks, [g.condition for g in problem.goals])
    keep = [i for n in layout.slots if n not in dropped for i in range(layout[n].offset,
                                                                        layout[n].offset + layout[n].decl.size)]
    project = lambda st: {(t[0], tuple(t[1][i] for i in keep)) for t in st}  # noqa: E731
    assert project(block_depths(sliced, horizon)) == project(states)


test_bounded_checkers_agree_with_block_step_search_many = slow_twin(
    test_bounded_checkers_agree_with_block_step_search, max_examples=60
)


# ---------------------------------------------------------------- the solver and the slice
def test_lambda_is_sliced_away_and_the_finite_domain_solver_answers(pipeline4):
    problem = problem_of(pipeline4, ["inspected[1] == 1", "inspected[4] == 1"])
    smt = make_checker(problem, "smt")
    assert "Lambda" in smt.dropped and smt.solver_note == "finite domain (sat)"
    assert smt.achievable(["inspected[1] == 1"]) and "inspect.1" in smt.last.witness


def test_an_unbounded_integer_keeps_the_arithmetic_solver():
    model = parse_model("var c = 5; var d = 0;\nP() = [c >= 1] half{c = c / 2; d = d + 1} -> P() [] stop -> Skip;\n"
                        "#assert P() deadlockfree;\n")
    smt = make_checker(model_problem(model, ["c == 0", "c == 1", "d >= 3"]), "smt", 4)
    assert smt.solver_note.startswith("lia") and not smt.dropped
    assert smt.achievable(["c == 0", "d >= 3"]) and not smt.achievable(["c == 1", "d >= 3"])


def test_a_deep_expression_is_ranged_and_sliced_without_a_deep_python_stack():
    """Regression: the step ranges and the slice's safety check recursed on the Python stack, so an
    update ``cost += 1 + 1 + ... + 1`` 5,000 terms long was a RecursionError; both now walk iteratively."""
    from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
    from gravitas_smt.lang.build import eq, le
    from gravitas_smt.lang.decl import Layout, VarDecl
    from gravitas_smt.lang.interp import Env
    from gravitas_smt.ts.system import Edge, Location

    e = Const(1)
    for _ in range(5_000):
        e = Binary(Op.ADD, e, Const(1))
    lay = Layout([VarDecl("x", (0,), lo=0, hi=3), VarDecl("cost", (0,))])
    up = Block((Assign(Name("x"), "+=", Const(1)), Assign(Name("cost"), "+=", e)))
    ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "up", guard=le("x", 2), update=up),))
    assert [r["cost"] for r in step_ranges(ts, 2)] == [[(0, 0)], [(0, 5_001)], [(0, 10_002)]]
    assert slice_system(ts, [eq("x", 3)])[1] == {"cost"}
