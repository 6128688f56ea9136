"""GTN -> CSP# -> parse -> explore agrees with the direct GTN semantics.

On random small GTNs (hypothesis: 2-5 tasks, 1-2 variables of range 0..2,
random guards, effects, rewards, ordered and unordered tasks, indexed event
labels, a resource that pays for the rewards so that Λ stays finite):

- the reachable data states of both sides are the same set;
- the visible traces (tau and terminate removed) of the compiled CSP# system
  up to a length equal the GTN's attempts, and its terminating traces equal
  the GTN's valid executions;
- ``reaches goal with max(Lambda)`` answered by the explicit engine on the
  parsed model equals the direct semantics' optimum, and the direct
  semantics' witness replays on the system to a goal state with that value
  (the engine replays its own witness before it answers).
"""

from __future__ import annotations

from collections.abc import Hashable

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.gtn import (
    GTN,
    Conversion,
    Resource,
    Task,
    executions,
    gtn_system,
    make_gtn,
    optimum,
    reachable,
)
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.lang.ast import TRUE, Assign, Binary, Block, Const, If, Index, Name, Op
from gravitas_smt.lang.build import add, conj, disj, mod
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import TAU, TERMINATE, State, System

MAX_LEN = 5
HI = 2  # every variable ranges over 0..HI


def system_traces(system: System, max_len: int, complete: bool) -> set[tuple[str, ...]]:
    """Visible traces up to ``max_len`` (all, or those that can end terminated), by subsets."""

    def close(states: dict[Hashable, State]) -> dict[Hashable, State]:
        todo = list(states.values())
        while todo:
            s = todo.pop()
            for label, t in system.successors(s):
                k = system.key(t)
                if label in (TAU, TERMINATE) and k not in states:
                    states[k] = t
                    todo.append(t)
        return states

    init = system.initial()
    frontier = {(): close({system.key(init): init})}
    out: set[tuple[str, ...]] = set()
    for depth in range(max_len + 1):
        nxt: dict[tuple[str, ...], dict[Hashable, State]] = {}
        for tr, states in frontier.items():
            if not complete or any(system.terminated(s) for s in states.values()):
                out.add(tr)
            if depth == max_len:
                continue
            for s in states.values():
                for label, t in system.successors(s):
                    if label not in (TAU, TERMINATE):
                        nxt.setdefault((*tr, label), {})[system.key(t)] = t
        frontier = {tr: close(states) for tr, states in nxt.items()}
    return out


def system_values(system: System) -> set[tuple]:
    """The data part of every reachable state of ``system`` (exhaustive search)."""
    init = system.initial()
    seen = {system.key(init): init}
    todo = [init]
    while todo:
        for _, t in system.successors(todo.pop()):
            k = system.key(t)
            if k not in seen:
                seen[k] = t
                todo.append(t)
    return {s[1] for s in seen.values()}


# ------------------------------------------------------------------ strategies
CMP = [Op.LT, Op.LE, Op.EQ, Op.NE, Op.GT, Op.GE]


@st.composite
def atoms(draw, names):
    return Binary(
        draw(st.sampled_from(CMP)),
        Name(draw(st.sampled_from(names))),
        Const(draw(st.integers(0, HI))),
    )


@st.composite
def conditions(draw, names):
    kind = draw(st.sampled_from(["true", "true", "atom", "atom", "and", "or"]))
    if kind == "true":
        return TRUE
    a = draw(atoms(names))
    if kind == "atom":
        return a
    b = draw(atoms(names))
    return conj(a, b) if kind == "and" else disj(a, b)


@st.composite
def statements(draw, names):
    v = Name(draw(st.sampled_from(names)))
    kind = draw(st.sampled_from(["set", "step", "if"]))
    if kind == "set":
        return Assign(v, "=", Const(draw(st.integers(0, HI))))
    if kind == "step":
        return Assign(v, "=", mod(add(v, Const(draw(st.integers(1, HI)))), Const(HI + 1)))
    return If(Binary(Op.LT, v, Const(HI)), Block((Assign(v, "+=", Const(1)),)))


