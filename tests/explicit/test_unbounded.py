"""``reaches goal with max(x)`` where x has no maximum: the explicit search proves it by a pump (:mod:`.unbounded`).

Said only where it holds: the objective a proven resource with no bound on its better side, the cycle's two ends
equal in every other cell, a goal state reachable after it; the lasso replays twice before it is reported.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit import unbounded
from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.explicit.store import Limits
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from tests._twins import slow_twin


def answer(text: str, **kw):
    m = parse_model(text)
    return check_assertion(m, m.assertions[0], **kw)


INC = "var x = 0;\nP() = inc{x = x + 3;} -> P();\n#define goal true;\n#assert P() reaches goal with max(x);\n"
# the cycle walks pos round 0, 1, 2 (+1 each step) and the goal needs fin, which a last step sets
ROUND = """var x = 0; var pos:{0..2} = 0; var fin:{0..1} = 0;
P() = [fin == 0] hop{x = x + 1; pos = (pos + 1) % 3;} -> P() [] [fin == 0] end{fin = 1;} -> Stop;
#define goal fin == 1;
#assert P() reaches goal with max(x);
"""


def test_an_increment_for_ever_is_unbounded_with_its_lasso():
    r = answer(INC)
    assert r.verdict is Verdict.VALID and r.reason.startswith("x is unbounded: the cycle <inc> gains +3")
    u = r.stats.extra["unbounded"]
    assert u["cycle"] == ["inc"] and u["gain_per_round"] == 3 and r.witness == ("inc",) and r.value == 3
    assert r.stats.states < 1_000


def test_the_suffix_leads_to_the_goal_and_more_rounds_give_more():
    r = answer(ROUND)
    u = r.stats.extra["unbounded"]
    assert u["cycle"] == ["hop"] * 3 and u["gain_per_round"] == 3 and u["suffix"] == ["end"]
    m = parse_model(ROUND)
    from gravitas_smt.csp.compile import build_system

    system = build_system(m, m.assertions[0].process)
    for rounds in (1, 4):
        rp = replay(system, (*u["prefix"], *u["cycle"] * rounds, *u["suffix"]))
        assert rp.ok and rp.states[0][1][0] == r.value + (rounds - 1) * 3


def test_min_is_the_mirror_image():
    r = answer("var x = 0;\nP() = dec{x = x - 2;} -> P();\n#define goal true;\n#assert P() reaches goal with min(x);\n")
    assert r.verdict is Verdict.VALID and r.stats.extra["unbounded"]["gain_per_round"] == -2


def test_a_cycle_that_loses_or_gains_nothing_keeps_its_optimum_without_branch_and_bound():
    for step in ("x = x - 1;", "x = x + 0;"):
        text = (f"var x = 0; var d:{{0..1}} = 0;\nP() = a{{{step}}} -> P() [] [d == 0] b{{x = x + 5; d = 1;}} -> P();\n"
                "#define goal true;\n#assert P() reaches goal with max(x);\n")
        r = answer(text, branch_and_bound=False)
        assert r.verdict is Verdict.VALID and r.value == 5 and "unbounded" not in r.stats.extra, step


def test_a_cycle_after_which_no_goal_is_reachable_is_not_unbounded():
    text = """var x = 0; var done:{0..1} = 0;
P() = loop{x = x + 3;} -> Q() [] fin{done = 1; x = x + 1;} -> Stop;
Q() = spin{x = x + 3;} -> Q();
#define goal done == 1;
#assert P() reaches goal with max(x);
"""
    r = answer(text)
    assert "unbounded" not in r.stats.extra and r.reason is None
    # refused, and (x read by no guard nor the goal) its states are left out: the optimum is proven
    assert r.verdict is Verdict.VALID and r.value == 1 and r.witness == ("fin",)
    assert r.stats.extra["pump_pruned_states"] >= 1


def test_a_dead_cycle_is_not_pruned_where_a_guard_reads_the_objective():
    text = """var x = 0; var done:{0..1} = 0;
