"""SMT-LIB terms as strings, for the survey's encodings that Z3 parses in one call.

:mod:`.smt` writes its whole encoding with these and :mod:`.walk_tree` its prefix tree's clauses;
building the terms through Z3's Python API cost more than solving at Level 2
(``docs/decisions/2026-12-17-survey-smt-targets.md``).

>>> _imp(_and(["a", "b"]), _or([_not("c")])), _sum([]), _ite("a", -3)
('(=> (and a b) (not c))', '0', '(ite a (- 3) 0)')
"""

from __future__ import annotations


def _n(v: int) -> str:
    return str(v) if v >= 0 else f"(- {-v})"


def _and(xs: list[str]) -> str:
    return "true" if not xs else xs[0] if len(xs) == 1 else f"(and {' '.join(xs)})"


def _or(xs: list[str]) -> str:
    return "false" if not xs else xs[0] if len(xs) == 1 else f"(or {' '.join(xs)})"


def _not(x: str) -> str:
    return f"(not {x})"


def _imp(a: str, b: str) -> str:
    return f"(=> {a} {b})"


def _sum(xs: list[str]) -> str:
    return "0" if not xs else xs[0] if len(xs) == 1 else f"(+ {' '.join(xs)})"


def _ite(b: str, v: int) -> str:
    return f"(ite {b} {_n(v)} 0)"


def _at_most_one(xs: list[str]) -> str | None:
    return f"((_ at-most 1) {' '.join(xs)})" if len(xs) > 1 else None
