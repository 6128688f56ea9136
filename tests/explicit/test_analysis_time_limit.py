"""The analyses before an explicit search (resources, the bound's gains and fault check) keep the time limit.

At a survey's Level 2 with 14 areas they take seconds (3.3 s for the gains alone, measured), and they
did not look at the clock: ``plan(..., engine="explicit", timeout=1)`` answered after 5-6 s. They tick
the run's :mod:`gravitas_smt.budget` now; ``explicit_engine`` opens one over them: the resource analysis
running out answers ``unknown`` ("... before the search ran"); the bound's analysis may take half the
limit, past it the search runs without the bound; the search gets what they left. No tight wall-clock
assertion: a slow analysis is simulated by one that ticks for 30 s, sleeping between its ticks (so it costs no
CPU and a loaded machine does not stretch it), and the limits leave the real work around it (the stages before
the analysis, the search after it) several times what it takes on a quiet machine, so a run at load 16-20
still meets the limit in the analysis and still finds its plan. The wall bounds stay far below the 30 s a
slow analysis that is not stopped takes.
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


def _slow(monkeypatch, module, name: str, seconds: float, where: str) -> None:
    real = getattr(module, name)

    def slow(*args, **kw):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            budget.tick(where, every=1)
            time.sleep(0.002)
        return real(*args, **kw)

    monkeypatch.setattr(module, name, slow)


def _slow_bound(monkeypatch, seconds: float) -> None:
    _slow(monkeypatch, bound, "bound_for", seconds, "analysing the gains bound")


def _plan(thread: bool, timeout: float) -> tuple:
    out = {}

    def run():
        t = time.monotonic()
        out["r"] = planning.plan(M, 2, engine="explicit", timeout=timeout)
        out["wall"] = time.monotonic() - t

    if thread:
        th = threading.Thread(target=run)
        th.start()
        th.join()
    else:
        run()
    return out["r"], out["wall"]


@pytest.mark.parametrize("thread", [False, True])
def test_a_limit_met_in_the_resource_analysis_is_unknown_before_the_search(monkeypatch, thread):
    from gravitas_smt.explicit import dominance

    model_system(M, 2)  # the replay model built: the limit falls in the engine's analysis
    _slow(monkeypatch, dominance, "antichains_for", 30.0, "analysing the model's resources")
    r, wall = _plan(thread, 2.0)  # the stages before the analysis take 0.1-0.3 s quiet
    assert r.status is Status.UNKNOWN and r.plan is None
    assert r.reason == "time limit of 2 s reached while analysing the model's resources, before the search ran"
    assert wall < 15  # stopped, not the 30 s the analysis would take


@pytest.mark.parametrize("thread", [False, True])
def test_past_its_share_the_bound_is_left_out_and_the_search_runs(monkeypatch, thread):
    model_system(M, 2)
    _slow_bound(monkeypatch, 30.0)
    r, wall = _plan(thread, 5.0)  # the search without the bound gets 2.5 s (0.2-0.5 s CPU quiet)
    assert r.status in (Status.OPTIMAL, Status.FEASIBLE) and r.plan  # replayed by plan()
    assert r.stats.extra["branch_and_bound"] is False
    assert r.stats.extra["bound_reason"].startswith("its analysis passed 50% of the time left")
    assert wall < 20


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


def test_gravitas_checks_explicit_search_leaves_a_slow_bound_out_too(monkeypatch):
    from gravitas_smt.explicit.check import check_assertion
    from gravitas_smt.explicit.store import Limits
    from gravitas_smt.gtn import gtn_model
    from gravitas_smt.mission.build import mission_model

    model = gtn_model(mission_model(M, 2).gtn)
    _slow_bound(monkeypatch, 30.0)
    t = time.monotonic()
    r = check_assertion(model, model.assertions[0], limits=Limits(timeout=5.0))
    assert time.monotonic() - t < 20
    assert r.stats.extra["branch_and_bound"] is False
    assert r.stats.extra["bound_reason"].startswith("its analysis passed 50% of the time left")
