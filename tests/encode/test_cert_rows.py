"""The bound's step cases by effect lemmas and arithmetic (encode/cert_rows): the forms are the bounds the search
uses and the formulas Z3 checks, every edge of a survey closes by its rows, a wrong effect is refused by its
lemma (a proof that would rest on it fails), and a bound that grows is refused by the arithmetic."""

from __future__ import annotations

import dataclasses

import pytest
import z3

from gravitas_smt.encode import cert_lp, cert_rows
from gravitas_smt.encode import certificate as cert
from gravitas_smt.encode.cert_rows import Effect, Form, gains_form
from gravitas_smt.encode.certificate import Certificate, certify
from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.encode.z3expr import as_int
from tests.encode.test_cert_lp import _mission, _model, _parts, _reachable, _survey_model
from tests.oracle import oracle as survey_oracle

CASES = [("survey", 3, 2, 1), ("survey", 3, 1, 2), ("pipeline", 3, 1, None)]


def _z3_value(u, f: Form, state, sign: int, objective) -> int:
    """``f``'s Z3 term at step 0 of ``u`` with the concrete ``state`` substituted, simplified."""
    lay = u.system.layout
    pairs = [(u.loc(0), z3.IntVal(state[0]))]
    for name in u.written:
        off = lay[name].offset
        for k, t in enumerate(u.state(0).vals[name]):
            v = state[1][off + k]
            pairs.append((t, z3.BoolVal(bool(v)) if z3.is_bool(t) else z3.IntVal(int(v))))
    t = f.term(u, 0, sign * as_int(u.prop(objective, 0)))
    return z3.simplify(z3.substitute(t, *pairs)).as_long()


# Level 2 (every reachable state of a survey at Level 2 checked) in the slow tier; its edges close fast below
@pytest.mark.parametrize(("kind", "n", "seed", "level"),
                         [pytest.param(*c, marks=pytest.mark.slow) if c[3] == 2 else c for c in CASES])