P() = loop{x = x + 3;} -> Q() [] fin{done = 1; x = x + 1;} -> Stop;
Q() = [x >= 0] spin{x = x + 3;} -> Q();
#define goal done == 1;
#assert P() reaches goal with max(x);
"""
    r = answer(text, limits=Limits(max_states=2_000))
    assert r.verdict is Verdict.INCONCLUSIVE and "state limit" in r.reason
    assert r.stats.extra["pump_pruned_states"] == 0 and "unbounded" not in r.stats.extra


def test_an_objective_with_a_declared_bound_or_an_expression_is_not_claimed():
    bounded = INC.replace("var x = 0;", "var x:{0..30} = 0;")
    with pytest.raises(ModelError, match="outside its range"):  # the cycle ends in a fault, never a pump
        answer(bounded, branch_and_bound=False)
    expr = INC.replace("max(x)", "max(x + 1)")
    r = answer(expr, limits=Limits(max_states=2_000))
    assert r.verdict is Verdict.INCONCLUSIVE and "pump_checks" not in r.stats.extra


def test_a_counter_that_grows_without_a_gain_is_unknown_at_the_limit():
    text = ("var x = 0; var n = 0;\nP() = inc{n = n + 1; x = x + 1;} -> P();\n#define goal true;\n"
            "#assert P() reaches goal with max(x);\n")
    r = answer(text, limits=Limits(max_states=3_000))
    assert r.verdict is Verdict.INCONCLUSIVE and "state limit" in r.reason and "unbounded" not in r.stats.extra


def test_the_last_look_at_the_limit_finds_a_pump_the_checks_did_not(monkeypatch):
    monkeypatch.setattr(unbounded, "FIRST_CHECK", 10**9)
    r = answer(INC, limits=Limits(max_states=500))
    assert r.verdict is Verdict.VALID and r.stats.extra["unbounded"]["cycle"] == ["inc"]


def test_check_prints_the_unbounded_answer(tmp_path, capsys):
    p = tmp_path / "inc.csp"
    p.write_text(INC)
    assert main(["check", str(p)]) == 0
    out = capsys.readouterr().out
    assert "is VALID" in out and "x is unbounded: the cycle <inc> gains +3 each time round" in out
    assert "<init -> inc>" in out


def _long_round(cycle: int) -> str:
    """ROUND with ``cycle`` positions: the pump goes round all of them."""
    return ROUND.replace("{0..2}", f"{{0..{cycle - 1}}}").replace("% 3", f"% {cycle}")


def test_a_cycle_longer_than_the_walk_is_found_as_dominance_retires_its_start():
    """5,000 hops round, more than the walk's 4,096 states: the state that closes the cycle retires its start
    (equal but for a larger x), and that pair is the pump; before, the search ran to its limit."""
    r = answer(_long_round(5_000), limits=Limits(max_states=100_000))
    assert r.verdict is Verdict.VALID and "unbounded" in r.stats.extra, r.reason
    u = r.stats.extra["unbounded"]
    assert u["cycle"] == ["hop"] * 5_000 and u["gain_per_round"] == 5_000 and u["suffix"] == ["end"]
    assert r.stats.states < 20_000 and r.stats.extra["pump_twin_checks"] >= 1


def test_a_pump_is_found_as_its_cycle_closes_without_any_walk(monkeypatch):
    monkeypatch.setattr(unbounded, "FIRST_CHECK", 10**9)  # no walk before the limit
    r = answer(ROUND, limits=Limits(max_states=50_000))
    assert r.verdict is Verdict.VALID and r.stats.extra["unbounded"]["cycle"] == ["hop"] * 3
    assert r.stats.extra["pump_checks"] == 0 and r.stats.states < 100


def test_a_retired_state_that_is_no_ancestor_makes_no_pump():
    """Two branches to one state, the later with more x: a pair of twins, but no cycle between them (a claim
    here would not replay: the check raises)."""
    text = ("var x = 0; var d:{0..1} = 0;\nP() = [d == 0] a{x = x + 1; d = 1;} -> P() [] [d == 0] b{x = x + 5; d = 1;}"
            " -> P();\n#define goal true;\n#assert P() reaches goal with max(x);\n")
    r = answer(text, branch_and_bound=False)
    assert r.verdict is Verdict.VALID and r.value == 5 and "unbounded" not in r.stats.extra
    assert r.stats.extra["pump_twin_checks"] == 1 and r.stats.extra["retired_states"] == 1


def test_the_walk_grows_with_the_search_without_dominance(monkeypatch):
    """Without dominance no pair is retired: the walk's window, a sixteenth of the expansions once that is more
    than WALK, meets a cycle longer than WALK (scaled down here: WALK 64, a cycle of 300)."""
    monkeypatch.setattr(unbounded, "WALK", 64)
    r = answer(_long_round(300), dominance=False, limits=Limits(max_states=40_000))
    assert r.verdict is Verdict.VALID and r.stats.extra["unbounded"]["cycle"] == ["hop"] * 300
    monkeypatch.setattr(unbounded, "WINDOW_SHARE", 10**9)  # the window fixed at WALK, as before: not found
    r = answer(_long_round(300), dominance=False, limits=Limits(max_states=40_000))
    assert r.verdict is Verdict.INCONCLUSIVE and "unbounded" not in r.stats.extra


@pytest.mark.slow
def test_a_cycle_longer_than_the_walk_is_found_without_dominance():
    r = answer(_long_round(5_000), dominance=False, limits=Limits(max_states=400_000))
    assert r.verdict is Verdict.VALID and r.stats.extra["unbounded"]["cycle"] == ["hop"] * 5_000


def test_a_pump_whose_start_another_state_retired_before_the_cycle_closed(monkeypatch):
    """A boost of y at position 0 retires every start of the 300-hop round (it differs in y, not in x alone) long
    before the round closes: no twin pair and (WALK scaled down to 64, the window fixed) no walk meets the cycle.
    The retired starts are remembered by place and vector without x, and the state that closes the round is paired
    with its own start; before, the search ran to its limit."""
    monkeypatch.setattr(unbounded, "WALK", 64)
    monkeypatch.setattr(unbounded, "WINDOW_SHARE", 10**9)
    text = """var x = 0; var y = 0; var pos:{0..299} = 0; var fin:{0..1} = 0;
