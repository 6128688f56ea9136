"""GRAVITAS's Interpret step: the local model, the learning rule, the re-planning mission.

The local model is what the vehicle believes: where it is, how much energy is
left, which areas are surveyed, the learned consumption scale. From it
:func:`replanning_mission` builds the mission the planner is asked about: the
original mission with ``start`` at the current position, ``energy`` the energy
left, ``consumption_scale_percent`` the learned scale and only the areas not
yet surveyed (``dataclasses.replace`` on the mission type, so every field is
checked again).

The learning rule (the paper's Section 5): after a survey,
``scale = actual consumption / unscaled expected consumption``, in percent,
rounded up so that the model never under-estimates what it has just seen.

>>> learn_scale(23284, 14400), learn_scale(17411, 16800)
(162, 104)
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..mission import geometry as g
from ..mission.plan import SURVEY, PlanStep
from ..mission.spec import Area, Mission, Point


def learn_scale(actual: float, expected: float) -> int:
    """``ceil(100 * actual / expected)``: the learned consumption scale in percent."""
    if expected <= 0:
        raise ValueError("the expected consumption of a survey must be positive")
    return max(1, math.ceil(100.0 * actual / expected - 1e-9))


def unscaled_expected(mission: Mission, metres: int) -> int:
    """What the model expects a move of ``metres`` to cost at a scale of 100 %."""
    return g.consumed(replace(mission, consumption_scale_percent=100), metres)


def grid_point(x: float, y: float) -> Point:
    """The model's integer position for a simulated position (rounded)."""
    return (int(math.floor(x + 0.5)), int(math.floor(y + 0.5)))


def replanning_mission(
    base: Mission,
    position: Point,
    energy_left: float,
    scale: int,
    remaining: tuple[Area, ...],
    placeholder: Area | None = None,
) -> Mission:
    """The mission from the current state; see the module docstring.

    A mission needs at least one area: when none remains, ``placeholder`` (an
    area already surveyed, with its reward set to 0 and not critical) stands
    in, so the plans that remain are the rendezvous or nothing; re-surveying
    the placeholder costs energy and gains nothing.
    """
    areas = remaining
    if not areas:
        if placeholder is None:
            placeholder = base.areas[0]
        areas = (replace(placeholder, reward=0, critical=False),)
    return replace(
        base,
        start=position,
        energy=max(0, int(math.floor(energy_left))),
        consumption_scale_percent=scale,
        areas=areas,
    )


def survey_steps(plan: tuple[PlanStep, ...]) -> tuple[str, ...]:
    """The names of the areas a plan surveys, in order."""
    return tuple(s.area for s in plan if s.kind == SURVEY and s.area is not None)
