"""Dominance pruning against the full search, on random models with resources and on the survey.

- pruned and unpruned searches give the same verdict, optimum and (for plain
  reachability, breadth first) witness length, or both a model error;
- what the analysis calls a resource really is one: on pairs of reachable
  states at one place, the larger one can take every step the smaller one takes
  and stays larger (the simulation the pruning relies on), checked with the
  reference interpreter, not the analysis;
- ``check --format json`` and ``plan`` say whether pruning was used.
"""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.cli import main
from gravitas_smt.csp import parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.semantics import resolve_conditions
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit.store import Limits, Search
from gravitas_smt.lang.interp import evaluate, execute
from gravitas_smt.mission import generate_mission
from gravitas_smt.planning import plan
from gravitas_smt.result import Verdict
from gravitas_smt.ts.resources import analyse
from tests._twins import slow_twin

conds = st.sampled_from(["x == 0", "x != 1", "y < 2", "y == 1", "x < y", "true"])
moves = st.sampled_from(["x = (x + 1) % 3;", "y = (y + 2) % 3;", "x = y;", "", "h = x;"])
#: rarely: a guard, an update or a value step that is not monotone in e or L (the analysis must refuse it)
odd_guards = st.sampled_from(["e == 2", "e <= 3", "L < 2", "e >= 1"])
odd_updates = st.sampled_from(["e += 1;", "e = 3;", "x = e % 3;", "e -= 1;", "L -= e;", "L += x;", "L += 2;"])


@st.composite
def branches(draw, name: str):
    kind = draw(st.sampled_from(["spend"] * 6 + ["free"] * 3 + ["odd"]))
    guard = [draw(conds)]
    body = draw(moves)
    if kind == "spend":  # guarded like the survey's legs: e >= c, then e -= c, and a gain or loss of L
        c = draw(st.integers(1, 3))
        guard.append(draw(st.sampled_from([f"e >= {c}", f"e > {c - 1}", f"{c} <= e"])))
        body = f"e -= {c}; L += {draw(st.integers(-c, 3))};" + body
    elif kind == "odd":
        guard.append(draw(odd_guards))
        body = draw(odd_updates) + body
    return f"[{' && '.join(guard)}] {name}{{{body}}} -> P{draw(st.integers(0, 2))}()"


@st.composite
def resource_models(draw):
    energy = draw(st.integers(2, 7))
    procs = []
    for p in range(3):
        bs = [draw(branches(f"a{p}{j}")) for j in range(draw(st.integers(2, 4)))]
        procs.append(f"P{p}() = {' [] '.join(bs)};")
    goal = draw(conds) + draw(st.sampled_from(["", " && e >= 1", " && e <= 2", " && L > 0"]))
    query = draw(st.sampled_from(["", " with max(L)", " with min(L)", " with max(e)", " with max(L + e)"]))
    return (
        f"var e:{{0..{energy}}} = {energy};\nvar L:{{-12..24}} = 0;\nvar x:{{0..2}} = 0;\nvar y:{{0..2}} = 0;\n"
        "var h:{0..2} = 0;\n" + "\n".join(procs) + f"\n#define goal ({goal});\n#assert P0() reaches goal{query};\n"
    )


def outcome(model, dominance: bool):
    try:
        r = check(model, 0, dominance=dominance, max_states=200_000)
    except ModelError:
        return ("model error",), None
    length = len(r.witness) if r.witness is not None and model.assertions[0].objective is None else None
    return (r.verdict, r.value, length), r


@settings(max_examples=25, deadline=None)
@given(resource_models())
def test_pruned_and_full_search_agree(text):
    model = parse_model(text)
    full, _ = outcome(model, False)
    pruned, r = outcome(model, True)
    assert pruned == full
    assert full[0] is not Verdict.INCONCLUSIVE
    if r is not None:
        assert r.stats.extra["dominance"] in (True, False)


