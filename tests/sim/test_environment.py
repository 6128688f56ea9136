"""Strong currents: seeded, at the world's chance, scripted ones always."""

from __future__ import annotations

from gravitas_smt.sim.environment import active, current_schedule
from gravitas_smt.sim.world import Currents


def test_the_same_seed_gives_the_same_currents_and_seeds_differ():
    spec = Currents(chance=0.2, period=100.0, duration=(50.0, 300.0))
    assert current_schedule(spec, 10_000, 7) == current_schedule(spec, 10_000, 7)
    assert current_schedule(spec, 10_000, 7) != current_schedule(spec, 10_000, 8)


def test_currents_start_at_the_chance_per_period_and_last_within_bounds():
    spec = Currents(chance=0.2, period=10.0, duration=(5.0, 20.0))
    sched = current_schedule(spec, 100_000, 3)
    assert 0.18 < len(sched) / 10_000 < 0.22
    assert all(5.0 - 1e-6 <= b - a <= 20.0 + 1e-6 for a, b in sched)


def test_scripted_currents_happen_whatever_the_seed():
    spec = Currents(chance=0.0, scripted=((100.0, 50.0),))
    for seed in range(5):
        s = current_schedule(spec, 1000, seed)
        assert s == ((100.0, 150.0),)
        assert active(s, 100.0) and active(s, 149.9) and not active(s, 150.0)
