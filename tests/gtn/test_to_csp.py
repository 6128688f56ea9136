"""The CSP# text of the paper's template, line by line, and the names that lead back."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import UnsupportedError
from gravitas_smt.gtn import Conversion, Resource, Task, emit, make_gtn, sanitise, to_csp
from gravitas_smt.lang.ast import Assign, Block, Const, Index, Name
from gravitas_smt.lang.build import conj, eq, lt
from gravitas_smt.lang.decl import VarDecl

X = VarDecl("x", (0,), lo=0, hi=3)


def lines(text: str) -> list[str]:
    return text.strip().splitlines()


def test_template_for_unordered_tasks_parenthesises_the_choice():
    g = make_gtn([Task("a"), Task("b"), Task("main", subtasks=("a", "b"))], "main")
    out = lines(to_csp(g))
    assert "sub_main() = (a() <> b()); (sub_main() <> Skip);" in out
    assert "main() = (sub_main() <> Skip); trans_main();" in out
    assert "trans_a() = a -> Skip;" in out and "a() = trans_a();" in out
    assert out[-1] == "#assert main() reaches goal with max(Lambda);"


def test_template_for_ordered_tasks():
    g = make_gtn(
        [Task("a"), Task("b"), Task("main", subtasks=("a", "b", "a"), ordered=True)], "main"
    )
    out = lines(to_csp(g))
    assert "main() = a(); b(); a(); trans_main();" in out
    assert not any(line.startswith("sub_main") for line in out)


def test_guard_effect_and_resources_in_the_prefix():
    t = Task(
        "go",
        lt(Name("x"), 3),
        Block((Assign(Name("x"), "+=", Const(1)),)),
        consumes=(("energy", 4),),
        reward=10,
    )
    g = make_gtn([t], "go", [X], resources=[Resource("energy", 20, Conversion("linear", (2.0,)))])
    assert (
        "trans_go() = [((x < 3) && (energy >= 4))] "
        "go{Lambda -= 8; energy -= 4; Lambda += 10; x += 1;} -> Skip;" in lines(to_csp(g))
    )


def test_declarations():
    g = make_gtn(
        [Task("main", guard=eq(Index(Index(Name("T"), Name("x")), Const(1)), Name("N")))],
        "main",
        [
            X,
            VarDecl("a", (1, 2, 3), shape=(3,)),
            VarDecl("b", (False,), is_bool=True),
            VarDecl("h", (5,), hidden=True),
            VarDecl("m", (0, 1, 2, 3), shape=(2, 2), lo=0, hi=9),
        ],
        consts={"N": 4, "M": -2, "T": ((0, 1), (2, 3)), "F": True},
    )
    out = lines(to_csp(g))
    for want in [
        "#define N 4;",
        "#define M -2;",
        "#define F true;",
        "var T[2][2] = [0, 1, 2, 3]; // constant table",
        "var x:{0..3} = 0;",
        "var a[3] = [1, 2, 3];",
        "var b = false;",
        "hvar h = 5;",
        "var m[2][2]:{0..9} = [0, 1, 2, 3];",
        "var Lambda = 0;",
    ]:
        assert want in out
    assert emit(g).names.tables == ("T",)


def test_half_open_range_is_unsupported():
    g = make_gtn([Task("main")], "main", [VarDecl("x", (0,), lo=0)])
    with pytest.raises(UnsupportedError, match="half-open range of variable x"):
        to_csp(g)


def test_ragged_table_is_unsupported():
    g = make_gtn([Task("main")], "main", consts={"T": ((1, 2), (3,))})
    with pytest.raises(UnsupportedError, match="ragged"):
        to_csp(g)


def test_goals_are_defines_and_inlined():
    g = make_gtn(
        [Task("main", guard=Name("low"))],
        "main",
        [X],
        goals={"low": lt(Name("x"), 2), "one": eq(Name("x"), 1)},
        critical=["one"],
        goal=conj(Name("low"), lt(Name("Lambda"), 5)),
    )
    out = lines(to_csp(g))
    assert "#define low (x < 2);" in out and "#define one (x == 1);" in out
    assert "#define goal (((x < 2) && (Lambda < 5)) && (x == 1));" in out
    assert "trans_main() = [(x < 2)] main -> Skip;" in out


def test_a_goal_called_goal_gets_a_fresh_define():
    g = make_gtn([Task("main")], "main", [X], goals={"goal": eq(Name("x"), 0)}, critical=["goal"])
    e = emit(g)
    assert e.names.goal == "goal_1"
    assert "#define goal (x == 0);" in lines(e.text) and "#define goal_1 (x == 0);" in lines(e.text)
    assert lines(e.text)[-1] == "#assert main() reaches goal_1 with max(Lambda);"


def test_names_are_sanitised_and_mapped_back():
    tasks = [
        Task("goto(1, 2)"),
        Task("survey(LR)", event="go.LR.0"),
        Task("Skip"),
        Task("main", subtasks=("goto(1, 2)", "survey(LR)", "Skip")),
    ]
    e = emit(make_gtn(tasks, "main"))
    n = e.names
    assert n.process["goto(1, 2)"] == "goto_1__2_" and n.event["goto(1, 2)"] == "goto.1.2"
    assert n.event["survey(LR)"] == "go_LR_0" and n.process["survey(LR)"] == "survey_LR_"
    assert n.process["Skip"] == "Skip_" and n.event["Skip"] == "Skip_"
    assert "trans_survey_LR_() = go_LR_0 -> Skip;" in lines(e.text)
    assert n.task_of_process["trans_goto_1__2_"] == "goto(1, 2)"
    assert n.tasks_of(("tau", "goto.1.2", "go_LR_0", "tau", "main", "terminate")) == (
        "goto(1, 2)",
        "survey(LR)",
        "main",
    )


def test_name_collisions_get_suffixes():
    tasks = [
        Task("a b"),
        Task("a_b"),
        Task("trans_a_b"),
        Task("main", subtasks=("a b", "a_b", "trans_a_b")),
    ]
    n = emit(make_gtn(tasks, "main", [VarDecl("a_b_x", (0,))])).names
    procs = [*n.process.values(), *n.trans.values(), *n.sub.values()]
    assert len(set(procs)) == len(procs)
    assert len(set(n.event.values())) == 4


def test_sanitise():
    assert sanitise("survey(1, 2)") == "survey_1__2_"
    assert sanitise("if") == "if_" and sanitise("9lives") == "_9lives"


def test_indices_print_as_pat_prints_them_and_terminate_is_reserved():
    tasks = [
        Task("a", event="go.01.2"),
        Task("b", event="terminate"),
        Task("main", subtasks=("a", "b")),
    ]
    n = emit(make_gtn(tasks, "main")).names
    assert n.event["a"] == "go.1.2" and n.task_of_event["go.1.2"] == "a"
    assert n.event["b"] == "terminate_"
