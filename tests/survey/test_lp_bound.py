"""The LP bound of the label search: admissible on every path, under fixings, and wrong variants are caught."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mission.random_missions import random_mission
from oracle import oracle

from gravitas_smt import planning
from gravitas_smt.deadline import NEVER
from gravitas_smt.mission.generate import generate_mission
from gravitas_smt.mission.tables import START
from gravitas_smt.survey import labels, lp_bound
from gravitas_smt.survey.labels import NO, LabelSearch
from gravitas_smt.survey.lp_bound import LPBound
from survey.test_labels import searches


def _paths(s: LabelSearch):
    """Every label of the search as a path, without pruning: (moves as (point, option), surveyed bits, position,
    best Λ of a plan that extends it (``NO``: none))."""
    out = []

    def go(path, done, p, used, lam):
        best = NO
        if done & s.critical == s.critical:
            end = s.ending(p, used)
            if end is not None:
                best = lam + end[0]
        for b, n, q, de, dl in s.moves[p]:
            if not done & b and used + de <= s.energy:
                best = max(best, go([*path, (p, n, b)], done | b, q, used + de, lam + dl))
        out.append((path, done, p, best))
        return best

    go([], 0, START, 0, 0)
    return out


def _solved(s: LabelSearch) -> LPBound | None:
    """The solved LP of ``s``; ``None`` when it fails, which it may only where no plan exists."""
    lp = LPBound(s)
    lp.solve()
    if not lp.ok:
        assert _best_of(s, lambda done: True) == NO
        return None
    return lp


def _violations(s: LabelSearch, lp: LPBound, child: bool = True) -> list:
    """The paths whose LP bounds (the path bound, and the child bound from the parent's set) are below the best plan
    that extends them."""
    left, derive = lp.left_of(s)
    bad = []
    for path, done, q, best in _paths(s):
        if best == NO:
            continue
        paid = sum(lp.pen[lp.col[(p, n)]] for p, n, _ in path)
        bounds = [lp.value - paid - lp.tail[q]]
        if child and path:
            parent = done & ~path[-1][2]
            total, ms = left(parent)[:2]
            bounds.append(lp.value - paid - (total - ms[path[-1][2].bit_length() - 1]))
        if min(bounds) + labels.LP_MARGIN < best:
            bad.append((path, best, bounds))
    return bad


def test_the_lp_bounds_are_never_below_the_best_completion():
    n = 0
    for m, level, s in searches():
        lp = _solved(s)
        if lp is not None:
            assert not _violations(s, lp), (m.name, level)
            n += 1
    assert n >= 25


def test_derived_child_items_equal_the_items_built_afresh():
    for _, _, s in searches(range(300, 310)):
        lp = _solved(s)
        if lp is None:
            continue
        left, derive = lp.left_of(s)
        for path, done, _q, _best in _paths(s):
            if path:
                c = path[-1][2]
                got, want = derive(left(done & ~c), c, done), left(done)
                assert got[1:] == want[1:] and math.isclose(got[0], want[0], abs_tol=1e-9)


def _wrong_cuts(self, inside: np.ndarray, ks: np.ndarray) -> None:
    """Wrong subtour cuts: ``in(S) >= 2 y_k`` (a plan enters ``S`` once)."""
    nm = self.nmoves
    dst, src = self.dst_node[:nm], self.src_node[:nm]
    for mask, k in zip(inside, ks, strict=True):
        row = 2.0 * (dst == k) - (mask[dst] & ~mask[src])
        self.cut_rows.append(np.r_[row, np.zeros(self.nv - nm)])
        self.cuts += 1


def test_wrong_lp_bounds_are_caught(monkeypatch):
    caught_cut = caught_dearest = 0
    for _, _, s in searches():
        # the child bound with each area's dearest way in instead of its least
        lp = _solved(s)
        if lp is None:
            continue
        left, derive = lp.left_of(s)

        def dearest(done, left=left):
            total, ms, *rest = left(done)
            return total + sum(m for m in ms if m != math.inf), ms, *rest

        lp.left_of = lambda s, dearest=dearest, derive=derive: (dearest, derive)
        caught_dearest += bool(_violations(s, lp))
    monkeypatch.setattr(LPBound, "_cuts", _wrong_cuts)
    for _, _, s in searches():
        lp = LPBound(s)
        lp.solve()
        caught_cut += lp.ok and bool(_violations(s, lp, child=False))
    assert caught_cut and caught_dearest


def _best_of(s: LabelSearch, want) -> int:
    best = NO

    def go(done, p, used, lam):
        nonlocal best
        if done & s.critical == s.critical and want(done):
            end = s.ending(p, used)
            if end is not None:
                best = max(best, lam + end[0])
        for b, _n, q, de, dl in s.moves[p]:
            if not done & b and used + de <= s.energy:
                go(done | b, q, used + de, lam + dl)

    go(0, START, 0, 0)
    return best


def test_the_lp_with_an_area_fixed_bounds_the_plans_with_it_fixed():
    n = 0
    for _, _, s in searches(range(300, 312), n=4):
        lp = _solved(s)
        if lp is None:
            continue
        for b in s.bit.values():
            for value in (0, 1):
                fixed = lp.fixing(b, value)
                fixed.solve()
                best = _best_of(s, lambda done, b=b, value=value: bool(done & b) == bool(value))
                if fixed.ok and best != NO:
                    assert fixed.value + labels.LP_MARGIN >= best
                    n += 1
    assert n >= 40


def test_fixed_moves_keep_every_better_plan():
    for m, level, s in searches(range(300, 312), n=4):
        lp = _solved(s)
        opt = oracle(m, level)[1]
        if lp is None or opt is None:
            continue
        keep = lp.fixed(opt - 1, labels.LP_MARGIN)  # a plan better than opt - 1: the optimum itself
        kept = s.restricted(keep)
        assert _best_of(kept, lambda done: True) == opt, (m.name, level)


@pytest.mark.parametrize("level", [1, 2])
def test_with_the_lp_from_the_first_round_equals_the_oracle(monkeypatch, level):
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)
    monkeypatch.setattr(labels, "LP_ROUND", 0)
    monkeypatch.setattr(labels, "NODE_LP_ROUND", 0)  # Level 1: node LPs from the first round too
    used = 0
    for seed in range(500, 530):
        m = random_mission(seed, 2 + seed % (4 if level == 1 else 3))
        r = planning.plan(m, level, engine="labels")  # replayed on the model, or it raises
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)
        used += "LP bound" in r.stats.search
    assert used >= 10


def _lp_from_the_first_round_equals_the_oracle(monkeypatch, level, n, seeds, **options):
    """The labels engine with the LP (and node LPs) from its first round, against the oracle on random missions."""
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)
    monkeypatch.setattr(labels, "LP_ROUND", 0)
    monkeypatch.setattr(labels, "NODE_LP_ROUND", 0)
    for seed in seeds:
        m = random_mission(seed, n)
        r = planning.plan(m, level, engine="labels", **options)
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)


@pytest.mark.slow
@pytest.mark.parametrize("level,n", [(1, 5), (1, 6), (2, 3), (2, 4)])
def test_with_the_lp_many_missions_equal_the_oracle(monkeypatch, level, n):
    _lp_from_the_first_round_equals_the_oracle(monkeypatch, level, n, range(2200, 2230))


def _node_violations(s: LabelSearch, lp: LPBound, depth: int = 2) -> tuple[int, list]:
    """For every path of at most ``depth`` moves, the node LP with it fixed (:meth:`LPBound.node`): the paths that
    extend it (it too) whose node bounds (path, child from the parent's set, the moves :meth:`LPBound.open_moves`
    keeps) are below the best plan extending them; and how many node LPs were checked."""
    paths = _paths(s)
    bad, checked = [], 0
    for prefix, pdone, pq, pbest in paths:
        if not prefix or len(prefix) > depth or pbest == NO:
            continue
        nlp = lp.node([lp.col[(p, n)] for p, n, _ in prefix], pdone)
        if nlp is None:
            continue
        checked += 1
        left, _derive = nlp.left_of(s, pdone)
        ok = nlp.open_moves(pq, pdone, pbest - labels.LP_MARGIN)
        k = len(prefix)
        for path, done, q, best in paths:
            if best == NO or len(path) < k or path[:k] != prefix:
                continue
            rest = path[k:]
            paid = sum(nlp.pen[nlp.col[(p, n)]] for p, n, _ in rest)
            bounds = [nlp.value - paid - nlp.tail[q]]
            if rest:
                parent = done & ~rest[-1][2]
                total, ms = left(parent)[:2]
                bounds.append(nlp.value - paid - (total - ms[rest[-1][2].bit_length() - 1]))
            if min(bounds) + labels.LP_MARGIN < best:
                bad.append((prefix, path, best, bounds))
        # the best plan through the prefix takes only kept moves after it
        if _best_through(s, prefix, pdone, pq, lambda p, n: ok[nlp.col[(p, n)]]) != pbest:
            bad.append((prefix, "open_moves dropped the best plan", pbest))
    return checked, bad


def _best_through(s: LabelSearch, prefix, done0: int, q0: int, keep) -> int:
    """The best Λ of a plan that extends ``prefix`` (at ``q0``, set ``done0``) with moves ``keep`` allows."""
    lam0 = used0 = 0
    for p, n, _ in prefix:
        m = next(m for m in s.moves[p] if m[1] == n)
        used0, lam0 = used0 + m[3], lam0 + m[4]
    best = NO

    def go(done, p, used, lam):
        nonlocal best
        if done & s.critical == s.critical:
            end = s.ending(p, used)
            if end is not None:
                best = max(best, lam + end[0])
        for b, n, q, de, dl in s.moves[p]:
            if not done & b and used + de <= s.energy and keep(p, n):
                go(done | b, q, used + de, lam + dl)

    go(done0, q0, used0, lam0)
    return best


def _split(fast, slow):
    """Seed sets for a test's two tiers: ``fast`` a few cheap seeds that meet the test's counts on their own, ``slow``
    the test's former range (its Level 2 searches of a few hundred node LPs take seconds each), in the slow tier."""
    return pytest.mark.parametrize("seeds", [pytest.param(tuple(fast), id="fast"),
                                             pytest.param(slow, id="all", marks=pytest.mark.slow)])


@_split((303, 307, 308, 309), range(300, 306))
def test_node_lps_bound_every_plan_through_their_path(seeds):
    checked = 0
    for _, _, s in searches(seeds, n=4):
        lp = _solved(s)
        if lp is not None:
            n, bad = _node_violations(s, lp)
            assert not bad, bad[:3]
            checked += n
    assert checked >= 50


def test_a_node_bound_without_the_paths_reduced_costs_is_caught(monkeypatch):
    """A node's Z that leaves out the fixed columns' ``r`` (as if the path were free and paid nothing) must fail."""
    real = LPBound._duals

    def wrong(self, row_dual, fixed=()):
        z, pen, u = real(self, row_dual, fixed)
        if len(fixed):
            r = self.reduced(np.where(np.arange(len(u)) >= self.a_eq.shape[0], np.maximum(0.0, -np.asarray(row_dual)),
                                      -np.asarray(row_dual)))
            z -= float(r[np.asarray(fixed)].sum())
        return z, pen, u

    monkeypatch.setattr(LPBound, "_duals", wrong)
    caught = 0
    for _, _, s in searches(range(300, 306), n=4):
        lp = _solved(s)
        if lp is not None:
            caught += bool(_node_violations(s, lp, depth=1)[1])
    assert caught


@pytest.mark.parametrize("level", [1, 2])
def test_with_node_lps_from_the_first_round_equals_the_oracle(monkeypatch, level):
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)
    monkeypatch.setattr(labels, "LP_ROUND", 0)
    monkeypatch.setattr(labels, "NODE_LP_ROUND", 0)
    used = 0
    for seed in range(700, 730 if level == 1 else 715):
        m = random_mission(seed, 3 + seed % (3 if level == 1 else 2))
        r = planning.plan(m, level, engine="labels", node_depth=8, node_energy=0.0)  # Level 2 too; replayed
        assert (r.status.value, r.lambda_) == oracle(m, level)[:2], (seed, level)
        used += "LP bound" in r.stats.search
    assert used >= 5


