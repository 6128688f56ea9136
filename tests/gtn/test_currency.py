"""Each conversion kind on hand-worked numbers, floors of negative and fractional values too."""

from __future__ import annotations

import math

import pytest

from gravitas_smt.errors import ModelError, SemanticError
from gravitas_smt.gtn.currency import Conversion


@pytest.mark.parametrize(
    ("kind", "params", "amount", "expected"),
    [
        # the paper's power law r * x**e
        ("power", (1.0, 1.0), 14400, 14400),
        ("power", (0.5, 1.5), 9, 13),  # 0.5 * 27 = 13.5
        ("power", (2.0, 0.5), 10, 6),  # 2 * 3.1623 = 6.32
        ("power", (-0.5, 1.0), 3, -2),  # -1.5 floors to -2
        ("power", (-1.0, 1.0), 3, -3),  # exact negative stays
        ("power", (1.0, 2.0), -3, 9),  # negative base, integer exponent is real
        ("power", (1.0, 1.0), 0, 0),
        # linear a*x + b
        ("linear", (-1.5,), 3, -5),  # -4.5
        ("linear", (2.0, 0.5), 3, 6),  # 6.5
        ("linear", (0.1,), 3, 0),  # 0.30000000000000004
        ("linear", (0.1,), 30, 3),  # 3.0000000000000004: floats, as written
        ("linear", (1.0, -0.25), 0, -1),  # -0.25 floors to -1
        # logistic L / (1 + exp(-k (x - x0)))
        ("logistic", (100.0, 1.0, 0.0), 0, 50),
        ("logistic", (100.0, 1.0, 0.0), 2, 88),  # 88.08
        ("logistic", (100.0, 1.0, 0.0), -2, 11),  # 11.92
        ("logistic", (-100.0, 1.0, 0.0), 2, -89),  # -88.08
        # exponential a * (exp(b x) - 1)
        ("exponential", (10.0, 0.5), 2, 17),  # 10 * 1.71828 = 17.18
        ("exponential", (10.0, 0.5), -2, -7),  # 10 * (0.3679 - 1) = -6.32
        ("exponential", (10.0, 0.5), 0, 0),
        # logarithmic a * ln(1 + b x)
        ("logarithmic", (10.0, 1.0), 9, 23),  # 10 * ln 10 = 23.03
        ("logarithmic", (10.0, 0.5), -1, -7),  # 10 * ln 0.5 = -6.93
        ("logarithmic", (10.0, 1.0), 0, 0),
    ],
)
def test_cost_hand_worked(kind, params, amount, expected):
    assert Conversion(kind, params).cost(amount) == expected


def test_power_matches_the_spec_formula_in_floats():
    # spec: floor(r_energy * consumed ** e_energy), Python floats
    for r, e, x in [(1.3, 1.1, 1234), (0.7, 0.9, 99), (2.5, 1.0, 7)]:
        assert Conversion.paper(r, e).cost(x) == math.floor(r * float(x) ** e)


def test_custom_floor_both_signs():
    quarter = Conversion("custom", (), func=lambda x: x / 4)
    assert quarter.cost(7) == 1  # 1.75
    assert quarter.cost(-7) == -2  # -1.75
    assert Conversion("custom", func=lambda x: 3).cost(5) == 3  # ints accepted


@pytest.mark.parametrize(
    "conv, amount",
    [
        (Conversion("power", (1.0, 0.5)), -4),  # complex in Python
        (Conversion("logarithmic", (10.0, 1.0)), -1),  # ln 0
        (Conversion("exponential", (1.0, 1.0)), 1000),  # overflow
        (Conversion("custom", func=lambda x: float("nan")), 1),
        (Conversion("custom", func=lambda x: 1 / 0), 1),
        (Conversion("custom", func=lambda x: "three"), 1),
    ],
)
def test_not_a_real_number_is_a_model_error(conv, amount):
    with pytest.raises(ModelError, match="conversion"):
        conv.cost(amount)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"kind": "quadratic", "params": (1.0,)}, "unknown conversion kind"),
        ({"kind": "power", "params": (1.0,)}, "takes 2 parameters"),
        ({"kind": "linear", "params": (1.0, 2.0, 3.0)}, "takes 1 or 2 parameters"),
        ({"kind": "custom"}, "needs a callable"),
        ({"kind": "linear", "params": (1.0,), "func": abs}, "takes no func"),
        ({"kind": "power", "params": (1.0, float("inf"))}, "not a finite number"),
    ],
)
def test_bad_conversions_are_rejected(kwargs, message):
    with pytest.raises(SemanticError, match=message):
        Conversion(**kwargs)
