"""``plan(..., timeout=T)`` counts the limit from its start, the replay model's build included; smt's start honours it.

The replay model (the mission's CSP# transition system every printed plan is replayed on) is built
before the engine runs, within the limit (a :mod:`gravitas_smt.budget`, ticked by the build's parse,
resolution and compilation): a build that would pass it is stopped there and the answer is ``unknown``
at the limit, the engine not run (no plan it found could be replayed in time); otherwise the engine gets
what is left. In any thread: the budget is no signal. No tight wall-clock assertion: the build is replaced
by one that would take 30 s (ticking as the parser does; the code before ran it to its end and then gave
the engine 1 ms), or that takes a known share of the limit; the real build is stopped within seconds of a
limit it takes ten times over; the smt engine's deadline is one that falls when the test says.
"""

from __future__ import annotations

import threading
import time

import pytest

from gravitas_smt import budget, planning
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.parser import scan
from gravitas_smt.deadline import NEVER, Deadline, TimeUp
from gravitas_smt.mission import generate_mission
from gravitas_smt.result import Status
from gravitas_smt.survey import smt
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import FIRST_LABELS, LabelSearch
from tests._clock import timed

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


def _slow_build(monkeypatch, seconds: float) -> list[str]:
    """Make the replay model's first build in plan() take ``seconds`` (then the real one): "start", "end" as it goes."""
    real, done = planning.model_system, []

    def slow(mission, level, drop_guards=frozenset()):
        done.append("start")
        end = time.monotonic() + seconds
        while time.monotonic() < end:  # a long parse: it ticks the budget, as lark's tokens do
            budget.tick("parsing")
        done.append("end")
        monkeypatch.setattr(planning, "model_system", real)
        return real(mission, level, drop_guards)

    monkeypatch.setattr(planning, "model_system", slow)
    return done


def test_a_build_longer_than_the_limit_answers_unknown_at_the_limit(monkeypatch, engine_calls):
    done = _slow_build(monkeypatch, 30.0)
    t = time.monotonic()
    r = planning.plan(M, 2, engine="smt", timeout=0.05)
    assert r.status is Status.UNKNOWN and r.plan is None and done == ["start"] and engine_calls == []
    assert "time limit of 0.05 s reached while building the model plans are replayed on" in r.reason
    assert time.monotonic() - t < 29  # stopped, not waited for (the old code slept the 30 s)


def test_the_engine_gets_the_limit_less_the_build(monkeypatch, engine_calls):
    done = _slow_build(monkeypatch, 0.2)
    r = planning.plan(M, 2, engine="smt", timeout=60)
    assert done == ["start", "end"] and len(engine_calls) == 1 and engine_calls[0] <= 60 - 0.2
    assert r.status is Status.OPTIMAL and r.plan  # replayed on the model built within the limit


def test_a_build_longer_than_the_limit_answers_unknown_in_a_worker_thread(monkeypatch, engine_calls):
    done = _slow_build(monkeypatch, 30.0)
    out = []
    worker = threading.Thread(target=lambda: out.append(planning.plan(M, 2, engine="smt", timeout=0.05)))
    worker.start()
    worker.join(29)
    assert not worker.is_alive() and done == ["start"] and engine_calls == []  # stopped, not waited for
    assert out[0].status is Status.UNKNOWN and "while building the model plans are replayed on" in out[0].reason


def test_the_real_build_is_stopped_at_the_limit_in_any_thread():
    """The replay model of Level 2 with 14 areas (a 40,000-character CSP# text, about a second to build on
    this machine) at a limit of 0.05 s: unknown, far sooner than the build, from the main thread and a worker."""
    m = generate_mission(14, 3)  # a mission no other test builds: not in the model cache
    for where in ("main", "worker"):
        out: list = []
        run = lambda out=out: out.append(planning.plan(m, 2, engine="smt", timeout=0.05))  # noqa: E731
        with timed() as took:
            if where == "main":
                run()
            else:
                worker = threading.Thread(target=run)
                worker.start()
                worker.join()
        assert out[0].status is Status.UNKNOWN and out[0].plan is None, where
        # within 5 CPU seconds of work past the limit (the build alone takes ~1 s)
        assert took.kept(0.05, allowance=5.0, cap=60.0), (where, str(took))


def test_the_parse_itself_ticks_the_budget(monkeypatch):
    """Every 64th token of the pre-scan and of lark's parse, and every 64th node the transformer builds, ticks
    the budget: a parse of any length is stopped within 256 of them of the limit, and a LimitReached (not
    lark's VisitError) leaves it."""
    text = "var x = 0;\n" + "".join(f"P{i}() = a.{i}{{x = x + {i} * 2 - 1;}} -> P{i}();\n" for i in range(300))
    real, ticks = budget.tick, []
    monkeypatch.setattr(budget, "tick", lambda where, every=256: ticks.append((where, every)) or real(where, every))
    parse_model(text)
    after_load = ticks.index(("parsing", 1))  # the one tick after the pre-scan and the grammar's load
    assert after_load >= 2 * (len(scan(text)) // 64)  # the pre-scan's two passes
    assert len(ticks) - after_load > len(scan(text)) // 64  # lark's tokens and the transformer's nodes
    ticks.clear()
    monkeypatch.setattr(budget, "tick", lambda where, every=256: real(where, 1) if ("parsing", 1) in ticks
                        else ticks.append((where, every)))
    with budget.limited(0.0), pytest.raises(budget.LimitReached, match="while parsing"):
        parse_model(text)  # the ticks up to the grammar's load pass: stopped inside lark's parse or the transform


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
