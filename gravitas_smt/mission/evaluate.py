"""The value of a plan by the spec's arithmetic, computed directly (no model, no tables).

:func:`evaluate_plan` walks a plan step by step exactly as
../shared/spec/survey-mission.md "Plans and their value" says, with this
project's extensions (obstacle clearance, the reporting task) applied the same
way the model's guards apply them. The model replay
(:mod:`.validate`) must agree with it on every plan: two independent
computations of the same numbers.

>>> from .spec import Area, Mission
>>> from .plan import survey, RENDEZVOUS_STEP
>>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
>>> e = evaluate_plan(m, 1, (survey("A"), RENDEZVOUS_STEP))
>>> e.ok, e.lambda_, e.energy_used
(True, 312, 195)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from . import geometry as g
from .plan import REPORT, SURVEY, PlanStep
from .spec import Mission, Point


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The outcome of a plan: its Λ and energy, or the first step that cannot be taken.

    ``failed_step`` is the index of the failing step (``len(plan)`` when every
    step was taken but the goal does not hold), ``guard`` names the failing
    condition (``energy``, ``clearance``, ``hostile``, ``visited``, ``order``,
    ``mode``, ``goal``), ``reason`` says why in words.
    """

    ok: bool
    lambda_: int
    energy_used: int
    energy_left: int
    failed_step: int | None = None
    guard: str | None = None
    reason: str | None = None


def evaluate_plan(mission: Mission, level: int, plan: Sequence[PlanStep]) -> Evaluation:
    """Λ and energy of ``plan`` by the spec's rules, or the first rule it breaks."""
    areas = mission.areas
    pos: Point = mission.start
    energy = mission.energy
    lam = 0
    done: set[int] = set()
    phase = 0  # 0 surveys, 1 after the report, 2 after the rendezvous

    def fail(k: int, guard: str, reason: str) -> Evaluation:
        return Evaluation(False, lam, mission.energy - energy, energy, k, guard, reason)

    def move(k: int, target: Point, what: str) -> Evaluation | None:
        nonlocal pos, energy, lam
        c = g.consumed(mission, g.dist(pos, target))
        if energy < c:
            return fail(k, "energy", f"{what} needs {c} energy, {energy} left")
        if not g.segment_clear(pos, target, mission.obstacles, mission.obstacle_clearance):
            return fail(k, "clearance", f"{what} passes within {mission.obstacle_clearance} of an obstacle")
        energy -= c
        lam -= g.cost(mission, c)
        pos = target
        return None

    for k, step in enumerate(plan):
        if step.kind == SURVEY:
            if phase > 0:
                return fail(k, "order", "a survey after the report or the rendezvous")
            try:
                i = mission.area_index(step.area)  # type: ignore[arg-type]
            except KeyError:
                return fail(k, "mode", f"no area named {step.area!r}")
            a = areas[i]
            if i in done:
                return fail(k, "visited", f"area {a.name} is already surveyed")
            if (step.entry is None) != (level == 1):
                return fail(k, "mode", f"a level {level} step needs {'no ' if level == 1 else ''}entry/orientation")
            if level == 1:
                entry, internal, exit_ = g.centre(a), g.level1_internal(a, mission.lane_spacing), g.centre(a)
            else:
                o = g.ORIENTATIONS.index(step.orientation)  # type: ignore[arg-type]
                n = g.lanes(a, o, mission.lane_spacing)
                cs = g.corners(a)
                entry, exit_ = cs[step.entry], cs[g.pattern_exit(o, step.entry, n)]  # type: ignore[index]
                internal = g.internal_distance(a, o, mission.lane_spacing)
            bad = move(k, entry, f"transit to {a.name}")
            if bad:
                return bad
            c = g.consumed(mission, internal)
            if energy < c:
                return fail(k, "energy", f"survey of {a.name} needs {c} energy, {energy} left")
            if not g.area_clear(a, mission.obstacles, mission.obstacle_clearance):
                return fail(k, "clearance", f"area {a.name} lies within {mission.obstacle_clearance} of an obstacle")
            energy -= c
            lam += a.reward - g.cost(mission, c)
            pos = exit_
            done.add(i)
        elif step.kind == REPORT:
            if mission.report == "none":
                return fail(k, "mode", "this mission has no reporting task")
            if phase > 0:
                return fail(k, "order", "the report comes once, before the rendezvous")
            if g.hostile_near(pos, mission.hostiles, mission.hostile_radius):
                return fail(k, "hostile", f"a hostile is within {mission.hostile_radius} of {pos}")
            phase = 1
        else:
            if phase == 2:
                return fail(k, "order", "the rendezvous comes once, last")
            bad = move(k, mission.final, "transit to final")
            if bad:
                return bad
            lam += mission.reward_rendezvous
            phase = 2
    end = len(plan)
    for i in mission.critical:
        if i not in done:
            return fail(end, "goal", f"critical area {areas[i].name} is not surveyed")
    if mission.rendezvous == "required" and phase != 2:
        return fail(end, "goal", "the rendezvous is required")
    if mission.report == "required" and not any(s.kind == REPORT for s in plan):
        return fail(end, "goal", "the report is required")
    return Evaluation(True, lam, mission.energy - energy, energy)
