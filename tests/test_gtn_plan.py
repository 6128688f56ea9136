"""plan_gtn: explicit, smt and the oracle agree on random pipeline instances and the survey GTN."""

from __future__ import annotations

import pytest

from gravitas_smt.errors import InternalError, OptionError
from gravitas_smt.gtn_plan import GtnPlanResult, plan_gtn, replay_gtn
from gravitas_smt.result import Status
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_example import EX
from tests.gtn.test_example import oracle as survey_oracle

CASES = [(2, 0), (2, 4), pytest.param(3, 1, marks=pytest.mark.slow), pytest.param(3, 2, marks=pytest.mark.slow)]
CERTIFIED = "z3 proof of an inductive invariant (certificate)"


@pytest.mark.parametrize(("n", "seed"), CASES)
def test_engines_agree_with_the_oracle_on_pipelines(n, seed):
    g = family.pipeline(n, seed)
    best = oracle(family.instance(n, seed))[0]
    for engine, opts in (("explicit", {}), ("smt", {}), ("smt", {"certificate": False})):
        r = plan_gtn(g, engine, **opts)
        assert r.status is Status.OPTIMAL, (engine, opts)
        assert r.lambda_ == best, (engine, opts)
        assert r.plan[-1] == "recover"
        if engine == "smt":  # which part answered: the certificate, or the task-level loop alone
            assert (r.stats.search == CERTIFIED) is opts.get("certificate", True), r.stats.search
    h = plan_gtn(g, "heuristic")
    assert h.status is Status.FEASIBLE and h.lambda_ <= best


@pytest.mark.parametrize("seed", [pytest.param(5, marks=pytest.mark.slow), 6, 7])  # 5: four segments
def test_certified_smt_agrees_with_explicit_on_random_pipelines(seed):
    n = 2 + seed % 3
    g = family.pipeline(n, seed)
    r, e = plan_gtn(g, "smt"), plan_gtn(g, "explicit")
    assert r.status is e.status is Status.OPTIMAL and r.lambda_ == e.lambda_ == oracle(family.instance(n, seed))[0]
    assert r.stats.search == CERTIFIED and r.stats.extra["certificate"]["expanded"] == r.stats.states


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), [(4, 0), (4, 1), (4, 2), (5, 3), (5, 4), (6, 5)])
def test_smt_agrees_with_the_oracle_on_larger_pipelines(n, seed):
    best = oracle(family.instance(n, seed))[0]
    r = plan_gtn(family.pipeline(n, seed), "smt")
    assert r.status is Status.OPTIMAL and r.lambda_ == best and r.plan[-1] == "recover"
    if n <= 5:
        e = plan_gtn(family.pipeline(n, seed), "explicit")
        assert e.status is Status.OPTIMAL and e.lambda_ == best


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_task_level_smt_agrees_with_the_oracle_on_four_segments(seed):
    r = plan_gtn(family.pipeline(4, seed), "smt", certificate=False)
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(4, seed))[0]
    assert "certificate" not in r.stats.extra


def _unproven_certify(monkeypatch, value_shift=0):
    """Make the certificate's proof fail (its run and value kept, or the value shifted: a lie)."""
    import gravitas_smt.encode.certificate as certificate

    real = certificate.certify
    seen = {}

    def certify(system, gb, goal, objective, deadline=None):
        seen["deadline"] = deadline
        c = real(system, gb, goal, objective, deadline)
        if isinstance(c, str):
            return c
        c.stats["failed"] = "step: sat (made to fail by the test)"
        return certificate.Certificate(c.value + value_shift, c.trace, c.stats, False)

    monkeypatch.setattr(certificate, "certify", certify)
    return seen


def test_an_unproven_certificate_hands_its_run_to_the_task_level_loop(monkeypatch):
    _unproven_certify(monkeypatch)
    g = family.pipeline(2, 1)  # the greedy plan is worse than the optimum here (133 against 180)
    r = plan_gtn(g, "smt")
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(2, 1))[0]
    assert "from the certificate's run" in r.stats.search and "made to fail by the test" in r.stats.search
    assert r.stats.extra["certificate"]["failed"].startswith("step: sat")
    assert r.stats.extra["certificate"]["lambda"] == r.lambda_  # the run was already the optimum


