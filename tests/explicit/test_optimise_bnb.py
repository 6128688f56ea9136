"""Branch and bound for ``reaches … with max/min`` against breadth-first search with and without dominance.

- on random CSP# models with once-flagged tasks, budgets and legs read through
  a position (where the bound applies) and on the dominance tests' models
  (where it mostly does not): the same verdict and optimum, or both a model error;
- on small surveys: the oracle's optimum, the plan replayed by ``plan``;
- a deliberately inadmissible bound is caught by the same agreement check;
- a model whose steps can fault gets no bound; ``check --format json`` says what pruned how many.
"""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit.bound import bound_for
from gravitas_smt.mission import generate_mission
from gravitas_smt.planning import plan
from gravitas_smt.result import Verdict
from gravitas_smt.ts.gains import Gains
from tests._twins import slow_twin
from tests.explicit.test_explicit_dominance import resource_models
from tests.oracle import oracle


@st.composite
def task_models(draw):
    """Tasks done once (a flag), reached by a leg whose cost depends on where the last task left off."""
    n = draw(st.integers(1, 4))
    energy = draw(st.integers(3, 14))
    legs = [[draw(st.integers(0, 4)) for _ in range(n + 1)] for _ in range(n)]
    tables = "".join(f"var leg{i}[{n + 1}] = [{', '.join(map(str, row))}];\n" for i, row in enumerate(legs))
    branches = []
    tasks = []
    for i in range(n):
        c, r = draw(st.integers(0, 4)), draw(st.integers(-2, 9))
        branches.append(f"[done[{i}] == 0 && e >= leg{i}[pos]] go.{i}{{e -= leg{i}[pos]; L -= leg{i}[pos]; "
                        f"pos = {i + 1};}} -> T{i}()")
        body = f"[e >= {c}] work.{i}{{done[{i}] = 1; e -= {c}; L += {r};}} -> P()"
        if draw(st.booleans()):
            body += f" [] skip.{i} -> P()"
        tasks.append(f"T{i}() = {body};")
    ends = [ENDS[0], "[e >= 1] end{fin = 1; e -= 1; L += 2;} -> Skip", *ENDS[1:]]
    return task_model_text(draw, n, energy, 60, tables, branches, tasks, ends)


#: ways a random task model ends: plainly, by a leg home read through the position, or that leg and a last choice
ENDS = ("end{fin = 1;} -> Skip",
        "[e >= home[pos]] end{fin = 1; e -= home[pos]; L -= home[pos];} -> Skip",
        "[e >= home[pos]] end{e -= home[pos]; L -= home[pos];} -> "
        "([e >= 1] back{fin = 1; e -= 1; L += 3;} -> Skip [] stay{fin = 1;} -> Skip)")


def task_model_text(draw, n: int, energy: int, lam: int, tables: str, branches: list, tasks: list,
                    ends) -> str:
    """The CSP# text of a random task model: energy ``e``, ``L`` in ``-lam..lam``, position ``pos``, once-flags
    ``done``; a last leg home from where the last task left off, one of ``ends``, a goal and a sense drawn."""
    home = [draw(st.integers(0, 4)) for _ in range(n + 1)]
    tables += f"var home[{n + 1}] = [{', '.join(map(str, home))}];\n"
    fin = draw(st.sampled_from(ends))
    goal = "fin == 1" + draw(st.sampled_from(["", " && done[0] == 1", " && pos != 1"]))
    sense = draw(st.sampled_from(["max", "max", "min"]))
    return (
        f"var e:{{0..{energy}}} = {energy};\nvar L:{{-{lam}..{lam}}} = 0;\nvar pos:{{0..{n}}} = 0;\n"
        f"var done[{n}]:{{0..1}};\nvar fin:{{0..1}} = 0;\n" + tables
        + f"P() = {' [] '.join(branches)} [] {fin};\n" + "\n".join(tasks)
        + f"\n#define goal ({goal});\n#assert P() reaches goal with {sense}(L);\n"
    )


def admissible(text: str) -> int:
    """Check the bound on every reachable state against the best goal value reachable from it; the states checked."""
    from gravitas_smt.explicit.store import Limits, Search

    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    goal = resolve_conditions(a.condition, model.conditions)
    gains, _ = bound_for(ts, goal, a.objective, a.sense, enabled=True)
    if gains is None:
        return 0
    from gravitas_smt.lang.codegen import compile_expr

    reached, value = compile_expr(goal, ts.env), compile_expr(a.objective, ts.env)
    search = Search(ts, Limits(max_states=50_000), edges=True)
    try:
        search.run(lambda i, s, nxt: False)
    except ModelError:
        return 0
    states = [search.store.states[i] for i in range(len(search.store))]
    sign = gains.sign
    best = [sign * value(s[1]) if reached(s[1]) else None for s in states]
    changed = True
    while changed:  # the best goal value reachable from each state, to a fixpoint (the graph may have cycles)
        changed = False
        for i, _, j in search.edges:
            if best[j] is not None and (best[i] is None or best[j] > best[i]):
                best[i], changed = best[j], True
    for s, b in zip(states, best, strict=True):
        est = gains.bound(s)
        assert (est is None) == (b is None) or (est is not None and b is None), (s, est, b)
        if b is not None:
            assert est >= b, (s, est, b)
    return len(states)


