"""GTN construction: what is accepted, and each class of bad input with its message."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import SemanticError
from gravitas_smt.gtn import GTN, Conversion, Resource, Task, default_label, make_gtn
from gravitas_smt.lang.ast import Assign, Block, Const, Fold, Index, Local, Name, Op
from gravitas_smt.lang.build import conj, eq, ge, lt
from gravitas_smt.lang.decl import VarDecl

LAM = VarDecl("Lambda", (0,))
X = VarDecl("x", (0,), lo=0, hi=3)


def gtn(tasks, root="main", variables=(LAM, X), **kw):
    return GTN({t.name: t for t in tasks}, root, tuple(variables), **kw)


def test_a_small_gtn_and_its_queries():
    g = gtn([Task("a"), Task("b", subtasks=("a",)), Task("main", subtasks=("b", "a"))])
    assert g.task("main").subtasks == ("b", "a")
    assert g.reachable_tasks() == ("main", "b", "a")
    assert not g.task("main").primitive and g.task("a").primitive
    assert sorted(g.hierarchy().edges) == [("b", "a"), ("main", "a"), ("main", "b")]


def test_shared_subtask_is_a_dag_not_a_cycle():
    gtn(
        [
            Task("a"),
            Task("b", subtasks=("a",)),
            Task("c", subtasks=("a",)),
            Task("main", subtasks=("b", "c")),
        ]
    )


@pytest.mark.parametrize(
    "name, label",
    [
        ("goto(3)", "goto.3"),
        ("survey(1, 2)", "survey.1.2"),
        ("go(0,0)", "go.0.0"),
        ("x(a)", "x(a)"),
        ("main", "main"),
    ],
)
def test_default_labels(name, label):
    assert default_label(name) == label


def test_event_overrides_the_label():
    assert Task("goto(3)", event="go.3.1").label == "go.3.1"


@pytest.mark.parametrize(
    "tasks, root, message",
    [
        ([Task("main", subtasks=("nope",))], "main", "unknown sub-task 'nope'"),
        ([Task("a")], "main", "root task 'main' is not a task"),
        (
            [Task("a", subtasks=("b",)), Task("b", subtasks=("a",)), Task("main", subtasks=("a",))],
            "main",
            "cyclic",
        ),
        ([Task("main", subtasks=("main",))], "main", "cyclic"),
        (
            [Task("a", event="go.1"), Task("main", subtasks=("a",), event="go.1")],
            "main",
            "share the event label 'go.1'",
        ),
        ([Task("main", guard=lt(Name("y"), 2))], "main", "guard of task main: undeclared name y"),
        (
            [Task("main", effect=Block((Assign(Name("y"), "=", Const(1)),)))],
            "main",
            "effect of task main: cannot assign to y",
        ),
        (
            [Task("main", effect=Block((Assign(Name("x"), "=", Name("z")),)))],
            "main",
            "undeclared name z",
        ),
        ([Task("main", consumes=(("x", 1),))], "main", "'x' is not a resource"),
    ],
)
def test_bad_gtns(tasks, root, message):
    with pytest.raises(SemanticError, match=message):
        gtn(tasks, root)


def test_the_cycle_is_named():
    with pytest.raises(SemanticError, match=r"a -> b -> a|b -> a -> b"):
        gtn([Task("a", subtasks=("b",)), Task("b", subtasks=("a",)), Task("main", subtasks=("a",))])


def test_key_must_be_the_task_name():
    with pytest.raises(SemanticError, match="holds a task named 'b'"):
        GTN({"a": Task("b")}, "a", (LAM,))


def test_constants_cannot_be_assigned_and_tables_can_be_read():
    ok = Task(
        "main",
        guard=eq(Index(Name("T"), Name("x")), 1),
        effect=Block((Assign(Name("x"), "=", Name("N")),)),
    )
    gtn([ok], consts={"T": (0, 1, 2), "N": 2})
    bad = Task("main", effect=Block((Assign(Name("N"), "=", Const(1)),)))
    with pytest.raises(SemanticError, match="cannot assign to N"):
        gtn([bad], consts={"N": 2})


def test_locals_and_fold_variables_are_in_scope():
    body = Block((Local("t", Name("x")), Assign(Name("x"), "=", Name("t"))))
    fold = Fold(Op.AND, "i", Const(0), Const(2), ge(Name("i"), 0))
    gtn([Task("main", guard=fold, effect=body)])
    with pytest.raises(SemanticError, match="undeclared name i"):
        gtn([Task("main", guard=conj(fold, ge(Name("i"), 0)))])


def test_unknown_function():
    from gravitas_smt.lang.ast import Call

    with pytest.raises(SemanticError, match="unknown function f"):
        gtn([Task("main", guard=eq(Call("f", (Name("x"),)), 0))])
    gtn([Task("main", guard=eq(Call("f", (Name("x"),)), 0))], funcs={"f": abs})


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"objective": "score"}, "objective 'score' must be a declared integer scalar"),
        ({"resources": (Resource("energy", 5),)}, "resource 'energy' must be a declared"),
        ({"resources": (Resource("x", 5),)}, "its variable starts at 0, but its launch amount is 5"),
        ({"critical": ("c",)}, "critical goal 'c' is not a named goal"),
        ({"critical": ("c",), "goals": {"c": eq(Name("x"), 1)}}, "not a conjunct of the goal"),
        ({"goals": {"a": Name("b"), "b": Name("a")}}, "cycle"),
        ({"consts": {"x": 1}}, "'x' is declared twice"),
        ({"goal": eq(Name("q"), 1)}, "the goal: undeclared name q"),
    ],
)
def test_bad_declarations(kw, message):
    with pytest.raises(SemanticError, match=message):
        gtn([Task("main")], **kw)


def test_critical_goal_as_a_conjunct_by_name_or_by_expression():
    c = eq(Name("x"), 1)
    gtn([Task("main")], goals={"c": c}, critical=("c",), goal=conj(ge(Name("x"), 0), Name("c")))
    gtn([Task("main")], goals={"c": c}, critical=("c",), goal=conj(c, ge(Name("x"), 0)))


def test_make_gtn_declares_resources_objective_and_critical_goals():
    g = make_gtn(
        [Task("main", consumes=(("energy", 3),))],
        "main",
        [X],
        resources=[Resource("energy", 10, Conversion.paper())],
        goals={"c": eq(Name("x"), 0)},
        critical=["c"],
    )
    assert g.decl("energy") == VarDecl("energy", (10,))
    assert g.decl("Lambda") == VarDecl("Lambda", (0,))
    assert g.goal == Name("c")
    assert g.task("main").consumes == (("energy", Const(3)),)


def test_make_gtn_rejects_duplicate_task_names():
    with pytest.raises(SemanticError, match="two tasks are named 'a'"):
        make_gtn([Task("a"), Task("a")], "a")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"name": ""}, "non-empty name"),
        ({"name": "a", "subtasks": "bc"}, "not a string"),
        ({"name": "a", "event": "go 1"}, "bad event label"),
        ({"name": "a", "reward": True}, "reward must be an int"),
        ({"name": "a", "guard": "x > 1"}, "guard must be an expression"),
        ({"name": "a", "consumes": (("e", 1.5),)}, "amount must be an expression or an int"),
    ],
)
def test_bad_tasks(kwargs, message):
    with pytest.raises(SemanticError, match=message):
        Task(**kwargs)


def test_critical_goal_that_is_a_conjunction_stays_valid_once_inlined():
    # regression (found by the round-trip property): resolve() inlines g0 = (a && b) into the goal,
    # which flattens to the conjuncts a, b; the critical-goal check must still accept it
    from gravitas_smt.gtn import resolve

    c = conj(lt(Name("x"), 2), ge(Name("x"), 1))
    g = make_gtn(
        [Task("main")], "main", [X], goals={"g0": c, "g1": Name("g0")}, critical=["g0", "g1"]
    )
    r = resolve(g)
    assert r.goal == c and r.goals["g1"] == c  # g1 is g0, already a conjunct


def test_make_task_names_the_task_and_the_field_of_bad_csp_text():
    """From Python, CSP# text that does not parse says which task and which of its fields (was <input>:1:5)."""
    from gravitas_smt.errors import InputError
    from gravitas_smt.gtn import make_task

    with pytest.raises(InputError, match=r"^task a: guard 1:5: syntax error") as exc:
        make_task("a", guard="x ==")
    assert "^" in exc.value.context
    with pytest.raises(InputError, match=r"^task b: effect 1:\d+: "):
        make_task("b", effect="x = ;")
    with pytest.raises(InputError, match=r"^task c: consumes energy 1:\d+: "):
        make_task("c", consumes={"energy": "3 +"})
    with pytest.raises(InputError, match=r"^task d: reward 1:\d+: "):
        make_task("d", reward="*")
