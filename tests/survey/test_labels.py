"""The label-setting engine: the oracle's optimum, the other engines', an admissible bound, the time limit, the CLI."""

from __future__ import annotations

import dataclasses
import json

import pytest
from conftest import EXAMPLES
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt import planning
from gravitas_smt.cli import main
from gravitas_smt.deadline import Deadline
from gravitas_smt.mission import generate_mission, load_mission
from gravitas_smt.mission.tables import START
from gravitas_smt.mission.validate import model_system
from gravitas_smt.result import Status
from gravitas_smt.survey import labels
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.labels import NO, LabelSearch, plan_labels
from gravitas_smt.survey.walk_bound import WalkBound

TINY = EXAMPLES / "missions" / "tiny.json"


def _agree(m, level: int, others: tuple[str, ...] = ()) -> None:
    status, value, _ = oracle(m, level)
    r = planning.plan(m, level, engine="labels")  # replayed on the model, or it raises
    assert (r.status.value, r.lambda_) == (status, value), (m.name, level)
    for e in others:
        o = planning.plan(m, level, engine=e)
        assert (o.status, o.lambda_) == (r.status, r.lambda_), (e, m.name, level)


def _cases(level: int, seeds: range, sizes: tuple[int, ...]) -> list[tuple[int, int]]:
    return [(s, sizes[s % len(sizes)]) for s in seeds]


@pytest.mark.parametrize("seed,n", _cases(1, range(0, 24), (1, 2, 3, 4, 5)))
def test_level1_equals_the_oracle(seed, n):
    _agree(random_mission(seed, n), 1)


@pytest.mark.parametrize(
    "seed,n",
    [pytest.param(*c, marks=pytest.mark.slow) if c == (104, 3) else c for c in _cases(2, range(100, 118), (1, 2, 3))],
)
def test_level2_equals_the_oracle(seed, n):
    _agree(random_mission(seed, n), 2)


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_agrees_with_smt_maxsat_and_explicit(seed):
    m = random_mission(500 + seed, 1 + seed % 2)
    _agree(m, 1, ("smt", "maxsat", "explicit"))
    _agree(m, 2, ("smt", "explicit"))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_agrees_with_smt_maxsat_and_explicit_on_three_areas(seed):
    m = random_mission(600 + seed, 3)
    _agree(m, 1, ("smt", "maxsat", "explicit"))
    _agree(m, 2, ("smt", "explicit"))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
def test_agrees_with_smt_and_maxsat_on_generated_missions(seed):
    m = generate_mission(4, 40 + seed)  # the benchmarks' family
    for level in (1, 2):
        r = planning.plan(m, level, engine="labels")
        assert r.status is Status.OPTIMAL
        for e in ("smt", "maxsat"):
            assert planning.plan(m, level, engine=e).lambda_ == r.lambda_, (e, level)


@pytest.mark.slow
@pytest.mark.parametrize("level,n", [(1, 6), (1, 7), (2, 4), (2, 5)])  # the oracle's own time grows fast
def test_many_random_missions_equal_the_oracle(level, n):
    for seed in range(1000, 1040):
        _agree(random_mission(seed, n), level)


@pytest.mark.slow
@pytest.mark.parametrize("n", [6, 8, 10])
def test_generated_missions_agree_with_maxsat_and_explicit(n):
    for seed in range(3):
        m = generate_mission(n, 70 + seed)
        _agree(m, 1, ("maxsat",) if n <= 8 else ())
        _agree(m, 2, ("explicit",) if n <= 6 else ())


def test_pruning_rules_off_give_the_same_optimum():
    for seed in range(200, 204):
        m = random_mission(seed, 3)
        for level in (1, 2):
            want = plan_labels(m, level)
            for bound in (True, False):
                for dominance in (True, False):
                    r = plan_labels(m, level, bound=bound, dominance=dominance)
                    assert (r.status, r.lambda_) == (want.status, want.lambda_)


