"""The replay on a compiled system (edges of the event's label alone evaluated) against the reference successors."""

from __future__ import annotations

import random

import pytest

from gravitas_smt.gtn.pipeline import gtn_system
from gravitas_smt.mission.build import mission_gtn
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import TAU
from tests.gtn.pipeline_oracle import family


def _systems():
    yield "pipeline", gtn_system(family.pipeline(3, 2))
    for level in (1, 2):
        yield f"survey L{level}", gtn_system(mission_gtn(generate_mission(4, 11), level))


def _walk(system, rng: random.Random, steps: int) -> list[str]:
    """A random run's visible events, then a random event (enabled somewhere or not) at its end."""
    ref = replay(system, [], implicit_tau=True, successors=system.successors)
    trace: list[str] = []
    for _ in range(steps):
        events = sorted({label for s in ref.states for label, _ in system.successors(s) if label != TAU})
        if not events:
            break
        trace.append(rng.choice(events))
        ref = replay(system, trace, implicit_tau=True, successors=system.successors)
    labels = sorted({e.label for e in system.edges if e.label != TAU})
    return [*trace, rng.choice(labels)]


@pytest.mark.parametrize("name,system", list(_systems()), ids=[n for n, _ in _systems()])
def test_the_replay_by_label_agrees_with_the_reference_successors(name, system):
    rng = random.Random(7)
    for _ in range(6):
        trace = _walk(system, rng, rng.randint(0, 8))
        for implicit in (True, False):
            for k in range(len(trace) + 1):  # every prefix: the ones that replay and the first one that fails
                want = replay(system, trace[:k], implicit_tau=implicit, successors=system.successors)
                got = replay(system, trace[:k], implicit_tau=implicit)
                assert set(got.states) == set(want.states)
                assert (got.steps, got.failed_at, got.reason, got.enabled) == \
                    (want.steps, want.failed_at, want.reason, want.enabled)
