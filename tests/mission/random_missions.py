"""Seeded random small missions covering every feature the oracle and the model must agree on."""

from __future__ import annotations

import dataclasses
import random

from gravitas_smt.mission.spec import Area, Mission


def random_mission(seed: int, n: int, *, tight: bool | None = None) -> Mission:
    """A small mission: ``n`` areas, tight or loose energy, critical areas, both rendezvous modes,
    sometimes obstacles with a clearance, hostiles and a report task, a non-linear currency."""
    rng = random.Random(seed)
    areas = []
    for i in range(n):
        w, h = rng.randrange(20, 160), rng.randrange(20, 160)
        areas.append(Area(f"Z{i}", (rng.randrange(0, 600), rng.randrange(50, 600)), w, h,
                          rng.randrange(-50, 1500), critical=rng.random() < 0.2))
    start = (rng.randrange(0, 600), 0)
    final = (rng.randrange(0, 600), rng.choice((0, 300)))
    if tight is None:
        tight = rng.random() < 0.5
    energy = rng.randrange(300, 1500) if tight else rng.randrange(3000, 9000)
    obstacles = tuple((rng.randrange(0, 700), rng.randrange(0, 700)) for _ in range(rng.choice((0, 0, 1, 3))))
    hostiles = tuple((rng.randrange(0, 700), rng.randrange(0, 700)) for _ in range(rng.choice((0, 2))))
    return Mission(
        start=start,
        final=final,
        energy=energy,
        areas=tuple(areas),
        name=f"rnd{seed}",
        energy_per_meter=rng.choice((1, 1, 2)),
        consumption_scale_percent=rng.choice((100, 104, 162, 75)),
        r_energy=rng.choice((1.0, 0.5, 1.3)),
        e_energy=rng.choice((1.0, 1.0, 0.9, 1.1)),
        reward_rendezvous=rng.choice((0, 200, 2000, -100)),
        rendezvous=rng.choice(("optional", "required")),
        lane_spacing=rng.choice((30, 40, 25)),
        obstacles=obstacles,
        hostiles=hostiles,
        obstacle_clearance=rng.choice((0, 20, 60)) if obstacles else 0,
        hostile_radius=rng.choice((3, 150)),
        report=rng.choice(("none", "optional", "required")) if hostiles else "none",
    )


def variant(m: Mission, rend: str, crit: int) -> Mission:
    """``m`` with the given rendezvous mode and (``crit >= 0``) area ``crit`` made critical."""
    if 0 <= crit < len(m.areas):
        areas = tuple(dataclasses.replace(a, critical=(k == crit)) for k, a in enumerate(m.areas))
        m = m.replace(areas=areas)
    return m.replace(rendezvous=rend)


def varied_missions(max_areas: int):
    """A hypothesis strategy: random missions of 1..``max_areas`` areas, tight or loose, either rendezvous
    mode, at most one chosen critical area."""
    from hypothesis import strategies as st

    return st.builds(
        lambda seed, n, tight, rend, crit: variant(random_mission(seed, n, tight=tight), rend, crit),
        st.integers(0, 10**6),
        st.integers(1, max_areas),
        st.booleans(),
        st.sampled_from(("optional", "required")),
        st.integers(-1, 2),
    )
