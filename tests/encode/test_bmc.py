"""The SMT engine's reaches [with max/min] agrees with the explicit engine (corpus and random systems)."""

from __future__ import annotations

import pytest
import z3
from conftest import EXAMPLES
from hypothesis import example, given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check, load_model
from gravitas_smt.encode.bmc import bmc_reaches
from gravitas_smt.errors import GravitasError, ModelError, OptionError
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.explicit.reach import reaches
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Name, Op
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin

from .test_unroll import ENV, LAYOUT, edges

CORPUS = sorted((EXAMPLES / "csp").glob("*.csp"))


def _reaches_assertions():
    for path in CORPUS:
        model = load_model(path)
        for i, a in enumerate(model.assertions):
            if a.kind.value == "reaches":
                slow = f"{path.stem}-{i}" in ("dining-2", "river-0")  # the two dearest: the slow tier checks them
                yield pytest.param(path, i, id=f"{path.stem}-{i}", marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize(("path", "index"), list(_reaches_assertions()))
def test_corpus_reaches_agree(path, index):
    model = load_model(path)
    want = check(model, index, engine="explicit")
    got = check(model, index, engine="smt", timeout=60)
    assert got.verdict is want.verdict
    assert got.value == want.value
    if got.verdict is Verdict.NOT_VALID:
        assert got.stats.bound_reason  # proven by a completeness argument
    if got.value is not None:
        assert got.reason is None  # optimal over all plans, not only up to a horizon


def test_other_assertion_kinds_are_option_errors():
    model = load_model(EXAMPLES / "csp" / "dining.csp")
    deadlock = next(i for i, a in enumerate(model.assertions) if a.kind.value == "deadlockfree")
    with pytest.raises(OptionError, match="deadlockfree"):
        check(model, deadlock, engine="smt")


goals = st.builds(
    lambda o, n, c: Binary(o, Name(n), Const(c)),
    st.sampled_from([Op.EQ, Op.GE, Op.LE]),
    st.sampled_from(["x", "y"]),
    st.integers(-2, 4),
)


_X_IS_0 = Binary(Op.EQ, Name("x"), Const(0))


@pytest.mark.parametrize(("relaxed", "at_once"), [(True, True), pytest.param(True, False, marks=pytest.mark.slow),
                                                 (False, False)])
@settings(max_examples=20, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), goals, st.sampled_from([None, "max", "min"]))
# regression: the goal holds at once; a breadth-first search stops there, before the faulty step
@example([Edge(0, 0, "e0"), Edge(0, 0, "e0", update=Block((Assign(Name("x"), "-=", Const(1)),)))], _X_IS_0, None)
# regression (found by the slow twin): the goal at depth 1, and a faulty step from another state of depth 1
# that the breadth-first search expands before it visits the goal state
@example([Edge(0, 0, "e0", update=Block((Assign(Name("y"), "+=", Const(2)),))),
          Edge(0, 0, "e0", update=Block((Assign(Name("x"), "=", Const(2)),)))],
         Binary(Op.EQ, Name("x"), Const(2)), None)
# regression: a guard that divides by zero is the model's error in every engine
@example([Edge(0, 0, "e0"), Edge(0, 0, "e0", guard=Binary(Op.LT, Const(0), Binary(Op.MOD, Const(0), Const(0))))],
         _X_IS_0, "max")
def test_random_systems_agree(relaxed, at_once, es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Binary(Op.ADD, Name("x"), Name("y")), sense, relaxed=relaxed,
                                at_once=at_once)


test_random_systems_agree_many = slow_twin(test_random_systems_agree, max_examples=40)


def assert_agrees_with_explicit(ts, goal, obj, sense, **options):
    """``bmc_reaches`` gives the explicit engine's verdict and value (or both fail); its witness replays."""
    g = lambda v: evaluate(goal, ENV, v)  # noqa: E731
    try:
        if sense is None:
            want = reaches(ts, g)
        else:
            want = reaches_optimum(ts, g, lambda v: evaluate(obj, ENV, v), sense)
    except ModelError as exc:
        if sense is None:
            # a plain reaches stops at its goal at depth d, having checked every step from the states at
            # depths < d; a breadth-first search may also expand a state at depth d before it visits the goal
            # state of that depth: a faulty step from there (its trace d events long) is the one case where
            # the two may differ, and then the smt witness must be exactly d steps long and replay
            try:
                got = bmc_reaches(ts, goal, None, None, **options)
            except GravitasError:
                return
            assert got.verdict is Verdict.VALID and len(got.witness) == len(exc.trace), (got, exc.trace)
            assert replay(ts, got.witness).ok
            return
        with pytest.raises(GravitasError):
            bmc_reaches(ts, goal, obj if sense else None, sense, **options)
        return
    except GravitasError:
        with pytest.raises(GravitasError):
            bmc_reaches(ts, goal, obj if sense else None, sense, **options)
        return
    got = bmc_reaches(ts, goal, obj if sense else None, sense, **options)
    assert got.verdict is want.verdict
    assert got.value == want.value
    assert got.reason is None
    if got.witness is not None:
        assert replay(ts, got.witness).ok


