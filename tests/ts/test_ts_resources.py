"""The resource analysis: what it proves, and every rule that makes it refuse a variable."""

from __future__ import annotations

import pytest

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.lang.ast import Name
from gravitas_smt.mission import generate_mission
from gravitas_smt.mission.validate import model_system
from gravitas_smt.ts.resources import ResourceError, analyse, declared_in


def analysis(text: str, index: int = 0, exhaustive: bool | None = None, declared=()):
    m = parse_model(text)
    a = m.assertions[index]
    ts = build_system(m, a.process)
    goal = resolve_conditions(a.condition, m.conditions) if a.condition is not None else None
    obj = resolve_conditions(a.objective, m.conditions) if a.objective is not None else None
    ex = obj is not None if exhaustive is None else exhaustive
    return analyse(ts, goal, obj, (a.sense or "max") if obj is not None else None, exhaustive=ex, declared=declared)


def model(body: str, goal: str = "x == 3", query: str = " with max(L)", decls: str = "") -> str:
    return (
        "var e:{0..20} = 20;\nvar x:{0..3} = 0;\nvar L:{-100..100} = 0;\nvar y[2];\n" + decls + body
        + f"\n#define goal ({goal});\n#assert P() reaches goal{query};\n"
    )


def test_energy_and_value_are_resources():
    a = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++; L += 5;} -> P();"))
    assert set(a.names) == {"e", "L"}
    assert {r.name: r.polarity for r in a.resources} == {"e": 1, "L": 1}
    assert "x" in a.rejected


def test_a_reset_to_a_value_free_of_resources_keeps_a_resource():
    a = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++;} -> P() [] [x == 1] dock{e = 20;} -> P();"))
    assert "e" in a.names


def test_a_cost_minimised_is_a_resource_of_negative_polarity():
    a = analysis(model("P() = [x < 3 && L <= 90] go{x++; L += 5;} -> P();", query=" with min(L)"))
    assert [(r.name, r.polarity) for r in a.resources] == [("L", -1)]


@pytest.mark.parametrize(
    "body,why",
    [
        ("P() = [e == 20 && x < 3] go{e -= 3; x++;} -> P();", "wrong direction"),
        ("P() = [e <= 10 && e >= 3 && x < 3] go{e -= 3; x++;} -> P();", "wrong direction"),
        ("P() = [e >= 3 && x < 3] go{e -= 3; x = e % 4;} -> P();", "update of x"),
        ("P() = [e >= 3 && x < 3] go{e -= 3; y = e % 4;} -> P();", "assignment to y"),
        ("P() = [e >= 3 && x < 3] go{e = e * 2 - 3; x++;} -> P();", "update of e"),
        ("P() = [e >= 3 && x < 3] go{e *= 2; x++;} -> P();", "written by"),
        ("P() = [e >= 3 && x < 3] go{e -= L; x++; L += 1;} -> P();", "below its lower bound 0"),
        ("P() = [e >= 3 && x < 3] go{e -= x; x++;} -> P() [] [e > 0] f{if (e > 5) {x = 0;}} -> P();", "if test"),
        ("P() = [x < 3] go{e -= 3; x++;} -> P();", "below its lower bound 0"),
        ("P() = [e >= 2 && x < 3] go{e -= 3; x++;} -> P();", "below its lower bound 0"),
        ("P() = [e >= 3 && x < 3] go{x++; e -= x;} -> P();", "below its lower bound 0"),
        ("P() = [e >= 3 && x < 3] go{e -= 3; e -= 3; x++;} -> P();", "below its lower bound 0"),
    ],
)
def test_energy_is_refused(body, why):
    a = analysis(model(body))
    assert "e" not in a.names
    assert why in a.rejected["e"]


@pytest.mark.parametrize("target", ["z[e - 14][0]", "z[0][e - 14]", "z[1][e - 14 - 6 * (e / 14)]"])
def test_a_resource_read_in_any_index_of_a_write_target_is_refused(target):
    # the base read only the last index of ``a[i][j] = v``: ``z[e - 14][0] = 1`` kept e a resource, though
    # more energy writes another cell (a state with more e no longer simulates one with less)
    body = f"P() = [e >= 3 && x < 3] go{{e -= 3; x++; {target} = 1; L += 5;}} -> P();"
    a = analysis(model(body, decls="var z[8][2];\n"))
    assert "e" not in a.names
    assert "read in an index" in a.rejected["e"]


def test_a_goal_that_needs_little_energy_refuses_it():
    a = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++;} -> P();", goal="x == 3 && e < 10"))
    assert "e" not in a.names and "the goal" in a.rejected["e"]


def test_an_objective_that_wants_little_refuses_it():
    a = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++;} -> P();", query=" with max(L - e)"))
    assert "e" not in a.names  # the objective wants it small, the guard large
    b = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++;} -> P();", query=" with max(L - e * e)"))
    assert "e" not in b.names and "objective" in b.rejected["e"]