def _places(text: str):
    """Reachable states (full search), the analysis, and the state's place and resource vector."""
    model = parse_model(text)
    a = model.assertions[0]
    ts = build_system(model, a.process)
    obj = None if a.objective is None else resolve_conditions(a.objective, model.conditions)
    an = analyse(ts, resolve_conditions(a.condition, model.conditions), obj, a.sense if obj is not None else None,
                 exhaustive=obj is not None)
    search = Search(ts, Limits(max_states=None))
    try:
        search.run(lambda i, s, nxt: False)
    except ModelError:
        return None
    return ts, an, search.store.states


@settings(max_examples=15, deadline=None)
@given(resource_models())
def test_a_resource_is_one_on_every_pair_of_reachable_states(text):
    got = _places(text)
    if got is None:
        return
    ts, an, states = got
    res = {r.offset: r.polarity for r in an.resources}
    if not res:
        return
    unread = {ts.layout[n].offset for n in an.unread}

    def place(s):
        return s[0], tuple(v for i, v in enumerate(s[1]) if i not in res and i not in unread)

    def geq(t, s):
        return all(p * t[1][i] >= p * s[1][i] for i, p in res.items())

    groups: dict = {}
    for s in states:
        groups.setdefault(place(s), []).append(s)
    for group in groups.values():
        for s, t in itertools.permutations(group[:6], 2):
            if not geq(t, s):
                continue
            for e in ts.outgoing(s[0]):
                try:
                    if not evaluate(e.guard, ts.env, s[1]):
                        continue
                    s2 = list(s[1])
                    execute(e.update, ts.env, s2)
                except ModelError:
                    continue
                assert evaluate(e.guard, ts.env, t[1]), f"{e.label} enabled in {s} but not in {t}"
                t2 = list(t[1])
                try:
                    execute(e.update, ts.env, t2)
                except ModelError:
                    continue  # past the better bound: a real fault, met by both searches
                assert place((e.dst, tuple(t2))) == place((e.dst, tuple(s2)))
                assert geq((e.dst, tuple(t2)), (e.dst, tuple(s2)))