@pytest.mark.slow
@pytest.mark.parametrize("level,n", [(1, 6), (1, 7), (2, 4)])
def test_with_node_lps_many_missions_equal_the_oracle(monkeypatch, level, n):
    _lp_from_the_first_round_equals_the_oracle(monkeypatch, level, n, range(2400, 2430), node_depth=8, node_energy=0.0)


@pytest.mark.slow
def test_node_lps_bound_every_plan_through_their_path_many():
    for _, _, s in searches(range(1300, 1306), n=4):
        lp = _solved(s)
        if lp is not None:
            assert not _node_violations(s, lp, depth=3)[1]


def test_an_area_fixed_in_place_bounds_the_plans_with_it_fixed_and_unfixing_restores_the_lp():
    n = 0
    for _, _, s in searches(range(300, 310), n=4):
        lp = _solved(s)
        if lp is None:
            continue
        z0 = lp.value
        for b in s.bit.values():
            if lp.area_row(b) is None:  # critical: its row is an equality already
                continue
            for value in (0, 1):
                lp.fix_area(b, value)
                lp.solve(rounds=2)
                best = _best_of(s, lambda done, b=b, value=value: bool(done & b) == bool(value))
                if lp.ok and best != NO:
                    assert lp.value + labels.LP_MARGIN >= best
                    n += 1
                lp.fix_area(b, None)
        lp.solve()
        assert lp.ok and lp.value <= z0 + 1e-6  # the same LP, with the probes' cuts: no weaker
    assert n >= 40


