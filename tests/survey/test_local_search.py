"""The local search behind the label search's first incumbent: its O(1) move values, its plans are plans."""

from __future__ import annotations

from oracle import oracle

from gravitas_smt.mission.evaluate import evaluate_plan
from gravitas_smt.survey.decisions import plan_of
from gravitas_smt.survey.local_search import _EXCHANGE, Moves, _applied, local_search
from survey.test_labels import searches


def _searches(n: int = 4):
    return searches(range(700, 730), n)


def _mismatches(mv: Moves, seq: list[int]) -> list:
    """The moves whose value from the legs around the change differs from the whole sequence's score."""
    return [(t, v, mv.score(t)) for t, v in mv.changed(seq) if v != mv.score(t)]


def _plans(mv: Moves):
    """A few plans of each search to move from: the local search's, the critical areas alone, each prefix."""
    found = local_search(mv.s)
    seqs = [mv.critical_first() or []]
    if found is not None:
        seqs += [list(found[0][:k]) for k in range(len(found[0]) + 1)]
    return [q for q in seqs if mv.score(q) is not None]


def test_move_values_equal_the_whole_score():
    n = 0
    for _, _, s in _searches():
        mv = Moves(s)
        for seq in _plans(mv):
            assert not _mismatches(mv, seq)
            n += 1
    assert n >= 60


class _ForgetsTheLegOut(Moves):
    """A wrong valuation: an area inserted before another has its leg on to that one left out."""

    def changed(self, seq):
        for t, v in super().changed(seq):
            if v is not None and len(t) == len(seq) + 1 and t[-1] == (seq[-1] if seq else None):
                i = next(k for k in range(len(seq)) if t[k] != seq[k])  # where it went in
                de, dl = self.leg[self.exit_of[t[i]]][t[i + 1]]
                v = (v[0] - dl, v[1] - de, v[2])
            yield t, v


def test_a_wrong_move_value_is_caught():
    caught = 0
    for _, _, s in _searches():
        mv = _ForgetsTheLegOut(s)
        caught += any(_mismatches(mv, seq) for seq in _plans(mv))
    assert caught


def test_its_plan_is_a_plan_and_never_above_the_optimum():
    found = 0
    for m, level, s in _searches(3):
        status, best, _ = oracle(m, level)
        got = local_search(s)
        if status == "infeasible":
            assert got is None
            continue
        if got is None:
            continue
        options, rendezvous, lam = got
        plan = plan_of(s.prob, [s.prob.options[n] for n in options], m.report == "required", rendezvous)
        ev = evaluate_plan(m, level, plan)
        assert ev.ok and ev.lambda_ == lam <= best, (m.name, level)
        found += lam == best
    assert found >= 20  # it is meant to be good, too


def _rearranged_mismatches(mv: Moves, seq: list[int]) -> list:
    """The rearrangements (and exchanges) whose value from the prefix sums differs from the whole sequence's
    score, and any the sequences of :meth:`Moves.rearranged` has that the valued ones do not (or the other way)."""
    valued = [(_applied(seq, op, i, n, mv.flip), v) for v, op, i, n in mv._rearranged(seq)]
    wrong = [(t, v, mv.score(t)) for t, v in valued if v != mv.score(t)]
    listed = [t for t in mv.rearranged(seq)]
    if listed != [t for (t, v), (_, op, *_) in zip(valued, mv._rearranged(seq), strict=True)
                  if op != _EXCHANGE or v is not None]:
        wrong.append(("sequences", listed))
    return wrong


def test_rearranged_values_equal_the_whole_score():
    plans = 0
    for _, _, s in searches(range(700, 730), 6):
        mv = Moves(s)
        for seq in _plans(mv):
            assert not _rearranged_mismatches(mv, seq)
            plans += sum(v is not None for v, *_ in mv._rearranged(seq))
    assert plans >= 200


class _ForgetsTheReversedLegs(Moves):
    """A wrong valuation: a reversed segment valued with its legs in the old direction."""

    def _rearranged(self, seq, bar=None):
        for (v, op, i, j), _ in zip(super()._rearranged(seq), self.rearranged(seq), strict=True):
            if op == 4 and v is not None and j - i > 2:
                w = self.score(seq)
                v = None if w is None else (w[0], w[1], w[2])
            yield v, op, i, j


def test_a_wrong_rearranged_value_is_caught():
    caught = 0
    for _, _, s in searches(range(700, 730), 6):
        mv = _ForgetsTheReversedLegs(s)
        caught += any(_rearranged_mismatches(mv, seq) for seq in _plans(mv))
    assert caught