@settings(max_examples=10, deadline=None)
@given(task_models())
def test_the_bound_is_admissible_on_every_reachable_state(text):
    admissible(text)


test_the_bound_is_admissible_on_every_reachable_state_many = slow_twin(
    test_the_bound_is_admissible_on_every_reachable_state, max_examples=150
)


def test_a_last_leg_read_through_the_position_is_tabled():
    """The leg home is paid from where the last task left off: never looser than the cheapest leg from
    anywhere, tighter on some state, and still admissible."""
    from gravitas_smt.explicit.store import Search

    text = FIXED.replace("var leg1[3] = [1, 3, 0];", "var leg1[3] = [1, 3, 0];\nvar home[3] = [0, 1, 3];").replace(
        "end{fin = 1;}", "[e >= home[pos]] end{fin = 1; e -= home[pos]; L -= home[pos];}")
    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    gains, _ = bound_for(ts, resolve_conditions(a.condition, model.conditions), a.objective, "max", enabled=True)
    assert gains.dag is not None
    static = Gains(gains.cell, gains.sign, gains.flags, gains.budgets, gains.ahead, gains.least)
    search = Search(ts)
    search.run(lambda i, s, nxt: False)
    pairs = [(gains.bound(s), static.bound(s)) for s in search.store.states]
    assert all(t is None or (b is not None and t <= b) for t, b in pairs)
    assert any(t is not None and t < b for t, b in pairs)
    assert admissible(text) > 0
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb == (Verdict.VALID, 4)  # leg 2, work 0 (+7), home from pos 1 (1); both do not fit


def outcome(model, **options):
    try:
        r = check(model, 0, max_states=200_000, **options)
    except ModelError:
        return ("model error",), None
    return (r.verdict, r.value), r


def agree(text: str) -> tuple[tuple, tuple, tuple, object]:
    """Full search, breadth first with dominance, branch and bound best first (the default) and by a dive
    then depth first (``search="dfs"``): the last two must agree, the first three are returned."""
    model = parse_model(text)
    full, _ = outcome(model, dominance=False, branch_and_bound=False)
    bfs, _ = outcome(model, branch_and_bound=False)
    bnb, r = outcome(model)
    dive, _ = outcome(model, branch_and_bound=True, search="dfs")
    assert dive == bnb
    return full, bfs, bnb, r


@settings(max_examples=12, deadline=None)
@given(task_models())
def test_branch_and_bound_agrees_with_both_searches(text):
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb
    assert full[0] is not Verdict.INCONCLUSIVE


@settings(max_examples=8, deadline=None)
@given(resource_models())
def test_branch_and_bound_agrees_on_the_dominance_models(text):
    if "with" not in text:
        text = text.replace("reaches goal;", "reaches goal with max(L);")
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb


test_branch_and_bound_agrees_on_the_dominance_models_many = slow_twin(
    test_branch_and_bound_agrees_on_the_dominance_models, max_examples=15
)


FIXED = (
    "var e:{0..9} = 9;\nvar L:{-60..60} = 0;\nvar pos:{0..2} = 0;\nvar done[2]:{0..1};\nvar fin:{0..1} = 0;\n"
    "var leg0[3] = [2, 0, 3];\nvar leg1[3] = [1, 3, 0];\n"
    "P() = [done[0] == 0 && e >= leg0[pos]] go.0{e -= leg0[pos]; L -= leg0[pos]; pos = 1;} -> T0()"
    " [] [done[1] == 0 && e >= leg1[pos]] go.1{e -= leg1[pos]; L -= leg1[pos]; pos = 2;} -> T1()"
    " [] end{fin = 1;} -> Skip;\n"
    "T0() = [e >= 3] work.0{done[0] = 1; e -= 3; L += 7;} -> P();\n"
    "T1() = [e >= 4] work.1{done[1] = 1; e -= 4; L += 6;} -> P();\n"
    "#define goal (fin == 1);\n#assert P() reaches goal with max(L);\n"
)


def test_the_bound_is_used_where_the_analysis_allows_it():
    full, bfs, bnb, r = agree(FIXED)
    assert full == bfs == bnb == (Verdict.VALID, 5)  # one task only: leg 2, work 0 (+7), or leg 1, work 1 (+6)
    x = r.stats.extra
    assert x["branch_and_bound"] is True and x["bound_flags"] == 2 and x["bound_budgets"] == ["e"]


