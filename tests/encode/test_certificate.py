"""The optimum proven by an inductive invariant (encode/certificate.py): the same answers, and no wrong one."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.encode import cert_cases
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode.bmc import bmc_reaches, check_model
from gravitas_smt.encode.certificate import Certificate, _knapsack, _moves, certify, prove, search
from gravitas_smt.encode.potential import GainsBound, gains_bound
from gravitas_smt.errors import GravitasError
from gravitas_smt.explicit.optimise import reaches_optimum
from gravitas_smt.gtn import to_csp
from gravitas_smt.lang.ast import Assign, Binary, Block, Const, Index, Name, Op
from gravitas_smt.lang.build import conj, eq
from gravitas_smt.lang.codegen import Closures
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.resources import analyse
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle

from .test_bmc import assert_agrees_with_explicit, goals
from .test_unroll import ENV, LAYOUT, edges


def _pipeline(n: int, seed: int):
    model = parse_model(to_csp(family.pipeline(n, seed)))
    a = model.assertions[0]
    ts = build_system(model, a.process, compiled=True)
    goal = resolve_conditions(a.condition, model.conditions)
    obj = resolve_conditions(a.objective, model.conditions)
    return model, ts, derive(ts, [goal, obj], blocks=True), goal, obj


@pytest.mark.parametrize(
    ("n", "seed"),
    [(2, 0), (3, 1), pytest.param(3, 4, marks=pytest.mark.slow), pytest.param(4, 2, marks=pytest.mark.slow)],
)
def test_pipeline_optimum_is_proven_by_the_certificate(n, seed):
    model, ts, _, _, _ = _pipeline(n, seed)
    got = check_model(model, model.assertions[0], timeout=120)
    want = oracle(family.instance(n, seed))[0]
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, want, None)
    assert "inductive invariant" in got.stats.search, got.stats.extra.get("certificate")
    assert got.stats.extra["certificate"]["knapsack"] == "energy"
    assert replay(ts, got.witness).ok


def test_the_loop_still_answers_without_the_certificate():
    _, ts, _, goal, obj = _pipeline(2, 0)
    got = bmc_reaches(ts, goal, obj, "max", certificate=False)
    assert got.value == oracle(family.instance(2, 0))[0] and got.reason is None
    assert "inductive invariant" not in got.stats.search


def _parts(n: int, seed: int):
    _, ts, bs, goal, obj = _pipeline(n, seed)
    gb = gains_bound(ts, obj, goal, "max")
    assert isinstance(gb, GainsBound)
    return ts, bs, goal, obj, gb


def test_a_claimed_optimum_below_the_true_one_is_not_proven():
    ts, bs, goal, obj, gb = _parts(3, 0)
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None)
    res = analyse(ts, goal, obj, "max").resources
    assert prove(bs, gb, goal, obj, opt, inside, res, None)[0]
    ok, stats = prove(bs, gb, goal, obj, opt - 1, inside, res, None)
    assert not ok and stats["failed"].startswith("goal")


def test_dropping_a_state_of_the_invariant_is_caught():
    ts, bs, goal, obj, gb = _parts(3, 0)
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None)
    res = analyse(ts, goal, obj, "max").resources
    ok, stats = prove(bs, gb, goal, obj, opt, inside[1:], res, None)  # the initial state is the first expanded
    assert not ok and stats["failed"].startswith(("initial", "step"))


class _TooTight(GainsBound):
    """A bound that claims 40 less than the gains analysis allows: it prunes runs that beat it."""

    def __init__(self, gb: GainsBound) -> None:
        self.__dict__.update(gb.__dict__)

    def ahead(self, u, j):
        excl, gain = super().ahead(u, j)
        return excl, gain - 40

    def concrete(self, system, state):
        b = super().concrete(system, state)
        return None if b is None else b - 40


@pytest.mark.parametrize(("n", "seed"), [(3, 0), (4, 1)])
def test_a_too_tight_bound_gives_no_certificate(n, seed):
    _, bs, goal, obj, gb = _parts(n, seed)
    got = certify(bs, _TooTight(gb), goal, obj)
    want = oracle(family.instance(n, seed))[0]
    assert isinstance(got, Certificate) and got.value <= want  # a real run, not proven optimal
    assert not got.proven and got.stats["failed"].startswith(("goal", "step"))


@settings(max_examples=20, deadline=None)
@given(st.lists(edges, min_size=1, max_size=4), goals, st.sampled_from(["max", "min"]))
def test_random_systems_agree_with_the_certificate(es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


def _task(src: int, dst: int, flag: int | None, gain: int, spend: int, n: int) -> Edge:
    """A step that gains ``gain`` of x and spends ``spend`` of y (its guard keeps y >= 0), once with a flag."""
    guard = [Binary(Op.GE, Name("y"), Const(spend))]
    upd = [Assign(Name("x"), "+=" if gain >= 0 else "-=", Const(abs(gain))), Assign(Name("y"), "-=", Const(spend))]
    if flag is not None:
        guard.append(eq(Index(Name("d"), Const(flag)), False))
        upd.append(Assign(Index(Name("d"), Const(flag)), "=", Const(True)))
    return Edge(src, dst, f"t{n}", guard=conj(*guard), update=Block(tuple(upd)))


tasks = st.builds(_task, st.integers(0, 1), st.integers(0, 2), st.sampled_from([0, 1, None]), st.integers(-2, 3),
                  st.integers(0, 2), st.integers(0, 9))


@settings(max_examples=20, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=5), goals, st.sampled_from(["max", "min"]))
def test_random_task_systems_agree_with_the_certificate(es, goal, sense):
    """Once-flagged steps with gains and a budget: the kind of system the certificate is tried on."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


