"""A peer baseline: the survey family (``gravitas-survey/1``) as an OR-tools CP-SAT model.

Not part of the package and never a runtime dependency (``pip install -e '.[bench]'``
brings ortools): it exists so that the project's engines are measured beside a
strong outside solver on the same instances, and it is checked against the test
suite's exact oracle (``tests/peers/test_cpsat_survey.py``).

The model is a routing problem over points: the start, an entry and an exit node
at each corner of an area (Level 2; one of each at its centre at Level 1), the
rendezvous, and an end node that closes the tour back to the start. ``AddCircuit``
picks a tour; a skipped node takes its self-loop. An arc from an exit node to an
entry node is a transit move, an arc from an area's entry node to its exit node
one of its survey patterns, each with constant energy and Λ, so Λ is a sum of
per-arc constants and the spec's "a move may start only if the energy left
covers it" becomes one budget on the total: consumption is never negative, so
the running total is at its largest at the end. (A node per pattern instead of
per corner gave four times the transit arcs and was 5-30x slower at Level 2.) Moves and
areas that break the obstacle clearance are left out. The reporting task is not
modelled; a mission that has it is refused.

>>> from gravitas_smt.mission.generate import generate_mission
>>> answer = solve_cpsat(generate_mission(3, seed=5), 2)
>>> answer.status, answer.lambda_ > 0
('optimal', True)
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ortools.sat.python import cp_model

from gravitas_smt.mission import geometry as g
from gravitas_smt.mission.plan import RENDEZVOUS_STEP, PlanStep, survey
from gravitas_smt.mission.spec import Mission

_ORIENTATION = ("EW", "NS")


@dataclass(frozen=True, slots=True)
class CpsatAnswer:
    """CP-SAT's answer: ``optimal`` (proven), ``feasible``, ``infeasible`` or ``unknown``."""

    status: str
    lambda_: int | None
    plan: tuple[PlanStep, ...] | None
    solver_seconds: float  # CPU seconds of CP-SAT's search (its own wall_time grows with the machine's load)
    build_seconds: float  # building the tables and the model


@dataclass(frozen=True, slots=True)
class _Survey:
    """One way to survey an area: an arc from an entry node to an exit node."""

    area: int
    entry: int  # node indices
    exit: int
    step: PlanStep
    energy: int  # consumed by the internal survey
    gain: int  # the reward minus the internal survey's cost


def _layout(mission: Mission, level: int) -> tuple[list[tuple[tuple[int, int], int | None]], list[_Survey]]:
    """Nodes (their point, their area) after the start node, and the survey arcs between them.

    Level 2: four entry and four exit nodes an area, at its corners; a pattern is an arc from
    its entry corner to its exit corner. Where both orientations join the same two corners the
    costlier one is dropped: it uses more energy for the same reward and leaves the vehicle at
    the same place. Level 1: one entry and one exit node at the centre.
    """
    nodes: list[tuple[tuple[int, int], int | None]] = [(mission.start, None)]
    surveys: list[_Survey] = []
    for i, area in enumerate(mission.areas):
        if not g.area_clear(area, mission.obstacles, mission.obstacle_clearance):
            continue
        if level == 1:
            points = [g.centre(area)]
            pats = [(0, 0, g.level1_internal(area, mission.lane_spacing), survey(area.name))]
        else:
            points = list(g.corners(area))
            best: dict[tuple[int, int], tuple] = {}
            for p in g.patterns(area, mission.lane_spacing):
                step = survey(area.name, p.entry, _ORIENTATION[p.orientation])
                key = (p.entry, p.exit)
                if key not in best or p.internal < best[key][2]:
                    best[key] = (p.entry, p.exit, p.internal, step)
            pats = list(best.values())
        first = len(nodes)
        nodes += [(q, i) for q in points]  # entry nodes
        nodes += [(q, i) for q in points]  # exit nodes
        for entry, exit_, internal, step in pats:
            e = g.consumed(mission, internal)
            surveys.append(
                _Survey(i, first + entry, first + len(points) + exit_, step, e, area.reward - g.cost(mission, e))
            )
    return nodes, surveys


def solve_cpsat(mission: Mission, level: int, *, timeout: float | None = None, workers: int = 1) -> CpsatAnswer:
    """The best plan of ``mission`` at ``level`` by CP-SAT (see the module docstring)."""
    if mission.report != "none":
        raise ValueError("the CP-SAT peer does not model the reporting task")
    t0 = time.perf_counter()
    nodes, surveys = _layout(mission, level)
    entries = {sv.entry for sv in surveys}
    exits = {sv.exit for sv in surveys}
    r, e = len(nodes), len(nodes) + 1  # the rendezvous and the end
    nodes += [(mission.final, None), (mission.final, None)]
    model = cp_model.CpModel()
    arcs, energy, value = [], [], []
    for k in range(1, e):  # every node but the start and the end may be skipped
        arcs.append((k, k, model.new_bool_var(f"skip{k}")))

    def arc(a: int, b: int, move: bool = True):
        lit = model.new_bool_var(f"a{a}_{b}")
        arcs.append((a, b, lit))
        if move:
            c = g.consumed(mission, g.dist(nodes[a][0], nodes[b][0]))
            energy.append(c * lit)
            value.append(-g.cost(mission, c) * lit)
        return lit

    clear = mission.obstacle_clearance
    for a in (0, *sorted(exits)):  # the start and every exit node
        for b in (*sorted(entries), r):
            if b != r and nodes[b][1] == nodes[a][1]:
                continue
            if g.segment_clear(nodes[a][0], nodes[b][0], mission.obstacles, clear):
                lit = arc(a, b)
                if b == r:
                    value.append(mission.reward_rendezvous * lit)
        if mission.rendezvous == "optional":
            arc(a, e, move=False)
    arc(r, e, move=False)
    arcs.append((e, 0, model.new_constant(1)))
    chosen = []
    for sv in surveys:
        lit = model.new_bool_var(f"survey{sv.entry}_{sv.exit}")
        arcs.append((sv.entry, sv.exit, lit))
        energy.append(sv.energy * lit)
        value.append(sv.gain * lit)
        chosen.append(lit)
    model.add_circuit(arcs)
    for i, area in enumerate(mission.areas):
        options = [lit for sv, lit in zip(surveys, chosen, strict=True) if sv.area == i]
        if area.critical:
            model.add(sum(options) == 1)
        elif options:
            model.add(sum(options) <= 1)
    model.add(sum(energy) <= mission.energy)
    model.maximize(sum(value))
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = workers
    if timeout is not None:
        solver.parameters.max_time_in_seconds = timeout
    build = time.perf_counter() - t0
    cpu0 = time.process_time()
    code = solver.solve(model)
    search = time.process_time() - cpu0
    status = {
        cp_model.OPTIMAL: "optimal",
        cp_model.FEASIBLE: "feasible",
        cp_model.INFEASIBLE: "infeasible",
    }.get(code, "unknown")
    if status not in ("optimal", "feasible"):
        return CpsatAnswer(status, None, None, search, build)
    succ = {a: (b, lit) for a, b, lit in arcs if a != b and solver.boolean_value(lit)}
    step_of = {(sv.entry, sv.exit): sv.step for sv in surveys}
    plan, k = [], 0
    while k != e:
        b = succ[k][0]
        if (k, b) in step_of:
            plan.append(step_of[(k, b)])
        elif b == r:
            plan.append(RENDEZVOUS_STEP)
        k = b
    return CpsatAnswer(status, round(solver.objective_value), tuple(plan), search, build)
