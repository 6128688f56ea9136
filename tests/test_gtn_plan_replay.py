""":func:`gravitas_smt.gtn_plan.replay_gtn` on long plans: linear in the plan's length, checking what it checked.

Regression of the second user audit (docs/decisions/2026-12-17-user-audit-2.md): ``plan unb.toml --engine explicit
--timeout 5`` (a task that repeats for ever) handed a 524,512-step best run to the replay, which built the prefix
``tasks[:k]`` for every step k (quadratic: over 10 minutes).
"""

from __future__ import annotations

import pytest

from gravitas_smt.errors import ModelError
from gravitas_smt.gtn.load import load_gtn
from gravitas_smt.gtn.semantics import _Steps
from gravitas_smt.gtn_plan import replay_gtn

UNBOUNDED = '''format = "gravitas-gtn/1"
root = "main"
variables = [{name = "n", init = 0, lo = 0, hi = HI}]
resources = [{name = "energy", initial = 100}]
goal = "n >= 1"

[[tasks]]
name = "s"
guard = "true"
effect = "EFFECT"
reward = 3
produces = {energy = 1}

[[tasks]]
name = "main"
subtasks = ["s"]
'''


def _gtn(tmp_path, effect="n = 1;", hi=9):
    f = tmp_path / "unb.toml"
    f.write_text(UNBOUNDED.replace("EFFECT", effect).replace("HI", str(hi)))
    return load_gtn(str(f))


def test_no_step_is_handed_the_prefix_before_it(tmp_path, monkeypatch):
    handed = []
    fire = _Steps.fire

    def counting(self, t, v, trace=()):
        handed.append(len(trace))
        return fire(self, t, v, trace)

    monkeypatch.setattr(_Steps, "fire", counting)
    r = replay_gtn(_gtn(tmp_path), ("s",) * 3000)
    assert r.ok and r.lambda_ == 9000 and r.resources == {"energy": 3100}
    assert len(handed) == 3000 and sum(handed) == 0  # was 3000 * 2999 / 2 elements copied


def test_what_it_checks_is_unchanged(tmp_path):
    g = _gtn(tmp_path)
    assert not replay_gtn(g, ()).ok and "goal" in replay_gtn(g, ()).reason
    bad = replay_gtn(g, ("s", "t"))
    assert not bad.ok and bad.failed_at == 1 and "no task named 't'" in bad.reason
    # a fault in an effect still carries the whole trace before it
    with pytest.raises(ModelError) as exc:
        replay_gtn(_gtn(tmp_path, "n = n + 1;", hi=3), ("s",) * 6)
    assert exc.value.trace[:3] == ("s", "s", "s") and len(exc.value.trace) == 4
    assert "task s: effect" in exc.value.message


def test_the_same_plan_replayed_again_is_the_same_answer(tmp_path):
    g = _gtn(tmp_path)
    a, b = replay_gtn(g, ("s",) * 50), replay_gtn(g, ("s",) * 50)
    assert a == b and a.resources is not b.resources  # a copy: a caller's change cannot reach the next


def test_the_replay_keeps_a_deadline(tmp_path):
    from gravitas_smt.deadline import Deadline, TimeUp

    g = _gtn(tmp_path)
    with pytest.raises(TimeUp):
        replay_gtn(g, ("s",) * 50, Deadline(0.0))
    assert replay_gtn(g, ("s",) * 50, Deadline(60.0)).ok


def test_the_explicit_engine_keeps_its_limit_with_an_endless_task(tmp_path, monkeypatch):
    """The best run of a stopped search is as long as the states searched (a task that repeats without end):
    its replay is inside --timeout, and a run not replayed in time is not printed."""
    import gravitas_smt.gtn_plan as gp
    from tests._clock import timed

    g = _gtn(tmp_path)
    with timed() as took:
        r = gp.plan_gtn(g, "explicit", timeout=1.0)
    # within 2 CPU seconds of work past the limit (3 s wall on a quiet machine); was a minute at --timeout 5
    # (the replay after the limit)
    assert took.kept(1.0, allowance=2.0, cap=60.0), str(took)
    assert r.status.value in ("feasible", "unknown")
    monkeypatch.setattr(gp, "EXPLICIT_REPLAY_SHARE", 1e-9)  # the search takes the whole limit: no time to replay
    r = gp.plan_gtn(g, "explicit", timeout=0.5)
    assert r.status.value == "unknown" and r.plan is None
    assert "was not replayed within the limit" in r.reason and "task executions" in r.reason