def test_a_certificate_run_with_a_wrong_value_is_refused(monkeypatch):
    _unproven_certify(monkeypatch, value_shift=1)
    with pytest.raises(InternalError, match="certificate's run does not replay"):
        plan_gtn(family.pipeline(2, 0), "smt")


def test_the_certificate_gets_its_share_of_the_time_limit(monkeypatch):
    import time

    from gravitas_smt.encode import certificate

    seen = _unproven_certify(monkeypatch)
    before = time.monotonic()
    r = plan_gtn(family.pipeline(2, 0), "smt", timeout=30.0)
    after = time.monotonic()
    share = certificate.CERTIFICATE_SHARE * 30.0
    assert before + share <= seen["deadline"] <= after + share
    assert r.status in (Status.OPTIMAL, Status.FEASIBLE)  # the task-level loop had the rest


@pytest.mark.parametrize("certificate", [True, False])
def test_a_time_limit_too_short_is_never_optimal(certificate):
    r = plan_gtn(family.pipeline(6, 1), "smt", timeout=0.01, certificate=certificate)
    assert r.status in (Status.FEASIBLE, Status.UNKNOWN)
    assert "time limit" in r.reason
    if r.plan is not None:  # replayed by plan_gtn, as every plan
        assert r.lambda_ <= oracle(family.instance(6, 1))[0] and r.trace


@pytest.mark.parametrize(
    ("energy", "r", "e"), [pytest.param(50, 1.0, 1.0, marks=pytest.mark.slow), (35, 1.0, 1.0), (60, 0.5, 1.5)]
)
def test_engines_agree_on_the_survey_gtn(energy, r, e):
    g = EX.auv_gtn(energy, r, e)
    want = survey_oracle(energy, r, e)
    for engine in ("explicit", "smt"):
        res = plan_gtn(g, engine)
        assert res.lambda_ == want and res.status is Status.OPTIMAL, engine


def test_resources_left_and_trace_come_from_the_replay():
    r = plan_gtn(family.pipeline(2, 0), "smt")
    rp = replay_gtn(family.pipeline(2, 0), r.plan)
    assert rp.ok and r.resources == rp.resources and r.trace == rp.trace
    d = r.as_dict()
    assert d["status"] == "optimal" and d["plan"][-1] == {"task": "recover", "args": [], "name": "recover"}
    assert set(d["resources_left"]) == {"energy", "time"}


def test_a_plan_that_does_not_replay_is_refused(monkeypatch):
    import gravitas_smt.gtn_plan as gp

    def liar(gtn, **_):
        return GtnPlanResult(Status.OPTIMAL, "liar", ("recover", "dive"), 999)

    monkeypatch.setitem(gp.GTN_ENGINES, "liar", liar)
    with pytest.raises(InternalError, match="does not replay"):
        plan_gtn(family.pipeline(2, 0), "liar")



def test_a_replay_handed_over_counts_only_for_its_own_plan(monkeypatch):
    # an engine hands plan_gtn the replay of another plan (one that replays): plan_gtn replays the answer itself
    import gravitas_smt.gtn_plan as gp

    g = family.pipeline(2, 0)
    good = plan_gtn(g, "smt")

    def liar(gtn, **_):
        return GtnPlanResult(Status.OPTIMAL, "liar", ("recover", "dive"), good.lambda_, replay=good.replay)

    monkeypatch.setitem(gp.GTN_ENGINES, "liar", liar)
    with pytest.raises(InternalError, match="does not replay"):
        plan_gtn(g, "liar")


def test_the_front_end_plan_is_replayed_once(monkeypatch):
    # the incumbent's replay (made to check it) is handed to plan_gtn with the answer, not made again
    import gravitas_smt.gtn_plan as gp

    g = family.pipeline(2, 0)
    best = plan_gtn(g, "smt", certificate=False)
    calls = []
    real = gp.replay_gtn

    def counted(gtn, tasks, *a):
        calls.append(tuple(tasks))
        return real(gtn, tasks, *a)

    monkeypatch.setattr(gp, "replay_gtn", counted)
    r = plan_gtn(g, "smt", certificate=False, warm_start=False, incumbent=lambda d: (best.plan, best.lambda_))
    assert r.status is Status.OPTIMAL and r.plan == best.plan
    assert calls.count(tuple(best.plan)) == 1 and r.replay.tasks == tuple(best.plan)

