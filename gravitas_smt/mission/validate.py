"""Replay a plan on the mission model: one path, no search over plans.

:func:`validate` turns the plan into the model's events
(:func:`~.plan.trace_from_plan`), fires them one after the other on the
model's transition system (the same one the engines explore, built through
``mission -> GTN -> CSP# -> System``), and reads Λ and the energy from the
last state; or it reports the first step whose event cannot fire, and which
named guard conjunct is false there. The CSP# template's internal choices are
``tau`` steps, so each event is looked for in the tau-closure of the current
states (a handful of control locations, never a search over plans).

The result is cross-checked against :func:`~.evaluate.evaluate_plan` (the
spec's arithmetic, computed without the model): when the two disagree that is
an :class:`~gravitas_smt.errors.InternalError`, never a silent answer.

>>> from .spec import Area, Mission
>>> from .plan import survey, RENDEZVOUS_STEP
>>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
>>> v = validate(m, 1, (survey("A"), RENDEZVOUS_STEP))
>>> v.ok, v.lambda_, v.energy_used
(True, 312, 195)
>>> validate(m.replace(energy=100), 1, (survey("A"),)).describe()
'step 0 (A): guard energy fails: survey of A needs 90 energy, 71 left'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

from .. import budget
from ..errors import InternalError
from ..lang.interp import Env, evaluate, execute
from ..ts.system import TAU, System, TransitionSystem
from .build import MissionModel, mission_model
from .evaluate import evaluate_plan
from .plan import REPORT, SURVEY, PlanStep, trace_from_plan
from .spec import Mission


@dataclass(frozen=True, slots=True)
class Validation:
    """A plan replayed on the model: Λ and energy, or the first failing step and why."""

    ok: bool
    lambda_: int
    energy_used: int
    energy_left: int
    trace: tuple[str, ...] = ()
    failed_step: int | None = None
    guard: str | None = None
    reason: str | None = None
    step: str | None = None

    def describe(self) -> str:
        if self.ok:
            return f"valid: lambda {self.lambda_}, energy used {self.energy_used}, left {self.energy_left}"
        where = f"step {self.failed_step}" + (f" ({self.step})" if self.step else "")
        if self.guard == "goal":
            return f"after the last step: goal fails: {self.reason}"
        return f"{where}: guard {self.guard} fails: {self.reason}"


@lru_cache(maxsize=32)
def _compiled(mission: Mission, level: int, drop: frozenset[str]):
    from ..gtn import gtn_system
    from ..gtn.semantics import resolve

    model = mission_model(mission, level, drop)
    budget.tick("building the mission model", every=1)  # an open budget's limit (plan()'s), between stages
    system = gtn_system(model.gtn)
    return model, system, resolve(model.gtn).goal


def model_system(mission: Mission, level: int, drop_guards: frozenset[str] = frozenset()):
    """(MissionModel, System, goal expression) of a mission, built once and cached."""
    return _compiled(mission, level, frozenset(drop_guards))


def _after(system: System, state, label: str):
    """The states ``state`` reaches by one edge labelled ``label`` (only those edges' guards are evaluated:
    the survey choice offers a hundred edges, and the replay wants one label of them)."""
    if not isinstance(system, TransitionSystem):  # a lazily compiled system: its own successors
        yield from (n for lab, n in system.successors(state) if lab == label)
        return
    loc, values = state
    env = system.env
    for e in system.outgoing(loc):
        if e.label == label and evaluate(e.guard, env, values):
            new = list(values)
            execute(e.update, env, new)
            yield (e.dst, tuple(new))


def _closure(system: System, states: list) -> list:
    seen = {system.key(s): s for s in states}
    todo = list(states)
    while todo:
        for n in _after(system, todo.pop(), TAU):
            k = system.key(n)
            if k not in seen:
                seen[k] = n
                todo.append(n)
    return list(seen.values())


def _fire(system: System, states: list, event: str) -> list:
    out = {}
    for s in _closure(system, states):
        for n in _after(system, s, event):
            out.setdefault(system.key(n), n)
    return list(out.values())


def validate(mission: Mission, level: int, plan: Sequence[PlanStep],
             drop_guards: frozenset[str] = frozenset(), cross_check: bool = True) -> Validation:
    """Replay ``plan`` on the model of ``mission`` at ``level`` (see the module docstring)."""
    model, system, goal = model_system(mission, level, frozenset(drop_guards))
    env: Env = system.env
    lay = system.layout
    # the plan's events with the index of the step each belongs to
    events: list[tuple[str, int]] = []
    bad_shape: tuple[int, str] | None = None
    for k, step in enumerate(plan):
        problem = _shape_problem(mission, level, step)
        if problem:
            bad_shape = (k, problem)
            break
        prefix = trace_from_plan(mission, level, plan[: k + 1])
        events += [(ev, k) for ev in prefix[len(events):]]
    states = [system.initial()]
    done: list[str] = []
    result: Validation | None = None
    for ev, k in events:
        nxt = _fire(system, states, ev)
        if not nxt:
            result = _failure(model, env, states[0][1], ev, k, plan[k], tuple(done))
            break
        states = nxt
        done.append(ev)
    values = states[0][1]
    lam = values[lay["Lambda"].offset]
    left = values[lay["energy"].offset]
    used = mission.energy - left
    if result is None and bad_shape is not None:
        k, problem = bad_shape
        result = Validation(False, lam, used, left, tuple(done), k, "mode", problem, str(plan[k]))
    if result is None:
        if evaluate(goal, env, values):
            result = Validation(True, lam, used, left, tuple(done))
        else:
            result = Validation(False, lam, used, left, tuple(done), len(plan), "goal",
                                _goal_problem(mission, lay, values))
    else:
        result = Validation(False, lam, used, left, result.trace, result.failed_step, result.guard,
                            result.reason, result.step)
    if cross_check and not drop_guards:
        _cross_check(mission, level, plan, result)
    return result


def _shape_problem(mission: Mission, level: int, step: PlanStep) -> str | None:
    if step.kind == SURVEY:
        try:
            mission.area_index(step.area)  # type: ignore[arg-type]
        except KeyError:
            return f"no area named {step.area!r}"
        if (step.entry is None) != (level == 1):
            return f"a level {level} survey step {'has no' if level == 1 else 'needs an'} entry and orientation"
        if level == 2 and (step.orientation not in ("EW", "NS") or step.entry not in range(4)):
            return "entry must be 0..3 and orientation EW or NS"
    elif step.kind == REPORT and mission.report == "none":
        return "this mission has no reporting task"
    return None


def _failure(model: MissionModel, env: Env, values, event: str, k: int, step: PlanStep,
             done: tuple[str, ...]) -> Validation:
    for name, expr in model.guards.get(event, ()):
        if not evaluate(expr, env, values):
            return Validation(False, 0, 0, 0, done, k, name, _explain(model, env, values, name, event), str(step))
    return Validation(False, 0, 0, 0, done, k, "order",
                      f"event {event} is not possible at this point of the mission", str(step))


def _explain(model: MissionModel, env: Env, values, guard: str, event: str) -> str:
    m, t = model.mission, model.tables
    lay = env.layout
    pos = values[lay["pos"].offset]
    energy = values[lay["energy"].offset]
    what = _what(model, event)
    if guard == "energy":
        need = _need(model, event, pos)
        return f"{what} needs {need} energy, {energy} left"
    if guard == "clearance":
        return f"{what} passes within {m.obstacle_clearance} of an obstacle"
    if guard == "visited":
        return f"{what}: the area is already surveyed"
    if guard == "hostile":
        return f"a hostile is within {m.hostile_radius} of {t.names[pos]} {t.points[pos]}"
    if guard == "once":
        return "the report is made once"
    return f"{what}: {guard}"


def _what(model: MissionModel, event: str) -> str:
    parts = event.split(".")
    if parts[0] in ("go", "survey"):
        name = model.mission.areas[int(parts[1])].name
        return f"transit to {name}" if parts[0] == "go" else f"survey of {name}"
    return {"go_final": "transit to final"}.get(event, event)


def _need(model: MissionModel, event: str, pos: int) -> int:
    t = model.tables
    parts = event.split(".")
    if event == "go_final":
        return t.leg_cons[pos][1]
    i = int(parts[1])
    if parts[0] == "go":
        target = t.centre(i) if model.level == 1 else t.corner(i, int(parts[2]))
        return t.leg_cons[pos][target]
    k = 0 if model.level == 1 else 2 * int(parts[2]) + int(parts[3])
    return t.survey_cons[i][k]


def _goal_problem(mission: Mission, lay, values) -> str:
    done = lay["done"]
    for i in mission.critical:
        if values[done.offset + i] != 1:
            return f"critical area {mission.areas[i].name} is not surveyed"
    if mission.rendezvous == "required" and values[lay["rdv"].offset] != 1:
        return "the rendezvous is required"
    if mission.report == "required" and values[lay["reported"].offset] != 1:
        return "the report is required"
    return "the plan stops in the middle of a move"


def _cross_check(mission: Mission, level: int, plan: Sequence[PlanStep], v: Validation) -> None:
    e = evaluate_plan(mission, level, plan)
    if e.ok != v.ok or (v.ok and (e.lambda_, e.energy_used) != (v.lambda_, v.energy_used)) or (
        not v.ok and e.failed_step != v.failed_step
    ):
        raise InternalError(
            f"the model and the spec's arithmetic disagree on a plan: model {v.describe()}; "
            f"spec ok={e.ok} lambda={e.lambda_} energy={e.energy_used} failed_step={e.failed_step} ({e.reason})"
        )

