"""k-induction on hand-built systems with known safe and unsafe invariants."""

from __future__ import annotations

import z3

from gravitas_smt.result import Verdict
from gravitas_smt.verify.induction import k_induction
from gravitas_smt.verify.symbolic import PureUnrolling, counter


def test_inductive_invariant_is_proven_at_depth_zero():
    r = k_induction(counter(5), lambda v: z3.And(v["x"] >= 0, v["x"] <= 5))
    assert r.verdict is Verdict.VALID and r.k == 0 and "1-inductive" in r.reason


def test_violation_gives_shortest_counterexample_that_replays():
    u = counter(5)
    r = k_induction(u, lambda v: v["x"] != 4)
    assert r.verdict is Verdict.NOT_VALID and r.k == 4
    assert r.states == ((0,), (1,), (2,), (3,), (4,)) and r.trace == ("inc",) * 4


def _cycle_with_unreachable_tail(tail: int) -> PureUnrolling:
    """x cycles 0 -> 1 -> 2 -> 0; unreachable 3+tail -> ... -> 4 -> 3 lead into the bad state 3."""
    return PureUnrolling(
        ("x",),
        lambda v: v["x"] == 0,
        {
            "up": lambda v, w: z3.And(v["x"] < 2, w["x"] == v["x"] + 1),
            "wrap": lambda v, w: z3.And(v["x"] == 2, w["x"] == 0),
            "down": lambda v, w: z3.And(v["x"] >= 4, v["x"] <= 3 + tail, w["x"] == v["x"] - 1),
        },
    )


def test_true_but_not_one_inductive_needs_deeper_k():
    # x != 3 holds (3 is unreachable); 4 -> 3 refutes 1-induction, 5 -> 4 -> 3 2-induction
    r = k_induction(_cycle_with_unreachable_tail(2), lambda v: v["x"] != 3)
    assert r.verdict is Verdict.VALID and r.k >= 2


def test_strengthening_by_a_proven_invariant_makes_it_inductive():
    u = _cycle_with_unreachable_tail(30)
    bounded = lambda v: z3.And(v["x"] >= 0, v["x"] <= 2)  # noqa: E731
    assert k_induction(u, bounded).verdict is Verdict.VALID
    r = k_induction(u, lambda v: v["x"] != 3, strengthen=[bounded])
    assert r.verdict is Verdict.VALID and r.k == 0


def test_depth_limit_is_inconclusive_and_says_so():
    # exhaustion closes this one first: the cycle 0 -> 1 -> 2 has no simple path of 3 steps
    r = k_induction(_cycle_with_unreachable_tail(30), lambda v: v["x"] != 3, max_k=2)
    assert r.verdict is Verdict.VALID and "within 2 steps" in r.reason
    # so cut the reachable part open: an infinite chain upwards
    u = PureUnrolling(
        ("x",),
        lambda v: v["x"] == 0,
        {
            "up": lambda v, w: w["x"] == v["x"] + 1,
            "down": lambda v, w: z3.And(v["x"] <= -2, w["x"] == v["x"] + 1),
        },
    )
    r = k_induction(
        u, lambda v: v["x"] != -1, max_k=3
    )  # true, but -5 -> ... -> -1 breaks every k-step case
    assert r.verdict is Verdict.INCONCLUSIVE and "k=3" in r.reason


def test_unknown_timeout_is_inconclusive():
    r = k_induction(counter(5), lambda v: v["x"] <= 5, timeout=0.0)
    assert r.verdict is Verdict.INCONCLUSIVE and "time limit" in r.reason
