"""Edges whose writes ``delta`` does not follow but which only move the objective the other way (an ``if`` that
adds to a cost under ``min``) gain nothing in the gains analysis (gravitas_smt/ts/gains.py, through
gravitas_smt/ts/effects.py): the bound exists, is admissible on every reachable state, and the engines agree
with it; an ``if`` that lowers the cost still gets no bound, and passing it over is caught."""

from __future__ import annotations

import pytest

from gravitas_smt.api import check
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.lang.ast import Assign, Block, Const, If, Name
from gravitas_smt.lang.build import add, eq
from gravitas_smt.result import Verdict
from gravitas_smt.ts import gains as gains_module
from gravitas_smt.ts.effects import effects, gains_nothing, join
from gravitas_smt.ts.gains import NoBound, analyse_gains
from tests.explicit.test_optimise_bnb import admissible

#: a walk whose steps cost 1, and 4 more next to a hostile cell (an ``if`` that adds to the cost), with a way back
HOSTILE = (
    "var cost = 0;\nvar x:{0..3} = 0;\nvar h[4] = [0, 1, 0, 1];\n"
    "P() = [x < 3 && cost <= 30] step{cost = cost + 1; if (h[x] == 1) { cost = cost + 4; } x = x + 1;} -> P()\n"
    "   [] [x > 0 && cost <= 30] back{cost = cost + 1; x = x - 1;} -> P();\n"
    "#define goal (x == 3);\n#assert P() reaches goal with min(cost);\n"
)
#: the same walk forward only, where the ``if`` pays 4 back: the cost falls, so it is no edge that gains nothing
REBATE = (
    "var cost = 10;\nvar x:{0..3} = 0;\nvar h[4] = [0, 1, 0, 1];\n"
    "P() = [x < 3] step{cost = cost + 1; if (h[x] == 1) { cost = cost - 4; } x = x + 1;} -> P();\n"
    "#define goal (x == 3);\n#assert P() reaches goal with min(cost);\n"
)


def analysed(text: str):
    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    return analyse_gains(ts, resolve_conditions(a.condition, model.conditions), a.objective, a.sense)


def test_statements_that_only_raise_a_minimised_cost_gain_nothing():
    x = Name("x")
    up = Block((Assign(x, "+=", Const(1)), If(eq("y", 1), Block((Assign(x, "=", add(0, "x")),)), None)))
    assert not gains_nothing([up], "x", -1)  # x = 0 + x is no form the summary follows: "any"
    up = Block((Assign(x, "+=", Const(1)), If(eq("y", 1), Block((Assign(x, "+=", Const(4)),)), None)))
    assert gains_nothing([up], "x", -1) and not gains_nothing([up], "x", 1)
    down = Block((Assign(x, "-=", Const(2)),))
    assert gains_nothing([down], "x", 1) and not gains_nothing([down], "x", -1)
    assert not gains_nothing([up, down], "x", -1) and not gains_nothing([up, down], "x", 1)
    assert gains_nothing([Block((Assign(Name("y"), "=", Const(3)),))], "x", 1)  # x never written
    assert effects(up, {"x"}) == {"x": "up"} and join("up", "down") == "any"


def test_an_if_that_adds_to_the_cost_gets_a_gains_bound_that_is_admissible():
    g = analysed(HOSTILE)
    assert g.sign == -1
    assert admissible(HOSTILE) > 0  # the bound checked against the best goal value from every reachable state


def test_the_engines_agree_on_the_model_with_the_bound():
    model = parse_model(HOSTILE)
    ex = check(model, 0, engine="explicit")
    smt = check(model, 0, engine="smt", timeout=60)
    assert ex.verdict is Verdict.VALID and ex.value == 7
    assert (smt.verdict, smt.value) == (ex.verdict, ex.value)
    assert "not proven" not in (smt.reason or "")


def test_an_if_that_lowers_the_cost_gets_no_bound():
    with pytest.raises(NoBound):
        analysed(REBATE)


def test_passing_over_an_if_that_lowers_the_cost_is_caught(monkeypatch):
    """A broken rule (every edge gains nothing) gives a bound the admissibility check rejects."""
    monkeypatch.setattr(gains_module, "gains_nothing", lambda updates, name, sign: True)
    analysed(REBATE)  # no NoBound any more: the rule passed the rebate over
    with pytest.raises(AssertionError):
        admissible(REBATE)
