"""Small scripted worlds for the GRAVITAS tests (fast: a few simulated minutes each)."""

from __future__ import annotations

import copy

from gravitas_smt.sim.world import world_from_dict

BASE = {
    "format": "gravitas-survey/1",
    "name": "small",
    "start": [0, 0],
    "final": [420, 0],
    "energy": 4000,
    "reward_rendezvous": 100,
    "rendezvous": "required",
    "lane_spacing": 30,
    "areas": [
        {"name": "A", "origin": [60, 80], "width": 120, "height": 60, "reward": 900},
        {"name": "B", "origin": [260, 80], "width": 90, "height": 60, "reward": 700},
    ],
    "currents": {"strong": {"chance": 0.0}},
    "simulation": {"time_step": 1.0, "max_time": 8000, "planner_timeout": 10.0},
}


def small(**changes):
    """The small world as a dict with top-level fields replaced (nested dicts merged one level)."""
    d = copy.deepcopy(BASE)
    for k, v in changes.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k] = {**d[k], **v}
        else:
            d[k] = v
    return d


def world(**changes):
    return world_from_dict(small(**changes), "<test world>")
