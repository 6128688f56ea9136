"""The common currency Λ: conversions from a consumed resource amount to an integer cost.

GRAVITAS prices every resource in one currency so that rewards and
consumption can be traded off by one objective. The paper writes the energy
conversion as ``Λ -= ⌊r·consumed^e⌋``; a :class:`Conversion` is that function
for one resource, always integer-valued: the formula is computed in Python
floats, exactly as written, and floored with :func:`math.floor` (so ``-2.5``
costs ``-3``).

Kinds and their parameters (``x`` is the consumed amount):

=============== ============== ==========================================
kind            params         cost before the floor
=============== ============== ==========================================
``linear``      ``(a,)`` or     ``a*x + b``
                ``(a, b)``
``power``       ``(r, e)``     ``r * x**e`` (the paper's)
``logistic``    ``(L, k, x0)`` ``L / (1 + exp(-k*(x - x0)))``
``exponential`` ``(a, b)``     ``a * (exp(b*x) - 1)`` (nothing consumed costs 0)
``logarithmic`` ``(a, b)``     ``a * ln(1 + b*x)`` (nothing consumed costs 0)
``custom``      ``()``         ``func(x)``, a user-supplied callable
=============== ============== ==========================================

A value that is not a finite real number (a negative base to a fractional
power, the logarithm of a non-positive number, an overflow) is a
:class:`~gravitas_smt.errors.ModelError` naming the conversion and the amount,
never a silent NaN.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import ModelError, SemanticError

#: number of parameters each kind takes (a set of allowed counts)
ARITY: dict[str, frozenset[int]] = {
    "linear": frozenset({1, 2}),
    "power": frozenset({2}),
    "logistic": frozenset({3}),
    "exponential": frozenset({2}),
    "logarithmic": frozenset({2}),
    "custom": frozenset({0}),
}


def _linear(p: tuple[float, ...], x: float) -> float:
    return p[0] * x + (p[1] if len(p) > 1 else 0.0)


def _power(p: tuple[float, ...], x: float) -> float:
    return p[0] * x ** p[1]


def _logistic(p: tuple[float, ...], x: float) -> float:
    return p[0] / (1.0 + math.exp(-p[1] * (x - p[2])))


def _exponential(p: tuple[float, ...], x: float) -> float:
    return p[0] * math.expm1(p[1] * x)


def _logarithmic(p: tuple[float, ...], x: float) -> float:
    return p[0] * math.log1p(p[1] * x)


_FORMULA: dict[str, Callable[[tuple[float, ...], float], float]] = {
    "linear": _linear,
    "power": _power,
    "logistic": _logistic,
    "exponential": _exponential,
    "logarithmic": _logarithmic,
}


@dataclass(frozen=True, slots=True)
class Conversion:
    """λ_r: a consumed amount of resource r -> its integer cost in the currency Λ.

    >>> Conversion("power", (1.0, 1.0)).cost(14400)
    14400
    >>> Conversion("power", (0.5, 1.5)).cost(9)    # 0.5 * 27 = 13.5
    13
    >>> Conversion("linear", (-1.5,)).cost(3)      # floor(-4.5)
    -5
    >>> Conversion("custom", (), func=lambda x: x / 4).cost(7)
    1
    """

    kind: str
    params: tuple[float, ...] = ()
    func: Callable[[int], float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ARITY:
            raise SemanticError(
                f"unknown conversion kind {self.kind!r} (expected one of {', '.join(ARITY)})"
            )
        params = tuple(self.params)
        object.__setattr__(self, "params", params)
        if len(params) not in ARITY[self.kind]:
            counts = " or ".join(str(n) for n in sorted(ARITY[self.kind]))
            raise SemanticError(
                f"conversion {self.kind!r} takes {counts} parameters, got {len(params)}: {params}"
            )
        for p in params:
            if isinstance(p, bool) or not isinstance(p, int | float) or not math.isfinite(p):
                raise SemanticError(
                    f"conversion {self.kind!r}: parameter {p!r} is not a finite number"
                )
        if self.kind == "custom" and not callable(self.func):
            raise SemanticError("a 'custom' conversion needs a callable func")
        if self.kind != "custom" and self.func is not None:
            raise SemanticError(f"conversion {self.kind!r} takes no func (only 'custom' does)")

    @classmethod
    def paper(cls, r: float = 1.0, e: float = 1.0) -> Conversion:
        """The paper's ``⌊r·consumed^e⌋``.

        >>> Conversion.paper(2.0, 0.5).cost(10)   # 2 * sqrt(10) = 6.32...
        6
        """
        return cls("power", (float(r), float(e)))

    def real(self, amount: int) -> float:
        """The conversion before the floor, as a float (ModelError when not a finite real)."""
        x = float(amount)
        try:
            custom = self.kind == "custom"
            v = self.func(amount) if custom else _FORMULA[self.kind](self.params, x)  # type: ignore[misc]
        except (OverflowError, ValueError, ZeroDivisionError) as exc:
            raise ModelError(
                f"conversion {self.describe()} of amount {amount} failed: {exc}"
            ) from None
        except Exception as exc:  # a user function's failure is the model's error
            raise ModelError(
                f"conversion {self.describe()} of amount {amount} failed: {exc}"
            ) from None
        if isinstance(v, complex | bool) or not isinstance(v, int | float):
            raise ModelError(
                f"conversion {self.describe()} of amount {amount} is not a real number: {v!r}"
            )
        if not math.isfinite(v):
            raise ModelError(
                f"conversion {self.describe()} of amount {amount} is not finite: {v!r}"
            )
        return float(v)

    def cost(self, amount: int) -> int:
        """``floor(λ(amount))``: the integer charged to Λ.

        In integers when the conversion is ``a·x + b`` with integral ``a``, ``b`` (:meth:`integer_linear`),
        as its symbolic lowering is, so amounts past 2^53 are priced exactly; otherwise in Python floats.

        >>> Conversion("linear", (1,)).cost(12345678901234567891)   # a float gives 12345678901234567168
        12345678901234567891
        """
        linear = self.integer_linear()
        if linear is not None and isinstance(amount, int):
            a, b = linear
            return a * amount + b
        return math.floor(self.real(amount))

    def integer_linear(self) -> tuple[int, int] | None:
        """``(a, b)`` when this conversion is ``x -> a*x + b`` with integral a and b, else None.

        >>> Conversion("power", (3.0, 1.0)).integer_linear(), Conversion("power", (1.0, 1.2)).integer_linear()
        ((3, 0), None)
        """
        if self.kind == "linear":
            a, b = self.params[0], self.params[1] if len(self.params) > 1 else 0.0
        elif self.kind == "power" and self.params[1] == 1.0:
            a, b = self.params[0], 0.0
        else:
            return None
        if float(a).is_integer() and float(b).is_integer():
            return int(a), int(b)
        return None

    def describe(self) -> str:
        """A short human form, e.g. ``power(1.0, 1.0)``."""
        if self.kind == "custom":
            return f"custom({getattr(self.func, '__name__', 'func')})"
        return f"{self.kind}({', '.join(repr(p) for p in self.params)})"