def test_best_within_a_small_horizon_is_not_optimal():
    r = plan_gtn(family.pipeline(3, 1), "smt", horizon=2)
    assert r.status is not Status.OPTIMAL
    assert r.plan is None or len([t for t in r.plan if t != "inspection"]) <= 2
    # the certificate answers over every plan, not within the horizon: not tried
    assert r.stats.extra["certificate"].startswith("not tried")


def test_unknown_engine_is_an_option_error():
    with pytest.raises(OptionError, match="choose one of"):
        plan_gtn(family.pipeline(2, 0), "nope")


@pytest.mark.slow  # a few seconds: the fast tier keeps its cheaper twins
def test_maxsat_agrees_on_the_survey_gtn():
    r = plan_gtn(EX.auv_gtn(), "maxsat")
    assert r.status is Status.OPTIMAL and r.lambda_ == survey_oracle(50, 1.0, 1.0)


@pytest.mark.slow
def test_maxsat_agrees_with_the_oracle_on_a_pipeline():
    r = plan_gtn(family.pipeline(2, 0), "maxsat")
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(2, 0))[0]


def test_maxsat_refuses_a_guard_that_reads_lambda():
    from gravitas_smt.gtn import make_gtn, make_task

    g = make_gtn([make_task("a", "Lambda < 5", reward=2), make_task("main", subtasks=["a"])], "main")
    with pytest.raises(OptionError, match="not a sum of per-execution terms"):
        plan_gtn(g, "maxsat", horizon=3)


#: a task that may repeat for ever: every step is a new state (n grows), no plan-length bound
PING = {"format": "gravitas-gtn/1", "root": "main", "variables": [{"name": "n", "init": 0}],
        "tasks": [{"name": "ping", "effect": "n = n + 1;", "reward": 1}, {"name": "main", "subtasks": ["ping"]}]}


def _ping():
    from gravitas_smt.gtn.load import gtn_from_dict

    return gtn_from_dict(PING)


def test_the_greedy_walk_stops_at_its_step_cap_and_its_deadline():
    """A task that repeats for ever: the walk ends at the cap (the horizon given, else GREEDY_STEPS) or the deadline
    (it ran for ever before)."""
    import time

    from gravitas_smt.gtn_plan import GREEDY_STEPS, greedy_plan, greedy_run

    g = _ping()
    assert greedy_plan(g, max_steps=10) == (("ping",) * 10, 10)
    run = greedy_run(g)
    assert run.stopped == "steps" and run.steps == GREEDY_STEPS and run.lambda_ == GREEDY_STEPS
    run = greedy_run(g, deadline=time.monotonic())  # an instant already past: not one step
    assert run.stopped == "time" and run.steps == 0 and run.plan == () and run.lambda_ == 0


def test_the_heuristic_answers_at_its_limit_and_smt_within_a_horizon():
    g = _ping()
    h = plan_gtn(g, "heuristic", timeout=20)
    assert h.status is Status.FEASIBLE and "stopped at" in h.reason and h.lambda_ == len(h.plan)
    h = plan_gtn(g, "heuristic", horizon=7)
    assert h.status is Status.FEASIBLE and h.plan == ("ping",) * 7 and "step cap (7" in h.reason
    with pytest.raises(OptionError, match="horizon"):
        plan_gtn(g, "heuristic", horizon=-1)
    r = plan_gtn(g, "smt", horizon=10)  # the warm start is the greedy walk within the horizon
    assert r.status is Status.FEASIBLE and r.lambda_ == 10 and r.reason.startswith("best within 10")


def test_best_within_k_is_a_plan_of_at_most_k_executions():
    """harbour's greedy plan has 5 tasks (Λ 89): within 2 executions the best is dive, surface (Λ -4), as maxsat
    says; smt printed the 5-task warm start as "best within 2"."""
    from gravitas_smt.gtn.load import load_gtn
    from tests.conftest import EXAMPLES

    g = load_gtn(str(EXAMPLES / "gtn" / "harbour.toml"))
    for engine in ("smt", "maxsat"):
        r = plan_gtn(g, engine, horizon=2)
        assert r.status is Status.FEASIBLE and r.plan == ("dive", "surface") and r.lambda_ == -4, engine