def test_unreachable_goal_is_not_valid_by_the_bound():
    model = load_model(EXAMPLES / "csp" / "coins.csp")
    from gravitas_smt.csp.compile import build_system

    ts = build_system(model, model.assertions[0].process, compiled=True)
    r = bmc_reaches(ts, Binary(Op.EQ, Name("paid"), Const(8)), relaxed=False)  # outside paid's range 0..7
    assert r.verdict is Verdict.NOT_VALID and "ranking" in r.stats.bound_reason
    r = bmc_reaches(ts, Binary(Op.EQ, Name("paid"), Const(8)))
    assert r.verdict is Verdict.NOT_VALID and r.stats.bound_reason.startswith("relaxed suffix")


# ---------------------------------------------------------------- complete horizon at once, step hooks

_INC = Block((Assign(Name("x"), "+=", Const(1)),))
_DEC = Block((Assign(Name("y"), "-=", Const(1)),))
#: x climbs to 4 (each step +1), y may fall; max x + y: 4 + 1 = 5, by four incs and nothing else
_CLIMB = TransitionSystem(LAYOUT, ENV, (Location("A"),), (
    Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(4)), update=_INC),
    Edge(0, 0, "dec", guard=Binary(Op.GT, Name("y"), Const(-2)), update=_DEC),
))
_TRUE_GOAL = Binary(Op.GE, Name("x"), Const(0))
_SUM = Binary(Op.ADD, Name("x"), Name("y"))