def test_an_area_fixed_in_place_with_a_wrong_sign_is_caught(monkeypatch):
    """An area fixed in (its row ``= 1`` in the solver) whose bound is computed as if the row read ``<= 0`` (right-hand
    side 0, the dual clipped) must fail somewhere."""
    real = LPBound.fix_area

    def wrong(self, b, value):
        real(self, b, value)
        if value == 1:
            self.area_fix = {**self.area_fix, self.area_row(b): 0.0}

    monkeypatch.setattr(LPBound, "fix_area", wrong)
    caught = 0
    for _, _, s in searches(range(300, 310), n=4):
        lp = _solved(s)
        if lp is None:
            continue
        for b in s.bit.values():
            if lp.area_row(b) is None:
                continue
            lp.fix_area(b, 1)
            lp.solve(rounds=2)
            best = _best_of(s, lambda done, b=b: bool(done & b))
            caught += lp.ok and best != NO and lp.value + labels.LP_MARGIN < best
            lp.fix_area(b, None)
    assert caught


def _dropped(s: LabelSearch) -> tuple[LPBound | None, int]:
    """The solved LP of ``s`` with its slack cuts dropped (:meth:`LPBound.drop_slack_cuts`), and how many."""
    lp = _solved(s)
    if lp is None:
        return None, 0
    z0, pen0 = lp.value, lp.pen.copy()
    k = lp.drop_slack_cuts()
    assert lp._h.getNumRow() == lp.a_eq.shape[0] + lp.base_ub.shape[0] + len(lp.cut_rows)
    sol = lp._run()  # from the basis kept: the duals of the rows left give the same Z
    z, pen, _u = lp._duals(sol.row_dual)
    assert math.isclose(z, z0, abs_tol=1e-6) and np.allclose(pen, pen0, atol=1e-6)
    return lp, k