def test_the_forms_are_the_bounds_of_the_search_and_their_formulas(kind, n, seed, level):
    _, bs, goal, obj, gb = _parts(_model(kind, n, seed, level))
    pb = cert_lp.potential_bound(bs, gb, goal, obj)
    knap = cert._knapsack(bs, gb, goal, obj)
    gform, excluded = gains_form(gb, bs, 0)
    pform = pb.form()
    kforms = knap.forms() if knap is not None else []
    u = Unrolling(bs, stutter=False, prefix="@test:")
    vcell = gb.gains.cell
    states = list(_reachable(bs))
    checked = 0
    for k, s in enumerate(states):
        if s[0] in excluded:
            continue
        assert gform.value(s, gb.sign, vcell) == gb.concrete(bs, s)
        fp = pb.floor_at(s)
        if fp is not None:
            assert pform.value(s, gb.sign, vcell) // pform.v == fp
        if kforms:
            assert min(f.value(s, gb.sign, vcell) // f.v for f in kforms) == knap.floor_at(s)
        if k % 7 == 0:  # the Z3 formula has the same value
            for f in [gform, pform, *kforms]:
                assert _z3_value(u, f, s, gb.sign, obj) == f.value(s, gb.sign, vcell)
            checked += 1
    assert checked >= 3


@pytest.mark.parametrize(("kind", "n", "seed", "level"), CASES)
def test_every_edge_of_the_bound_case_closes_by_its_rows(kind, n, seed, level, monkeypatch):
    _, bs, goal, obj, gb = _parts(_model(kind, n, seed, level))
    c = certify(bs, gb, goal, obj)
    assert isinstance(c, Certificate) and c.proven, c.stats
    rows = c.stats["edge_rows"]
    assert rows["rows_closed"] == len(bs.edges), rows
    monkeypatch.setattr(cert, "EDGE_ROWS", False)  # as before: every edge by its query with P
    d = certify(bs, gb, goal, obj)
    assert d.proven and d.value == c.value and "edge_rows" not in d.stats


def _lying(effects, wrong: str):
    """Every effect of ``effects`` made wrong in one way (a row's gain, a budget's change, a flag, the position)."""
    out = {}
    for i, eff in effects.items():
        rows = eff.rows
        flags = eff.flags
        if wrong == "gain":
            rows = [(q0, q1, g - 10**6, d) for q0, q1, g, d in rows]
        elif wrong == "budget":
            rows = [(q0, q1, g, {c: v - 10**6 for c, v in d.items()}) for q0, q1, g, d in rows]
        elif wrong == "flag":  # every flag the edge writes said unchanged
            flags = {c: (pre, "same") for c, (pre, _) in flags.items()}
        else:  # the position said to stay where the edge writes it
            rows = [(q0, None, g, d) for q0, q1, g, d in rows]
        out[i] = dataclasses.replace(eff, rows=rows, flags=flags)
    return out


@pytest.mark.parametrize("level", [1, pytest.param(2, marks=pytest.mark.slow)])  # Level 2: 4-5 s of CPU each
@pytest.mark.parametrize("wrong", ["gain", "budget", "flag", "position"])
def test_a_wrong_effect_is_refused_by_its_lemma(wrong, level, monkeypatch):
    """Each way an effect can lie is caught by Z3 on some edge (its case then goes to its query with P), and the
    optimum is still proven as before."""
    real = cert_rows.effects
    monkeypatch.setattr(cert_rows, "effects", lambda *a: _lying(real(*a), wrong))
    m = _mission(3, 1)
    _, bs, goal, obj, gb = _parts(_survey_model(m, level))
    c = certify(bs, gb, goal, obj)
    assert isinstance(c, Certificate) and c.proven and c.value == survey_oracle(m, level)[1], c.stats
    rows = c.stats["edge_rows"]
    assert rows["rows_lemma_failed"] > 0, rows
    if wrong in ("gain", "budget"):  # every edge that fires spends or gains: none is closed
        assert rows["rows_closed"] < len(bs.edges) // 2, rows


def test_a_wrong_effect_that_would_hide_a_growing_bound_gives_no_proof(monkeypatch):
    """A potential too tight to be inductive, and effects that lie so that its arithmetic passes: the lemmas
    refuse the effects, the queries refuse the potential, no proof (the retry off)."""
    real_pb, real_eff = cert_lp.potential_bound, cert_rows.effects

    def tight(*args, **kw):
        pb = real_pb(*args, **kw)
        phi = {x: {v: val // 4 for v, val in row.items()} for x, row in pb.phi.items()}
        return cert_lp.PotentialBound(pb.gb, pb.q, pb.vcell, pb.budgets, pb.flags, pb.pos, pb.pcell, phi, pb.root)

    monkeypatch.setattr(cert_lp, "potential_bound", tight)
    monkeypatch.setattr(cert_rows, "effects", lambda *a: _lying(real_eff(*a), "gain"))
    monkeypatch.setattr(cert, "RETRY", False)
    m = _mission(6, 1)
    _, bs, goal, obj, gb = _parts(_survey_model(m, 1))
    c = certify(bs, gb, goal, obj)
    assert isinstance(c, Certificate) and not c.proven, c.stats


def _edge(flags=None, rows=None) -> Effect:
    return Effect(0, 1, 2, 7, flags or {}, rows or [(3, 4, 0, {})])


def test_the_arithmetic_takes_each_part_at_its_worst():
    w = {1: 5, 2: 9}
    f = Form(1, 0, flags=[("f", 0, 5, 0, w)])
    # a flag the edge does not write, its value unknown: it may be open, W grows from 5 to 9
    assert f.growth(_edge({5: (None, "same")}), (3, 4, 0, {}), None) == 4
    # known closed before and after: nothing
    assert f.growth(_edge({5: (1, "same")}), (3, 4, 0, {}), None) == 0
    # the edge closes it (open before, set to 1): -W(src)
    assert f.growth(_edge({5: (0, ("set", 1))}), (3, 4, 0, {}), None) == -5
    # written to something unknown: it may open at dst and may have been closed
    assert f.growth(_edge({5: (None, None)}), (3, 4, 0, {}), None) == 9
    # the objective's gain, a budget's change and the table
    g = Form(2, 0, res=[("r", 0, 6, 3)], table=("p", 0, 7, {1: {3: 10}, 2: {4: 1}}), const={1: 0, 2: 2})
    assert g.growth(_edge(), (3, 4, 5, {6: -4}), None) == 2 * 5 + 3 * -4 + (1 - 10) + 2
    assert g.growth(_edge(), (3, 4, 5, {}), None) is None  # a budget priced in without a bound on its change
    assert Form(1, 0, table=("p", 0, 8, {1: {}})).growth(_edge(), (3, 4, 0, {}), None) is None  # another cell


def test_a_bound_that_grows_is_refused_by_the_arithmetic(monkeypatch):
    """A form with Φ raised at the edge's destination: its growth is positive, the edge keeps its query."""
    grow = Form(1, 0, table=("p", 0, 7, {1: {3: 0}, 2: {4: 1}}))
    flat = Form(1, 0, table=("p", 0, 7, {1: {3: 1}, 2: {4: 1}}))
    rows = cert_rows.EdgeRows(None, None, [grow], set(), {}, 1, None, None, None)
    assert not rows.arithmetic(_edge())
    assert cert_rows.EdgeRows(None, None, [flat], set(), {}, 1, None, None, None).arithmetic(_edge())
    # an excluded destination closes it whatever the forms; an excluded source only with it
    assert cert_rows.EdgeRows(None, None, [grow], {2}, {}, 1, None, None, None).arithmetic(_edge())
    assert not cert_rows.EdgeRows(None, None, [flat], {1}, {}, 1, None, None, None).arithmetic(_edge())
