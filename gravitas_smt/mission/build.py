"""A survey mission as a Goal Task Network (the paper's Section 4), Level 1 and Level 2.

The GTN is the one pipeline into every engine: ``mission -> GTN -> CSP# ->
Model -> TransitionSystem``. Choices, all documented here:

Positions and tables
    Positions are indices into :attr:`.tables.Tables.points`: 0 = start,
    1 = final, then Level 1: ``2 + i`` = centre of area ``i``; Level 2:
    ``2 + 4*i + c`` = corner ``c`` (0 SW, 1 SE, 2 NE, 3 NW) of area ``i``.
    Constant tables (GTN constants) hold the per-leg energy ``leg_cons[p][q]``
    and Λ cost ``leg_cost[p][q]``, the clearance ``clear[p][q]`` (0/1), the
    hostile table ``near[p]`` (0/1) and ``area_clear[i]`` (0/1). Per-survey
    numbers (energy, Λ cost minus reward, exit position) are constants of the
    survey task itself. All are computed in Python by the spec's arithmetic
    (:mod:`.geometry`); the engines only look up and add integers.

Variables
    ``pos`` and ``prev`` (position before the last move, so a lemma can say
    "the last leg was clear": ``clear[prev][pos] == 1``), ``energy``
    (``0..energy``; when the energy guard is dropped the lower bound is widened
    by the most the plan could overdraw, so the mutation shows up as a
    violated ``energy >= 0`` rather than a range error), ``Lambda`` (bounded by
    the sums of rewards and costs), ``done[N]`` (0/1, the paper's ``visited``),
    ``busy`` (1 between a transit and the survey or rendezvous it leads to: the
    goal never holds mid-move), ``rdv`` (1 after the rendezvous) and, when the
    mission has a report task, ``surfaced`` and ``reported``.

Tasks (events in :mod:`.plan`)
    ``goto_i`` / ``goto_i_c`` primitive: guard ``done[i] == 0`` (visited),
    ``energy >= leg_cons[pos][t]`` (energy), ``clear[pos][t] == 1``
    (clearance); effect pays energy and Λ, ``prev = pos; pos = t; busy = 1``.
    ``survey_i`` / ``survey_i_c_o`` ordered ``[goto]``: guard energy for the
    internal survey and ``area_clear[i] == 1``; effect ``done[i] = 1``, pays,
    adds the reward, moves to the exit corner. ``mission``: the surveys, any
    order, any number (``done`` makes each at most once), event
    ``end_mission``. ``report`` (only when ``report`` is not ``"none"``):
    ``surface`` (guard ``near[pos] == 0``, hostile; at most once) then ``dive``,
    event ``end_report``. ``rendezvous`` ordered ``[goto_final]``: event ``rend``
    adds ``reward_rendezvous``. ``main`` ordered ``mission; [report;]
    rendezvous``, event ``end_main``. An optional rendezvous or report needs no
    choice in the process: the goal is a state condition, so a plan may stop
    before them.

Goal
    ``busy == 0``, every critical area done, ``rdv == 1`` when the rendezvous
    is required (a plan "ends at final" by its rendezvous step),
    ``reported == 1`` when the report is required. Named goals
    ``surveyed_i``, ``rendezvoused``, ``reported_goal`` are emitted as
    ``#define``s; ``critical`` lists the required ones.

Mutations
    ``drop_guards`` removes guard conjuncts by name (``energy``,
    ``clearance``, ``hostile``, ``visited``) for the verification mutation tests.

>>> from .spec import Area, Mission
>>> m = Mission((0, 0), (90, 0), 500, (Area("A", (10, 10), 20, 20, 9, critical=True),))
>>> g = mission_gtn(m, 2)
>>> g.root, sorted(g.tasks)[:3], g.task("goto_0_2").label
('main', ['goto_0_0', 'goto_0_1', 'goto_0_2'], 'go.0.2')
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache

from .. import budget
from ..errors import OptionError
from ..gtn.build import make_gtn
from ..gtn.currency import Conversion
from ..gtn.model import GTN, Resource, Task
from ..lang.ast import Assign, Block, Const, Expr, Index, Name
from ..lang.build import conj, eq, ge
from . import plan as P
from .spec import Mission
from .tables import FINAL, START, Tables, mission_tables

GUARDS = frozenset({"energy", "clearance", "hostile", "visited"})


def _ix(base: str, *idx: Expr | int) -> Expr:
    e: Expr = Name(base)
    for i in idx:
        e = Index(e, Const(i) if isinstance(i, int) else i)
    return e


def _set(target: str | Expr, value: Expr | int, op: str = "=") -> Assign:
    t = Name(target) if isinstance(target, str) else target
    return Assign(t, op, Const(value) if isinstance(value, int) else value)


@dataclass(frozen=True)
class MissionModel:
    """A mission's GTN with what the validator needs to explain a failing step.

    ``guards[event]`` lists the named conjuncts ``(name, expr)`` of the guard
    of the task whose transition is ``event`` (after ``drop_guards``).
    """

    mission: Mission
    level: int
    tables: Tables
    gtn: GTN
    guards: dict[str, tuple[tuple[str, Expr], ...]] = field(default_factory=dict)
    drop_guards: frozenset[str] = frozenset()


def mission_gtn(mission: Mission, level: int, drop_guards: Iterable[str] = frozenset()) -> GTN:
    """The GTN of ``mission`` at ``level``; see the module docstring."""
    return mission_model(mission, level, drop_guards).gtn


def mission_model(mission: Mission, level: int, drop_guards: Iterable[str] = frozenset()) -> MissionModel:
    """The GTN of ``mission`` at ``level`` with its guard table (for :mod:`.validate`).

    Built once per (mission, level, dropped guards) and kept (both are immutable): the GTN keeps what its
    stages derive from it (its resolved form, its CSP# model, its transition system: :mod:`gravitas_smt.gtn`),
    so the model a plan is replayed on (:func:`.validate.model_system`) and the GTN an engine plans
    (:func:`mission_gtn`) are one object, built and checked once.
    """
    drop = frozenset(drop_guards)
    if drop - GUARDS:
        raise OptionError(f"unknown guard(s) {sorted(drop - GUARDS)}; known: {sorted(GUARDS)}")
    return _mission_model(mission, level, drop)


@lru_cache(maxsize=32)
def tables_of(mission: Mission, level: int) -> Tables:
    """:func:`.tables.mission_tables`, computed once per (mission, level) and kept (immutable): the GTN's
    constants and the survey's decision problem (:func:`gravitas_smt.survey.decisions.decision_problem`) read
    the same tables."""
    return mission_tables(mission, level)


@lru_cache(maxsize=32)
def _mission_model(mission: Mission, level: int, drop: frozenset[str]) -> MissionModel:
    t = tables_of(mission, level)
    n = len(mission.areas)
    guards: dict[str, tuple[tuple[str, Expr], ...]] = {}
    tasks: list[Task] = []
    pos = Name("pos")

    def task(name: str, event: str, parts: list[tuple[str, Expr]], effect: list, **kw) -> Task:
        kept = tuple((g, e) for g, e in parts if g not in drop)
        guards[event] = kept
        out = Task(name, conj(*(e for _, e in kept)), Block(tuple(effect)), event=event, **kw)
        tasks.append(out)
        return out

    def transit(name: str, event: str, target: int, extra: list[tuple[str, Expr]]) -> Task:
        parts = [*extra,
                 ("energy", ge("energy", _ix("leg_cons", pos, target))),
                 ("clearance", eq(_ix("clear", pos, target), 1))]
        effect = [_set("energy", _ix("leg_cons", pos, target), "-="),
                  _set("Lambda", _ix("leg_cost", pos, target), "-="),
                  _set("prev", pos), _set("pos", target), _set("busy", 1)]
        return task(name, event, parts, effect)

    surveys: list[str] = []
    for i, a in enumerate(mission.areas):
        budget.tick("building the mission's tasks", every=1)
        visited = ("visited", eq(_ix("done", i), 0))
        if level == 1:
            entries = [(None, t.centre(i))]
        else:
            entries = [(c, t.corner(i, c)) for c in range(4)]
        for c, target in entries:
            gname = f"goto_{i}" if c is None else f"goto_{i}_{c}"
            transit(gname, P.go_event(level, i, c), target, [visited])
            for o in ((None,) if c is None else (0, 1)):
                k = 0 if c is None else 2 * c + o
                cons, cost = t.survey_cons[i][k], t.survey_cost[i][k]
                sname = f"survey_{i}" if c is None else f"survey_{i}_{c}_{o}"
                parts = [("energy", ge("energy", cons)), ("clearance", eq(_ix("area_clear", i), 1))]
                effect = [_set(_ix("done", i), 1), _set("energy", cons, "-="),
                          _set("Lambda", a.reward - cost, "+="), _set("prev", pos),
                          _set("pos", t.survey_exit[i][k]), _set("busy", 0)]
                task(sname, P.survey_event(level, i, c, o), parts, effect, subtasks=(gname,), ordered=True)
                surveys.append(sname)
    task("mission", "end_mission", [], [], subtasks=tuple(surveys))
    main_parts = ["mission"]
    if mission.report != "none":
        task("surface", "surface",
             [("once", conj(eq("reported", 0), eq("surfaced", 0))), ("hostile", eq(_ix("near", pos), 0))],
             [_set("surfaced", 1)])
        task("dive", "dive", [("surfaced", eq("surfaced", 1))], [_set("surfaced", 0), _set("reported", 1)])
        task("report", "end_report", [("surfaced", eq("surfaced", 0))], [], subtasks=("surface", "dive"))
        main_parts.append("report")
    transit("goto_final", "go_final", FINAL, [])
    task("rendezvous", "rend", [], [_set("Lambda", mission.reward_rendezvous, "+="), _set("rdv", 1),
                                    _set("busy", 0)], subtasks=("goto_final",), ordered=True)
    main_parts.append("rendezvous")
    task("main", "end_main", [], [], subtasks=tuple(main_parts), ordered=True)

    variables, bounds = _variables(mission, t, drop)
    goals: dict[str, Expr] = {f"surveyed_{i}": eq(_ix("done", i), 1) for i in range(n)}
    goals["rendezvoused"] = eq("rdv", 1)
    if mission.report != "none":
        goals["reported_goal"] = eq("reported", 1)
    critical = [f"surveyed_{i}" for i in mission.critical]
    if mission.rendezvous == "required":
        critical.append("rendezvoused")
    if mission.report == "required":
        critical.append("reported_goal")
    consts = {"leg_cons": t.leg_cons, "leg_cost": t.leg_cost, "clear": t.clear, "near": t.near,
              "area_clear": t.area_clear}
    gtn = make_gtn(
        tasks, "main", variables, consts=consts,
        resources=[Resource("energy", mission.energy, Conversion("power", (mission.r_energy, mission.e_energy)))],
        goal=conj(eq("busy", 0), *(Name(c) for c in critical)), critical=critical, goals=goals,
        name=_name(mission, level),
    )
    return MissionModel(mission, level, t, gtn, guards, drop)


def _name(mission: Mission, level: int) -> str:
    base = "".join(ch if ch.isalnum() else "_" for ch in (mission.name or "mission"))
    return f"{base}_level{level}"


def _variables(mission: Mission, t: Tables, drop: frozenset[str]):
    from ..lang.decl import VarDecl

    n = len(mission.areas)
    moves = 2 * n + 1  # at most n transits, n surveys and the final transit
    costs = [c for row in t.leg_cost for c in row] + [c for row in t.survey_cost for c in row]
    cons = [c for row in t.leg_cons for c in row] + [c for row in t.survey_cons for c in row]
    rewards = [a.reward for a in mission.areas] + [mission.reward_rendezvous]
    hi = sum(max(0, r) for r in rewards) + moves * max(0, -min(costs))
    lo = sum(min(0, r) for r in rewards) - moves * max(0, max(costs))
    e_lo = 0 if "energy" not in drop else mission.energy - moves * max(cons)
    last = t.size - 1
    decls = [
        VarDecl("pos", (START,), lo=0, hi=last),
        VarDecl("prev", (START,), lo=0, hi=last),
        VarDecl("energy", (mission.energy,), lo=min(0, e_lo), hi=mission.energy),
        VarDecl("Lambda", (0,), lo=lo, hi=hi),
        VarDecl("done", (0,) * n, shape=(n,), lo=0, hi=1),
        VarDecl("busy", (0,), lo=0, hi=1),
        VarDecl("rdv", (0,), lo=0, hi=1),
    ]
    if mission.report != "none":
        decls += [VarDecl("surfaced", (0,), lo=0, hi=1), VarDecl("reported", (0,), lo=0, hi=1)]
    return decls, (lo, hi)