def test_a_knapsack_with_costs_too_high_is_caught():
    """Every item's cost tripled: the bound drops below what runs gain, and the proof fails."""
    import gravitas_smt.encode.certificate as cert

    _, bs, goal, obj, gb = _parts(4, 1)
    real = cert._knapsack

    def tight(*args):
        k = real(*args)
        k.items = [(c, a, vals, 3 * cost) for c, a, vals, cost in k.items]
        return k

    cert._knapsack = tight
    try:
        got = certify(bs, gb, goal, obj)
    finally:
        cert._knapsack = real
    assert isinstance(got, Certificate) and not got.proven
    assert got.value <= oracle(family.instance(4, 1))[0]


# ---------------------------------------------------------------- the split checks (module docstring)


def _proposal(n: int, seed: int):
    """The pipeline's parts, the search's proposal (with its knapsack and successors) and the resources."""
    ts, bs, goal, obj, gb = _parts(n, seed)
    res = analyse(ts, goal, obj, "max").resources
    knap = _knapsack(bs, gb, goal, obj)
    succ: dict = {}
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None, res, knap, succ)
    return bs, goal, obj, gb, res, knap, succ, opt, inside


def _antichain(bs, res, inside) -> list:
    """The states of ``inside`` that no other one dominates (same location and other cells, resources no
    better): dropping one of them leaves a reachable state outside the invariant."""
    pol = {bs.layout[r.name].offset: r.polarity for r in res if not bs.layout[r.name].decl.shape}

    def key(s):
        return s[0], tuple(x for i, x in enumerate(s[1]) if i not in pol)

    def below(a, b):  # a dominated by b
        return a != b and key(a) == key(b) and all(p * a[1][i] <= p * b[1][i] for i, p in pol.items())

    return [s for s in inside if not any(below(s, t) for t in inside)]


@pytest.mark.parametrize("split", [True, False])
def test_the_split_and_the_one_query_prove_the_same_and_reject_opt_minus_one(split):
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    ok, stats = prove(bs, gb, goal, obj, opt, inside, res, None, knap, succ, split=split)
    assert ok, stats.get("failed")
    assert ("queries" in stats) is split
    ok, stats = prove(bs, gb, goal, obj, opt - 1, inside, res, None, knap, succ, split=split)
    assert not ok and stats["failed"].startswith("goal")


@pytest.mark.parametrize("which", [1, 2, -1])
def test_dropping_a_state_the_others_do_not_cover_fails_the_step(which):
    """A state of R's antichain other than the initial one (the second, third, last): the step check (its group
    case, or the bound's with all of M) fails."""
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    top = _antichain(bs, res, inside)
    gone = top[which]
    assert gone != bs.initial()
    ok, stats = prove(bs, gb, goal, obj, opt, [s for s in inside if s != gone], res, None, knap, succ)
    assert not ok and stats["failed"].startswith("step"), stats.get("failed")