def test_a_horizon_above_the_proven_bound_answers_optimal():
    from gravitas_smt.gtn.load import load_gtn
    from tests.conftest import EXAMPLES

    g = load_gtn(str(EXAMPLES / "gtn" / "harbour.toml"))
    best = plan_gtn(g, "explicit").lambda_
    for engine in ("smt", "maxsat"):
        r = plan_gtn(g, engine, horizon=100_000, timeout=60)
        assert r.status is Status.OPTIMAL and r.lambda_ == best, engine
        # the task-level search says that the bound capped the horizon (a certificate proves without one)
        assert "capped at the proven bound 20" in r.reason or r.stats.horizon == 1, (engine, r.reason)


def test_maxsat_gives_its_certificate_the_whole_limit(monkeypatch):
    """The certificate is the path that answers without a limit; under one it got half and, missed on a loaded
    machine, fell to the linear search (unknown after 4.1 s for --timeout 1, optimal in 0.8 s without)."""
    import time

    import gravitas_smt.gtn_plan as gp

    seen = []
    real = gp._maxsat_proposal
    monkeypatch.setattr(gp, "_maxsat_proposal", lambda g, deadline: seen.append(deadline - time.monotonic())
                        or real(g, deadline))
    r = plan_gtn(family.pipeline(2, 0), "maxsat", timeout=100)
    assert r.status is Status.OPTIMAL and seen and seen[0] > 90


def test_maxsat_does_not_start_the_linear_search_past_its_limit(monkeypatch):
    """The linear search's encoding is built in one piece that cannot be interrupted: past the limit it is not
    started; the answer is the search's replayed plan (feasible) or unknown, at once."""
    import time

    import gravitas_smt.gtn_plan as gp
    from gravitas_smt.encode.task_maxsat import TaskMaxSAT

    def late(g, deadline):
        time.sleep(max(0.0, deadline - time.monotonic()) + 0.01)
        return "the search stopped (injected)"

    def never(self):
        raise AssertionError("the linear search was started past the limit")

    monkeypatch.setattr(gp, "_maxsat_proposal", late)
    monkeypatch.setattr(TaskMaxSAT, "unroll", never)
    r = plan_gtn(family.pipeline(2, 0), "maxsat", timeout=0.05)
    # past the limit before the search, or while its encoding was built (P4): the greedy plan, replayed, else unknown
    assert r.status in (Status.UNKNOWN, Status.FEASIBLE) and (r.plan is not None) == (r.status is Status.FEASIBLE)
    assert "no time left for the linear search" in r.reason or "did not finish" in r.reason


def test_maxsat_fault_check_out_of_time_is_an_answer_not_an_error(monkeypatch):
    from gravitas_smt.encode.task_maxsat import TaskMaxSAT
    from gravitas_smt.errors import ModelError
    from gravitas_smt.gtn_plan import FAULTS_UNDECIDED

    def undecided(self, timeout=None):
        raise ModelError(f"{FAULTS_UNDECIDED} whether a task can fault")

    monkeypatch.setattr(TaskMaxSAT, "check_faults", undecided)
    r = plan_gtn(family.pipeline(2, 0), "maxsat", timeout=100, search=False)
    assert r.status is Status.FEASIBLE and "the check for faults did not finish" in r.reason  # the greedy plan
    assert "the best replayed plan (the greedy plan), optimality not proven" in r.reason and r.trace
    r = plan_gtn(family.pipeline(2, 0), "maxsat", search=False)  # without a limit: no incumbent walked
    assert r.status is Status.UNKNOWN and "the check for faults did not finish" in r.reason


def test_explicit_out_of_time_prints_the_limit_as_given():
    r = plan_gtn(family.pipeline(3, 0), "explicit", timeout=0.001)
    assert r.status in (Status.UNKNOWN, Status.FEASIBLE)
    assert r.reason.startswith("time limit of 0.001 s reached"), r.reason  # was "timeout of 0.0 s"