# ---------------------------------------------------------------- the bound is admissible


def _labels(s: LabelSearch):
    """Every label of the search without pruning: (surveyed bits, position, energy, Λ, the point before
    the position (None at the start), best Λ of a completion)."""
    out = []

    def go(done, p, used, lam, before):
        best = NO
        if done & s.critical == s.critical:
            end = s.ending(p, used)
            if end is not None:
                best = lam + end[0]
        for b, _n, q, de, dl in s.moves[p]:
            if not done & b and used + de <= s.energy:
                best = max(best, go(done | b, q, used + de, lam + dl, p))
        out.append((done, p, used, lam, before, best))
        return best

    go(0, START, 0, 0, None)
    return out


def _violations(s: LabelSearch, upper) -> list:
    """The labels whose bound (``upper(done, q, used, lam, before)``) is below the best plan that extends them."""
    return [lab for lab in _labels(s) if lab[5] != NO and upper(*lab[:5]) < lab[5]]


def _knapsack(upper):
    return lambda done, q, used, lam, before: upper(done, q, used, lam)


def searches(seeds=range(300, 320), n: int = 3):
    """``(mission, level, search)`` of random missions with ``n`` areas (every third with a critical area), at both
    levels, where the label search is not impossible from the start."""
    for seed in seeds:
        m = random_mission(seed, n)
        if seed % 3 == 0:  # a critical area
            m = m.replace(areas=tuple(dataclasses.replace(a, critical=k == 0) for k, a in enumerate(m.areas)))
        for level in (1, 2):
            s = LabelSearch(decision_problem(m, level))
            if not s.impossible:
                yield m, level, s


def test_the_bound_is_never_below_the_best_completion():
    n = 0
    for _, _, s in searches():
        assert not _violations(s, _knapsack(s.upper))
        n += 1
    assert n >= 25


def _dearest_way_in(s: LabelSearch):
    """A wrong bound: each area weighed with its dearest way in (a leg a plan may not take) instead of its cheapest."""
    dearest: dict[int, int] = {}
    for row in s.moves.values():
        for b, _n, _q, de, _dl in row:
            dearest[b] = max(dearest.get(b, de), de)
    free = sorted(((b, g, dearest[b]) for b, g, _ in s.free), key=lambda t: -t[1] / max(t[2], 1))

    def upper(done, q, used, lam):
        saved, s.free = s.free, free
        try:
            return s.upper(done, q, used, lam)
        finally:
            s.free = saved

    return upper


def _ignores_the_rendezvous(s: LabelSearch):
    """A wrong bound: the rendezvous reward left out."""
    return lambda done, q, used, lam: s.upper(done, q, used, lam) - s.end_gain


def test_a_wrong_bound_is_caught():
    # the admissibility check above finds a label each wrong bound cuts below its best completion ...
    caught = {"way in": 0, "rendezvous": 0}
    wrong_optimum = 0
    for m, level, s in searches():
        caught["way in"] += bool(_violations(s, _knapsack(_dearest_way_in(s))))
        bad = _ignores_the_rendezvous(s)
        if _violations(s, _knapsack(bad)):
            caught["rendezvous"] += 1
            # ... and the search with it may then prove a wrong optimum, which the oracle refutes
            out = s.run(Deadline(None), bound_fn=bad)
            wrong_optimum += out.lambda_ != oracle(m, level)[1]
    assert caught["way in"] and caught["rendezvous"], caught
    assert wrong_optimum


def _child_upper(s: LabelSearch, items_of=None):
    """A label's bound by :meth:`LabelSearch.child_upper`, with the items of its parent's set (its set less the
    area it surveyed last; ``items_of(parent set, own set)``: other items, to test a wrong one)."""
    def upper(done, q, used, lam, before):
        if before is None:  # the start: no parent
            return -NO
        b = s.bit[s.prob.owner[q]]
        parent = done & ~b
        items = s.shared(parent) if items_of is None else items_of(parent, done)
        return s.child_upper(items, b, used, lam)

    return upper


