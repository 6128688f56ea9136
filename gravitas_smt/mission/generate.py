"""Seeded random survey missions, for Table 1 style benchmarks and property tests.

:func:`generate_mission` lays ``n`` areas out on a grid of cells (one area per
cell, so areas never overlap), with sizes, rewards and the launch energy drawn
from :class:`random.Random` seeded with ``seed``: the same arguments always
give the same mission. Rewards are a random multiple (1.2 to 3) of the area's
own survey energy, so every area is worth surveying by itself; the energy is
``energy_fraction`` of what visiting every area in file order would need, so a
fraction below 1 forces a choice. Obstacles and hostiles are optional.
At most :data:`MAX_AREAS` areas: five times the largest size any engine proves
(Level 1 with 20 areas, Level 2 with 14, in about a second); past it no engine
answers (Level 2 with 200 areas spent over 5 s building its model before any
search; 100,000 areas wrote an 18 MB file of 400,002 positions).

>>> m = generate_mission(4, seed=7)
>>> len(m.areas), m.name, generate_mission(4, seed=7) == m
(4, 'random-4-7', True)
"""

from __future__ import annotations

import math
import random

from ..errors import OptionRangeError
from . import geometry as g
from .spec import Area, Mission

#: the most areas a generated mission has (see the module docstring)
MAX_AREAS = 100


def generate_mission(
    n: int,
    seed: int,
    *,
    energy_fraction: float = 0.7,
    rendezvous: str = "required",
    critical: int = 0,
    obstacles: int = 0,
    hostiles: int = 0,
    cell: int = 1000,
    reward_rendezvous: int = 1000,
) -> Mission:
    """A random mission with ``n`` areas (see the module docstring)."""
    if not 1 <= n <= MAX_AREAS:
        raise OptionRangeError("the number of areas", n, "at least 1" if n < 1 else f"at most {MAX_AREAS}")
    rng = random.Random(seed)
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    cells = [(c, r) for r in range(rows) for c in range(cols)]
    rng.shuffle(cells)
    lane = 30
    areas = []
    for i, (c, r) in enumerate(cells[:n]):
        w = rng.randrange(100, cell // 2)
        h = rng.randrange(100, cell // 2)
        x = c * cell + rng.randrange(50, cell - w - 50)
        y = (r + 1) * cell + rng.randrange(50, cell - h - 50)  # row 0 of the field is open water
        area = Area(f"A{i}", (x, y), w, h, 0)
        internal = g.level1_internal(area, lane)
        areas.append(Area(area.name, area.origin, w, h, int(internal * rng.uniform(1.2, 3.0))))
    crit = set(rng.sample(range(n), min(critical, n)))
    areas = [Area(a.name, a.origin, a.width, a.height, a.reward, i in crit) for i, a in enumerate(areas)]
    width = cols * cell
    start = (rng.randrange(0, width // 2), 0)
    final = (rng.randrange(width // 2, width), 0)
    need, pos = 0, start
    for a in areas:
        need += g.dist(pos, a.origin) + g.level1_internal(a, lane)
        pos = a.origin
    need += g.dist(pos, final)
    height = (rows + 1) * cell

    def points(k: int) -> tuple[tuple[int, int], ...]:
        return tuple((rng.randrange(0, width), rng.randrange(0, height)) for _ in range(k))

    return Mission(
        name=f"random-{n}-{seed}",
        start=start,
        final=final,
        energy=max(1, int(need * energy_fraction)),
        areas=tuple(areas),
        lane_spacing=lane,
        reward_rendezvous=reward_rendezvous,
        rendezvous=rendezvous,
        obstacles=points(obstacles),
        hostiles=points(hostiles),
        obstacle_clearance=50 if obstacles else 0,
        report="optional" if hostiles else "none",
    )