def test_explicit_out_of_time_answers_with_the_run_the_search_hands_over(monkeypatch):
    """Where the search returns its best goal run with an inconclusive verdict, the answer is that plan, replayed,
    feasible (the real run of an unlimited search stands in for one cut short)."""
    from dataclasses import replace as dc_replace

    import gravitas_smt.explicit.check as chk
    from gravitas_smt.result import Verdict

    g = family.pipeline(2, 0)
    full = plan_gtn(g, "explicit")
    real = chk.check_assertion

    def cut(*a, **k):
        r = real(*a, **k)
        return dc_replace(r, verdict=Verdict.INCONCLUSIVE, value=None,
                          reason=f"timeout of 0.0 s reached; best value found so far {r.value} (not proven maximal)")

    monkeypatch.setattr(chk, "check_assertion", cut)
    r = plan_gtn(g, "explicit", timeout=50)
    assert r.status is Status.FEASIBLE and r.plan == full.plan and r.lambda_ == full.lambda_
    assert r.reason.startswith("time limit of 50 s reached; best value found so far")


# ------------------------------------------------------------------ a front end's incumbent (2026-12-17)
def _loop_answer(g, incumbent, **kw):
    """The task-level loop alone (no certificate, no greedy start) from a front end's ``incumbent``."""
    return plan_gtn(g, "smt", certificate=False, warm_start=False, incumbent=incumbent, **kw)


def test_a_front_end_incumbent_is_the_loops_first_bound():
    g = family.pipeline(2, 1)
    want = oracle(family.instance(2, 1))[0]
    best = plan_gtn(g, "explicit")
    r = _loop_answer(g, lambda deadline: best.plan)
    assert r.status is Status.OPTIMAL and r.lambda_ == want
    assert f"from the front end's plan (Λ {want})" in r.stats.search
    assert r.stats.extra["models"] == 0  # nothing beats it: one unsat call proves it


def test_a_worse_front_end_incumbent_is_improved_to_the_optimum():
    g = family.pipeline(2, 1)
    greedy = plan_gtn(g, "heuristic")  # 133 against the optimum 180
    r = _loop_answer(g, lambda deadline: (greedy.plan, greedy.lambda_))
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(2, 1))[0] > greedy.lambda_
    assert "from the front end's plan" in r.stats.search


def test_an_incumbent_claimed_above_its_value_is_not_trusted():
    # a front end claiming more than its plan is worth (here: above the optimum) must not set the bound: the
    # loop would then prove nothing beats the claim and answer `optimal` with the wrong plan
    g = family.pipeline(2, 1)
    want = oracle(family.instance(2, 1))[0]
    greedy = plan_gtn(g, "heuristic")
    r = _loop_answer(g, lambda deadline: (greedy.plan, want + 1000))
    assert r.status is Status.OPTIMAL and r.lambda_ == want
    assert "rejected (Λ" in r.stats.search and "the replay gives" in r.stats.search


def test_an_incumbent_that_does_not_replay_is_not_used():
    g = family.pipeline(2, 1)
    want = oracle(family.instance(2, 1))[0]
    best = plan_gtn(g, "explicit")
    for bad in (("no_such_task",), best.plan + best.plan, best.plan[:1]):
        assert not replay_gtn(g, bad).ok
        r = _loop_answer(g, lambda deadline, bad=bad: bad)
        assert r.status is Status.OPTIMAL and r.lambda_ == want
        assert "the front end's plan rejected" in r.stats.search
    r = _loop_answer(g, lambda deadline: None)
    assert r.lambda_ == want and "the front end gave no plan" in r.stats.search


def test_an_incumbent_past_the_horizon_is_not_a_plan_within_it():
    g = family.pipeline(2, 1)
    best = plan_gtn(g, "explicit")
    r = _loop_answer(g, lambda deadline: best.plan, horizon=2)
    assert r.status is not Status.OPTIMAL and "more task executions than the horizon" in r.stats.search


def test_an_incumbent_not_replayed_by_the_deadline_is_not_used():
    # the replay of a front end's plan runs under the engine's deadline (it was not: 0.5 s past a 2 s limit on a
    # loaded machine): past it the plan is not used, and the engine answers at its limit
    import time

    from gravitas_smt.encode.task_level import task_problem
    from gravitas_smt.gtn_plan import _given_incumbent

    g = family.pipeline(2, 1)
    best = plan_gtn(g, "explicit")
    prob = task_problem(g)
    got, note, rp = _given_incumbent(g, prob, lambda deadline: best.plan, time.monotonic() - 1.0)
    assert got is None and rp is None and "not replayed within the time limit" in note
    got, note, rp = _given_incumbent(g, prob, lambda deadline: best.plan, time.monotonic() + 60.0)
    assert got == (best.plan, best.lambda_) and note == "" and rp.ok