@pytest.mark.parametrize("simulation", [False, True])
def test_wrong_targets_cost_fallbacks_never_a_proof(simulation, monkeypatch):
    """Successors that name nothing (every group's guess misses): each case is closed by its fallback, all of
    M' (with the simulation of encode/cert_edges.py, which computes the successors itself, no group needs a
    query); with a state of the antichain dropped as well, the check still fails."""
    monkeypatch.setattr(cert_cases, "SIMULATION", simulation)
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    lying = {s: [] for s in succ}
    ok, stats = prove(bs, gb, goal, obj, opt, inside, res, None, knap, lying)
    assert ok and (stats["fallbacks"] > 0) is not simulation, stats
    if simulation:
        assert stats["simulation"]["closed"] == stats["groups"] > 0
    good = prove(bs, gb, goal, obj, opt, inside, res, None, knap, succ)[1]
    assert good["fallbacks"] == 0
    gone = _antichain(bs, res, inside)[-1]
    ok, stats = prove(bs, gb, goal, obj, opt, [s for s in inside if s != gone], res, None, knap, lying)
    assert not ok and stats["failed"].startswith("step")


def test_the_knapsack_bound_in_integers_is_its_fraction_formula():
    """``Knapsack.concrete`` (integers per multiplier) against its definition, on the search's states."""
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(4, 2)
    g = gb.gains
    seen = [t for ts in succ.values() for t in ts if g.ahead[t[0]] is not None][:400]
    assert len(seen) > 50
    for loc, values in seen:
        cap = values[knap.cell] + sum(up for c, a, up in knap.refills if values[c] == a)
        base = gb.sign * values[g.cell] + g.ahead[loc]
        want = min(Fraction(base) + lam * cap + sum((max(Fraction(0), vals[loc] - lam * cost)
                                                      for c, a, vals, cost in knap.items if values[c] == a),
                                                     Fraction(0))
                   for lam in knap.lambdas)
        assert knap.concrete((loc, values)) == want


def _split_agrees(es, goal, sense, shift, drop):
    """On a random task system: the split checks and the one query give the same verdict for the search's
    proposal with ``opt + shift`` and some states of R dropped; a proven value is never beaten by the explicit
    engine's optimum."""
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    gb = gains_bound(ts, Name("x"), goal, sense)
    assume(isinstance(gb, GainsBound))
    res = analyse(ts, goal, Name("x"), sense).resources
    knap = _knapsack(ts, gb, goal, Name("x"))
    succ: dict = {}
    try:
        found = search(ts, gb, goal, Name("x"), None, res, knap, succ)
    except GravitasError:  # a step the interpreter rejects: certify gives up there (tested with bmc)
        return
    assume(not isinstance(found, str))
    opt, _, inside, _, _ = found
    inside = [s for k, s in enumerate(inside) if k not in drop]
    split = prove(ts, gb, goal, Name("x"), opt + shift, inside, res, None, knap, succ, split=True)
    whole = prove(ts, gb, goal, Name("x"), opt + shift, inside, res, None, knap, succ, split=False)
    assert split[0] == whole[0], (split[1].get("failed"), whole[1].get("failed"))
    if split[0]:
        want = reaches_optimum(ts, lambda v: evaluate(goal, ENV, v), lambda v: evaluate(Name("x"), ENV, v), sense)
        assert want.value is not None and gb.sign * want.value <= opt + shift


_drops = st.sets(st.integers(0, 6), max_size=2)


@settings(max_examples=15, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=5), goals, st.sampled_from(["max", "min"]), st.integers(-1, 1), _drops)
def test_random_proposals_split_and_whole_agree(es, goal, sense, shift, drop):
    _split_agrees(es, goal, sense, shift, drop)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=6), goals, st.sampled_from(["max", "min"]), st.integers(-2, 1), _drops)
def test_random_proposals_split_and_whole_agree_slow(es, goal, sense, shift, drop):
    _split_agrees(es, goal, sense, shift, drop)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.lists(edges, min_size=1, max_size=5), goals, st.sampled_from(["max", "min"]))
