"""A GTN whose Λ has no maximum: the explicit engine proves it and says so at once, with a short replayed lasso.

Regression of the user's report (tests/explicit/data/unbounded.toml: a task that repeats for ever, +3 each
time): ``--engine explicit`` ran to its limit and answered ``unknown`` with a run of 480,245 tasks it could not
replay. Now it answers ``feasible`` with ``"unbounded": true``, the cycle and a plan that goes round it once.
Not called unbounded: a cycle that gains nothing or loses, one after which the end is out of reach. The
property: wherever the explicit engine says unbounded, the smt engine within a horizon finds the values of
the lasso going round more often (they grow with the horizon), and the lasso replays with them.
"""

from __future__ import annotations

import json
from pathlib import Path

from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.cli import main
from gravitas_smt.gtn import Task, make_gtn
from gravitas_smt.gtn.load import load_gtn
from gravitas_smt.gtn_plan import GtnUnboundedResult, plan_gtn, replay_gtn
from gravitas_smt.lang.ast import Block
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.result import Status
from tests._twins import slow_twin
from tests.gtn.test_roundtrip import HI, conditions, statements

DATA = Path(__file__).parent / "explicit" / "data"
REPRO = str(DATA / "unbounded.toml")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def lasso(result, rounds: int) -> tuple[str, ...]:
    """The unbounded answer's plan with its cycle taken ``rounds`` times."""
    c = result.cycle
    start, size = c["start"], len(c["tasks"])
    plan = result.plan
    return (*plan[:start], *plan[start:start + size] * rounds, *plan[start + size:])


def test_the_reported_gtn_is_unbounded_at_once_as_text(capsys):
    code, out, _ = run(capsys, "plan", REPRO, "--engine", "explicit")
    assert code == 0
    assert "engine explicit: feasible" in out
    assert "Λ is unbounded: repeating a, +3 each time, from the state after a" in out
    assert "each further round adds 3" in out
    assert "  1. a\n  2. a\nlambda: 6\n" in out  # the prefix and the cycle once: two lines, not thousands
    states = int(out.split("states: ")[1].split()[0])
    assert states < 1_000  # found at the first check, not at a limit


def test_the_reported_gtn_is_unbounded_as_json_with_its_cycle(capsys):
    code, out, _ = run(capsys, "plan", REPRO, "--engine", "explicit", "--format", "json")
    d = json.loads(out)
    assert code == 0 and d["status"] == "feasible" and d["unbounded"] is True
    assert d["cycle"]["tasks"] == ["a"] and d["cycle"]["gain_per_round"] == 3 and d["cycle"]["start"] == 1
    assert [s["name"] for s in d["plan"]] == ["a", "a"] and d["lambda"] == 6
    assert "Λ is unbounded" in d["reason"]
    assert d["stats"]["unbounded"]["cycle"][-1] == "go_x"


def test_the_lasso_replays_more_rounds_with_more_lambda():
    g = load_gtn(REPRO)
    r = plan_gtn(g, engine="explicit")
    assert isinstance(r, GtnUnboundedResult)
    for rounds in (1, 2, 5):
        rp = replay_gtn(g, lasso(r, rounds))
        assert rp.ok and rp.lambda_ == r.lambda_ + (rounds - 1) * 3


def test_a_cycle_before_the_end_gives_the_way_to_the_end():
    g = load_gtn(str(DATA / "unbounded_then_end.toml"))
    r = plan_gtn(g, engine="explicit")
    assert r.status is Status.FEASIBLE and r.as_dict()["unbounded"] is True
    assert r.cycle["tasks"] == ["hop", "hop", "hop"] and r.cycle["gain_per_round"] == 3
    assert r.plan[-1] == "finish"  # the suffix: the mission ends (the critical goal)
    assert replay_gtn(g, lasso(r, 3)).lambda_ == r.lambda_ + 6


def test_a_cycle_that_gains_nothing_or_loses_is_not_unbounded():
    for name in ("gains_nothing.toml", "loses_each_round.toml"):
        r = plan_gtn(load_gtn(str(DATA / name)), engine="explicit")
        assert r.status is Status.OPTIMAL and r.lambda_ == 7 and "unbounded" not in r.as_dict(), name


def test_a_cycle_that_gains_but_never_reaches_the_end_is_not_unbounded_and_is_pruned():
    r = plan_gtn(load_gtn(str(DATA / "gains_without_end.toml")), engine="explicit")
    d = r.as_dict()
    assert "unbounded" not in d and "unbounded" not in r.reason
    # looked for, refused (no goal after the cycle), its states left out: the search ends and proves b's 5
    assert r.status is Status.OPTIMAL and r.lambda_ == 5 and r.plan == ("b",)
    assert r.stats.extra["pump_pruned_states"] >= 1 and "from which the end is out of reach" in r.reason


def test_smt_and_maxsat_still_ask_for_a_horizon(capsys):
    for engine in ("smt", "maxsat"):
        code, _, err = run(capsys, "plan", REPRO, "--engine", engine)
        assert code == 2 and "no complete bound: nothing bounds the executions of a" in err


# ------------------------------------------------------------------ property
@st.composite
def looping_gtns(draw):
    """Small GTNs whose tasks may repeat for ever (any sub-task recurs) and gain, lose or keep Λ, with no
    resource paying for it: some have an unbounded Λ, some not."""
    names = [f"v{i}" for i in range(draw(st.integers(1, 2)))]
    variables = [VarDecl(n, (draw(st.integers(0, HI)),), lo=0, hi=HI) for n in names]
    n = draw(st.integers(2, 4))
    tasks = []
    for i in range(n):
        lower = [f"t{j}" for j in range(i)]
        subs = draw(st.lists(st.sampled_from(lower), unique=True, min_size=1 if i == n - 1 else 0,
                             max_size=2)) if lower else []
        tasks.append(Task(f"t{i}", draw(conditions(names)), Block(tuple(draw(st.lists(statements(names), max_size=2)))),
                          tuple(subs), False, None, reward=draw(st.sampled_from([0, 0, 2, 3, -2]))))
    return make_gtn(tasks, f"t{n - 1}", variables, goal=draw(conditions(names)))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(looping_gtns())
def test_unbounded_only_where_smt_finds_values_growing_with_the_horizon(g):
    from gravitas_smt.gtn_plan import explicit_engine

    r = explicit_engine(g, max_states=20_000)
    assume(r.status is not Status.UNKNOWN)
    if not isinstance(r, GtnUnboundedResult):
        # a proven answer (dead cycles pruned or not): no plan within a horizon beats it, or none exists
        if r.status in Status.PROVEN:
            s = plan_gtn(g, engine="smt", horizon=8)
            assert s.lambda_ is None if r.status is Status.INFEASIBLE else s.lambda_ <= r.lambda_
        return
    gain = r.cycle["gain_per_round"]
    assert gain > 0
    for rounds in (1, 3, 6):
        plan = lasso(r, rounds)
        rp = replay_gtn(g, plan)
        assert rp.ok and rp.lambda_ == r.lambda_ + (rounds - 1) * gain
        s = plan_gtn(g, engine="smt", horizon=len(plan))  # an engine of its own, within the lasso's length
        assert s.status is Status.FEASIBLE and s.lambda_ >= rp.lambda_  # never optimal, and growing with it


test_unbounded_only_where_smt_finds_values_growing_with_the_horizon_many = slow_twin(
    test_unbounded_only_where_smt_finds_values_growing_with_the_horizon, max_examples=200)