@_split((303, 309), range(300, 312))
def test_node_lps_without_the_slack_cuts_bound_every_plan_through_their_path(seeds):
    checked = dropped = 0
    for _, _, s in searches(seeds, n=4):
        lp, k = _dropped(s)
        if lp is not None:
            dropped += k
            n, bad = _node_violations(s, lp)
            assert not bad, bad[:3]
            checked += n
    assert checked >= 50 and dropped > 0


def test_a_node_below_what_is_needed_has_no_tails_and_otherwise_the_same_bounds():
    seen_below = seen_above = 0
    for _, _, s in searches(range(300, 306), n=4):
        lp = _solved(s)
        if lp is None:
            continue
        for path, done, _q, _best in _paths(s):
            if not 0 < len(path) <= 2:
                continue
            cols = [lp.col[(p, n)] for p, n, _ in path]
            full = lp.node(cols, done)
            if full is None:
                continue
            below = lp.node(cols, done, need=full.value + 1.0)
            above = lp.node(cols, done, need=full.value - 1.0)
            assert below.tail is None and math.isclose(below.value, full.value, abs_tol=1e-6)
            assert above.tail == full.tail and math.isclose(above.value, full.value, abs_tol=1e-6)
            seen_below, seen_above = seen_below + 1, seen_above + 1
    assert seen_below >= 20


def _trials_equal_the_oracle(monkeypatch, seeds, n, resume: bool = True, count: str = "node_trials_stopped") -> int:
    """The engine with node LPs after trials of 3 labels from the root (most trials stopped: with ``resume`` their
    root's node LP takes over the rest of the subtree, else their labels are taken out of the fronts and the subtree
    is searched again) against the oracle at Level 1; returns how many trials were stopped (``count``: the sum of
    that entry of the stats' extra instead)."""
    monkeypatch.setattr(labels, "TRIAL_RESUME", resume)
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)
    monkeypatch.setattr(labels, "NODE_LP_ROUND", 0)
    monkeypatch.setattr(labels, "NODE_SURE", 0)
    monkeypatch.setattr(labels, "NODE_TRIAL", 3)
    monkeypatch.setattr(labels, "TRIAL_RATE_AFTER", 10**9)  # trials to the end
    stopped = 0
    for seed in seeds:
        m = generate_mission(n, seed)  # the random missions' searches are too small for trials
        r = planning.plan(m, 1, engine="labels", node_depth=8, node_energy=0.0)
        assert (r.status.value, r.lambda_) == oracle(m, 1)[:2], seed
        stopped += r.stats.extra[count]
    return stopped


