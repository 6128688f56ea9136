"""GRAVITAS's re-planning policy: what to plan from, which plan to follow, what the goals conflict on.

The decisions of the Evaluate and Plan/Goals steps, apart from the MOOS-style
app (:mod:`.gravitas_app`) that monitors, controls and logs them:

- :func:`mission_now`: the re-planning mission of the vehicle's state
  (:func:`.model.replanning_mission`); mid-survey, from the area's exit with the
  remaining lanes paid at the learned scale, when the energy left covers them.
- :func:`choose`: ask the planner with a deadline, and keep the current plan
  when it still validates on the model and the planner finds nothing strictly
  better (so a calm sea follows the initial plan to the end).
- :func:`obligation_conflict`: when no plan meets the obligations (a required
  rendezvous, critical areas), the Goals Manager's minimal conflict among them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .. import planning
from ..errors import GravitasError
from ..goals.manager import minimal_conflicts
from ..mission import geometry as g
from ..mission.plan import Plan, PlanStep
from ..mission.spec import Area, Mission
from ..mission.validate import validate
from ..result import PlanResult
from .control import Leg
from .model import grid_point, replanning_mission


def mission_now(
    base: Mission,
    areas: Mapping[str, Area],
    pending: Sequence[str],
    done: Sequence[str],
    position: tuple[float, float],
    energy_left: float,
    scale: int,
    leg: Leg | None,
) -> tuple[Mission, PlanStep | None]:
    """The re-planning mission of the current state, and the step committed to (mid-survey).

    With ``leg`` mid-survey (and energy enough to finish the remaining lanes at
    the learned scale), the model starts at the area's exit corner with that
    energy spent; otherwise it starts at ``position``, with a half-surveyed
    area among those left to survey (pass ``leg=None`` for that).
    """
    remaining = tuple(areas[n] for n in pending)
    placeholder = areas[done[-1]] if done else None
    if leg is not None and leg.kind == "area" and leg.lane >= 0 and leg.lanes is not None:
        f = leg.follower
        assert f is not None and leg.arc is not None
        left_m = float(leg.arc[-1] - leg.arc[f.index])
        projected = math.ceil(left_m * base.energy_per_meter * scale / 100.0)
        if energy_left - projected >= 0:
            area = areas[leg.lanes.area]
            exit_corner = g.corners(area)[leg.lanes.exit]
            rest = tuple(a for a in remaining if a.name != area.name)
            m = replanning_mission(base, exit_corner, energy_left - projected, scale, rest, placeholder or area)
            return m, leg.step
    return replanning_mission(base, grid_point(*position), energy_left, scale, remaining, placeholder), None


@dataclass(frozen=True)
class Choice:
    """The planner's answer and the plan to follow: ``chosen`` is None when there is none."""

    result: PlanResult
    seconds: float  # wall-clock seconds of the planning call
    chosen: Plan | None
    lambda_: int | None
    outcome: str | None  # "kept the current plan" or "enacted the new plan"


def choose(
    mission: Mission, level: int, engine: str, timeout: float | None, tail: Plan | None, invalid: bool
) -> Choice:
    """Plan ``mission``; keep ``tail`` (the current plan's rest) when it validates and is no worse.

    ``invalid`` says the current plan is known not to validate any more (it is
    then not replayed again).
    """
    t0 = time.perf_counter()
    result = planning.plan(mission, level, engine=engine, timeout=timeout)
    seconds = time.perf_counter() - t0
    current = None
    if tail is not None and not invalid:
        v = validate(mission, level, tail)
        current = v if v.ok else None
    if current is not None and (result.plan is None or result.lambda_ <= current.lambda_):
        return Choice(result, seconds, tail, current.lambda_, "kept the current plan")
    if result.plan is not None:
        return Choice(result, seconds, result.plan, result.lambda_, "enacted the new plan")
    return Choice(result, seconds, None, None, None)


def obligation_conflict(mission: Mission, obligations: Sequence[str], level: int) -> tuple[list[str] | None, str]:
    """A minimal set of ``obligations`` that cannot be met together (Algorithm 1, explicit checker).

    Returns the conflict (None when the Goals Manager found none) and its
    qualifier; when the Goals Manager cannot answer, None and why.
    """
    try:
        report = minimal_conflicts(mission, list(obligations), method="minimise", engine="explicit", level=level)
    except GravitasError as exc:
        return None, f"the Goals Manager could not answer: {exc}"
    if report.limit is not None:  # under an open budget a stopped search is no "no conflict"
        return None, f"the Goals Manager could not answer: {report.limit}"
    found = report.conflicts.get("minimise")
    return (sorted(found) if found is not None else None), report.qualifier
