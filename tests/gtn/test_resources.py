"""Resource consumption, production, rewards and Λ lowered into guards and effects, by hand."""

from __future__ import annotations

import pytest

from gravitas_smt.gtn import Conversion, Resource, Task, lower, make_gtn
from gravitas_smt.gtn.semantics import optimum, reachable
from gravitas_smt.lang.ast import Assign, Block, Cond, Const, Index, Local, Name
from gravitas_smt.lang.build import div, eq, ge, lt
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.lang.show import show, show_stmt

POWER = Conversion("power", (0.5, 1.5))  # 0.5 * x**1.5
DIST = ((0, 4), (9, 1))  # costs: 0, 0.5*8=4, 0.5*27=13.5 -> 13, 0.5 -> 0
POS = VarDecl("pos", (0,), lo=0, hi=1)


def one(task, variables=(POS,), consts=None, energy=100, conv=POWER, **kw):
    g = make_gtn(
        [task],
        task.name,
        variables,
        consts=consts,
        resources=[Resource("energy", energy, conv)],
        **kw,
    )
    return g, lower(g).task(task.name), lower(g)


def test_constant_amount_becomes_constant_cost():
    _, t, _ = one(Task("go", consumes=(("energy", 9),)))
    assert show(t.guard) == "(energy >= 9)"
    assert show_stmt(t.effect) == "Lambda -= 13; energy -= 9;"
    assert not t.consumes and t.reward == 0


def test_zero_cost_is_not_written_and_guard_is_kept_first():
    _, t, _ = one(Task("go", guard=eq(Name("pos"), 0), consumes=(("energy", 1),)))  # 0.5 -> 0
    assert show(t.guard) == "((pos == 0) && (energy >= 1))"
    assert show_stmt(t.effect) == "energy -= 1;"


def test_table_lookup_becomes_a_cost_table():
    amount = Index(Index(Name("dist"), Name("pos")), Const(1))
    effect = Block((Assign(Name("pos"), "=", Const(1)),))
    _, t, g = one(
        Task("go", effect=effect, consumes=(("energy", amount),)),
        consts={"dist": DIST},
        goal=eq(Name("pos"), 1),
    )
    assert g.consts["lambda_energy_dist"] == ((0, 4), (13, 0))
    assert (
        show_stmt(t.effect)
        == "Lambda -= lambda_energy_dist[pos][1]; energy -= dist[pos][1]; pos = 1;"
    )
    # bookkeeping reads the state before the task's own transition moves pos
    best = optimum(g)
    assert best.value == -4 and best.trace == ("go",)
    assert dict(zip(("pos", "energy", "Lambda"), best.values, strict=True)) == {
        "pos": 1,
        "energy": 96,
        "Lambda": -4,
    }


def test_scalar_constant_and_conditional_amounts_are_tabulated():
    amount = Cond(eq(Name("pos"), 0), Name("N"), Const(4))
    _, t, g = one(Task("go", consumes=(("energy", amount),)), consts={"N": 9})
    assert show_stmt(t.effect).startswith("Lambda -= ((pos == 0) ? 13 : 4);")
    assert "lambda_energy" not in g.funcs


def test_unknown_amount_calls_a_registered_function():
    x = VarDecl("x", (9,))
    _, t, g = one(
        Task("go", consumes=(("energy", Name("x")),)), variables=(x,), goal=lt(Name("energy"), 100)
    )
    assert show_stmt(t.effect) == "Lambda -= call(lambda_energy, x); energy -= x;"
    assert g.funcs["lambda_energy"](9) == 13
    assert optimum(g).value == -13


def test_table_whose_costs_are_not_real_falls_back_to_the_function():
    conv = Conversion("power", (1.0, 0.5))  # sqrt: -4 has no real cost
    amount = Index(Name("T"), Name("pos"))
    _, t, g = one(
        Task("go", consumes=(("energy", amount),)),
        consts={"T": (4, -4)},
        conv=conv,
        goal=eq(Name("energy"), 96),
    )
    assert show_stmt(t.effect) == "Lambda -= call(lambda_energy, T[pos]); energy -= T[pos];"
    assert optimum(g).value == -2  # pos == 0: sqrt(4)