@pytest.mark.parametrize("resume", [True, False])
def test_node_lps_after_trials_equal_the_oracle(monkeypatch, resume):
    assert _trials_equal_the_oracle(monkeypatch, range(740, 760), 7, resume) >= 20


@pytest.mark.slow
@pytest.mark.parametrize("n", [8, 9])
@pytest.mark.parametrize("resume", [True, False])
def test_node_lps_after_trials_many_missions_equal_the_oracle(monkeypatch, n, resume):
    assert _trials_equal_the_oracle(monkeypatch, range(2500, 2530), n, resume) >= 20


def test_a_stopped_trial_whose_labels_stay_in_the_fronts_is_caught(monkeypatch):
    """In the re-search mode a stopped trial's labels left in the dominance fronts drop their own copies when the
    subtree is searched again: some optimum must be missed."""
    monkeypatch.setattr(labels, "_forget", lambda fronts, added: None)
    with pytest.raises(AssertionError):
        _trials_equal_the_oracle(monkeypatch, range(740, 760), 7, resume=False)


def test_a_node_lp_taking_over_frames_above_its_subtree_is_caught(monkeypatch):
    """With :data:`labels.TRIAL_RESUME` the node LP of a trial's root bounds the frames of its subtree only; one that
    every frame on the stack takes (its ancestors too, whose other subtrees it does not bound) must miss some
    optimum."""
    monkeypatch.setattr(labels, "_taken", lambda ovs, gen, depth: ovs[-1] if len(ovs) > gen else None)
    with pytest.raises(AssertionError):
        _trials_equal_the_oracle(monkeypatch, range(740, 760), 7)


def test_a_taken_over_path_value_less_the_fixed_moves_penalties_is_caught(monkeypatch):
    """Under the node LP that took over a trial's subtree a label pays the penalties of its moves below the root only
    (those above are fixed in that LP, their reduced costs in its Z); paying theirs too must miss some optimum."""
    real = labels._lz
    monkeypatch.setattr(labels, "_lz", lambda o, depth, steps, path: real((0, *o[1:]), depth, steps, path))
    with pytest.raises(AssertionError):
        _trials_equal_the_oracle(monkeypatch, range(740, 760), 7)


def test_child_bound_by_direct_indexing_equals_the_reduction():
    """Where every pair of areas has one move (Level 1), the child bound's table is filled by indexing; it equals the
    reduction over the moves (the general way) for the root LP and every node set of up to two areas."""
    compared = 0
    for _, level, s in searches(range(300, 312), 5):
        lp = _solved(s)
        if lp is None:
            continue
        lp._ways(s)
        if not lp._ways_unique[id(s)]:
            assert level == 2 or len(s.prob.options) > len(s.areas)
            continue
        bits = sorted(s.bit.values())
        for done in [0, *bits, *(a | b for a in bits for b in bits if a < b)]:
            lp._ways_unique[id(s)] = True
            fast = lp.left_of(s, done)[0](done)
            lp._ways_unique[id(s)] = False
            assert fast == lp.left_of(s, done)[0](done)
            compared += 1
    assert compared >= 100