def test_check_json_says_whether_pruning_was_used(tmp_path, capsys):
    f = tmp_path / "m.csp"
    f.write_text(
        "var e:{0..9} = 9; // @resource e\nvar x:{0..3} = 0;\nvar L:{0..50} = 0;\n"
        "P() = [e >= 2 && x < 3] a{e -= 2; x++; L += 3;} -> P() [] [e >= 1] b{e -= 1; L += 1;} -> P()\n"
        "   [] [e >= 3 && x < 3] c{e -= 3; x++; L += 2;} -> P();\n"
        "#define goal (x == 3);\n#assert P() reaches goal with max(L);\n"
    )
    assert main(["check", str(f), "--format", "json"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert main(["check", str(f), "--format", "json", "--no-dominance"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert on["value"] == off["value"] == 12
    assert on["stats"]["dominance"] is True
    assert on["stats"]["dominated_states"] + on["stats"]["retired_states"] > 0
    assert "e" in on["stats"]["resources"]
    assert off["stats"]["dominance"] is False and on["stats"]["states"] < off["stats"]["states"]
    assert main(["check", str(f), "--resource", "x"]) == 2
    assert "x is not provably a resource" in capsys.readouterr().err


@pytest.mark.parametrize("level,areas,seed", [(1, 4, 1), (2, 3, 2), pytest.param(2, 4, 5, marks=pytest.mark.slow)])
def test_survey_plans_agree_with_and_without_pruning(level, areas, seed):
    m = generate_mission(areas, seed)
    on, off = plan(m, level, "explicit"), plan(m, level, "explicit", dominance=False)
    assert on.status.value == off.status.value == "optimal"
    assert on.lambda_ == off.lambda_
    assert on.stats.extra["dominance"] is True and off.stats.extra["dominance"] is False
    assert on.stats.states < off.stats.states


@pytest.mark.parametrize(("n", "seed"), [(5, 1), (6, 3), (7, 2)])
def test_pipeline_family_optimum_with_pruning_matches_its_oracle(n, seed):
    """The own non-survey family (energy reset by the once-only dock, time, Λ): pruned on three resources."""
    from gravitas_smt.gtn import to_csp
    from tests.gtn.pipeline_oracle import family
    from tests.gtn.pipeline_oracle import optimum as oracle

    model = parse_model(to_csp(family.pipeline(n, seed)))
    r = check(model, 0)
    assert r.stats.extra["dominance"] is True
    assert set(r.stats.extra["resources"]) == {"energy", "time", "Lambda"}
    assert r.verdict is Verdict.VALID and r.value == oracle(family.instance(n, seed))[0]


def test_a_fault_inside_a_chain_of_unstored_steps_reports_the_whole_trace():
    text = (
        "var e:{0..5} = 5;\nvar x:{0..3} = 0;\nvar L:{0..9} = 0;\n"
        "P() = [e >= 1] a{e -= 1; L += 1;} -> Q();\nQ() = b{x = x + 5;} -> P();\n"
        "#define goal (x == 1);\n#assert P() reaches goal with max(L);\n"
    )
    model = parse_model(text)
    traces = []
    for dominance in (True, False):
        with pytest.raises(ModelError, match="outside its range") as err:
            check(model, 0, dominance=dominance)
        traces.append(err.value.trace)
    assert traces[0] == traces[1] == ("a",)


test_pruned_and_full_search_agree_many = slow_twin(test_pruned_and_full_search_agree, max_examples=400)


test_a_resource_is_one_on_every_pair_of_reachable_states_many = slow_twin(
    test_a_resource_is_one_on_every_pair_of_reachable_states, max_examples=300
)


def _place_figures(model, bnb):
    try:
        r = check(model, 0, max_states=200_000, branch_and_bound=bnb)
    except ModelError as exc:
        return ("model error", str(exc), exc.trace)
    x = r.stats.extra
    return (r.verdict, r.value, r.witness, r.stats.states, r.stats.transitions, x.get("dominated_states"),
            x.get("retired_states"), x.get("chained_states"), x.get("pump_checks"), x.get("pump_twin_checks"))


def _with_and_without_fixed_cells(model, bnb):
    """The figures of a check with the cells no edge writes left out of the place (as the engine does), and with
    every visible cell in it (as before): the same states must be explored."""
    from gravitas_smt.explicit import dominance

    cut = _place_figures(model, bnb)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(dominance, "fixed_cells", lambda system: set())
        whole = _place_figures(model, bnb)
    return cut, whole


@settings(max_examples=15, deadline=None)
@given(resource_models(), st.sampled_from(["", "var t[3] = [2, 0, 1];\n"]), st.sampled_from([None, False]))
def test_a_place_without_the_cells_no_edge_writes_explores_the_same_states(text, table, bnb):
    if table:  # a constant table the guards read, as the GTN templates' distance tables are
        text = table + text.replace("x < y", "t[x] < y")
    cut, whole = _with_and_without_fixed_cells(parse_model(text), bnb)
    assert cut == whole


@pytest.mark.parametrize(("n", "seed"), [(5, 1), (6, 3)])
def test_the_pipeline_place_leaves_out_its_constant_tables_and_explores_the_same_states(n, seed):
    from gravitas_smt.explicit.dominance import Antichains, fixed_cells
    from gravitas_smt.gtn import to_csp
    from tests.gtn.pipeline_oracle import family

    text = to_csp(family.pipeline(n, seed))
    model = parse_model(text)
    system = build_system(model, model.assertions[0].process)
    fixed = fixed_cells(system)
    tables = [line.split()[1].split("[")[0] for line in text.splitlines() if line.endswith("// constant table")]
    assert tables and all(system.layout[t].offset in fixed for t in tables)
    assert system.layout["inspected"].offset not in fixed  # written by the inspections
    a = analyse(system, None, None, None)
    chains = Antichains(system, a)
    s0 = system.initial()
    assert len(chains.place(s0)[1]) <= len(system.layout.visible) - len(fixed)
    for bnb in (None, False):
        cut, whole = _with_and_without_fixed_cells(model, bnb)
        assert cut == whole
