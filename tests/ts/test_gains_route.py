"""The route relaxation of the bound (gravitas_smt/ts/route.py): where it applies, that it is admissible on
every reachable state and never looser than the knapsack's bound, that a too-tight variant is caught, and
that the engines still agree with it (random models whose tasks leave the position somewhere)."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.explicit.bound import bound_for
from gravitas_smt.explicit.store import Search
from gravitas_smt.lang.ast import Name
from gravitas_smt.mission import generate_mission
from gravitas_smt.mission.validate import model_system
from gravitas_smt.result import Verdict
from gravitas_smt.ts import gains as gains_module
from gravitas_smt.ts.route import Route
from tests._twins import slow_twin
from tests.explicit.test_optimise_bnb import ENDS, admissible, agree, task_model_text

#: three tasks on a line, each left where it was done; the energy fits all three and the leg home just so
ROUTE = (
    "var e:{0..12} = 12;\nvar L:{-60..60} = 0;\nvar pos:{0..3} = 0;\nvar done[3]:{0..1};\nvar fin:{0..1} = 0;\n"
    "var leg0[4] = [3, 0, 1, 5];\nvar leg1[4] = [3, 1, 0, 1];\nvar leg2[4] = [5, 5, 1, 0];\n"
    "var home[4] = [0, 3, 3, 4];\n"
    "P() = [done[0] == 0 && e >= leg0[pos]] go.0{e -= leg0[pos]; L -= leg0[pos]; pos = 1;} -> T0()"
    " [] [done[1] == 0 && e >= leg1[pos]] go.1{e -= leg1[pos]; L -= leg1[pos]; pos = 2;} -> T1()"
    " [] [done[2] == 0 && e >= leg2[pos]] go.2{e -= leg2[pos]; L -= leg2[pos]; pos = 3;} -> T2()"
    " [] [e >= home[pos]] end{fin = 1; e -= home[pos]; L -= home[pos];} -> Skip;\n"
    "T0() = [e >= 1] work.0{done[0] = 1; e -= 1; L += 5; pos = 1;} -> P();\n"
    "T1() = [e >= 1] work.1{done[1] = 1; e -= 1; L += 5; pos = 2;} -> P();\n"
    "T2() = [e >= 1] work.2{done[2] = 1; e -= 1; L += 6; pos = 3;} -> P();\n"
    "#define goal (fin == 1);\n#assert P() reaches goal with max(L);\n"
)


def gains_of(text: str, route: bool = True, monkeypatch=None):
    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    if monkeypatch is not None:
        monkeypatch.setattr(gains_module, "ROUTE", route)
    gains, _ = bound_for(ts, resolve_conditions(a.condition, model.conditions), a.objective, a.sense, enabled=True)
    return ts, gains


def test_the_route_bound_applies_and_is_tighter_than_the_knapsack(monkeypatch):
    ts, with_route = gains_of(ROUTE, True, monkeypatch)
    _, without = gains_of(ROUTE, False, monkeypatch)
    assert with_route.route is not None and without.route is None
    search = Search(ts)
    search.run(lambda i, s, nxt: False)
    pairs = [(with_route.bound(s), without.bound(s)) for s in search.store.states]
    assert all(r is None or (k is not None and r <= k) for r, k in pairs)
    # the root: the knapsack charges each task its nearest way in and the leg home from anywhere (13); the
    # route pays the way from the start and the leg home from where the last task left off
    assert with_route.bound(ts.initial()) == 9 < without.bound(ts.initial()) == 13
    assert sum(r < k for r, k in pairs if r is not None) > 3
    assert admissible(ROUTE) > 0
    full, bfs, bnb, _ = agree(ROUTE)
    assert full == bfs == bnb == (Verdict.VALID, 7)  # all three in order, then home from 3


@pytest.mark.parametrize(("old", "new", "why"), [
    ("pos = 2;} -> P();", "pos = 2;} -> P() [] skip.1 -> P();", "a way out of a region that does not close its flag"),
    ("L += 5; pos = 2;}", "L += 5;}", "a closing that does not write the position"),
    ("L += 6; pos = 3;}", "L += 6; pos = fin + 3;}", "a closing that writes it from a variable"),
])
def test_the_route_bound_is_refused_where_its_argument_fails(old, new, why):
    text = ROUTE.replace(old, new)
    assert text != ROUTE
    _, gains = gains_of(text)
    assert gains is not None and gains.route is None, why
    assert admissible(text) > 0  # the knapsack's bound alone, still admissible
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb


def test_a_too_tight_route_bound_is_caught(monkeypatch):
    """A relaxation one unit too tight is below the best reachable value on some state, which the
    admissibility check sees (at a state with nothing left but the leg home, the relaxation is exact)."""
    assert admissible(ROUTE) > 0
    orig = Route.gain

    def tight(self, loc, values, j, mu):
        got = orig(self, loc, values, j, mu)
        return None if got is None else got - 1

    monkeypatch.setattr(Route, "gain", tight)
    with pytest.raises(AssertionError):
        admissible(ROUTE)


@pytest.mark.parametrize("level", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_the_route_bound_applies_to_the_survey(level):
    m = generate_mission(4, 1)
    _, ts, goal = model_system(m, level)
    gains, _ = bound_for(ts, goal, Name("Lambda"), "max", enabled=True)
    assert gains.route is not None and len(gains.route.cells) == 4


@st.composite
def route_models(draw):
    """Tasks done once and left at a position of their own; legs (in energy and in L) read through it, a leg
    home from where the last one left off; rarely a way out of a task that does not do it, or a task that gains
    nothing (no once-flag: no route bound)."""
    n = draw(st.integers(1, 4))
    energy = draw(st.integers(3, 16))
    tables = ""
    branches, tasks = [], []
    for i in range(n):
        le = [draw(st.integers(0, 4)) for _ in range(n + 1)]
        ll = [max(0, x - draw(st.integers(0, 1))) for x in le]  # no dearer in L than in energy: L stays in range
        tables += (f"var le{i}[{n + 1}] = [{', '.join(map(str, le))}];\n"
                   f"var ll{i}[{n + 1}] = [{', '.join(map(str, ll))}];\n")
        branches.append(f"[done[{i}] == 0 && e >= le{i}[pos]] go.{i}{{e -= le{i}[pos]; L -= ll{i}[pos]; "
                        f"pos = {i + 1};}} -> T{i}()")
        c, out = draw(st.integers(0, 4)), draw(st.integers(0, n))
        r = draw(st.integers(-2, 0)) if draw(st.integers(0, 7)) == 0 else draw(st.integers(1, 9))  # rarely no gain
        body = f"[e >= {c}] work.{i}{{done[{i}] = 1; e -= {c}; L += {r}; pos = {out};}} -> P()"
        if draw(st.integers(0, 7)) == 0:
            body += f" [] skip.{i} -> P()"
        tasks.append(f"T{i}() = {body};")
    return task_model_text(draw, n, energy, 80, tables, branches, tasks, ENDS)


@settings(max_examples=10, deadline=None)
@given(route_models())
def test_the_route_bound_is_admissible_on_every_reachable_state(text):
    admissible(text)


@settings(max_examples=8, deadline=None)
@given(route_models())
def test_branch_and_bound_with_the_route_bound_agrees_with_both_searches(text):
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb
    assert full[0] is not Verdict.INCONCLUSIVE


test_branch_and_bound_with_the_route_bound_agrees_with_both_searches_many = slow_twin(
    test_branch_and_bound_with_the_route_bound_agrees_with_both_searches, max_examples=20
)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(route_models())
def test_the_route_bound_is_admissible_and_agrees_many(text):
    admissible(text)
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb


def test_check_json_says_whether_the_route_bound_is_used(tmp_path, capsys):
    from gravitas_smt.cli import main

    f = tmp_path / "route.csp"
    f.write_text(ROUTE)
    assert main(["check", str(f), "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["value"] == 7 and out["stats"]["bound_route"] is True
    f.write_text(ROUTE.replace("L += 5; pos = 2;}", "L += 5;}"))
    assert main(["check", str(f), "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stats"]["bound_route"].startswith("done[1]: a closing edge (work.1)")