def _bellman_ford(g: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """``dist[i] = min(dist[i], g[i, k] + dist[k])`` to its fixed point, the plain way."""
    for _ in range(len(dist)):
        new = np.minimum(dist, (g + dist[None, :]).min(axis=1))
        if np.array_equal(new, dist):
            break
        dist = new
    return dist


def test_shortest_paths_equal_bellman_ford():
    """The tails and heads (:func:`lp_bound._shortest`, Dijkstra) equal a Bellman-Ford on dense graphs with zero
    edges, missing edges and unreachable points."""
    rng = np.random.default_rng(5)
    for n in (1, 2, 5, 21):
        for _ in range(30):
            g = rng.choice([0.0, 0.5, 3.0, 40.0, math.inf], size=(n, n)) * rng.uniform(0.5, 1.5, size=(n, n))
            dist = np.where(rng.random(n) < 0.3, rng.uniform(0, 100, n), math.inf)
            assert lp_bound._shortest(g.tolist(), dist.tolist()) == _bellman_ford(g, dist).tolist()


def test_a_shortest_path_that_stops_at_the_first_end_is_caught():
    rng = np.random.default_rng(6)

    def first_only(g, dist):
        k = min(range(len(dist)), key=dist.__getitem__)
        return [min(dist[i], g[i][k] + dist[k]) for i in range(len(dist))]

    wrong = 0
    for _ in range(30):
        g = rng.uniform(0, 10, size=(6, 6))
        dist = np.where(rng.random(6) < 0.3, rng.uniform(0, 100, 6), math.inf)
        wrong += first_only(g.tolist(), dist.tolist()) != _bellman_ford(g, dist).tolist()
    assert wrong


@_split((303, 309), range(300, 308))
def test_node_lps_from_an_ancestors_basis_and_cut_off_at_what_is_needed_keep_every_plan_that_reaches_it(seeds):
    """A node LP started from its parent node's basis (``start``) and stopped at the objective bound it is asked for
    (``need``: the best plan through the path, or that plus 1) drops the path only when no plan through it reaches
    ``need``; where it keeps it, its bounds hold for every plan through the path (depth 2, both levels)."""
    checked = dropped = 0
    for _, _, s in searches(seeds, n=4):
        lp = _solved(s)
        if lp is None:
            continue
        lp.keep_basis()
        paths = _paths(s)
        views = {}
        for path, done, _q, best in paths:
            if not 0 < len(path) <= 2 or best == NO:
                continue
            parent = views.get(tuple(path[:-1]), lp)
            cols = [lp.col[(p, n)] for p, n, _ in path]
            for need in (best - labels.LP_MARGIN, best + 1 - labels.LP_MARGIN):
                nlp = lp.node(cols, done, need=need, start=parent)
                if nlp is None:
                    continue
                checked += 1
                if nlp.value + labels.LP_MARGIN < need:  # dropped: no plan through the path may reach need
                    assert best < need, (path, best, nlp.value)
                    dropped += 1
                    continue
                views.setdefault(tuple(path), nlp)
                for path2, _done2, q2, best2 in paths:
                    if best2 == NO or path2[:len(path)] != path:
                        continue
                    paid = sum(nlp.pen[nlp.col[(p, n)]] for p, n, _ in path2[len(path):])
                    assert nlp.value - paid - nlp.tail[q2] + labels.LP_MARGIN >= best2, (path, path2)
    assert checked >= 50 and dropped >= 10


def test_node_lps_without_trials_far_above_the_incumbent_equal_the_oracle(monkeypatch):
    """Every label within the node depth straight to its node LP (:data:`labels.TRIAL_SKIP` 0 from the first label), the
    node LPs from their ancestors' bases and cut off at the objective bound: the engine equals the oracle."""
    monkeypatch.setattr(labels, "TRIAL_SKIP", 0.0)
    monkeypatch.setattr(labels, "TRIAL_SKIP_AFTER", 0)
    monkeypatch.setattr(lp_bound, "NODE_BASES", True)
    monkeypatch.setattr(lp_bound, "NODE_CUTOFF", True)
    _trials_equal_the_oracle(monkeypatch, range(760, 775), 7)


def _reduced_afresh(lp: LPBound, u: np.ndarray) -> np.ndarray:
    """``c - uA`` with every row of the solver's built again from the LP's parts."""
    from scipy.sparse import csr_array, vstack

    parts = [lp.a_eq, lp.base_ub] + ([csr_array(np.array(lp.cut_rows))] if lp.cut_rows else [])
    return lp.c - vstack(parts).T.tocsr() @ u


@pytest.mark.parametrize("level, n, seed", [(1, 12, 1), (1, 20, 2), (2, 8, 3)])
def test_reduced_costs_from_the_kept_rows_equal_those_built_afresh(level, n, seed):
    """:meth:`LPBound.reduced` (the base rows transposed once, the cut rows as a dense array extended as cuts come and
    cut down with them) equals ``c - uA`` built afresh after the root's cut rounds, after the slack cuts are dropped
    (and the LP solved again), and for a copy with an area fixed out (:meth:`LPBound.fixing`)."""
    from gravitas_smt.survey.decisions import decision_problem

    lp = LPBound(LabelSearch(decision_problem(generate_mission(n, seed * 1000 + n), level)))
    lp.solve()
    assert lp.cuts > 0
    checked = 0
    for step in ("root", "dropped", "fixing"):
        if step == "dropped":
            assert lp.drop_slack_cuts() > 0
            lp.solve()
        target = lp.fixing(lp.free_bits[0], 0) if step == "fixing" else lp
        if step == "fixing":
            target.solve()
        u = -np.asarray(target._h.getSolution().row_dual)
        assert len(u) == target._h.getNumRow()
        assert np.allclose(target.reduced(u), _reduced_afresh(target, u), rtol=0, atol=1e-7)
        checked += 1
    assert checked == 3


def test_max_flow_over_the_near_lists_equals_scipys_and_cuts_at_its_value():
    """:func:`lp_bound._max_flow` scanning only the nodes with a capacity to or from each one (:func:`lp_bound._near`)
    reaches the maximum flow (scipy's, on integer capacities) and its source side is a cut of that capacity; on a graph
    whose second augmenting path runs against the first's flow, lists without the reverse-only neighbours come
    short."""
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import maximum_flow

    rng = np.random.default_rng(7)
    for _ in range(150):
        n = int(rng.integers(4, 22))
        cap = np.where(rng.random((n, n)) < 0.25, rng.integers(1, 9, (n, n)), 0).astype(float)
        np.fill_diagonal(cap, 0.0)
        rows = cap.tolist()
        t = int(rng.integers(1, n))
        want = maximum_flow(csr_array(cap.astype(np.int32)), 0, t).flow_value
        value, reach = lp_bound._max_flow(rows, 0, t, math.inf, lp_bound._near(rows))
        assert math.isclose(value, want, abs_tol=1e-9)
        inside = sorted(reach)
        outside = [v for v in range(n) if v not in reach]
        assert math.isclose(float(cap[np.ix_(inside, outside)].sum()), value, abs_tol=1e-9)
    # the first augmenting path takes a -> b; the second needs the residual b -> a (s=0, a=1, c=2, b=3, d=4, t=5)
    rows = [[0.0] * 6 for _ in range(6)]
    for u, v in ((0, 1), (0, 2), (1, 3), (1, 4), (2, 3), (3, 5), (4, 5)):
        rows[u][v] = 1.0
    assert lp_bound._max_flow(rows, 0, 5, math.inf, lp_bound._near(rows))[0] == 2.0
    forward = [[v for v in range(6) if rows[u][v] > 0] for u in range(6)]
    assert lp_bound._max_flow(rows, 0, 5, math.inf, forward)[0] == 1.0


def _restricted(seeds, n: int):
    """``(mission, level, kept, lp, opt, columns before)``: the search with the moves the root LP fixes at the
    optimum less 1 (:meth:`LPBound.fixed`) and that LP restricted to them (:meth:`LPBound.restrict`)."""
    for m, level, s in searches(seeds, n=n):
        lp = _solved(s)
        opt = oracle(m, level)[1]
        if lp is None or opt is None:
            continue
        kept = s.restricted(lp.fixed(opt - 1, labels.LP_MARGIN))
        before = lp.nmoves
        lp.restrict(kept)
        yield m, level, kept, lp, opt, before


def test_an_lp_restricted_to_the_kept_moves_bounds_every_plan_of_the_search():
    checked = dropped = 0
    for m, level, kept, lp, opt, before in _restricted(range(300, 312), 4):
        assert lp.ok and lp.nmoves == sum(len(row) for row in kept.moves.values()), (m.name, level)
        assert _best_of(kept, lambda done: True) == opt
        assert not _violations(kept, lp), (m.name, level)
        n, bad = _node_violations(kept, lp)
        assert not bad, bad[:3]
        checked, dropped = checked + n, dropped + before - lp.nmoves
    assert checked >= 40 and dropped >= 500


def test_an_lp_restricted_past_the_kept_moves_is_caught():
    """The LP restricted to a search without the first move of the optimum's plan (columns deleted that a plan the
    search must find takes): its root bound falls below the optimum, which the test above would catch."""
    caught = tried = 0
    for m, level, s in searches(range(300, 312), n=4):
        lp = _solved(s)
        opt = oracle(m, level)[1]
        if lp is None or opt is None:
            continue
        kept = s.restricted(lp.fixed(opt - 1, labels.LP_MARGIN))
        first = kept.run(NEVER).options
        if not first:
            continue
        tried += 1
        lp.restrict(kept.restricted(lambda p, n, n0=first[0]: not (p == START and n == n0)))
        caught += not lp.ok or lp.value + labels.LP_MARGIN - lp.tail[START] < opt
    assert tried >= 10 and caught >= 8


def test_the_knapsack_bound_given_up_early_in_the_lp_searches_equals_the_oracle(monkeypatch):
    """``KNAP_TEST``: with the knapsack bound asked no more after 5 calls in every search with the LP (a bound left out
    keeps every plan: the other bounds and dominance alone), node LPs on, against the oracle."""
    monkeypatch.setattr(labels, "KNAP_TEST", 5)
    monkeypatch.setattr(labels, "KNAP_RATE", 1.0)
    _lp_from_the_first_round_equals_the_oracle(monkeypatch, 1, 6, range(2500, 2515), node_depth=8, node_energy=0.0)
    _lp_from_the_first_round_equals_the_oracle(monkeypatch, 2, 4, range(2500, 2508))


def test_the_knapsack_bound_is_given_up_only_below_its_rate(monkeypatch):
    """L1/20 seed 2 (the knapsack drops ~5 % of its children there) gives it up, seed 5 (~50 %) does not: the labels
    with the rule and without it (KNAP_TEST -1: always asked) are the same at seed 5 and not at seed 2."""
    counts, rule = {}, labels.KNAP_TEST
    for test in (rule, -1):
        monkeypatch.setattr(labels, "KNAP_TEST", test)
        for seed in (2, 5):
            r = labels.plan_labels(generate_mission(20, seed * 1000 + 20), 1)
            counts[(test, seed)] = r.stats.states
            assert r.status.value == "optimal"
    assert counts[(rule, 5)] == counts[(-1, 5)]
    assert counts[(rule, 2)] != counts[(-1, 2)]


def _walk_again_at_once(monkeypatch) -> None:
    """The walk bound optimised again at a search's first node LP (:data:`labels.REWALK_AFTER` 0), whatever it
    dropped so far."""
    monkeypatch.setattr(labels, "REWALK_AFTER", 0)
    monkeypatch.setattr(labels, "REWALK_SHARE", -1.0)


def _walk_again_equals_the_oracle(monkeypatch, seeds, n) -> int:
    """The engine with node LPs from the first round (its own trials) and the walk optimised again at the first node
    LP against the oracle on generated Level 1 missions; returns how many searches took the new walk."""
    _walk_again_at_once(monkeypatch)
    monkeypatch.setattr(labels, "FIRST_LABELS", 1)
    monkeypatch.setattr(labels, "LP_ROUND", 0)
    monkeypatch.setattr(labels, "NODE_LP_ROUND", 0)
    walked = 0
    for seed in seeds:
        m = generate_mission(n, seed)
        r = planning.plan(m, 1, engine="labels")
        assert (r.status.value, r.lambda_) == oracle(m, 1)[:2], seed
        walked += r.stats.extra["walk_again"]
    return walked


def test_the_walk_optimised_again_mid_search_equals_the_oracle(monkeypatch):
    """``REWALK_AFTER``: the node LPs' subtrees after the walk was optimised again use the new walk (each frame's walk
    part under the walk of its move table), the frames before it the first walk; against the oracle."""
    assert _walk_again_equals_the_oracle(monkeypatch, range(760, 800), 8) >= 4


@pytest.mark.parametrize("resume", [True, False])
def test_the_walk_optimised_again_under_trials_equals_the_oracle(monkeypatch, resume):
    """The same with trials from the root: a trial's take-over builds its node table on the walk of the trial's frames
    (their walk part is under it), though the walk was optimised again in between."""
    _walk_again_at_once(monkeypatch)
    assert _trials_equal_the_oracle(monkeypatch, range(740, 760), 7, resume, count="walk_again") >= 3


def test_a_walk_part_under_the_wrong_penalties_is_caught(monkeypatch):
    """A node LP's subtree on the new walk starting from a walk part that pays every area's penalty (not only its
    set's): its walk bounds are too low, some optimum must be missed."""
    monkeypatch.setattr(labels, "_walk_z", lambda lam, done, pi_bit: lam - sum(pi_bit.values()))
    with pytest.raises(AssertionError):
        _walk_again_equals_the_oracle(monkeypatch, range(760, 800), 8)


def test_the_walk_is_optimised_again_in_the_large_l1_20_searches_only():
    """L1/20 seed 2 (its walk bound drops about half the children) takes the new walk, seed 5 (the LP's bounds
    drop ~15 times as many as the walk's) and seed 4 (its search ends before REWALK_AFTER labels) do not; all
    proven."""
    got = {}
    for seed in (2, 4, 5):
        r = labels.plan_labels(generate_mission(20, seed * 1000 + 20), 1)
        assert r.status.value == "optimal"
        got[seed] = r.stats.extra["walk_again"]
    assert got == {2: True, 4: False, 5: False}