def test_the_child_bound_is_never_below_the_best_completion_nor_above_the_knapsack():
    n = 0
    for _, _, s in searches():
        child = _child_upper(s)
        assert not _violations(s, child)
        assert all(child(*lab[:5]) <= s.upper(*lab[:4]) for lab in _labels(s) if lab[4] is not None)
        n += 1
    assert n >= 25


def test_the_child_bound_with_the_own_set_as_sources_is_caught():
    # the items of the label's own set: a way in from its own position (the area surveyed last) left out
    caught = 0
    for _, _, s in searches():
        caught += bool(_violations(s, _child_upper(s, lambda parent, done, s=s: s.shared(done))))
    assert caught


def test_derived_items_equal_the_items_built_afresh():
    n = 0
    for _, _, s in searches(range(300, 312), 4):
        bits = sorted(s.bit.values())
        for k in range(1 << len(bits)):
            done = sum(b for i, b in enumerate(bits) if k >> i & 1)
            for b in bits:
                if not done & b:
                    assert s.derived(s.shared(done), b, done | b) == s.shared(done | b)
                    n += 1
    assert n >= 300


@pytest.mark.parametrize("level", [1, 2])
def test_with_the_child_bound_from_the_start_equals_the_oracle(monkeypatch, level):
    _always_walk(monkeypatch)
    monkeypatch.setattr(labels, "SHARED_AFTER", 0)
    used = 0
    for seed in range(420, 428):
        m = random_mission(seed, 2 + seed % 3)
        if seed % 2:
            m = m.replace(areas=tuple(dataclasses.replace(a, critical=k == 0) for k, a in enumerate(m.areas)))
        r = plan_labels(m, level)
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)
        used += "child bound" in r.stats.search
    assert used


@pytest.mark.slow
@pytest.mark.parametrize("level,n", [(1, 5), (1, 6), (2, 3), (2, 4)])
def test_with_the_child_bound_many_missions_equal_the_oracle(monkeypatch, level, n):
    monkeypatch.setattr(labels, "SHARED_AFTER", 0)
    for seed in range(2100, 2125):
        m = random_mission(seed, n)
        r = planning.plan(m, level, engine="labels")
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)


def _walk_searches():
    """The searches of :func:`searches` that have a move (without one there is no walk table)."""
    for m, level, s in searches():
        if any(s.moves.values()):
            yield m, level, s


def _walk(s: LabelSearch, lower: int | None) -> WalkBound:
    wb = WalkBound(s, buckets=40)
    assert wb.ok
    wb.optimise(lower)
    return wb


def _walk_upper(wb: WalkBound):
    def upper(done, q, used, lam, before):
        pi_done = sum(pi for b, pi in wb.pi_bit.items() if done & b)
        return wb.upper(pi_done, q, used, lam, before)

    return upper


def test_the_walk_bound_is_never_below_the_best_completion():
    n = 0
    for m, level, s in _walk_searches():
        for lower in (None, oracle(m, level)[1]):  # the penalties with and without subgradient steps
            wb = _walk(s, lower)
            assert not _violations(s, _walk_upper(wb))
            n += 1
    assert n >= 40


def test_a_wrong_walk_bound_is_caught():
    # moves rounded up to whole buckets instead of down: a continuation may then not fit
    caught = 0
    for m, level, s in _walk_searches():
        wb = WalkBound(s, buckets=40)
        wb.cost = -(-wb.energies // wb.step)
        wb.cmin = int(wb.cost.min())
        wb.optimise(oracle(m, level)[1])
        caught += bool(_violations(s, _walk_upper(wb)))
    assert caught


def test_a_wrong_two_cycle_rule_is_caught():
    # the walk forbidden to start with an area not yet surveyed (not the one before the position)
    caught = 0
    for m, level, s in _walk_searches():
        wb = _walk(s, oracle(m, level)[1])
        point_of = {s.bit[o.area]: o.exit for o in s.prob.options}
        right = _walk_upper(wb)

        def wrong(done, q, used, lam, before, point_of=point_of, right=right):
            others = [p for b, p in sorted(point_of.items()) if not done & b and p != q]
            return right(done, q, used, lam, others[0] if others else before)

        caught += bool(_violations(s, wrong))
    assert caught


def _always_walk(monkeypatch):
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)  # the walk stage runs on every mission