def test_random_systems_agree_with_the_certificate_slow(es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.lists(tasks, min_size=1, max_size=6), goals, st.sampled_from(["max", "min"]))
def test_random_task_systems_agree_with_the_certificate_slow(es, goal, sense):
    ts = TransitionSystem(LAYOUT, ENV, (Location("A"), Location("B"), Location("C")), tuple(es))
    assert_agrees_with_explicit(ts, goal, Name("x"), sense, certificate=True)


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed"), [(5, 0), (6, 3)])
def test_pipeline_optimum_is_proven_by_the_certificate_slow(n, seed):
    test_pipeline_optimum_is_proven_by_the_certificate(n, seed)


def test_moves_with_shared_prefixes_are_the_blocks_expansions():
    """``_moves`` keeps the state after each prefix of original edges; the steps are ``expand``'s, block by block."""
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 2)
    closures = Closures(bs.original.env)  # compiled guards and updates: the same steps
    states = list(succ)[:300] + [t for ts in list(succ.values())[:100] for t in ts]
    for s in states:
        want = []
        for i in bs.out[s[0]]:
            steps = bs.expand(s, i)
            if steps:
                want.append((tuple(label for label, _ in steps), steps[-1][1]))
        assert list(_moves(bs, s)) == want == list(_moves(bs, s, closures))


# ---------------------------------------------------------------- survey-like models: the objective's floor

#: a survey-like model: a survey pays, a detour of two legs only costs; ``LO`` is Λ's lower bound
_DRIFT = """
var energy:{0..10} = 10;
var Lambda:{LO..30} = 0;
var done:{0..1} = 0;
var rdv:{0..1} = 0;
Main() = Survey() [] Detour();
Survey() = [energy >= 2] survey{done = 1; energy -= 2; Lambda += 10;} -> Home();
Detour() = [energy >= 3] drift{energy -= 3; Lambda -= 3;} -> [energy >= 3] drift2{energy -= 3; Lambda -= 3;} -> Home();
Home() = [energy >= 1] rend{energy -= 1; Lambda -= 1; rdv = 1;} -> Skip;
#define goal (rdv == 1);
#assert Main() reaches goal with max(Lambda);
"""


def _drift(lo: int):
    return parse_model(_DRIFT.replace("LO", str(lo)))


def _certificate(model) -> Certificate | str:
    from gravitas_smt.encode.query import certify_model

    return certify_model(model, model.assertions[0]).certificate


def test_the_objectives_floor_proves_a_survey_like_model():
    """Λ in {-10..30}: the bound part admits Λ = -10 before a leg (a step out of range); Λ - energy >= -10, paid
    by the energy every loss of Λ spends, rules it out, and the certificate proves the explicit optimum."""
    from gravitas_smt.api import check

    model = _drift(-10)
    c = _certificate(model)
    assert isinstance(c, Certificate) and c.proven, c
    assert c.stats["floor"] == "1·objective - 1·energy >= -10"
    assert c.value == check(model, 0, engine="explicit").value == 9


def test_without_the_floor_the_fault_check_fails():
    import gravitas_smt.encode.certificate as cert

    real = cert.objective_floor
    cert.objective_floor = lambda *args: None
    try:
        c = _certificate(_drift(-10))
    finally:
        cert.objective_floor = real
    assert isinstance(c, Certificate) and not c.proven and c.stats["failed"].startswith("faults")


def test_a_survey_like_model_with_a_reachable_fault_is_not_certified():
    """Λ in {-5..30}: the detour writes Λ = -6, a fault the search never meets (it prunes the detour); no floor
    rules it out, so no proof, and check reports the model's error as the explicit engine does."""
    from gravitas_smt.api import check
    from gravitas_smt.errors import ModelError

    model = _drift(-5)
    c = _certificate(model)
    assert isinstance(c, Certificate) and not c.proven and c.stats["failed"].startswith("faults"), c
    for engine in ("explicit", "smt"):
        with pytest.raises(ModelError):
            check(model, 0, engine=engine)