def _objective_assertions():
    """``reaches ... with max/min`` of the bundled examples and of the PAT corpus that the smt engine answers."""
    from conftest import CORPUS as PAT

    planner = PAT / "mellic03+3806ICT-a3planner" / "pat"
    small = [*CORPUS, EXAMPLES / "gtn" / "auv_survey.csp", planner / "search.csp"]
    for path in small:
        model = load_model(path)
        for i, a in enumerate(model.assertions):
            if a.kind.value == "reaches" and a.objective is not None:
                slow = path.stem not in ("coins", "auv_goals")  # a second or more each
                yield pytest.param(path, i, id=f"{path.stem}-{i}", marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize(("path", "index"), list(_objective_assertions()))
def test_complete_horizon_at_once_and_deepening_agree(path, index):
    from gravitas_smt.api import check
    from gravitas_smt.encode.bmc import check_model

    model = load_model(path)
    a = model.assertions[index]
    if path.stem == "search":
        # about 25 s CPU at once and 60 s deepening here: a wall limit of 60 s is flaky on a
        # loaded machine, so more time at once, and the explicit engine's exhaustive answer (a
        # fraction of a second) as the reference instead of deepening
        once = check_model(model, a, timeout=600)
        deep = check(model, index)
    else:
        once = check_model(model, a, timeout=60)
        deep = check_model(model, a, timeout=60, at_once=False)
        assert deep.reason is None  # proven
    assert once.verdict is deep.verdict
    assert once.value == deep.value
    assert once.reason is None  # proven
    if once.stats.extra.get("at_once"):
        assert once.stats.bound_reason.startswith("ranking")


def test_at_once_is_taken_with_a_static_bound_and_replays():
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max")
    assert r.stats.extra.get("at_once") and r.value == 5 and r.reason is None
    assert replay(_CLIMB, r.witness).ok and r.witness == ("inc",) * 4
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", at_once=False)
    assert not r.stats.extra.get("at_once") and r.value == 5


def test_at_once_stats_split_encoding_and_the_loop():
    hooked = _Recorder(0, 99)  # never forbids anything: only its time is counted
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", step_constraints=[hooked])
    st, ex = r.stats, r.stats.extra
    assert ex["at_once"] and r.value == 5 and r.reason is None
    assert 0 <= ex["hook_seconds"] <= st.encode_seconds and 0 <= ex["last_check_seconds"] <= st.solve_seconds
    assert st.encode_seconds + st.solve_seconds <= st.seconds + 1e-6
    values = [v for v, _ in ex["improvements"]]
    assert values and values[-1] == 5 and values == sorted(set(values))  # each model strictly better
    assert ex["checks"] == len(values) + 1  # the last check is the proof (unsat)


def test_at_once_out_of_time_is_not_optimal():
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", timeout=1e-9)
    assert r.reason is not None  # a bounded answer, never "optimal"
    assert r.verdict in (Verdict.INCONCLUSIVE, Verdict.VALID)


#: x climbs past its range 0..4: the fifth inc is a fault of the model
_OVER = TransitionSystem(LAYOUT, ENV, (Location("A"),), (
    Edge(0, 0, "inc", guard=Binary(Op.LT, Name("x"), Const(5)), update=_INC),
))


@pytest.mark.parametrize("objective", [Name("x"), None])
def test_the_fault_check_keeps_the_time_limit(objective):
    goal = Binary(Op.EQ, Name("x"), Const(9))  # never: every horizon is searched up to the bound
    with pytest.raises(ModelError, match=r"x = 5 is outside its range \{0..4\}"):  # named as explicit names it
        bmc_reaches(_OVER, goal, objective, "max" if objective is not None else None)
    r = bmc_reaches(_OVER, goal, objective, "max" if objective is not None else None, timeout=1e-9)
    assert r.verdict is Verdict.INCONCLUSIVE and r.reason  # neither the fault nor NOT_VALID, unproven
    if objective is not None:
        assert "faults did not finish" in r.reason and r.stats.extra["at_once"]


class _Recorder:
    """A step hook that forbids ``edge`` at step ``at`` and records the steps it was called for."""

    def __init__(self, edge: int, at: int) -> None:
        self.edge, self.at, self.calls = edge, at, []

    def __call__(self, u, j):
        self.calls.append(j)
        return [z3.Not(u.takes(j, self.edge))] if j == self.at else []


@pytest.mark.parametrize("at_once", [True, False])
def test_step_constraints_are_added_on_every_step(at_once):
    # forbidding inc at step 0 costs a step: dec first would lower y, so the best within the
    # bound is another plan; the hook is unsound here on purpose, to see that it is applied
    hook = _Recorder(0, 0)
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", at_once=at_once, step_constraints=[hook])
    assert r.witness[0] != "inc"
    assert hook.calls == list(range(len(hook.calls))) and hook.calls
    assert replay(_CLIMB, r.witness).ok
    free = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", at_once=at_once, step_constraints=[lambda u, j: []])
    assert free.value == 5 and free.reason is None


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), [(2, 0)])
def test_pipeline_csp_at_once_and_deepening_agree_with_the_oracle(n, seed):
    """The GTN template's CSP# text of the pipeline family: both paths prove the oracle's optimum."""
    from gravitas_smt.csp import parse_model
    from gravitas_smt.encode.bmc import check_model
    from gravitas_smt.gtn import to_csp
    from tests.gtn.pipeline_oracle import family
    from tests.gtn.pipeline_oracle import optimum as oracle

    model = parse_model(to_csp(family.pipeline(n, seed)))
    want = oracle(family.instance(n, seed))[0]
    for at_once in (True, False):
        got = check_model(model, model.assertions[0], timeout=120, at_once=at_once, certificate=False)
        assert (got.verdict, got.value, got.reason) == (Verdict.VALID, want, None), at_once
        assert bool(got.stats.extra.get("at_once")) is at_once
    got = check_model(model, model.assertions[0], timeout=120)  # the default: the certificate
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, want, None)


def test_a_check_the_time_limit_stops_says_so_with_its_horizon(monkeypatch):
    # R8 of the fourth audit: "z3 gave up at horizon 0: canceled" where the time limit had stopped z3
    import z3

    monkeypatch.setattr(z3.Solver, "check", lambda self, *a: z3.unknown)
    monkeypatch.setattr(z3.Solver, "reason_unknown", lambda self: "canceled")
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", timeout=60, at_once=False, certificate=False)
    assert r.verdict is Verdict.INCONCLUSIVE and r.reason == "time limit reached at horizon 0 (z3 stopped)"
    r = bmc_reaches(_CLIMB, _TRUE_GOAL, _SUM, "max", at_once=False, certificate=False)  # no limit: z3's own words
    assert r.reason == "z3 gave up at horizon 0: canceled"