@pytest.mark.parametrize("level", [1, 2])
def test_with_the_walk_stage_equals_the_oracle(monkeypatch, level):
    _always_walk(monkeypatch)
    for seed in range(400, 406):
        m = random_mission(seed, 2 + seed % 2)
        r = plan_labels(m, level)
        assert "walk bound" in r.stats.search or r.stats.extra["walk_root_bound"] is None
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)


@pytest.mark.slow
@pytest.mark.parametrize("level,n", [(1, 5), (1, 6), (2, 3), (2, 4)])
def test_with_the_walk_stage_many_missions_equal_the_oracle(monkeypatch, level, n):
    _always_walk(monkeypatch)
    for seed in range(2000, 2030):
        m = random_mission(seed, n)
        r = planning.plan(m, level, engine="labels")
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)


@pytest.mark.slow
def test_with_the_walk_stage_generated_missions_agree_with_maxsat(monkeypatch):
    _always_walk(monkeypatch)
    for seed in range(3):
        m = generate_mission(7, 90 + seed)
        for level in (1, 2):
            want = planning.plan(m, level, engine="maxsat" if level == 1 else "explicit")
            assert planning.plan(m, level, engine="labels").lambda_ == want.lambda_, (seed, level)


# ---------------------------------------------------------------- limits, infeasibility, the CLI


def test_the_time_limit_stops_the_search():
    m = generate_mission(20, 2)  # a search of ~0.3 s: six times the limit
    model_system(m, 1)  # built (and cached) first: the limit then falls in the engine's stages, not in the build
    r = planning.plan(m, 1, engine="labels", timeout=0.05)
    assert r.status in (Status.FEASIBLE, Status.UNKNOWN)
    assert "time limit of 0.05 s" in r.reason
    if r.plan is not None:
        assert "optimality not proven" in r.reason and r.lambda_ is not None
    out = LabelSearch(decision_problem(m, 1)).run(Deadline(0.0))
    assert not out.proven


def test_an_unreachable_critical_area_is_infeasible():
    from gravitas_smt.mission.spec import Area, Mission

    m = Mission((0, 0), (10, 0), 100, (Area("A", (500, 500), 50, 50, 99, critical=True),))
    for level in (1, 2):
        r = planning.plan(m, level, engine="labels")
        assert r.status is Status.INFEASIBLE and r.plan is None and "label search" in r.reason


def test_cli_json_has_the_shape_of_the_other_engines(capsys):
    reports = {}
    for engine in ("labels", "smt"):
        assert main(["plan", str(TINY), "--level", "2", "--engine", engine, "--format", "json"]) == 0
        reports[engine] = json.loads(capsys.readouterr().out)
    a, b = reports["labels"], reports["smt"]
    assert set(a) == set(b) and a["engine"] == "labels" and a["status"] == "optimal"
    assert (a["lambda"], a["energy_used"]) == (b["lambda"], b["energy_used"])
    assert a["stats"]["engine_cpu_seconds"] >= 0 and a["stats"]["states"] > 0


@pytest.mark.parametrize("name,level", [
    ("case-study", 1), ("tiny", 1), ("tiny", 2), ("two-areas-tight", 1), ("two-areas-tight", 2), ("hazards", 1),
    pytest.param("case-study", 2, marks=pytest.mark.slow), pytest.param("hazards", 2, marks=pytest.mark.slow),
])
def test_bundled_missions(name, level):
    _agree(load_mission(EXAMPLES / "missions" / f"{name}.json"), level)