CONVERSIONS = [
    Conversion("linear", (0.5,)),
    Conversion("linear", (2.0, -0.5)),
    Conversion("power", (1.5, 1.5)),
    Conversion("logistic", (10.0, 1.0, 1.0)),
    Conversion("exponential", (1.0, 0.5)),
    Conversion("logarithmic", (3.0, 1.0)),
    Conversion("linear", (2.0, -1.0)),
    Conversion("power", (3.0, 1.0)),
    Conversion("custom", func=lambda x: -x / 3),
]


@st.composite
def amounts(draw, names):
    """A positive fuel amount (fuel only decreases): a constant, a table lookup, or neither."""
    v = Name(draw(st.sampled_from(names)))
    return draw(st.sampled_from([Const(1), Const(2), Index(Name("T"), v), add(v, Const(1))]))


@st.composite
def gtns(draw) -> GTN:
    nvars = draw(st.integers(1, 2))
    names = [f"v{i}" for i in range(nvars)]
    variables = [VarDecl(n, (draw(st.integers(0, HI)),), lo=0, hi=HI) for n in names]
    n = draw(st.integers(2, 5))
    goal = draw(conditions(names))
    tasks = []
    for i in range(n):
        lower = [f"t{j}" for j in range(i)]
        ordered = bool(lower) and draw(st.integers(0, 3)) == 0
        least = 1 if i == n - 1 else 0  # the root has sub-tasks
        if ordered:
            subs = draw(st.lists(st.sampled_from(lower), min_size=1, max_size=3))
        else:
            subs = (
                draw(st.lists(st.sampled_from(lower), unique=True, min_size=least, max_size=3))
                if lower
                else []
            )
        reward = draw(st.sampled_from([0, 0, 1, 4, -3]))
        event = draw(st.sampled_from([None, f"ev.{i}", f"go.{i}.{draw(st.integers(0, 3))}"]))
        tasks.append(
            Task(
                f"t{i}",
                TRUE if i == n - 1 and draw(st.booleans()) else draw(conditions(names)),
                Block(tuple(draw(st.lists(statements(names), max_size=2)))),
                tuple(subs),
                ordered,
                event,
                consumes=(("fuel", draw(amounts(names))),) if reward else (),
                reward=reward,
            )
        )
    fuel = Resource("fuel", draw(st.integers(1, 4)), draw(st.sampled_from(CONVERSIONS)))
    goals = {"g0": draw(conditions(names))}
    critical = ["g0"] if draw(st.booleans()) else []
    return make_gtn(
        tasks,
        f"t{n - 1}",
        variables,
        resources=[fuel],
        goal=goal,
        consts={"T": (1, 2, 1)},
        goals=goals,
        critical=critical,
    )


# ---------------------------------------------------------------------- checks
def _goal_value(system, model, states) -> set[int]:
    goal, lam = model.assertions[0].condition, system.layout["Lambda"].offset
    return {s[1][lam] for s in states if evaluate(goal, system.env, s[1])}


def check_round_trip(g: GTN, max_len: int = MAX_LEN) -> None:
    model, names = gtn_model_and_names(g)
    system = gtn_system(g)
    to_gtn = {names.event[t]: g.task(t).label for t in g.tasks}

    def mapped(traces):
        return {tuple(to_gtn[e] for e in tr) for tr in traces}

    assert mapped(system_traces(system, max_len, complete=False)) == executions(
        g, max_len, complete=False
    )
    assert mapped(system_traces(system, max_len, complete=True)) == executions(g, max_len)

    assert system_values(system) == set(reachable(g))

    direct = optimum(g)
    result = check_assertion(model, model.assertions[0])
    if direct is None:
        assert result.verdict is Verdict.NOT_VALID
        return
    assert result.verdict is Verdict.VALID and result.value == direct.value
    # the direct witness, in CSP# labels, replays on the system to a goal state of that value
    to_csp = {g.task(t).label: names.event[t] for t in g.tasks}
    r = replay(system, [to_csp[e] for e in direct.trace], implicit_tau=True)
    assert r.ok, r.reason
    assert direct.value in _goal_value(system, model, r.states)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_round_trip_random_gtns(g):
    check_round_trip(g)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_round_trip_random_gtns_quick(g):
    check_round_trip(g, max_len=4)


def _inc(v: str, bound: int, **kw) -> Task:
    return Task(
        kw.pop("name"),
        Binary(Op.LT, Name(v), Const(bound)),
        Block((Assign(Name(v), "+=", Const(1)),)),
        **kw,
    )


