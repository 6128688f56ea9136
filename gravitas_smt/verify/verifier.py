"""``verify(mission, level)``: the safety lemmas proven two independent ways, required to agree.

For each lemma of :mod:`.lemmas` the mission's model (``mission -> GTN ->
CSP# -> TransitionSystem``, the one every planner uses; optionally with a
guard dropped, for the mutation tests) is checked by

* ``explicit``: the explicit engine's exhaustive breadth-first invariant check
  (:func:`gravitas_smt.explicit.invariant.invariant`; shortest counterexample),
* ``induction``: k-induction on the Z3 unrolling (:mod:`.induction` over
  :class:`~.symbolic.SystemUnrolling`) of the large-block system for the names
  the lemma reads (:mod:`gravitas_smt.ts.blocks`: an invariant over them is
  violated in it exactly when in the model); its counterexample is shortest in
  block steps, its events are the model's,

and with ``method="both"`` the verdicts must agree: a disagreement is an
:class:`~gravitas_smt.errors.InternalError`, never an answer. Every
counterexample, from either method, is replayed on the checked model's
explicit semantics (:func:`gravitas_smt.ts.replay.replay`), and the state it
ends in must falsify the lemma, before it is reported.

>>> import pathlib
>>> from gravitas_smt.mission import load_mission
>>> m = load_mission(pathlib.Path(__file__).parents[2] / "examples/missions/tiny.json")
>>> [(r.lemma, r.verdict.value) for r in verify(m, 1, lemma="energy")]
[('energyNonNegative', 'VALID')]
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from ..errors import InternalError, OptionError
from ..lang.interp import evaluate
from ..mission.spec import Mission
from ..result import Verdict
from .induction import InductionResult, k_induction
from .lemmas import LEMMAS, Lemma, lemma, model_mission

METHODS = ("explicit", "induction", "both")


@dataclass(frozen=True)
class LemmaResult:
    """One lemma's verdict on one model, with the evidence of each method that ran.

    ``trace`` is a counterexample (the model's events, tau steps included) that
    has been replayed on the model; ``k`` is the induction depth that closed
    the proof or the length of the induction counterexample.
    """

    lemma: str
    ltl: str
    verdict: Verdict
    method: str
    level: int
    drop_guards: tuple[str, ...] = ()
    trace: tuple[str, ...] | None = None
    k: int | None = None
    states: int | None = None
    seconds: float = 0.0
    reason: str = ""
    details: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (self.verdict is Verdict.NOT_VALID) != (self.trace is not None):
            raise ValueError("a violated lemma comes with its counterexample, and only it")

    def as_dict(self) -> dict[str, Any]:
        return {
            "lemma": self.lemma,
            "ltl": self.ltl,
            "verdict": self.verdict.value,
            "method": self.method,
            "level": self.level,
            "drop_guards": list(self.drop_guards),
            "counterexample": list(self.trace) if self.trace is not None else None,
            "k": self.k,
            "states": self.states,
            "seconds": round(self.seconds, 6),
            "reason": self.reason,
            **self.details,
        }


def _system(mission: Mission, level: int, drop: frozenset[str]):
    from ..mission.validate import model_system

    _, system, _ = model_system(mission, level, drop)
    return system


def _check_counterexample(system, lem: Lemma, trace: tuple[str, ...], method: str) -> None:
    from ..ts.replay import replay

    r = replay(system, trace)
    if not r.ok:
        raise InternalError(f"{method} counterexample of {lem.name} does not replay: {r.reason}")
    if all(evaluate(lem.prop, system.env, s[1]) for s in r.states):
        raise InternalError(
            f"{method} counterexample of {lem.name} replays but ends where the lemma holds"
        )


def _explicit(system, lem: Lemma, timeout: float | None, max_states: int | None):
    from ..explicit.invariant import invariant
    from ..explicit.store import Limits

    env = system.env
    res = invariant(
        system,
        lambda values: evaluate(lem.prop, env, values),
        lem.ltl,
        Limits(max_states=max_states, timeout=timeout),
    )
    return res


def check_lemma(
    mission: Mission,
    level: int,
    lem: Lemma,
    method: str = "both",
    *,
    drop_guards: Iterable[str] = (),
    max_k: int = 80,
    timeout: float | None = None,
    max_states: int | None = None,
    strengthened: bool = True,
    _cache: dict | None = None,
) -> LemmaResult:
    """One lemma on the model of ``mission`` at ``level`` (with ``drop_guards`` removed).

    With ``strengthened`` the inductive step assumes the flags' location
    invariant (:mod:`.strengthen`) once k-induction has proven it on the same model.
    """
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    t0 = time.perf_counter()
    drop = frozenset(drop_guards)
    checked = model_mission(mission, lem)
    system = _system(checked, level, drop)
    details: dict[str, Any] = {}
    notes: list[str] = []
    if checked is not mission:
        notes.append("checked with an optional reporting task added (the mission has none)")
    verdicts: dict[str, Verdict] = {}
    trace: tuple[str, ...] | None = None
    k = states = None
    if method in ("explicit", "both"):
        ex = _explicit(system, lem, timeout, max_states)
        verdicts["explicit"] = ex.verdict
        states = ex.stats.states
        details["explicit"] = {
            "verdict": ex.verdict.value,
            "states": states,
            "seconds": round(ex.stats.seconds, 6),
            "reason": ex.reason,
        }
        if ex.verdict is Verdict.NOT_VALID:
            _check_counterexample(system, lem, ex.witness, "explicit")  # type: ignore[arg-type]
            trace = ex.witness
        notes.append(
            f"explicit: {ex.verdict.value} over {states} states"
            + (f" ({ex.reason})" if ex.reason else "")
        )
        if drop and ex.verdict is Verdict.VALID and _drop_changes_nothing(
            checked, level, lem, states, timeout, max_states
        ):
            # removing guards only adds transitions, so the same number of reachable states
            # means the same states: the guard never blocks a move here, and the exhaustive
            # search has proven the lemma on the mutated model; k-induction on it (whose
            # widened variable ranges make it slow) would only repeat that
            notes.append(
                f"dropping {', '.join(sorted(drop))} adds no reachable state ({states} states "
                "with and without): on this mission the lemma does not depend on it "
                "(k-induction skipped: the exhaustive search decided the mutated model)"
            )
            details["explicit"]["drop_changes_nothing"] = True
            method = "explicit"
    if method in ("induction", "both"):
        from ..encode.blocks import derive
        from .symbolic import SystemUnrolling

        # one unrolling (and one proof of the flags' invariant) per model and observed names, shared
        # across lemmas; the unrolling is of the large-block system for the names the lemma reads
        cache = {} if _cache is None else _cache
        unrolled = derive(system, [lem.prop])
        key = (id(system), getattr(unrolled, "observed", None))
        if key not in cache:
            su = SystemUnrolling(unrolled)
            cache[key] = (system, su, _proven_flag_invariant(su, system, timeout))
        _, su, aux = cache[key]
        strengthen, flags = aux if strengthened else ([], ())
        ind: InductionResult = k_induction(
            su, lem.prop, max_k=max_k, timeout=timeout, strengthen=strengthen
        )
        verdicts["induction"] = ind.verdict
        k = ind.k
        details["induction"] = {
            "verdict": ind.verdict.value,
            "k": ind.k,
            "seconds": round(ind.seconds, 6),
            "reason": ind.reason,
            "strengthened_by": list(flags),
            "counterexample": list(ind.trace) if ind.trace is not None else None,
        }
        if ind.verdict is Verdict.NOT_VALID:
            ind = _first_violation(system, lem, ind)
            details["induction"]["counterexample"] = list(ind.trace)  # type: ignore[arg-type]
            _check_counterexample(system, lem, ind.trace, "induction")  # type: ignore[arg-type]
            trace = trace if trace is not None else ind.trace
        notes.append(f"induction: {ind.verdict.value}, {ind.reason}")
    verdict = _combine(lem, verdicts)
    return LemmaResult(
        lem.name,
        lem.ltl,
        verdict,
        method,
        level,
        tuple(sorted(drop)),
        trace if verdict is Verdict.NOT_VALID else None,
        k,
        states,
        time.perf_counter() - t0,
        "; ".join(notes),
        details,
    )


def _first_violation(system, lem: Lemma, ind: InductionResult) -> InductionResult:
    """The counterexample cut at the first state on its way that violates the lemma.

    A block step of the large-block system runs several of the model's steps;
    the lemma may already fail inside the last one. One pass along the trace
    (:func:`~gravitas_smt.goals.checker.first_hold`, every state an event may lead
    to, as a replay), not a replay of every prefix; a trace that never violates
    the lemma is returned whole, for :func:`_check_counterexample` to refuse.
    """
    from dataclasses import replace

    from ..goals.checker import first_hold

    trace = ind.trace or ()
    env = system.env
    try:
        n, _ = first_hold(system, trace, lambda values: not evaluate(lem.prop, env, values))
    except InternalError:
        return ind
    return replace(ind, trace=trace[:n])


def _drop_changes_nothing(
    mission: Mission, level: int, lem: Lemma, states: int | None, timeout, max_states
) -> bool:
    """Whether the intact model reaches as many states as the one with guards dropped."""
    intact = _explicit(_system(mission, level, frozenset()), lem, timeout, max_states)
    return intact.verdict is Verdict.VALID and states is not None and intact.stats.states == states


def _proven_flag_invariant(su, system, timeout: float | None) -> tuple[list, tuple[str, ...]]:
    """The flags' location invariant, if k-induction proves it (then it may strengthen a lemma)."""
    from .strengthen import flag_invariant

    aux = flag_invariant(system)
    if aux is None:
        return [], ()
    prop, flags = aux
    proof = k_induction(su, prop, max_k=2, timeout=timeout)
    return ([prop], flags) if proof.verdict is Verdict.VALID else ([], ())


def _combine(lem: Lemma, verdicts: dict[str, Verdict]) -> Verdict:
    decided = {m: v for m, v in verdicts.items() if v is not Verdict.INCONCLUSIVE}
    if len(set(decided.values())) > 1:
        raise InternalError(f"the methods disagree on {lem.name}: {verdicts}")
    if len(decided) < len(verdicts):
        return Verdict.INCONCLUSIVE  # "both" means both: one method alone is not agreement
    return next(iter(decided.values()))


def verify(
    mission: Mission,
    level: int,
    lemma_name: str | None = None,
    method: str = "both",
    **options: Any,
) -> list[LemmaResult]:
    """Check every lemma (or the one named) on the model of ``mission`` at ``level``.

    ``options``: ``drop_guards``, ``max_k``, ``timeout`` (per method and lemma), ``max_states``.
    The keyword ``lemma`` is accepted for ``lemma_name``.
    """
    if level not in (1, 2):
        raise OptionError(f"level must be 1 or 2, got {level!r}")
    lemma_name = options.pop("lemma", lemma_name)
    chosen = LEMMAS if lemma_name is None else (lemma(lemma_name),)
    cache: dict = {}
    return [check_lemma(mission, level, lem, method, _cache=cache, **options) for lem in chosen]
