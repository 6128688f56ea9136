"""The certificate's per-edge cases and its simulation (encode/cert_edges.py): equivalent, exact, never a wrong proof."""

from __future__ import annotations

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import cert_cases
from gravitas_smt.encode.cert_edges import EdgeSteps, Unsupported, compiled
from gravitas_smt.encode.certificate import prove
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.ts.resources import Resource

from .test_certificate import _proposal

# ---------------------------------------------------------------- compiled: Z3's value of a term, in Python

_X, _Y, _B = z3.Int("x"), z3.Int("y"), z3.Bool("b")
_SLOTS = {_X.get_id(): "v[0]", _Y.get_id(): "v[1]", _B.get_id(): "v[2]"}

_ints = st.recursive(
    st.one_of(st.integers(-5, 5).map(z3.IntVal), st.sampled_from([_X, _Y])),
    lambda sub: st.one_of(
        st.tuples(sub, sub).map(lambda p: p[0] + p[1]),
        st.tuples(sub, sub).map(lambda p: p[0] - p[1]),
        st.tuples(sub, st.integers(-3, 3)).map(lambda p: p[0] * p[1]),
        sub.map(lambda a: -a),
        st.tuples(st.just(_B), sub, sub).map(lambda p: z3.If(*p)),
    ),
    max_leaves=8,
)
_bools = st.recursive(
    st.one_of(st.tuples(_ints, _ints, st.sampled_from(["<=", "<", "==", ">=", ">"])).map(
        lambda p: {"<=": p[0] <= p[1], "<": p[0] < p[1], "==": p[0] == p[1], ">=": p[0] >= p[1],
                   ">": p[0] > p[1]}[p[2]]), st.just(_B), st.booleans().map(z3.BoolVal)),
    lambda sub: st.one_of(
        st.lists(sub, min_size=1, max_size=3).map(z3.And), st.lists(sub, min_size=1, max_size=3).map(z3.Or),
        sub.map(z3.Not), st.tuples(sub, sub).map(lambda p: z3.Implies(*p)),
        st.tuples(_ints, _ints).map(lambda p: z3.Distinct(*p)),
    ),
    max_leaves=6,
)


@settings(max_examples=150, deadline=None)
@given(_bools, st.integers(-4, 4), st.integers(-4, 4), st.booleans(), st.booleans())
def test_compiled_terms_have_z3s_value(f, x, y, b, simplified):
    """On random Boolean/integer terms, raw and as Z3's simplifier leaves them: the compiled function gives the
    value Z3 gives the term at the same point."""
    f = z3.simplify(f) if simplified else f
    fn = compiled(f, _SLOTS)
    want = z3.simplify(z3.substitute(f, (_X, z3.IntVal(x)), (_Y, z3.IntVal(y)), (_B, z3.BoolVal(b))))
    assert z3.is_true(want) or z3.is_false(want)
    assert fn(0, (x, y, b)) is z3.is_true(want)


def test_compiled_refuses_what_it_does_not_translate():
    with pytest.raises(Unsupported):
        compiled(_X / 2 >= 1, _SLOTS)
    with pytest.raises(Unsupported):
        compiled(z3.Int("free") >= 1, _SLOTS)


# ---------------------------------------------------------------- EdgeSteps: T ∧ edge = i, specialised


@pytest.mark.parametrize(("n", "seed"), [(3, 1)])
def test_each_edges_step_is_the_relation_with_that_edge(n, seed):
    """Z3: ``⋀ step(i)`` (where the edge's choice is substituted away) with ``takes(0, i)`` is equivalent to
    ``T ∧ takes(0, i)``, and :meth:`ends` names the edge's two locations (the conjuncts it reads really are in
    the step)."""
    bs, *_ = _proposal(n, seed)
    u = Unrolling(bs, stutter=False, prefix="@t:")
    steps = EdgeSteps(u, u.trans(0))
    whole = z3.And(u.trans(0))
    for i, e in enumerate(bs.edges):
        s = z3.SolverFor("QF_LIA")
        s.add(z3.Not(z3.And(*steps.step(i), u.takes(0, i)) == z3.And(whole, u.takes(0, i))))
        assert s.check() == z3.unsat, i
        assert steps.ends(i) == (e.src, e.dst)
        s = z3.SolverFor("QF_LIA")
        s.add(*steps.step(i), z3.Or(u.loc(0) != e.src, u.loc(1) != e.dst))
        assert s.check() == z3.unsat


# ---------------------------------------------------------------- the simulation: the same verdict, or a fallback


def _both(bs, goal, obj, gb, res, knap, succ, opt, inside, monkeypatch):
    """prove() with the simulation on and off: (ok, stats) of each."""
    out = []
    for on in (True, False):
        monkeypatch.setattr(cert_cases, "SIMULATION", on)
        out.append(prove(bs, gb, goal, obj, opt, inside, res, None, knap, succ))
    return out


def test_the_simulation_closes_every_group_of_a_pipeline(monkeypatch):
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    (ok, stats), (ok_off, stats_off) = _both(bs, goal, obj, gb, res, knap, succ, opt, inside, monkeypatch)
    assert ok and ok_off
    sim = stats["simulation"]
    assert sim["closed"] == sim["groups"] == stats["groups"] and sim["lemma_failed"] == 0
    assert stats["queries"] < stats_off["queries"]


@pytest.mark.parametrize("flip", [0, 1])
def test_a_wrong_resource_is_not_trusted(flip, monkeypatch):
    """A resource given with the wrong polarity (more of it claimed better where it is worse): the groups and
    the lemma rest on it, so the simulation must not close what its lemma does not prove; the verdict is the
    per-group queries' (and with opt - 1, no proof either way)."""
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    wrong = tuple(Resource(r.name, r.offset, -r.polarity) if k == flip else r for k, r in enumerate(res))
    (ok, stats), (ok_off, _) = _both(bs, goal, obj, gb, wrong, knap, succ, opt, inside, monkeypatch)
    assert ok == ok_off
    sim = stats["simulation"]
    assert sim["lemma_failed"] > 0 and sim["closed"] < sim["groups"], sim
    (bad, why), _ = _both(bs, goal, obj, gb, wrong, knap, succ, opt - 1, inside, monkeypatch)
    assert not bad


def test_a_state_dropped_from_the_invariant_is_caught_with_the_simulation(monkeypatch):
    """Every state of R's antichain but one: some successor of a kept state is now outside M and above the
    bound, so the simulation's concrete check does not close that group and its query fails."""
    from .test_certificate import _antichain

    monkeypatch.setattr(cert_cases, "SIMULATION", True)
    bs, goal, obj, gb, res, knap, succ, opt, inside = _proposal(3, 1)
    for gone in _antichain(bs, res, inside)[1:4]:
        ok, stats = prove(bs, gb, goal, obj, opt, [s for s in inside if s != gone], res, None, knap, succ)
        assert not ok and stats["failed"].startswith("step"), stats.get("failed")
        assert stats["simulation"]["closed"] < stats["simulation"]["groups"]
