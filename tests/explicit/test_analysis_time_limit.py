"""The analyses before an explicit search (resources, the bound's gains and fault check) keep the time limit.

At a survey's Level 2 with 14 areas they take seconds (3.3 s for the gains alone, measured), and they
did not look at the clock: ``plan(..., engine="explicit", timeout=1)`` answered after 5-6 s. They tick
the run's :mod:`gravitas_smt.budget` now; ``explicit_engine`` opens one over them and answers
``unknown`` ("... before the search ran") when it runs out, and the search gets what they left. No tight
wall-clock assertion: a slow analysis is simulated by one that ticks for 30 s.
"""

from __future__ import annotations

import threading
import time

import pytest

from gravitas_smt import budget, planning
from gravitas_smt.explicit import bound, optimise
from gravitas_smt.explicit.bound import bound_for, fault_free
from gravitas_smt.explicit.dominance import antichains_for
from gravitas_smt.lang.ast import Name
from gravitas_smt.mission import generate_mission
from gravitas_smt.mission.validate import model_system
from gravitas_smt.result import Status
from gravitas_smt.ts.gains import analyse_gains

M = generate_mission(5, 2)
LAM = Name("Lambda")


def _system():
    _, system, goal = model_system(M, 2)
    system.__dict__.pop("_resource_analyses", None)  # the analyses kept on the system: computed anew
    return system, goal


@pytest.mark.parametrize("stage", ["resources", "gains", "faults"])
def test_each_analysis_stops_at_a_spent_budget(stage):
    system, goal = _system()
    gains = analyse_gains(system, goal, LAM, "max") if stage == "faults" else None
    antichains_for(system, goal, LAM, "max") if stage != "resources" else None
    with budget.limited(timeout=0.0), pytest.raises(budget.LimitReached) as caught:
        if stage == "resources":
            antichains_for(system, goal, LAM, "max")
        elif stage == "gains":
            analyse_gains(system, goal, LAM, "max")
        else:
            fault_free(system, goal, LAM, "max", gains)
    where = caught.value.where
    assert where is not None and ("analysing" in where or "fault" in where)


def test_the_same_answers_without_a_limit_met():
    system, goal = _system()
    with budget.limited(timeout=600.0):
        g1, s1 = bound_for(system, goal, LAM, "max")
    g2, s2 = bound_for(*_system(), LAM, "max")
    assert s1 == s2 and s1["branch_and_bound"] and g1.flags == g2.flags


def _slow_bound(monkeypatch, seconds: float) -> None:
    real = bound.bound_for

    def slow(*args, **kw):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            budget.tick("analysing the gains bound")
        return real(*args, **kw)

    monkeypatch.setattr(bound, "bound_for", slow)


@pytest.mark.parametrize("thread", [False, True])
def test_a_limit_met_in_the_analysis_is_unknown_before_the_search(monkeypatch, thread):
    model_system(M, 2)  # the replay model built: the limit falls in the engine's analysis
    _slow_bound(monkeypatch, 30.0)
    out = {}

    def run():
        t = time.monotonic()
        out["r"] = planning.plan(M, 2, engine="explicit", timeout=0.3)
        out["wall"] = time.monotonic() - t

    if thread:
        th = threading.Thread(target=run)
        th.start()
        th.join()
    else:
        run()
    r = out["r"]
    assert r.status is Status.UNKNOWN and r.plan is None
    assert r.reason == "time limit of 0.3 s reached while analysing the gains bound, before the search ran"
    assert out["wall"] < 15  # stopped, not the 30 s the analysis would take


def test_the_search_gets_what_the_analysis_left(monkeypatch):
    model_system(M, 2)
    _slow_bound(monkeypatch, 0.4)
    given = []
    real = optimise.branch_and_bound

    def recorded(system, reached, value, sense, limits, *args, **kw):
        given.append(limits.timeout)
        return real(system, reached, value, sense, limits, *args, **kw)

    monkeypatch.setattr(optimise, "branch_and_bound", recorded)
    r = planning.explicit_engine(M, 2, timeout=60.0)
    assert r.status is Status.OPTIMAL
    assert given and given[0] <= 60.0 - 0.4


def test_the_route_relaxation_is_not_first_imported_with_little_time_left(monkeypatch):
    # its first import (SciPy's optimiser) takes longer than the limits it would be started under
    import sys

    from gravitas_smt.ts import gains as gains_mod

    system, goal = _system()
    monkeypatch.delitem(sys.modules, gains_mod._ROUTE, raising=False)
    with budget.limited(timeout=gains_mod.ROUTE_IMPORT_SECONDS + 600):
        assert analyse_gains(system, goal, LAM, "max").route is not None  # time enough: imported
    monkeypatch.delitem(sys.modules, gains_mod._ROUTE, raising=False)
    monkeypatch.setattr(gains_mod, "ROUTE_IMPORT_SECONDS", 10**6)  # 600 s left: "too little" (no race with the clock)
    with budget.limited(timeout=600):
        g = analyse_gains(system, goal, LAM, "max")
    assert g.route is None and g.route_reason.startswith("not loaded")
    assert analyse_gains(system, goal, LAM, "max").route is not None  # once loaded, used again