def test_round_trip_zero_sub_tasks_is_a_valid_execution():
    g = make_gtn(
        [_inc("x", 2, name="a"), Task("main", subtasks=("a",))],
        "main",
        [VarDecl("x", (0,), lo=0, hi=2)],
    )
    system = gtn_system(g)
    assert ("main",) in system_traces(
        system, 3, complete=True
    )  # e() = (sub_e() <> Skip); trans_e()
    check_round_trip(g)


def test_round_trip_every_sub_task_may_recur():
    # unparenthesised, `a() <> b(); (sub() <> Skip)` would only let b be followed by more
    x, y = VarDecl("x", (0,), lo=0, hi=2), VarDecl("y", (0,), lo=0, hi=2)
    g = make_gtn(
        [_inc("x", 2, name="a"), _inc("y", 2, name="b"), Task("main", subtasks=("a", "b"))],
        "main",
        [x, y],
    )
    assert ("a", "a", "b", "main") in executions(g, 4)
    check_round_trip(g)


def test_round_trip_with_tables_resources_and_critical_goals():
    pos = VarDecl("pos", (0,), lo=0, hi=2)
    done = VarDecl("done", (0, 0, 0), shape=(3,), lo=0, hi=1)

    def go(i):
        leg = Index(Index(Name("dist"), Name("pos")), Const(i))
        return Task(
            f"goto({i})",
            Binary(Op.EQ, Index(Name("done"), Const(i)), Const(0)),
            Block(
                (
                    Assign(Name("pos"), "=", Const(i)),
                    Assign(Index(Name("done"), Const(i)), "=", Const(1)),
                )
            ),
            consumes=(("energy", leg),),
            reward=10 * (i + 1),
        )

    g = make_gtn(
        [go(1), go(2), Task("main", subtasks=("goto(1)", "goto(2)"))],
        "main",
        [pos, done],
        consts={"dist": ((0, 5, 9), (5, 0, 4), (9, 4, 0))},
        resources=[Resource("energy", 12, Conversion("power", (1.5, 1.0)))],
        goals={"at2": Binary(Op.EQ, Index(Name("done"), Const(2)), Const(1))},
        critical=["at2"],
    )
    model, names = gtn_model_and_names(g)
    assert "lambda_energy_dist" in model.consts and "dist" in model.consts
    assert all(d.name not in ("dist", "lambda_energy_dist") for d in model.variables)
    # goto(2) directly: 30 - floor(1.5 * 9) = 17; goto(1) then goto(2): 20 - 7 + 30 - 6 = 37
    # (energy 5 + 4 = 9 <= 12); goto(2) then goto(1) needs 9 + 4 = 13 > 12
    best = optimum(g)
    assert best.value == 37 and best.trace == ("goto.1", "goto.2")
    check_round_trip(g)


def _literal_system(g: GTN, old: str, new: str):
    """The system of ``to_csp(g)`` with one line rewritten (a template variant)."""
    from gravitas_smt.csp import parse_model
    from gravitas_smt.csp.ast import ProcCall
    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.gtn import to_csp

    text = to_csp(g)
    assert old in text
    return build_system(parse_model(text.replace(old, new)), ProcCall(g.root))


def test_the_literal_templates_would_get_the_semantics_wrong():
    x, y = VarDecl("x", (0,), lo=0, hi=2), VarDecl("y", (0,), lo=0, hi=2)
    g = make_gtn(
        [_inc("x", 2, name="a"), _inc("y", 2, name="b"), Task("main", subtasks=("a", "b"))],
        "main",
        [x, y],
    )
    ours = system_traces(gtn_system(g), 4, complete=True)
    assert ours == executions(g, 4)
    # e() = sub_e(); trans_e(); forbids zero sub-tasks
    at_least_one = _literal_system(
        g, "main() = (sub_main() <> Skip); trans_main();", "main() = sub_main(); trans_main();"
    )
    assert ours - system_traces(at_least_one, 4, complete=True) == {("main",)}
    # without the parentheses, `;` binds tighter than `<>`: after a, nothing more may run
    unparenthesised = _literal_system(g, "sub_main() = (a() <> b());", "sub_main() = a() <> b();")
    lost = ours - system_traces(unparenthesised, 4, complete=True)
    assert ("a", "b", "main") in lost and ("b", "a", "main") not in lost
