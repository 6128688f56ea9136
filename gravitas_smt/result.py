"""Typed results shared by every engine: verdicts for assertions, statuses for plans.

The constructors check that their parts agree (a VALID reachability answer has
a witness, an ``optimal`` plan has a value, ...), so an engine cannot report an
inconsistent answer by accident. Code asks a status what it means through the
sets :data:`Status.POSITIVE` (a plan comes with it) and :data:`Status.PROVEN`
(nothing better or different can exist), never by comparing its string.

>>> Status.FEASIBLE in Status.POSITIVE, Status.FEASIBLE in Status.PROVEN
(True, False)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar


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

    POSITIVE: ClassVar[frozenset[Status]]  # the answer carries a valid plan
    PROVEN: ClassVar[frozenset[Status]]  # the answer is proven over all plans


# set after the class body: inside it an assignment would make another member
Status.POSITIVE = frozenset({Status.OPTIMAL, Status.FEASIBLE})
Status.PROVEN = frozenset({Status.OPTIMAL, Status.INFEASIBLE})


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


def peak_rss_bytes() -> int:
    """The process's peak resident set so far, in bytes (for :attr:`Stats.peak_memory_bytes`)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux reports KiB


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


def check_plan_agrees(status: Status, plan: object, lambda_: int | None) -> None:
    """A planner's answer is consistent: a positive status has a plan and its Λ, any other has no plan."""
    has = status in Status.POSITIVE
    if has and (plan is None or lambda_ is None):
        raise ValueError(f"a {status.value} result needs a plan and its lambda")
    if not has and plan is not None:
        raise ValueError(f"a {status.value} result has no plan")


def claimed_mismatch(report: object, replayed: dict[str, int | None]) -> str | None:
    """The first value a plan report claims (``lambda``, ``energy_used``) that its replay does not give.

    ``validate`` and ``view --plan`` replay a report's plan; a report whose plan is valid but whose
    figures are not the plan's (edited, or from a faulty planner) must not pass as checked.

    >>> claimed_mismatch({"lambda": 9, "energy_used": 5}, {"lambda": 9, "energy_used": 4})
    'the report claims energy_used 5, the replay gives 4'
    >>> claimed_mismatch([{"area": "A"}], {"lambda": 9}) is None   # a bare plan claims nothing
    True
    """
    if not isinstance(report, dict):
        return None
    for key, value in replayed.items():
        claim = report.get(key)
        if claim is not None and value is not None and claim != value:
            return f"the report claims {key} {claim}, the replay gives {value}"
    return None


@dataclass(frozen=True, slots=True)
class PlanResult:
    """What a planner answers; :meth:`as_dict` is the spec's report format.

    ``optimal``/``feasible`` (:data:`Status.POSITIVE`) carry a plan and its Λ;
    ``infeasible``/``unknown`` carry none. ``plan`` is a tuple of steps, each
    with ``as_dict()`` for the JSON report (:class:`~gravitas_smt.mission.plan.PlanStep`).
    ``reason`` qualifies a bounded or timed-out answer.
    """

    status: Status
    engine: str
    level: int
    plan: tuple[Any, ...] | None = None
    lambda_: int | None = None
    energy_used: int | None = None
    trace: tuple[str, ...] = ()
    seconds: float = 0.0
    stats: Stats | None = None
    reason: str | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        check_plan_agrees(self.status, self.plan, self.lambda_)

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "status": self.status.value,
            "lambda": self.lambda_,
            "energy_used": self.energy_used,
            "plan": [s.as_dict() for s in self.plan] if self.plan is not None else None,
            "trace": list(self.trace),
            "engine": self.engine,
            "seconds": round(self.seconds, 6),
            "level": self.level,
        }
        if self.reason:
            out["reason"] = self.reason
        if self.stats is not None:
            out["stats"] = self.stats.as_dict()
        out.update(self.extra)
        return out