def test_a_guard_that_wants_little_makes_a_cost():
    a = analysis(model("P() = [e <= 10 && x < 3] go{e -= 3; x++;} -> P();"))
    assert [(r.name, r.polarity) for r in a.resources] == [("e", -1)]


def test_an_upper_bound_a_larger_value_can_pass_is_refused_only_where_the_search_stops_early():
    text = model("P() = [x < 3] go{e -= 0; x++; L += 30;} -> P();", query="")
    assert "L" not in analysis(text).names  # plain reachability stops early
    assert "can pass its bound 100" in analysis(text).rejected["L"]
    assert "L" in analysis(text, exhaustive=True).names  # an exhaustive search meets the fault either way


def test_an_unguarded_decrease_is_proven_by_the_potential_of_a_guarded_resource():
    # L loses what e loses, e never goes below 0: L >= 0 + (0 - 20) = -20 >= -100
    ok = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++; L -= 3;} -> P();"))
    assert {"e", "L"} <= set(ok.names)
    # L loses more than e: no proof
    bad = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++; L -= 40;} -> P();"))
    assert "L" not in bad.names and "L" in bad.rejected


def test_a_variable_nothing_reads_is_reported_unread():
    a = analysis(model("P() = [e >= 3 && x < 3] go{e -= 3; x++; h = x;} -> P();", decls="var h:{0..3} = 0;\n"))
    assert a.unread == ("y", "h")


def test_declared_resources_are_checked():
    text = model("P() = [e == 20 && x < 3] go{e -= 3; x++;} -> P();")
    with pytest.raises(ResourceError, match="e is not provably a resource: read in the guard"):
        analysis(text, declared=("e",))
    with pytest.raises(ResourceError, match="no variable nope"):
        analysis(text, declared=("nope",))
    assert declared_in("var e = 1; // @resource e, L\n") == ("e", "L")


def test_the_survey_models_resources_are_energy_and_lambda():
    for level in (1, 2):
        _, ts, goal = model_system(generate_mission(3, 2), level)
        a = analyse(ts, goal, Name("Lambda"), "max")
        assert set(a.names) == {"energy", "Lambda"}
        assert "prev" in a.unread


def test_a_guard_with_a_margin_over_the_amount_proves_the_lower_bound():
    decls = "var c[4] = [1, 2, 3, 1];\n#define R 2;\n"
    ok = analysis(model("P() = [e >= c[x] + R && x < 3] go{e = e - c[x]; x++;} -> P();", decls=decls))
    assert "e" in ok.names
    short = analysis(model("P() = [e >= c[x] - 1 && x < 3] go{e = e - c[x]; x++;} -> P();", decls=decls))
    assert "e" not in short.names and "below its lower bound 0" in short.rejected["e"]


def test_deep_guards_and_updates_are_analysed_without_recursion():
    from gravitas_smt.lang.ast import Assign, Binary, Block, Const, If, Op
    from gravitas_smt.lang.decl import Layout, VarDecl
    from gravitas_smt.lang.interp import Env
    from gravitas_smt.ts.system import Edge, Location, TransitionSystem

    deep = 5_000  # past Python's recursion limit
    guard = Binary(Op.GE, Name("e"), Const(1))
    for _ in range(deep):
        guard = Binary(Op.AND, guard, Binary(Op.GE, Binary(Op.ADD, Name("e"), Const(1)), Const(1)))
    body = Block((Assign(Name("e"), "-=", Const(1)),))
    for _ in range(deep):
        body = Block((If(Binary(Op.GE, Name("x"), Const(0)), body),))
    lay = Layout([VarDecl("e", (9,), lo=0, hi=9), VarDecl("x", (0,), lo=0, hi=3)])
    ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "go", guard=guard, update=body),))
    a = analyse(ts, Binary(Op.GE, Name("x"), Const(0)))
    assert a.names == () and "e" in a.rejected  # e is written inside an if: refused, but analysed


def test_a_comment_that_declares_a_resource_is_named_as_the_comment_not_as_the_flag():
    # the fourth audit's R7: "// @resource e" on a variable no step writes said "--resource e: ...", a flag the
    # user never gave
    from gravitas_smt.explicit.check import check_assertion

    m = parse_model("var e = 3; // @resource e\nvar n:{0..3} = 0;\nP() = [n < 3] a{n = n + 1;} -> P();\n"
                    "#assert P() reaches (n == 3);\n")
    with pytest.raises(ResourceError, match=r"^line 1: // @resource e: only a scalar"):
        check_assertion(m, m.assertions[0])
    with pytest.raises(ResourceError, match=r"^--resource e: only a scalar"):  # the flag is still the flag
        check_assertion(m, m.assertions[0], resources=("e",))
