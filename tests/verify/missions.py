"""Small survey missions that trap the un-trusted heuristic, and a brute-force optimum."""

from __future__ import annotations

from itertools import permutations, product

from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.mission.geometry import ORIENTATIONS
from gravitas_smt.mission.plan import RENDEZVOUS_STEP, REPORT_STEP, survey
from gravitas_smt.mission.spec import Area, Mission

THREE = (
    Area("A", (100, 0), 30, 30, 5000),
    Area("B", (300, 0), 30, 30, 5000),
    Area("C", (0, 300), 30, 30, 5000),
)


def energy_trap() -> Mission:
    """The learned 162 % consumption scale makes the heuristic's nominal greedy order run dry."""
    return Mission(
        (0, 0), (0, 0), 1200, THREE, rendezvous="required", consumption_scale_percent=162
    )


def obstacle_trap() -> Mission:
    """An obstacle on the legs start -> A and start -> B (A is the heuristic's first choice)."""
    return Mission(
        (0, 0),
        (0, 100),
        5000,
        THREE,
        rendezvous="required",
        obstacles=((50, 8),),
        obstacle_clearance=10,
    )


def hostile_trap() -> Mission:
    """Hostiles guard area B, the heuristic's last survey, where it would surface to report."""
    areas = (Area("A", (100, 0), 30, 30, 5000), Area("B", (0, 200), 30, 30, 4000))
    return Mission(
        (0, 0),
        (0, 0),
        5000,
        areas,
        rendezvous="required",
        report="required",
        hostiles=((15, 215), (0, 200), (30, 200), (0, 230), (30, 230)),
        hostile_radius=20,
    )


def all_plans(m: Mission, level: int):
    """Every structurally possible plan (distinct areas, any patterns, every allowed ending)."""
    n = len(m.areas)
    reports = {"none": [()], "optional": [(), (REPORT_STEP,)], "required": [(REPORT_STEP,)]}[
        m.report
    ]
    rvs = [(RENDEZVOUS_STEP,)] if m.rendezvous == "required" else [(), (RENDEZVOUS_STEP,)]
    pats = [(None, None)] if level == 1 else [(c, o) for c in range(4) for o in ORIENTATIONS]
    for k in range(n + 1):
        for order in permutations(range(n), k):
            for choice in product(pats, repeat=k):
                body = tuple(
                    survey(m.areas[i].name, c, o) for i, (c, o) in zip(order, choice, strict=True)
                )
                for r in reports:
                    for v in rvs:
                        yield body + r + v


def brute_optimum(m: Mission, level: int, check=evaluate_plan) -> int | None:
    best = None
    for p in all_plans(m, level):
        e = check(m, level, p)
        if e.ok and (best is None or e.lambda_ > best):
            best = e.lambda_
    return best


_ONE = (Area("A", (100, 0), 30, 30, 5000),)


def single_area_mutants() -> dict[str, Mission]:
    """One-area missions where each guard bites: small enough for k-induction at level 2."""
    return {
        "energy": Mission(
            (0, 0), (0, 0), 250, _ONE, rendezvous="required", consumption_scale_percent=162
        ),
        "clearance": Mission(
            (0, 0),
            (0, 100),
            5000,
            _ONE,
            rendezvous="required",
            obstacles=((50, 8),),
            obstacle_clearance=10,
        ),
        "hostile": Mission(
            (0, 0),
            (0, 0),
            5000,
            _ONE,
            rendezvous="required",
            report="required",
            hostiles=((100, 30), (130, 30), (115, 15)),
            hostile_radius=5,
        ),
    }