def test_amount_reading_bookkept_variable_is_pinned_to_the_pre_state():
    amount = div(Name("energy"), Const(2))
    _, t, g = one(
        Task("go", consumes=(("energy", amount),)),
        energy=10,
        conv=Conversion("linear", (1.0,)),
        goal=eq(Name("energy"), 5),
    )
    kinds = [type(s) for s in t.effect.stmts]
    assert kinds[:2] == [Local, Local]
    assert show_stmt(t.effect).endswith("Lambda -= gtn_cost_energy; energy -= gtn_amount_energy;")
    best = optimum(g)
    assert best.values[1:] == (5, -5)  # energy 10 -> 5, Lambda 0 -> -5


def test_production_and_rewards():
    t = Task("go", produces=(("energy", 3),), reward=7)
    _, lt, g = one(t, energy=1)
    assert show(lt.guard) == "true"
    assert show_stmt(lt.effect) == "energy += 3; Lambda += 7;"
    assert optimum(g).values[1:] == (4, 7)
    rew = Task("go", reward=ge(Name("pos"), 0))
    _, lt2, _ = one(rew)
    assert show_stmt(lt2.effect) == "Lambda += (pos >= 0);"


def test_two_resources_with_their_own_conversions():
    tasks = [
        Task("a", consumes=(("energy", 4), ("time", 3)), reward=100),
        Task("main", subtasks=("a",)),
    ]
    g = make_gtn(
        tasks,
        "main",
        resources=[
            Resource("energy", 10, Conversion("linear", (2.0,))),
            Resource("time", 5, Conversion("exponential", (1.0, 1.0))),
        ],
    )
    a = lower(g).task("a")
    assert show(a.guard) == "((energy >= 4) && (time >= 3))"
    # 2*4 = 8; e^3 - 1 = 19.08 -> 19
    assert (
        show_stmt(a.effect) == "Lambda -= 8; energy -= 4; Lambda -= 19; time -= 3; Lambda += 100;"
    )
    # a can run once (time 5 -> 2 < 3): best is a then main, Lambda = 73
    best = optimum(g)
    assert best.value == 73 and best.trace == ("a",)  # the shortest trace to that state


def test_lowering_is_idempotent_and_keeps_plain_tasks():
    g = make_gtn(
        [Task("a"), Task("main", subtasks=("a",), consumes=(("energy", 2),))],
        "main",
        resources=[Resource("energy", 3, POWER)],
    )
    once = lower(g)
    assert lower(once) == once
    assert once.task("a") is g.task("a")


def test_reachable_respects_the_energy_guard():
    g = make_gtn(
        [Task("a", consumes=(("energy", 4),)), Task("main", subtasks=("a",))],
        "main",
        resources=[Resource("energy", 10, Conversion("linear", (1.0,)))],
    )
    energies = sorted({v[0] for v in reachable(g)})
    assert energies == [2, 6, 10]  # a at most twice


@pytest.mark.parametrize(
    "conv, text",
    [
        (Conversion("linear", (2.0, -1.0)), "Lambda -= ((2 * x) + -1); energy -= x;"),
        (Conversion("power", (3.0, 1.0)), "Lambda -= (3 * x); energy -= x;"),
        (Conversion.paper(), "Lambda -= x; energy -= x;"),
    ],
)
def test_integer_linear_conversion_of_an_unknown_amount_stays_symbolic(conv, text):
    x = VarDecl("x", (9,))
    _, t, g = one(Task("go", consumes=(("energy", Name("x")),)), variables=(x,), conv=conv)
    assert show_stmt(t.effect) == text.replace("+ -1", "+ (-1)")
    assert not g.funcs
    assert optimum(g).value == 0 and min(v[-1] for v in reachable(g)) == -conv.cost(9)
