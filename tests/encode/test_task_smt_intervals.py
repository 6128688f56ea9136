"""The fault check's interval pre-check (:func:`~gravitas_smt.encode.task_smt._interval_free`) against the template's
local query it replaces: where the intervals say a task cannot fault, Z3 must refute every one of its template's
fault conditions with the same box (the declared ranges of the written cells and the objective's range)."""

from __future__ import annotations

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT, _interval_free
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.mission.build import mission_gtn
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.task_level import survey_groups, survey_horizon, survey_pruning
from tests._twins import slow_twin

VARS = [VarDecl("x", (0,), lo=0, hi=3), VarDecl("y", (2,), lo=-2, hi=5), VarDecl("z", (0,)),
        VarDecl("a", (0, 1, 2), shape=(3,), lo=0, hi=4), VarDecl("k", (1,), lo=0, hi=1)]
CONSTS = {"T": (2, 0, 7), "M": ((1, 2), (3, 4))}


def _verdicts(enc: TaskSMT) -> dict[str, tuple[bool, bool]]:
    """Per task: (the intervals prove it fault-free, Z3 refutes its template's fault conditions with the box)."""
    rng = enc.objective_range()
    box = enc._box(rng)
    local = list(enc._template_ranges)
    if rng is not None:
        v = enc._T[enc.gtn.objective][0]
        local += [v >= rng[0], v <= rng[1]]
    out = {}
    for t in enc.tasks:
        free = box is not None and _interval_free(enc.enc.env, enc.gtn.tasks[t], box)
        faults = enc._task_template(t)[1]
        s = z3.Solver()
        s.add(local)
        s.add(z3.Or([fc for fc, _ in faults]) if faults else z3.BoolVal(False))
        r = s.check()
        assert r != z3.unknown
        out[t] = (free, r == z3.unsat)
    return out


def _enc(tasks: list[tuple[str, str]]) -> TaskSMT:
    # "touch" writes every variable, so that each ranges over its declared range in the box (a cell no task writes
    # is its initial value there)
    ts = [make_task(f"t{i}", guard, effect) for i, (guard, effect) in enumerate(tasks)]
    ts.append(make_task("touch", "true", "x = x; y = y; z = z; a[0] = a[0]; k = k;"))
    g = make_gtn([*ts, make_task("main", subtasks=[t.name for t in ts])], "main", VARS, consts=CONSTS)
    return TaskSMT(task_problem(g, 2))


CASES = [  # (guard, effect, the intervals prove it)
    ("x < 3", "x += 1;", True),  # x in 0..2, then 1..3
    ("x < 3", "x += 2;", False),  # x = 2 gives 4: a real fault
    ("true", "x = T[x];", False),  # T[3] is out of bounds, and T[0] = 2, T[2] = 7 is out of x's range
    ("x <= 2", "a[x] = T[x] - 3 + 3;", False),  # 7 is outside a's range
    ("x <= 1", "a[x] = T[x];", True),
    ("y >= a[1]", "y -= a[1];", True),  # the guard's fact keeps y at or above 0
    ("y >= 2", "y = y - 2; x = M[k][1] - 1;", True),
    ("z > 0", "z -= 1;", True),  # z has no range: nothing to fault
    ("x < 3 && a[1] < 4", "a[1] += 1;", True),
    ("x < 3 && a[x] < 4", "a[x] += 1;", False),  # a symbolic element is not refined: the template decides
    ("true", "x = x / 2;", False),  # a division: not taken, the template decides
    ("k == 1", "k = 2;", False),
]


@pytest.mark.parametrize("guard,effect,free", CASES)
def test_the_intervals_prove_only_what_the_template_refutes(guard, effect, free):
    got, refuted = _verdicts(_enc([(guard, effect)]))["t0"]
    assert got == free
    if got:
        assert refuted


_name = st.sampled_from(["x", "y", "z", "k", "1", "2", "0", "-1"])


@st.composite
def _exprs(draw, depth: int = 2) -> str:
    if depth == 0 or draw(st.booleans()):
        return draw(_name)
    kind = draw(st.sampled_from(["+", "-", "*", "T", "a", "M"]))
    a, b = draw(_exprs(depth - 1)), draw(_exprs(depth - 1))
    reads = {"T": f"T[{a}]", "a": f"a[{a}]", "M": f"M[{a}][{b}]"}
    return reads.get(kind, f"({a} {kind} {b})")