@pytest.mark.parametrize("wrong", ["above the initial state", "a loss it does not pay"])
def test_a_wrong_floor_is_caught(wrong):
    """The floor is proven with the base, never trusted: one above the initial state fails the initial check,
    one that a step lowers (Λ >= 0, which rend breaks) fails the step."""
    from dataclasses import replace

    import gravitas_smt.encode.certificate as cert

    real = cert.objective_floor

    def bad(*args):
        f = real(*args)
        return replace(f, k=f.k + 1) if wrong.startswith("above") else replace(f, p=0, k=0)

    cert.objective_floor = bad
    try:
        c = _certificate(_drift(-10))
    finally:
        cert.objective_floor = real
    assert isinstance(c, Certificate) and not c.proven
    assert c.stats["failed"].startswith("initial" if wrong.startswith("above") else "step"), c.stats["failed"]


def _survey(n: int, seed: int, level: int):
    from gravitas_smt.mission import mission_gtn
    from gravitas_smt.mission.generate import generate_mission

    return parse_model(to_csp(mission_gtn(generate_mission(n, seed), level)))


@pytest.mark.parametrize(("n", "seed", "level"), [(3, 2, 1), (4, 3, 1)])
def test_survey_missions_are_proven_by_the_certificate(n, seed, level):
    from gravitas_smt.api import check

    model = _survey(n, seed, level)
    got = check_model(model, model.assertions[0], timeout=120)
    assert "inductive invariant" in got.stats.search, got.stats.extra.get("certificate")
    assert (got.verdict, got.value, got.reason) == (Verdict.VALID, check(model, 0, engine="explicit").value, None)
    assert "floor" in got.stats.extra["certificate"]


@pytest.mark.slow
@pytest.mark.parametrize(("n", "seed", "level"), [(3, 1, 2), (5, 1005, 2)])
def test_survey_missions_are_proven_by_the_certificate_slow(n, seed, level):
    test_survey_missions_are_proven_by_the_certificate(n, seed, level)


@pytest.mark.parametrize("max_horizon", [0, 2])
def test_an_unproven_certificates_run_is_the_incumbent_of_check(max_horizon):
    """Every proof refused: check's loop must beat the search's run; stopped early, the answer is that run (the
    optimum here), its bound said, never a worse plan of the loop's few steps."""
    import gravitas_smt.encode.certificate as cert
    from gravitas_smt.api import check

    model = _survey(3, 2, 1)
    real = cert.MAX_PROOF_STATES
    cert.MAX_PROOF_STATES = -1
    try:
        got = check_model(model, model.assertions[0], max_horizon=max_horizon)
    finally:
        cert.MAX_PROOF_STATES = real
    assert got.verdict is Verdict.VALID and got.value == check(model, 0, engine="explicit").value
    assert got.stats.extra["incumbent"].startswith("the certificate's run")
    assert "certificate's search, not proven optimal" in got.reason
    assert replay(build_system(model, model.assertions[0].process, compiled=True), got.witness).ok


def test_a_search_stopped_early_still_hands_its_best_run_to_check():
    """The search stopped (here by MAX_STATES) after it met a goal: an unproven certificate with that run, which
    check replays and must beat, never an answer without it."""
    import gravitas_smt.encode.certificate as cert

    model = _survey(3, 2, 1)
    real = cert.MAX_STATES
    cert.MAX_STATES = 10
    try:
        c = _certificate(model)
        got = check_model(model, model.assertions[0], max_horizon=0)
    finally:
        cert.MAX_STATES = real
    assert isinstance(c, Certificate) and not c.proven and c.stats["failed"].startswith("the search stopped")
    assert got.verdict is Verdict.VALID and got.value == c.value and "certificate's search" in got.reason
    assert replay(build_system(model, model.assertions[0].process, compiled=True), got.witness).ok


def test_when_z3_gives_up_check_answers_the_certificates_run_with_why(monkeypatch):
    """Every Z3 check unknown (the proof's and the loop's): the answer is the search's run, replayed, saying
    that Z3 gave up, never INCONCLUSIVE with that run in hand nor a claim of optimality."""
    import z3

    from gravitas_smt.api import check

    model = _survey(3, 2, 1)
    expected = check(model, 0, engine="explicit").value
    monkeypatch.setattr(z3.Solver, "check", lambda self, *a: z3.unknown)
    got = check_model(model, model.assertions[0])
    monkeypatch.undo()
    assert got.verdict is Verdict.VALID and got.value == expected
    assert "certificate's search, not proven optimal (z3 gave up" in got.reason
    assert replay(build_system(model, model.assertions[0].process, compiled=True), got.witness).ok
