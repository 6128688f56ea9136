"""The potential bound of encode/cert_lp: admissible and monotone on every reachable state, proven by the
certificate where it is right, caught where it is too tight; and the certificate with it against the oracles."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.encode import cert_cases, cert_lp
from gravitas_smt.encode import certificate as cert
from gravitas_smt.encode.blocks import derive
from gravitas_smt.encode.certificate import Certificate, Mover, _moves, certify
from gravitas_smt.encode.potential import gains_bound
from gravitas_smt.gtn import to_csp
from gravitas_smt.lang.codegen import Closures, compile_expr
from tests._twins import slow_twin
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as pipeline_oracle
from tests.oracle import oracle as survey_oracle


def _parts(model):
    a = model.assertions[0]
    ts = build_system(model, a.process, compiled=True)
    goal = resolve_conditions(a.condition, model.conditions)
    obj = resolve_conditions(a.objective, model.conditions)
    return ts, derive(ts, [goal, obj], blocks=True), goal, obj, gains_bound(ts, obj, goal, a.sense or "max")


def _mission(n: int, seed: int):
    from gravitas_smt.mission.generate import generate_mission

    return generate_mission(n, seed)


def _survey_model(mission, level: int):
    from gravitas_smt.mission import mission_gtn

    return parse_model(to_csp(mission_gtn(mission, level)))


def _pipeline_model(n: int, seed: int):
    return parse_model(to_csp(family.pipeline(n, seed)))


def _reachable(bs):
    """Every reachable state of ``bs`` and its successors (``Mover``'s)."""
    move = Mover(bs)
    s0 = bs.initial()
    succ: dict = {}
    todo = [s0]
    while todo:
        s = todo.pop()
        if s in succ:
            continue
        succ[s] = [t for _, t in move(s)]
        todo.extend(t for t in succ[s] if t not in succ)
    return succ


def _best_ahead(bs, succ, goal, obj, sign) -> dict:
    """The best ``sign * v`` of a goal state reachable from each state (None: none), by a fixpoint."""
    env = bs.original.env
    is_goal, value = compile_expr(goal, env), compile_expr(obj, env)
    best = {s: (sign * int(value(s[1])) if is_goal(s[1]) else None) for s in succ}
    changed = True
    while changed:
        changed = False
        for s, ts in succ.items():
            for t in ts:
                b = best[t]
                if b is not None and (best[s] is None or b > best[s]):
                    best[s] = b
                    changed = True
    return best


CASES = [("survey", 3, 2, 1), ("survey", 4, 3, 1), ("survey", 3, 1, 2), ("pipeline", 2, 0, None),
         ("pipeline", 3, 1, None)]


def _model(kind, n, seed, level):
    return _survey_model(_mission(n, seed), level) if kind == "survey" else _pipeline_model(n, seed)


@pytest.mark.parametrize(("kind", "n", "seed", "level"), CASES)
def test_the_bound_is_admissible_and_never_grows_on_every_reachable_state(kind, n, seed, level):
    _, bs, goal, obj, gb = _parts(_model(kind, n, seed, level))
    pb = cert_lp.potential_bound(bs, gb, goal, obj)
    assert pb is not None
    succ = _reachable(bs)
    best = _best_ahead(bs, succ, goal, obj, gb.sign)
    checked = 0
    for s, ts in succ.items():
        b = pb.floor_at(s)
        if best[s] is None or b is None:
            continue
        checked += 1
        assert b >= best[s], (s, b, best[s])
        for t in ts:
            bt = pb.floor_at(t)
            assert bt is None or best[t] is None or bt <= b, (s, t)
    assert checked > 10
    assert pb.root >= best[bs.initial()]


def test_the_bound_is_tighter_than_the_knapsack_at_the_root_of_a_survey():
    _, bs, goal, obj, gb = _parts(_survey_model(_mission(6, 1), 1))
    pb = cert_lp.potential_bound(bs, gb, goal, obj)
    knap = cert._knapsack(bs, gb, goal, obj)
    s0 = bs.initial()
    assert pb.floor_at(s0) < min(gb.concrete(bs, s0), knap.floor_at(s0))


def _certify(model):
    _, bs, goal, obj, gb = _parts(model)
    return certify(bs, gb, goal, obj)


@pytest.mark.parametrize(("n", "seed", "level"), [(3, 2, 1), (5, 7, 1), (3, 1, 2)])
def test_survey_optimum_is_proven_with_the_bound_and_agrees_with_the_oracle(n, seed, level):
    m = _mission(n, seed)
    c = _certify(_survey_model(m, level))
    assert isinstance(c, Certificate) and c.proven, c
    assert c.stats["potential"] is not None
    assert c.value == survey_oracle(m, level)[1]


@settings(max_examples=2, deadline=None)  # the fast tier; 6 in the slow twin below
@given(st.integers(2, 4), st.integers(0, 10_000), st.sampled_from([1, 2]))
def test_random_surveys_agree_with_the_oracle(n, seed, level):
    m = _mission(n, seed)
    c = _certify(_survey_model(m, level))
    want = survey_oracle(m, level)[1]
    assert isinstance(c, Certificate) and c.proven and c.value == want, (c, want)


test_random_surveys_agree_with_the_oracle_many = slow_twin(
    test_random_surveys_agree_with_the_oracle, max_examples=6
)


@settings(max_examples=3, deadline=None)  # the fast tier; 6 in the slow twin below
@given(st.integers(2, 4), st.integers(0, 10_000))
def test_random_pipelines_agree_with_the_oracle(n, seed):
    c = _certify(_pipeline_model(n, seed))
    want = pipeline_oracle(family.instance(n, seed))[0]
    assert isinstance(c, Certificate) and c.proven and c.value == want, (c, want)


test_random_pipelines_agree_with_the_oracle_many = slow_twin(
    test_random_pipelines_agree_with_the_oracle, max_examples=6
)


@pytest.mark.parametrize("areas", [4, pytest.param(6, marks=pytest.mark.slow)])  # 6 areas: 2-3 s of CPU each
@pytest.mark.parametrize("wrong", ["phi", "flags", "budget"])
def test_a_too_tight_potential_is_caught(wrong, areas, monkeypatch):
    """Φ, the flags' weights or the budget's price cut: the search prunes with a bound below what runs gain,
    and Z3 refuses the invariant; the run found is real (no better than the optimum)."""
    real = cert_lp.potential_bound

    def tight(*args):
        pb = real(*args)
        if wrong == "phi":
            phi = {x: {v: val // 4 for v, val in row.items()} for x, row in pb.phi.items()}
            return cert_lp.PotentialBound(pb.gb, pb.q, pb.vcell, pb.budgets, pb.flags, pb.pos, pb.pcell, phi, pb.root)
        if wrong == "flags":
            flags = [(c, o, w // 3) for c, o, w in pb.flags]
            return cert_lp.PotentialBound(pb.gb, pb.q, pb.vcell, pb.budgets, flags, pb.pos, pb.pcell, pb.phi, pb.root)
        budgets = [(n, i, c, 0) for n, i, c, _ in pb.budgets]
        return cert_lp.PotentialBound(pb.gb, pb.q, pb.vcell, budgets, pb.flags, pb.pos, pb.pcell, pb.phi, pb.root)

    monkeypatch.setattr(cert_lp, "potential_bound", tight)
    m = _mission(areas, 1)
    want = survey_oracle(m, 1)[1]
    monkeypatch.setattr(cert, "RETRY", False)
    c = _certify(_survey_model(m, 1))
    assert isinstance(c, Certificate)
    assert c.value <= want
    assert not c.proven, c.stats
    monkeypatch.setattr(cert, "RETRY", True)  # then the search and the proof again without it
    c = _certify(_survey_model(m, 1))
    assert isinstance(c, Certificate) and c.proven and c.value == want, c.stats
    assert c.stats["potential"].startswith("not inductive")


def test_a_potential_below_the_optimum_at_the_root_is_never_proven(monkeypatch):
    """Φ lowered so far that the bound at the initial state is below the optimum: no proof."""
    real = cert_lp.potential_bound

    def low(*args):
        pb = real(*args)
        phi = {x: {v: val - 10**6 for v, val in row.items()} for x, row in pb.phi.items()}
        return cert_lp.PotentialBound(pb.gb, pb.q, pb.vcell, pb.budgets, pb.flags, pb.pos, pb.pcell, phi, pb.root)

    monkeypatch.setattr(cert_lp, "potential_bound", low)
    monkeypatch.setattr(cert, "RETRY", False)
    for model in (_survey_model(_mission(4, 3), 1), _pipeline_model(3, 1)):
        c = _certify(model)
        assert not (isinstance(c, Certificate) and c.proven), c


def test_mover_gives_the_moves_of_the_interpreter():
    _, bs, _, _, _ = _parts(_survey_model(_mission(3, 1), 2))
    closures = Closures(bs.original.env)
    move = Mover(bs)
    states = list(_reachable(bs))[:400]
    for s in states:
        assert list(move(s)) == list(_moves(bs, s)) == list(_moves(bs, s, closures))


@pytest.mark.parametrize("flag", ["POTENTIAL", "FAST_SEARCH", "BY_LOCATION", "FAULT_CASES_MERGED"])
def test_each_switch_off_proves_the_same_optimum(flag, monkeypatch):
    m = _mission(4, 3)
    monkeypatch.setattr(cert_cases if flag in ("BY_LOCATION", "FAULT_CASES_MERGED") else cert, flag, False)
    c = _certify(_survey_model(m, 1))
    assert isinstance(c, Certificate) and c.proven and c.value == survey_oracle(m, 1)[1]
    assert (c.stats["potential"] is None) == (flag == "POTENTIAL")


def test_the_hull_of_a_location_covers_its_groups():
    """``Members.hull`` is implied by every group at its location (the cases it stands for are no stronger)."""
    import z3

    from gravitas_smt.encode.cert_cases import Members
    from gravitas_smt.encode.certificate import search
    from gravitas_smt.encode.unroll import Unrolling
    from gravitas_smt.ts.resources import analyse

    ts, bs, goal, obj, gb = _parts(_survey_model(_mission(4, 3), 1))
    res = analyse(ts, goal, obj, "max").resources
    _, _, inside, _, _ = search(bs, gb, goal, obj, None, res, None, {})
    u = Unrolling(bs, stutter=False, prefix="@t:")
    lay = bs.layout
    pol = {lay[r.name].offset: r.polarity for r in res if not lay[r.name].decl.shape}
    cells = [(d.name, i) for d in lay.decls if d.name in u.written for i in range(d.size)]
    disc = [((n, i), lay[n].offset + i) for n, i in cells if lay[n].offset + i not in pol]
    rs = [((n, i), lay[n].offset + i) for n, i in cells if lay[n].offset + i in pol]
    groups: dict = {}
    for s in inside:
        key = (s[0], tuple(s[1][o] for _, o in disc))
        groups.setdefault(key, []).append(tuple(pol[o] * s[1][o] for _, o in rs))
    mem = Members(u, disc, rs, pol, groups, {}, None, {})
    for loc in {k[0] for k in groups}:
        s = z3.Solver()
        s.add(mem.any(0, [k for k in groups if k[0] == loc]), z3.Not(mem.hull(loc, 0)))
        assert s.check() == z3.unsat


@pytest.mark.parametrize(("groups", "merged"), [(0, True), (4000, True), (0, False)])
def test_the_faults_and_goal_checks_per_location_prove_and_still_catch(groups, merged, monkeypatch):
    """M's cases per location (``LOCATION_GROUPS`` 0: always; the faults' bound part and hull in one query or
    two) prove what the one query proves, and a reachable fault (the survey-like model of test_certificate) or
    an optimum claimed one too low still fails."""
    from tests.encode.test_certificate import _certificate, _drift

    monkeypatch.setattr(cert_cases, "LOCATION_GROUPS", groups)
    monkeypatch.setattr(cert_cases, "FAULT_CASES_MERGED", merged)
    m = _mission(5, 7)
    c = _certify(_survey_model(m, 1))
    assert isinstance(c, Certificate) and c.proven and c.value == survey_oracle(m, 1)[1]
    bad = _certificate(_drift(-5))
    assert isinstance(bad, Certificate) and not bad.proven and bad.stats["failed"].startswith("faults"), bad
    _, bs, goal, obj, gb = _parts(_survey_model(m, 1))
    from gravitas_smt.encode.certificate import prove, search
    from gravitas_smt.ts.resources import analyse

    res = analyse(bs.original, goal, obj, "max").resources
    succ: dict = {}
    opt, _, inside, _, _ = search(bs, gb, goal, obj, None, res, None, succ)
    ok, stats = prove(bs, gb, goal, obj, opt - 1, inside, res, None, None, succ)
    assert not ok and stats["failed"].startswith("goal"), stats


@pytest.mark.parametrize(("kind", "n", "seed", "level"), CASES[:3] + CASES[4:])
def test_a_potential_made_least_at_any_reachable_state_is_admissible(kind, n, seed, level):
    """The search's refreshed bounds (the LP made least at a state it meets) are as admissible as the first."""
    import random

    _, bs, goal, obj, gb = _parts(_model(kind, n, seed, level))
    succ = _reachable(bs)
    best = _best_ahead(bs, succ, goal, obj, gb.sign)
    rnd = random.Random(seed)
    for at in rnd.sample(sorted(succ), 3):
        pb = cert_lp.potential_bound(bs, gb, goal, obj, state=at)
        if pb is None:
            continue
        for s, ts in succ.items():
            b = pb.floor_at(s)
            if best[s] is not None and b is not None:
                assert b >= best[s], (at, s, b, best[s])
                assert all(pb.floor_at(t) is None or best[t] is None or pb.floor_at(t) <= b for t in ts)


@pytest.mark.parametrize(("n", "seed", "level"), [(5, 7, 1), pytest.param(4, 3, 2, marks=pytest.mark.slow)])
def test_the_search_refreshing_its_potential_at_every_state_proves_the_oracles_optimum(n, seed, level, monkeypatch):
    monkeypatch.setattr(cert, "REFRESH", 1)
    monkeypatch.setattr(cert, "MAX_REFRESH", 12)
    m = _mission(n, seed)
    c = _certify(_survey_model(m, level))
    assert isinstance(c, Certificate) and c.proven and c.value == survey_oracle(m, level)[1], c
    assert "12 made least" in c.stats["potential"] or c.stats["expanded"] < 12


def test_the_case_studys_potential_is_not_inductive_and_the_retry_proves_it():
    """examples/missions/case-study.json at Level 2: the arcs analysis rules out a position at a location by
    projections the invariant's base does not have, so Z3 refuses the potential there; the retry without it
    proves the optimum the explicit engine finds."""
    from pathlib import Path

    from gravitas_smt.api import check
    from gravitas_smt.mission.spec import load_mission

    root = Path(__file__).resolve().parents[2]
    model = _survey_model(load_mission(root / "examples" / "missions" / "case-study.json"), 2)
    c = _certify(model)
    assert isinstance(c, Certificate) and c.proven, c
    assert c.value == check(model, 0, engine="explicit").value


@pytest.mark.parametrize("switch", ["EARLY_CUT", "DOMINANCE_FIRST"])
@pytest.mark.parametrize(("kind", "n", "seed", "level"),
                         [("survey", 5, 7, 1), ("survey", 4, 3, 2), ("pipeline", 3, 1, None)])
def test_the_early_cut_gives_the_same_search(kind, n, seed, level, switch, monkeypatch):
    """``EARLY_CUT`` (a successor's bounds only until one cuts it) and ``DOMINANCE_FIRST`` (a dominated successor
    dropped before its bounds) expand the same states, in the same order, to the same optimum and run as the least
    of all its bounds, then the dominance test, does."""
    from gravitas_smt.encode.cert_lp import potential_bound
    from gravitas_smt.encode.certificate import best_first

    _, bs, goal, obj, gb = _parts(_model(kind, n, seed, level))

    def run():
        extra = [pb] if (pb := potential_bound(bs, gb, goal, obj)) is not None else []
        succ: dict = {}
        found, _, _ = best_first(bs, gb, goal, obj, None, successors=succ, integral=True, extra=extra,
                                 refresh=lambda st: potential_bound(bs, gb, goal, obj, state=st))
        return found, succ, len(extra)

    monkeypatch.setattr(cert, "REFRESH", 8)
    on = run()
    monkeypatch.setattr(cert, switch, False)
    off = run()
    assert on[0][:2] == off[0][:2] and on[0][2] == off[0][2] and on[0][3:] == off[0][3:]
    assert list(on[1]) == list(off[1]) and on[2] == off[2]