P() = [fin == 0] hop{x = x + 1; pos = (pos + 1) % 300;} -> P() [] [fin == 0 && pos == 0] boost{y = y + 1;} -> P()
   [] [fin == 0] end{fin = 1;} -> Stop;
#define goal fin == 1 && y >= 0;
#assert P() reaches goal with max(x);
"""
    r = answer(text, limits=Limits(max_states=150_000))
    assert r.verdict is Verdict.VALID and "unbounded" in r.stats.extra, r.reason
    u = r.stats.extra["unbounded"]
    assert u["cycle"] == ["hop"] * 300 and u["gain_per_round"] == 300 and u["suffix"] == ["end"]


ROUND_GUARDED = """var x = 0; var pos:{0..2} = 0; var fin:{0..1} = 0;
P() = [fin == 0] hop{x = x + 1; pos = (pos + 1) % 3;} -> P() [] [fin == 0 && GUARD] end{fin = 1;} -> Stop;
#define goal fin == 1 && GOAL;
#assert P() reaches goal with max(x);
"""


@pytest.mark.parametrize(("guard", "goal"), [("x >= 30", "true"), ("true", "x >= 30"), ("x >= 1000", "true")])
def test_a_goal_reachable_only_once_the_objective_is_large_enough(guard, goal):
    """The way to the goal reads x: from the state that closes the round (x = 3) it is shut, so the x-blind suffix
    search found none and the pump was dead. It is searched again from more rounds on (x monotone in every guard
    and the goal): the lasso goes round first, and replays; before, the search ran to its limit."""
    r = answer(ROUND_GUARDED.replace("GUARD", guard).replace("GOAL", goal), limits=Limits(max_states=50_000))
    assert r.verdict is Verdict.VALID and "unbounded" in r.stats.extra, r.reason
    u = r.stats.extra["unbounded"]
    need = int(f"{guard} {goal}".split(">= ")[1].split()[0])
    # the fewest rounds (bisection): the suffix may take a hop or two of the next round before the end
    assert u["cycle"] == ["hop"] * 3 and u["suffix"][-1] == "end" and set(u["prefix"] + u["suffix"][:-1]) == {"hop"}
    assert need <= r.value < need + 3 and r.stats.states < 100
    m = parse_model(ROUND_GUARDED.replace("GUARD", guard).replace("GOAL", goal))
    from gravitas_smt.csp.compile import build_system

    rp = replay(build_system(m, m.assertions[0].process), (*u["prefix"], *u["cycle"] * 3, *u["suffix"]))
    assert rp.ok and rp.states[-1][1][0] == r.value + 2 * 3


#: bounded models that look like pumps: x gains round a cycle, but something else runs out or moves, the way to
#: the goal is shut for good, or the pair is no cycle
BOUNDED = {
    # fuel: the round spends f, so no two states of it differ in x alone; the goal's guard reads x
    "fuel": ("var x = 0; var f = 30; var pos:{0..2} = 0; var fin:{0..1} = 0;\n"
             "P() = [fin == 0 && f >= 1] hop{x = x + 1; f = f - 1; pos = (pos + 1) % 3;} -> P()"
             " [] [fin == 0 && x >= 9] end{fin = 1;} -> Stop;\n#define goal fin == 1;\n"
             "#assert P() reaches goal with max(x);\n", 30),
    # a guard that wants less x: x is no resource of max(x), no pump is looked for
    "capped": (ROUND_GUARDED.replace("[fin == 0] hop", "[fin == 0 && x < 30] hop").replace("GUARD", "x >= 9")
               .replace("GOAL", "true"), 30),
    # a retired state below a later one in x alone, on another branch: paired, and refused (no cycle between them)
    "branches": ("var x = 0; var y = 0; var d:{0..1} = 0;\n"
                 "P() = [d == 0] a{x = x + 1; d = 1;} -> P() [] [d == 0] c{x = x + 1; y = y + 1; d = 1;} -> P()"
                 " [] [d == 0] e{x = x + 5; d = 1;} -> P();\n#define goal y >= 0;\n"
                 "#assert P() reaches goal with max(x);\n", 5),
    # the round's way out needs x and a flag nothing sets: dead however many rounds; bounded by the end it needs
    "shut": ("var x = 0; var k:{0..1} = 0; var pos:{0..2} = 0; var fin:{0..1} = 0;\n"
             "P() = [fin == 0 && pos == 0] out{x = x + 7; fin = 1;} -> Stop [] [fin == 0] loop{pos = 1;} -> Q();\n"
             "Q() = [x >= 0] hop{x = x + 1; pos = (pos + 1) % 3;} -> Q()"
             " [] [x >= 60 && k == 1] end{fin = 1;} -> Stop;\n"
             "#define goal fin == 1;\n#assert P() reaches goal with max(x);\n", None),
}


@pytest.mark.parametrize("name", sorted(BOUNDED))
def test_bounded_models_that_look_like_pumps_are_not_unbounded(name):
    text, best = BOUNDED[name]
    r = answer(text, branch_and_bound=False, limits=Limits(max_states=20_000))
    assert "unbounded" not in r.stats.extra
    if best is None:  # the dead round grows x for ever: unknown at the limit, never unbounded
        assert r.verdict is Verdict.INCONCLUSIVE and "state limit" in r.reason
    else:
        assert r.verdict is Verdict.VALID and r.value == best
    if name == "branches":
        assert r.stats.extra["pump_twin_checks"] == 1


#: the way out of ROUND needs the objective large: 3,333,334 rounds of its 3 hops (10,000,002 events)
FAR = ROUND_GUARDED.replace("GUARD", "x >= 10000000").replace("GOAL", "true")
#: a second cycle in the suffix: after the 50-hop round, ``grow`` gains x round a 50-step cycle of q, and the end
#: needs x >= 10^8 (no way to it writes out in fewer than 14 million events)
SECOND = """var x = 0; var pos:{0..49} = 0; var q:{0..49} = 0; var fin:{0..2} = 0;
P() = [fin == 0] hop{x = x + 1; pos = (pos + 1) % 50;} -> P() [] [fin == 0] out{fin = 1;} -> Q();
Q() = [fin == 1] grow{x = x + 7; q = (q + 1) % 50;} -> Q() [] [fin == 1 && x >= 100000000] end{fin = 2;} -> Stop;
#define goal fin == 2;
#assert P() reaches goal with max(x);
"""


def _two_part_replay(text: str, u: dict, value: int) -> None:
    """The definition, checked from outside: the prefix and the cycle once and twice replay from the initial state
    and end equal but for the gain; from there shifted by ``rounds`` gains (the rounds not written out), the suffix
    ends in a goal state worth ``value``, and one more round first gives one more gain."""
    from dataclasses import replace

    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.csp.semantics import resolve_conditions
    from gravitas_smt.lang.codegen import compile_expr

    m = parse_model(text)
    a = m.assertions[0]
    system = build_system(m, a.process)
    goal = compile_expr(resolve_conditions(a.condition, m.conditions), system.env)
    k, gain = system.layout[u["variable"]].offset, u["gain_per_round"]
    once, twice = (replay(system, (*u["prefix"], *u["cycle"] * n)) for n in (1, 2))
    assert once.ok and twice.ok
    (b,), (b2,) = once.states, twice.states
    assert b2[0] == b[0] and b2[1][k] == b[1][k] + gain and b2[1][:k] + b2[1][k + 1:] == b[1][:k] + b[1][k + 1:]
    for more in (0, 1):
        vals = b[1]
        start = (b[0], (*vals[:k], vals[k] + u["rounds"] * gain, *vals[k + 1:]))  # after the rounds not written
        rp = replay(replace(system, initial_location=start[0], initial_values=start[1]),
                    (*u["cycle"] * more, *u["suffix"]))
        assert rp.ok and any(goal(s[1]) and s[1][k] == value + more * gain for s in rp.states)


@pytest.mark.parametrize(("text", "value", "rounds"), [(FAR, 10_000_000, 3_333_333), (SECOND, 100_000_000, None)],
                         ids=["one cycle", "a second cycle in the suffix"])
def test_a_goal_that_needs_more_rounds_than_a_run_can_be_written_out_with(text, value, rounds):
    """Before: the shifted searches stopped at 2^20 rounds and 65,536 events of them, and the search ran to its
    limit (INCONCLUSIVE at 50,000 states). Now the rounds double, then bisect back to the fewest, and a lasso too
    long to write out keeps them as a count, replayed in two parts; no witness is written out."""
    r = answer(text, limits=Limits(max_states=50_000))
    assert r.verdict is Verdict.VALID and "unbounded" in r.stats.extra, r.reason
    u = r.stats.extra["unbounded"]
    assert r.witness is None and "not written out" in r.reason and r.value == value
    if rounds is not None:
        assert u["cycle"] == ["hop"] * 3 and u["rounds"] + 1 == rounds and r.stats.states < 100
    _two_part_replay(text, u, value)


def test_the_fewest_rounds_are_taken_and_a_run_of_up_to_a_million_events_is_written_out():
    """x >= 100,000 needs 33,334 rounds (100,002 events): past the old 65,536 events (INCONCLUSIVE at the limit),
    below :data:`unbounded.WRITTEN`, so the lasso is written out whole, and with the fewest rounds (bisection)."""
    text = ROUND_GUARDED.replace("GUARD", "x >= 100000").replace("GOAL", "true")
    r = answer(text, limits=Limits(max_states=50_000))
    assert r.verdict is Verdict.VALID and "unbounded" in r.stats.extra, r.reason
    u = r.stats.extra["unbounded"]
    assert "rounds" not in u and r.value == 100_000 and len(r.witness) == 100_001
    assert u["suffix"][-1] == "end" and len(u["prefix"]) == 3 * 33_332


def test_a_gtn_plan_whose_end_needs_too_many_rounds_is_unknown_with_the_cycle(monkeypatch, tmp_path):
    """A GTN whose end needs Λ >= 300 (``unbounded_then_end.toml``'s finish guarded so) through ``plan_gtn``'s explicit
    engine: written out it is ``feasible`` (a plan of tasks, replayed on the GTN); with :data:`unbounded.WRITTEN`
    lowered below its length, ``unknown`` without a plan, the report saying unbounded, with the rounds."""
    from pathlib import Path

    from gravitas_smt.gtn.load import load_gtn
    from gravitas_smt.gtn_plan import plan_gtn

    text = (Path(__file__).parent / "data" / "unbounded_then_end.toml").read_text()
    assert text.count('guard = "fin == 0"') == 2
    f = tmp_path / "far.toml"
    f.write_text(text.replace('guard = "fin == 0"\neffect = "fin = 1;"', 'guard = "fin == 0 && Lambda >= 300"\n'
                                                                        'effect = "fin = 1;"'))
    gtn = load_gtn(str(f))
    r = plan_gtn(gtn, "explicit")
    assert r.status.value == "feasible" and r.as_dict()["unbounded"] is True and 300 <= r.lambda_ <= 305
    monkeypatch.setattr(unbounded, "WRITTEN", 100)
    r = plan_gtn(gtn, "explicit")
    d = r.as_dict()
    assert r.status.value == "unknown" and r.plan is None and d["unbounded"] is True and d["cycle"]["rounds"] > 30
    assert "not written out" in r.reason


@st.composite
def gaining_models(draw):
    """Random models where x is a resource of max(x): 4 positions, steps that move x by -1..3, guards ``x >= c``
    (monotone), ways out to the end from some positions, a goal that may read x too; cycles that gain, lose or
    keep x, ways out shut until x is large enough, or shut for good."""
    edges, met = [], [0]  # steps mostly leave positions met already, so that most models reach an end
    for k in range(draw(st.integers(2, 7))):
        i, j, d = draw(st.sampled_from(met)), draw(st.integers(0, 3)), draw(st.integers(-1, 3))
        met.append(j)
        guard = draw(st.sampled_from(["", "", f" && x >= {draw(st.integers(0, 40))}"]))
        edges.append(f"[fin == 0 && p == {i}{guard}] e{k}{{x = x + {d}; p = {j};}} -> P()")
    for k in range(draw(st.integers(0, 2))):
        i = draw(st.sampled_from([*met, 3]))
        guard = draw(st.sampled_from(["", f" && x >= {draw(st.integers(0, 300))}"]))
        edges.append(f"[fin == 0 && p == {i}{guard}] end{k}{{fin = 1;}} -> Stop")
    goal = draw(st.sampled_from(["fin == 1", "fin == 1", f"fin == 1 && x >= {draw(st.integers(0, 60))}"]))
    return (f"var x = 0; var p:{{0..3}} = 0; var fin:{{0..1}} = 0;\nP() = {' [] '.join(edges)};\n"
            f"#define goal {goal};\n#assert P() reaches goal with max(x);\n")


_WRITTEN = unbounded.WRITTEN
#: the oracle's window of x: states outside it are not followed
LOW, HIGH = -40, 900


def _window(text: str):
    """The definition, by brute force: every state reachable with x kept within [LOW, HIGH] (beyond that, not
    followed); the largest x of a goal state met, or None. With 8 control states and steps of -1..3, a model whose
    goal values are unbounded has goal states far up the window (a gaining cycle and a way out of at most 8 steps,
    at most 24 down), a bounded one has none above 40 + 3 * 8 * 8."""
    from gravitas_smt.csp.compile import build_system
    from gravitas_smt.csp.semantics import resolve_conditions
    from gravitas_smt.lang.codegen import compile_expr

    m = parse_model(text)
    a = m.assertions[0]
    system = build_system(m, a.process)
    goal = compile_expr(resolve_conditions(a.condition, m.conditions), system.env)
    k = system.layout["x"].offset
    s0 = system.initial()
    seen, todo, best = {s0}, [s0], None
    while todo:
        s = todo.pop()
        if goal(s[1]):
            best = s[1][k] if best is None else max(best, s[1][k])
        for _, t in system.successors(s):
            if LOW <= t[1][k] <= HIGH and t not in seen:
                seen.add(t)
                todo.append(t)
    return best


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=gaining_models(), short=st.booleans())
def test_random_models_are_called_unbounded_exactly_when_their_goal_values_are(text, short, monkeypatch):
    """Against the definition (goal states of every value, :func:`_window`): a pump is claimed only where the
    window meets goal states near its top, and where it does, a pump is found (these models need few states);
    a bounded model keeps its optimum, with or without branch and bound. With ``short`` no run of more than 30
    events is written out: the two-part replay is checked from outside."""
    monkeypatch.setattr(unbounded, "WRITTEN", 30 if short else _WRITTEN)
    top = _window(text)
    unbounded_by_definition = top is not None and top >= HIGH - 24
    for bnb in (None, False):
        r = answer(text, branch_and_bound=bnb, limits=Limits(max_states=3_000))
        claimed = "unbounded" in r.stats.extra
        assert claimed == unbounded_by_definition, (r.verdict, r.value, r.reason, top)
        if claimed:
            u = r.stats.extra["unbounded"]
            assert u["gain_per_round"] > 0
            if "rounds" in u:
                _two_part_replay(text, u, r.value)
        elif r.verdict is not Verdict.INCONCLUSIVE:  # a state space infinite without a pump: at the limit
            assert (r.verdict, r.value) == ((Verdict.NOT_VALID, None) if top is None else (Verdict.VALID, top))


test_random_models_are_called_unbounded_exactly_when_their_goal_values_are_many = slow_twin(
    test_random_models_are_called_unbounded_exactly_when_their_goal_values_are, max_examples=200)
