"""``reaches goal with max(x)`` where x has no maximum: the explicit search proves it by a pump (:mod:`.unbounded`).

Said only where it holds: the objective a proven resource with no bound on its better side, the cycle's two ends
equal in every other cell, a goal state reachable after it; the lasso replays twice before it is reported.
"""

from __future__ import annotations

import pytest

from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit import unbounded
from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.explicit.store import Limits
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay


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
