"""gtn_model / gtn_system: the emitted text through the project's own parser and compiler."""

from __future__ import annotations

from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.gtn import Conversion, Resource, Task, gtn_model, gtn_system, make_gtn, optimum
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.lang.ast import Assign, Block, Const, Index, Name
from gravitas_smt.lang.build import eq, ge, lt
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import TransitionSystem


def _strip(d: VarDecl) -> tuple:
    return (d.name, d.init, d.shape, d.lo, d.hi, d.is_bool, d.hidden)


def test_declarations_survive_the_text():
    variables = [
        VarDecl("x", (2,), lo=-1, hi=3),
        VarDecl("a", (1, -2, 3), shape=(3,)),
        VarDecl("b", (True,), is_bool=True),
        VarDecl("h", (5,), hidden=True),
        VarDecl("m", (0, 1, 2, 3, 4, 5), shape=(2, 3), lo=0, hi=9),
    ]
    consts = {"N": 4, "M": -2, "T": ((0, 1), (2, -3)), "V": (7, 8, 9)}
    g = make_gtn(
        [Task("main", guard=ge(Index(Index(Name("T"), Const(1)), Const(0)), Name("M")))],
        "main",
        variables,
        consts=consts,
    )
    m = gtn_model(g)
    assert [_strip(d) for d in m.variables] == [_strip(d) for d in g.variables]
    for k, v in consts.items():
        assert m.consts[k] == v
    assert m.assertions[0].sense == "max" and m.assertions[0].objective == Name("Lambda")


def test_system_is_compiled_and_its_events_map_back():
    go = Task("goto(1)", lt(Name("x"), 1), Block((Assign(Name("x"), "+=", Const(1)),)), reward=2)
    g = make_gtn(
        [go, Task("main", eq(Name("x"), 1), subtasks=("goto(1)",))],
        "main",
        [VarDecl("x", (0,), lo=0, hi=1)],
    )
    system = gtn_system(g)
    assert isinstance(
        system, TransitionSystem
    )  # the template's tail recursion compiles to finitely many locations
    model, names = gtn_model_and_names(g)
    result = check_assertion(model, model.assertions[0])
    assert result.verdict is Verdict.VALID and result.value == 2
    assert names.tasks_of(result.witness) == ("goto(1)",)


def test_fallback_conversion_is_registered_as_a_user_function():
    x = VarDecl("x", (9,), lo=0, hi=9)
    spend = Task(
        "spend",
        ge(Name("x"), 4),
        Block((Assign(Name("x"), "-=", Const(4)),)),
        consumes=(("energy", Name("x")),),
    )
    g = make_gtn(
        [spend, Task("main", subtasks=("spend",))],
        "main",
        [x],
        resources=[Resource("energy", 20, Conversion("power", (0.5, 1.5)))],
        goal=lt(Name("x"), 9),
    )
    model = gtn_model(g)
    assert model.funcs["lambda_energy"](9) == 13
    result = check_assertion(model, model.assertions[0])
    # spend with x = 9: Lambda -= floor(0.5 * 27) = 13, energy 11, x = 5;
    # again: 0.5 * 5**1.5 = 5.59 -> 5
    assert result.value == -13 == optimum(g).value
    r = replay(gtn_system(g), result.witness)
    assert r.ok


def test_the_full_text_carries_the_tables_and_the_lean_text_only_their_sizes():
    from gravitas_smt.csp import parse_model
    from gravitas_smt.gtn import emit

    consts = {"T": ((0, 1, 2), (3, 4, -5)), "V": (7, 8)}
    g = make_gtn([Task("main", guard=ge(Index(Name("V"), Const(1)), 0))], "main", consts=consts)
    e = emit(g)
    assert len(e.text.splitlines()) == len(e.lean.splitlines())
    assert "var T[2][3]; // constant table" in e.lean.splitlines()
    full = parse_model(e.text)  # what PAT or `gravitas check` read: never-written arrays
    arrays = {d.name: d.init for d in full.variables}
    assert arrays["T"] == (0, 1, 2, 3, 4, -5) and arrays["V"] == (7, 8)
    m = gtn_model(g)
    assert m.text == e.text and m.consts["T"] == consts["T"]
    assert (
        check_assertion(full, full.assertions[0]).value == check_assertion(m, m.assertions[0]).value
    )


def test_a_gtn_keeps_its_compiled_system_and_an_equal_gtn_compiles_its_own():
    from dataclasses import replace

    g = make_gtn([Task("a", reward=2), Task("main", subtasks=("a",))], "main")
    s = gtn_system(g)
    assert isinstance(s, TransitionSystem) and gtn_system(g) is s
    fresh = gtn_system(replace(g))  # an equal GTN, another object: its own system, alike
    assert fresh is not s and (fresh.edges, fresh.locations) == (s.edges, s.locations)
