"""A survey mission as decisions over integer tables, shared by the survey's SMT and MaxSAT encodings.

One decision is one survey of an area (at Level 2 with one of its 8
patterns: entry corner and lane orientation); every number comes from the
mission's tables (:func:`~gravitas_smt.mission.tables.mission_tables`, the same
numbers the model's guards use). Options that no plan can afford, or that
another option of the same area beats from every predecessor, are pruned
here (soundly: some optimal plan never needs them). The horizon is complete
(:func:`mission_bound`): each area is surveyed at most once, so an answer
within it is an answer over all plans.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from ..errors import InternalError
from ..mission.build import tables_of
from ..mission.evaluate import evaluate_plan
from ..mission.geometry import ORIENTATIONS
from ..mission.plan import RENDEZVOUS_STEP, REPORT_STEP, survey, trace_from_plan
from ..mission.spec import Mission
from ..mission.tables import FINAL
from ..result import PlanResult, Stats, Status


@dataclass(frozen=True, slots=True)
class Decision:
    """One survey decision: area ``area`` with pattern ``pattern`` (its index in the tables)."""

    area: int
    pattern: int
    entry: int  # position index of the entry point
    exit: int  # position index of the exit point
    cons: int  # energy of the internal survey
    gain: int  # reward minus the internal survey's cost in Λ


@dataclass(frozen=True)
class DecisionProblem:
    """A mission as decisions over integer tables, shared by the SMT and MaxSAT backends."""

    mission: Mission
    level: int
    options: tuple[Decision, ...]
    leg_cons: tuple[tuple[int, ...], ...]
    leg_cost: tuple[tuple[int, ...], ...]
    clear: tuple[tuple[int, ...], ...]
    near: tuple[int, ...]
    horizon: int
    bound_reason: str
    owner: tuple[int | None, ...]

    def leg_ok(self, p: int, q: int) -> bool:
        return bool(self.clear[p][q]) and self.leg_cons[p][q] <= self.mission.energy

    def sources(self, o: Decision) -> list[int]:
        """Points a plan can be at just before it takes ``o``: not final, not in ``o``'s own area.

        (An area is surveyed once, so its own corners are never the previous
        position; measured: excluding them makes the leg lower bounds, and so
        the relaxation of Λ, much tighter.)
        """
        return [
            p
            for p in range(len(self.owner))
            if p != FINAL and self.owner[p] != o.area and self.leg_ok(p, o.entry)
        ]


def decision_problem(mission: Mission, level: int) -> DecisionProblem:
    """The options of every area (those no budget can afford pruned) and the plan-length bound."""
    t = tables_of(mission, level)
    opts = []
    for i, a in enumerate(mission.areas):
        if not t.area_clear[i]:
            continue
        for k in range(len(t.survey_cons[i])):
            entry = t.survey_entry[i][k]
            cheapest = min(
                (t.leg_cons[p][entry] for p in range(t.size) if t.clear[p][entry]), default=None
            )
            c = t.survey_cons[i][k]
            if cheapest is None or cheapest + c > mission.energy:
                continue  # no plan can afford this option: sound pruning
            opts.append(Decision(i, k, entry, t.survey_exit[i][k], c, a.reward - t.survey_cost[i][k]))
    opts = _undominated(opts)
    owner = tuple(None if p < 2 else (p - 2 if level == 1 else (p - 2) // 4) for p in range(t.size))
    opts = _undominated_by_entry(opts, t, owner, mission.energy)
    cheapest: dict[int, int] = {}
    for o in opts:
        into = [
            t.leg_cons[p][o.entry]
            for p in range(t.size)
            if p != FINAL and owner[p] != o.area and t.clear[p][o.entry]
        ]
        if into:
            cheapest[o.area] = min(cheapest.get(o.area, o.cons + min(into)), o.cons + min(into))
    horizon, reason = mission_bound(mission, {o.area for o in opts}, cheapest)
    return DecisionProblem(
        mission, level, tuple(opts), t.leg_cons, t.leg_cost, t.clear, t.near, horizon, reason, owner
    )


def _undominated(opts: list[Decision]) -> list[Decision]:
    """Drop an option when another of its area has the same entry and exit and costs no more.

    Both then lead to the same legs, so the cheaper survey is at least as good
    in energy and in Λ (both costs grow with the energy consumed): sound. At
    Level 2 this halves the options of every area whose two lane counts are
    odd (both orientations from one corner exit at the opposite corner).
    """
    best: dict[tuple[int, int, int], Decision] = {}
    for o in opts:
        key = (o.area, o.entry, o.exit)
        cur = best.get(key)
        if cur is None or (o.cons, -o.gain) < (cur.cons, -cur.gain):
            best[key] = o
    keep = set(map(id, best.values()))
    return [o for o in opts if id(o) in keep]


def _undominated_by_entry(opts: list[Decision], t, owner, energy: int) -> list[Decision]:
    """Drop ``b`` when an option of its area with the same exit is no worse from every start.

    ``a`` dominates ``b`` when, from every point that can precede them (start
    or another area's corner), ``a``'s leg is allowed wherever ``b``'s is and
    ``a``'s leg plus survey costs no more energy and no more Λ. Then any plan
    with ``b`` stays valid, and no worse, with ``a``: sound.
    """
    srcs = [p for p in range(len(owner)) if p != FINAL]

    def ok(p: int, q: int) -> bool:
        return bool(t.clear[p][q]) and t.leg_cons[p][q] <= energy

    def dominates(a: Decision, b: Decision) -> bool:
        for p in srcs:
            if owner[p] == a.area or not ok(p, b.entry):
                continue
            if not ok(p, a.entry):
                return False
            if t.leg_cons[p][a.entry] + a.cons > t.leg_cons[p][b.entry] + b.cons:
                return False
            cost_a = t.leg_cost[p][a.entry] - a.gain
            if cost_a > t.leg_cost[p][b.entry] - b.gain:
                return False
        return True

    keep: list[Decision] = []
    for n, b in enumerate(opts):
        rivals = [a for a in opts if a.area == b.area and a.exit == b.exit and a is not b]
        # b goes if a rival dominates it, unless they dominate each other and b comes first
        if any(dominates(a, b) and not (dominates(b, a) and n < opts.index(a)) for a in rivals):
            continue
        keep.append(b)
    return keep


def plan_of(prob: DecisionProblem, chosen: list[Decision], report: bool, rendezvous: bool):
    m = prob.mission
    steps = []
    for o in chosen:
        name = m.areas[o.area].name
        if prob.level == 1:
            steps.append(survey(name))
        else:
            steps.append(survey(name, o.pattern // 2, ORIENTATIONS[o.pattern % 2]))
    if report:
        steps.append(REPORT_STEP)
    if rendezvous:
        steps.append(RENDEZVOUS_STEP)
    return tuple(steps)


def result_of(prob: DecisionProblem, best, proven: bool, stats: Stats, engine: str) -> PlanResult:
    m, level = prob.mission, prob.level
    if best is None:
        if proven:
            return PlanResult(
                Status.INFEASIBLE,
                engine,
                level,
                stats=stats,
                reason=f"no plan within the complete bound: {prob.bound_reason}",
            )
        return PlanResult(
            Status.UNKNOWN, engine, level, stats=stats, reason="time limit before any plan"
        )
    plan, lam = best
    ev = evaluate_plan(m, level, plan)
    if not ev.ok or ev.lambda_ != lam:
        raise InternalError(
            f"{engine}: decoded plan {plan} gives {ev}, the solver said lambda {lam}"
        )
    status = Status.OPTIMAL if proven else Status.FEASIBLE
    return PlanResult(
        status,
        engine,
        level,
        plan=plan,
        lambda_=lam,
        energy_used=ev.energy_used,
        trace=trace_from_plan(m, level, plan),
        stats=stats,
        reason=None if proven else "time limit: best plan found, optimality not proven",
    )


def mission_bound(
    mission: Mission, surveyable: Iterable[int], cheapest: dict[int, int] | None = None
) -> tuple[int, str]:
    """At most one survey decision per surveyable area; the report and rendezvous follow them.

    ``cheapest`` (area -> the least energy any plan spends to reach and survey
    it) tightens the bound: if the ``k + 1`` cheapest areas together exceed the
    energy, no plan surveys more than ``k`` areas.

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (9, 0), 99, (Area("A", (1, 1), 2, 2, 3), Area("B", (5, 1), 2, 2, 3)))
    >>> mission_bound(m, {0, 1})[0], mission_bound(m, {0, 1}, {0: 60, 1: 50})
    (2, (1, 'energy: the 2 cheapest areas already need 110 > 99, so at most 1 survey decisions'))
    """
    areas = set(surveyable)
    n = len(areas)
    reason = f"each area is surveyed at most once (done[]): at most {n} survey decisions, then report and rendezvous"
    if cheapest:
        costs = sorted(cheapest[i] for i in areas if i in cheapest)
        total = 0
        for k, c in enumerate(costs):
            total += c
            if total > mission.energy:
                return k, (
                    f"energy: the {k + 1} cheapest areas already need {total} > {mission.energy}, "
                    f"so at most {k} survey decisions"
                )
    return n, reason