@st.composite
def _tasks(draw) -> tuple[str, str]:
    guard = " && ".join(f"{draw(_exprs())} {draw(st.sampled_from(['<', '<=', '>=', '==']))} {draw(_exprs())}"
                        for _ in range(draw(st.integers(0, 2)))) or "true"
    stmts = []
    for _ in range(draw(st.integers(1, 3))):
        target = draw(st.sampled_from(["x", "y", "z", "k", "a[x]", "a[k]", "a[1]"]))
        stmts.append(f"{target} {draw(st.sampled_from(['=', '+=', '-=', '*=']))} {draw(_exprs())};")
    return guard, " ".join(stmts)


@settings(max_examples=50, deadline=None)  # the fast tier; 150 in the slow twin below
@given(st.lists(_tasks(), min_size=1, max_size=3))
def test_where_the_intervals_prove_a_task_fault_free_z3_refutes_its_template(tasks):
    for t, (free, refuted) in _verdicts(_enc(tasks)).items():
        assert refuted or not free, t


test_where_the_intervals_prove_a_task_fault_free_z3_refutes_its_template_many = slow_twin(
    test_where_the_intervals_prove_a_task_fault_free_z3_refutes_its_template, max_examples=150
)


@pytest.mark.parametrize("level,areas", [(1, 6), (2, 4)])
def test_the_survey_gtns_tasks_are_proven_by_the_intervals_and_refuted_by_z3(level, areas):
    # as the engine runs it: with the survey's groups proven (at Level 2 they bound the objective's range)
    m = generate_mission(areas, 7)
    d = decision_problem(m, level)
    prob = survey_pruning(d)(task_problem(mission_gtn(m, level), survey_horizon(d)[0]))
    enc = TaskSMT(prob, groups=survey_groups(d)(prob))
    assert len(enc.check_groups()) == len(enc.groups)
    verdicts = _verdicts(enc)
    assert all(free and refuted for free, refuted in verdicts.values()), verdicts
    # without the groups Λ's range faults are not refuted locally at Level 2: neither way proves them
    verdicts = _verdicts(TaskSMT(prob))
    assert all(refuted or not free for free, refuted in verdicts.values())
    assert level == 1 or not all(free for free, _ in verdicts.values())


@pytest.mark.parametrize("table, shape_flat", [
    ((4, -2, 7), ((3,), (4, -2, 7))),
    (((1, 2), (3, 4), (5, 6)), ((3, 2), (1, 2, 3, 4, 5, 6))),
    (((1, 2), (3,)), (None, None)),  # ragged
    (((1, 2), ()), (None, None)),
    ((True, 0), ((2,), (True, 0))),  # a bool entry: the general walk, the same answer
    ((((1,), (2,)), ((3,), (4,))), ((2, 2, 1), (1, 2, 3, 4))),
    ((), (None, None)),
    (5, (None, None)),
])
def test_constant_tables_shapes_and_values_read_row_by_row(table, shape_flat):
    from gravitas_smt.encode.ranges import _table_shape

    assert _table_shape(table) == shape_flat


def test_an_assignment_says_what_it_wrote_before_the_cut():
    from gravitas_smt.encode.ranges import IntervalState
    from gravitas_smt.gtn.build import block
    from gravitas_smt.lang.decl import Layout
    from gravitas_smt.lang.interp import Env

    env = Env(Layout(VARS), CONSTS)
    s = IntervalState(env, {"x": [(0, 3)], "y": [(-2, 5)], "z": [None], "a": [(0, 4)] * 3, "k": [(0, 1)]})
    assert s.assign(block("x += 2;").stmts[0]) == (True, {0: (2, 5)}) and s.vals["x"] == [(2, 3)]
    assert s.assign(block("a[x - 2] = T[x];").stmts[0]) == (True, {0: (7, 7), 1: (7, 7)})  # T[2], within bounds
    assert s.assign(block("y = 9;").stmts[0]) == (False, {0: (9, 9)})  # always outside -2..5: only faults
