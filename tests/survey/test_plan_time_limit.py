"""``plan(..., timeout=T)`` counts the limit from its start, the replay model's build included; smt's start honours it.

The replay model (the mission's CSP# transition system every printed plan is replayed on) is built
before the engine runs, within the limit: a build that would pass it is stopped there and the answer is
``unknown`` at the limit, the engine not run (no plan it found could be replayed in time); otherwise the
engine gets what is left. No wall-clock assertion: the build is replaced by one that would take 30 s
(the code before ran it to its end and then gave the engine 1 ms), or that takes a known share of the limit;
the smt engine's deadline is one that falls when the test says.
"""

from __future__ import annotations

import importlib
import time

import pytest

from gravitas_smt import planning
from gravitas_smt.deadline import NEVER, Deadline, TimeUp
from gravitas_smt.mission import generate_mission
from gravitas_smt.result import Status
from gravitas_smt.survey import smt
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import FIRST_LABELS, LabelSearch

validate_module = importlib.import_module("gravitas_smt.mission.validate")
M = generate_mission(4, 2)


@pytest.fixture
def engine_calls(monkeypatch):
    """The smt engine, its calls (the timeout each was given) recorded."""
    calls: list[float | None] = []
    real = planning.ENGINES["smt"]

    def recorded(mission, level, *, timeout=None, **options):
        calls.append(timeout)
        return real(mission, level, timeout=timeout, **options)

    monkeypatch.setitem(planning.ENGINES, "smt", recorded)
    return calls


def _slow_build(monkeypatch, seconds: float) -> list[bool]:
    """Make the replay model's first build take ``seconds`` (then the real one); whether it finished."""
    real, done = validate_module.model_system, []

    def slow(mission, level, drop_guards=frozenset()):
        time.sleep(seconds)  # an alarm interrupts the sleep as it would the parser
        done.append(True)
        monkeypatch.setattr(validate_module, "model_system", real)
        return real(mission, level, drop_guards)

    monkeypatch.setattr(validate_module, "model_system", slow)
    return done


def test_a_build_longer_than_the_limit_answers_unknown_at_the_limit(monkeypatch, engine_calls):
    done = _slow_build(monkeypatch, 30.0)
    t = time.monotonic()
    r = planning.plan(M, 2, engine="smt", timeout=0.05)
    assert r.status is Status.UNKNOWN and r.plan is None and not done and engine_calls == []
    assert "time limit of 0.05 s reached while building the model plans are replayed on" in r.reason
    assert time.monotonic() - t < 29  # stopped, not waited for (the old code slept the 30 s)


def test_the_engine_gets_the_limit_less_the_build(monkeypatch, engine_calls):
    done = _slow_build(monkeypatch, 0.2)
    r = planning.plan(M, 2, engine="smt", timeout=60)
    assert done and len(engine_calls) == 1 and engine_calls[0] <= 60 - 0.2
    assert r.status is Status.OPTIMAL and r.plan  # replayed on the model built within the limit


def test_within_stops_a_pure_python_loop_and_leaves_no_alarm():
    import signal

    def spin():
        while True:
            pass

    with pytest.raises(TimeUp):
        planning._within(0.02, spin)
    assert signal.getitimer(signal.ITIMER_REAL)[0] == 0
    assert planning._within(5, lambda: 7) == 7


class _Flagged(Deadline):
    """A deadline that falls once the test sets ``up``, whatever the clock says."""

    def __init__(self, seconds: float | None, started: float | None = None) -> None:
        super().__init__(None)
        self.seconds, self.up = seconds, False

    def left(self) -> float:
        return 0.0 if self.up else 600.0

    def expired(self) -> bool:
        return self.up

    def check(self) -> None:
        if self.up:
            raise TimeUp(f"time limit of {self.seconds:g} s reached")


@pytest.mark.parametrize(("n", "seed", "level"), [(5, 1, 2), (7, 2, 1)])
def test_smt_past_its_limit_after_the_first_label_search_answers_that_plan_at_once(monkeypatch, n, seed, level):
    """The start's stages check the deadline: no local search or walk bound once it has passed (the code
    before ran both, then stopped in the prefix tree's first node)."""
    m = generate_mission(n, seed)
    first = LabelSearch(decision_problem(m, level)).run(NEVER, limit=FIRST_LABELS)
    assert first.options is not None and not first.proven
    made: list[_Flagged] = []
    monkeypatch.setattr(smt, "Deadline", lambda seconds, started=None: made.append(_Flagged(seconds)) or made[-1])
    real_run, after = LabelSearch.run, []

    def run(self, deadline, *args, **kw):
        out = real_run(self, deadline, *args, **kw)
        made[0].up = True  # the limit falls as the first label search returns
        return out

    monkeypatch.setattr(LabelSearch, "run", run)
    monkeypatch.setattr(smt, "local_search", lambda *args: after.append("local search"))
    monkeypatch.setattr(smt, "WalkBound", lambda *args: after.append("walk bound"))
    r = planning.plan(m, level, engine="smt", timeout=600)
    assert after == [] and r.status is Status.FEASIBLE and r.lambda_ == first.lambda_  # replayed by plan()
    assert "reached while starting: the best plan found so far (the label search's, replayed)" in r.reason
