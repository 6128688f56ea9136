"""Python equivalents of the PAT libraries a CSP# model can ``#import``.

PAT ships C# libraries loaded with ``#import "PAT.Math";``. This project
provides ``PAT.Math`` only; any other ``PAT.*`` library (``PAT.Lib.Crypt``,
``PAT.Lib.RandomNumber``, ...) is an :class:`UnsupportedError` naming it. A
name that is not ``PAT.*`` is tried as a Python module: its public callables
become user functions (``call(f, ...)`` or ``f(...)``).

``PAT.Math`` here: ``Abs``, ``Max``, ``Min``, ``Pow``, ``Sqrt`` (integer square
root, rounded down), ``Sign``, ``Floor``/``Ceiling``/``Round`` (identity on
integers), ``Sum`` of two or more arguments. Results are integers, as in PAT's
integer-only data language; ``Pow`` with a negative exponent is an error (the
model's, reported at the step). In the corpus only ``Pow`` is called.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable

from ..errors import Span, UnsupportedError


def _pow(base: int, exponent: int) -> int:
    if exponent < 0:
        raise ValueError(f"negative exponent {exponent}")
    return int(base) ** int(exponent)


def _isqrt(x: int) -> int:
    if x < 0:
        raise ValueError(f"square root of {x}")
    return math.isqrt(int(x))


def _sign(x: int) -> int:
    return (x > 0) - (x < 0)


def _ident(x: int) -> int:
    return int(x)


def _abs(x: int) -> int:
    return abs(int(x))


def _max(*xs: int) -> int:
    return max(int(x) for x in xs)


def _min(*xs: int) -> int:
    return min(int(x) for x in xs)


def _sum(*xs: int) -> int:
    return sum(int(x) for x in xs)


#: module-level functions (not lambdas), so that a model's ``funcs`` pickle for worker processes
PAT_MATH: dict[str, Callable[..., int]] = {
    "Abs": _abs,
    "Max": _max,
    "Min": _min,
    "Pow": _pow,
    "Sqrt": _isqrt,
    "Sign": _sign,
    "Floor": _ident,
    "Ceiling": _ident,
    "Round": _ident,
    "Sum": _sum,
}

LIBRARIES: dict[str, dict[str, Callable[..., int]]] = {"PAT.Math": PAT_MATH}


def library_functions(name: str, span: Span | None = None) -> dict[str, Callable]:
    """The functions an ``#import "name";`` provides.

    >>> library_functions("PAT.Math")["Pow"](2, 10)
    1024
    >>> library_functions("PAT.Lib.Crypt")
    Traceback (most recent call last):
    ...
    gravitas_smt.errors.UnsupportedError: unsupported: library PAT.Lib.Crypt
    """
    if name in LIBRARIES:
        return dict(LIBRARIES[name])
    if name.startswith("PAT.") or not all(part.isidentifier() for part in name.split(".")):
        raise UnsupportedError(f"library {name}", span)
    try:
        module = importlib.import_module(name)
    except ImportError:
        raise UnsupportedError(f"library {name}", span) from None
    exported = getattr(module, "__all__", None)
    names = exported if exported is not None else [n for n in vars(module) if not n.startswith("_")]
    funcs = {n: getattr(module, n) for n in names if callable(getattr(module, n, None))}
    return {n: f for n, f in funcs.items() if not isinstance(f, type)}
