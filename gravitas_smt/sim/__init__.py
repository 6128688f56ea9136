"""sim stage: the GRAVITAS loop in a simulated AUV survey (a MOOS-shaped community).

The entry points: :func:`simulate` (one seeded run of a world, with its log,
summary and pictures) and :func:`run_summary` (the same as a plain dict, a
pure function of world and seed for campaigns; compare two with
:func:`without_wall_clock`); :func:`load_world` reads a world file.

>>> from gravitas_smt.sim import simulate, load_world, run_summary
"""

from .run import Summary, run_summary, simulate, without_wall_clock
from .world import World, load_world, world_from_dict

__all__ = [
    "Summary",
    "World",
    "load_world",
    "run_summary",
    "simulate",
    "without_wall_clock",
    "world_from_dict",
]
