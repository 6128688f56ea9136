"""Typed results shared by every engine: verdicts for assertions, statuses for plans.

The constructors check that their parts agree (a VALID reachability answer has
a witness, an ``optimal`` plan has a value, ...), so an engine cannot report an
inconsistent answer by accident.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any


class Verdict(str, Enum):
    """The answer to an assertion, as PAT prints it."""

    VALID = "VALID"
    NOT_VALID = "NOT VALID"
    INCONCLUSIVE = "INCONCLUSIVE"  # a limit was hit; never a guess


class Status(str, Enum):
    """The answer to a planning (optimisation) query; see spec/survey-mission.md."""

    OPTIMAL = "optimal"  # proven best over all plans
    FEASIBLE = "feasible"  # a valid plan, optimality not proven (limit, incomplete bound)
    INFEASIBLE = "infeasible"  # proven: no plan reaches the goal
    UNKNOWN = "unknown"  # nothing decided


@dataclass(frozen=True, slots=True)
class Stats:
    """How an answer was obtained. Fields an engine does not measure stay ``None``."""

    engine: str
    seconds: float = 0.0
    states: int | None = None
    transitions: int | None = None
    peak_memory_bytes: int | None = None
    search: str | None = None
    horizon: int | None = None
    bound: int | None = None
    bound_reason: str | None = None
    variables: int | None = None
    clauses: int | None = None
    encode_seconds: float | None = None
    solve_seconds: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        out = {k: getattr(self, k) for k in self.__slots__ if k != "extra" and getattr(self, k) is not None}
        out.update(self.extra)
        if self.states and self.seconds:
            out["states_per_second"] = round(self.states / self.seconds)
        return out


@dataclass(frozen=True, slots=True)
class CheckResult:
    """The answer to one assertion.

    ``witness`` is the event trace PAT would print (for ``reaches``: the path
    to the goal; for a violated property: the counterexample); for an LTL
    counterexample ``loop`` is the cycle that repeats after ``witness``.
    ``value`` is the optimum of ``reaches ... with max/min``. ``reason`` says why
    an answer is INCONCLUSIVE, or qualifies a bounded one.
    """

    assertion: str
    verdict: Verdict
    stats: Stats
    witness: tuple[str, ...] | None = None
    loop: tuple[str, ...] | None = None
    value: int | None = None
    reason: str | None = None

    def __post_init__(self) -> None:
        if self.verdict is Verdict.INCONCLUSIVE and not self.reason:
            raise ValueError("an INCONCLUSIVE result must say why")
        if self.loop is not None and self.witness is None:
            raise ValueError("a loop needs its prefix (use an empty witness)")

    def as_dict(self) -> dict[str, Any]:
        return {
            "assertion": self.assertion,
            "verdict": self.verdict.value,
            "witness": list(self.witness) if self.witness is not None else None,
            "loop": list(self.loop) if self.loop is not None else None,
            "value": self.value,
            "reason": self.reason,
            "stats": self.stats.as_dict(),
        }