def test_an_inadmissible_bound_is_caught_by_the_agreement_check(monkeypatch):
    """A bound that forgets what is still to gain (the value so far) prunes the optimum away."""
    from gravitas_smt.explicit import optimise

    monkeypatch.setattr(optimise, "DIVE_MAX", 0)  # no dive: the depth-first search itself must meet the optimum
    full, bfs, bnb, _ = agree(FIXED)
    assert full == bfs == bnb
    monkeypatch.setattr(Gains, "bound", lambda self, s, floor=None: self.sign * s[1][self.cell] - 10)
    model = parse_model(FIXED)
    full = outcome(model, dominance=False, branch_and_bound=False)[0]
    assert outcome(model, branch_and_bound=False)[0] == full
    assert outcome(model)[0] != full
    assert outcome(model, branch_and_bound=True, search="dfs")[0] != full


def test_a_model_whose_steps_can_fault_gets_no_bound():
    text = FIXED.replace("pos = 2;", "pos = pos + 2;")  # pos:{0..2} can overflow: the bound would hide that
    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    goal = resolve_conditions(a.condition, model.conditions)
    gains, why = bound_for(ts, goal, a.objective, "max", enabled=True)
    assert gains is None and "pos" in why["bound_reason"]
    assert outcome(model, branch_and_bound=True)[0] == outcome(model, branch_and_bound=False)[0]


@pytest.mark.parametrize(
    ("level", "areas", "seed"), [(1, 4, 0), (1, 5, 3), (2, 3, 1), pytest.param(2, 4, 2, marks=pytest.mark.slow)]
)
def test_survey_branch_and_bound_matches_the_oracle(level, areas, seed):
    m = generate_mission(areas, seed)
    r = plan(m, level, "explicit", branch_and_bound=True)  # plan() replays the plan on the model
    assert r.status.value == "optimal" and r.lambda_ == oracle(m, level, "dp")[1]
    assert r.stats.extra["branch_and_bound"] is True
    assert r.stats.extra["bound_pruned_states"] + r.stats.extra["bound_pruned_frontier"] > 0


@pytest.mark.slow
@pytest.mark.parametrize(("level", "areas", "seed"), [(1, 9, 4), (2, 6, 0), (2, 7, 3)])
def test_survey_branch_and_bound_matches_the_oracle_larger(level, areas, seed):
    m = generate_mission(areas, seed)
    r = plan(m, level, "explicit", branch_and_bound=True)
    assert r.status.value == "optimal" and r.lambda_ == oracle(m, level, "dp")[1]


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(task_models())
def test_branch_and_bound_agrees_with_both_searches_many(text):
    full, bfs, bnb, _ = agree(text)
    assert full == bfs == bnb


def test_check_json_says_what_pruned_how_many(tmp_path, capsys):
    f = tmp_path / "m.csp"
    f.write_text(FIXED)
    assert main(["check", str(f), "--format", "json", "--branch-and-bound"]) == 0
    out = json.loads(capsys.readouterr().out)
    stats = out["stats"]
    assert stats["branch_and_bound"] is True
    assert {"bound_pruned_states", "bound_pruned_frontier", "bound_dead_states", "dominated_states"} <= set(stats)
    assert main(["check", str(f), "--format", "json"]) == 0  # on by default where the analysis allows it
    out = json.loads(capsys.readouterr().out)
    assert out["stats"]["branch_and_bound"] is True and out["value"] == 5
    assert main(["check", str(f), "--format", "json", "--no-branch-and-bound"]) == 0
    out = json.loads(capsys.readouterr().out)
    stats = out["stats"]
    assert stats["branch_and_bound"] is False and "off" in stats["bound_reason"]


@pytest.mark.parametrize("branch_and_bound", [True, False])
def test_a_search_stopped_by_a_limit_hands_over_its_best_goal_run(branch_and_bound):
    """INCONCLUSIVE at a state limit, with "best value found so far V": the witness is a run of the model
    that ends in a goal state worth exactly V (the GTN planner answers it as a feasible plan)."""
    import re

    from gravitas_smt.gtn import to_csp
    from gravitas_smt.lang.codegen import compile_expr
    from gravitas_smt.mission import mission_gtn
    from gravitas_smt.ts.replay import replay

    model = parse_model(to_csp(mission_gtn(generate_mission(6, 2), 1)))
    a = model.assertions[0]
    full = check(model, 0, branch_and_bound=branch_and_bound)
    r = check(model, 0, max_states=max(5, full.stats.states // 4), branch_and_bound=branch_and_bound)
    assert r.verdict is Verdict.INCONCLUSIVE and r.value is None
    best = re.search(r"best value found so far (-?\d+)", r.reason)
    assert best is not None and r.witness is not None
    ts = build_system(model, a.process)
    run = replay(ts, r.witness)
    assert run.ok, run.reason
    goal, objective = (compile_expr(resolve_conditions(e, model.conditions), ts.env)
                       for e in (a.condition, a.objective))
    assert any(goal(s[1]) and objective(s[1]) == int(best.group(1)) for s in run.states)
    assert int(best.group(1)) <= full.value
