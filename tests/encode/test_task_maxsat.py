"""The direct MaxSAT encoding of a GTN agrees with the oracle, the direct semantics and smt, or says why not."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gravitas_smt.encode import task_maxsat
from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_maxsat import METHODS, NotApplicable, TaskMaxSAT
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import EncodingError, InternalError, ModelError, OptionError
from gravitas_smt.gtn import Conversion, Resource, make_gtn, make_task, optimum
from gravitas_smt.gtn.semantics import reachable
from gravitas_smt.gtn_plan import plan_gtn
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.result import Status
from tests._twins import slow_twin
from tests.gtn.pipeline_oracle import family
from tests.gtn.pipeline_oracle import optimum as oracle
from tests.gtn.test_roundtrip import gtns


def _pipeline_agrees(n: int, seed: int, method: str) -> None:
    r = plan_gtn(family.pipeline(n, seed), "maxsat", encoding={"method": method})  # replayed by plan_gtn
    assert r.status is Status.OPTIMAL
    assert r.lambda_ == oracle(family.instance(n, seed))[0]


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(1, 2), seed=st.integers(0, 1000))
def test_maxsat_agrees_with_the_pipeline_oracle_quick(n, seed, method):
    _pipeline_agrees(n, seed, method)


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(3, 4), seed=st.integers(0, 1000))
def test_maxsat_agrees_with_the_pipeline_oracle(n, seed, method):
    _pipeline_agrees(n, seed, method)


def test_the_default_linear_search_proves_six_segments():
    r = plan_gtn(family.pipeline(6, 2), "maxsat", search=False)  # the linear search alone, from its own models
    assert r.status is Status.OPTIMAL and r.lambda_ == oracle(family.instance(6, 2))[0]
    assert r.stats.search.startswith("pysat linear search") and r.stats.extra["models"] >= 1


def _smt_value(prob):
    """smt's best Λ within the problem's horizon (None: no plan), or raise its ModelError/EncodingError."""
    enc = TaskSMT(prob)
    enc.check_faults()
    best, proven, _ = enc.solve()
    assert proven
    return None if best is None else best[1]


def _check_random(g) -> None:
    try:
        prob = task_problem(g)
    except OptionError:  # no complete bound: compare within a horizon
        prob = task_problem(g, 4)
    try:
        enc = TaskMaxSAT(prob)
    except NotApplicable:
        assume(False)
    try:
        want = _smt_value(prob) if prob.automaton.edges else EncodingError  # TaskSMT needs an edge (z3.AtMost)
    except EncodingError:  # a conversion smt cannot tabulate: the direct semantics decides
        want = EncodingError
    except ModelError:
        with pytest.raises(ModelError):
            enc.check_faults()
        return
    _invariants_hold(g, enc)
    enc.check_faults()
    best, proven, _ = enc.solve()
    assert proven
    got = None if best is None else best[1]
    rc2, proven, _ = TaskMaxSAT(prob, method="rc2").solve()  # the linear search (default) and RC2 agree
    assert proven and (None if rc2 is None else rc2[1]) == got
    if prob.complete:
        direct = optimum(g)
        assert got == (direct.value if direct else None)
    if want is not EncodingError:
        assert got == want
    if best is not None and prob.complete:
        r = plan_gtn(g, "maxsat")  # the plan replays, on the GTN and on its transition system
        assert r.lambda_ == got and r.status is Status.OPTIMAL


def _invariants_hold(g, enc) -> None:
    """Every invariant the encoding found holds in every state the direct semantics reaches."""
    try:
        states = reachable(g, max_states=2000)
    except ModelError:
        return
    for v in states:
        for clause in enc.invariants:
            assert any((v[o] == val) == pos for o, val, pos in clause), (clause, v)


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(gtns())
def test_maxsat_agrees_with_smt_and_the_semantics_quick(g):
    _check_random(g)


test_maxsat_agrees_with_smt_and_the_semantics = slow_twin(
    test_maxsat_agrees_with_smt_and_the_semantics_quick, max_examples=80,
    name="test_maxsat_agrees_with_smt_and_the_semantics")


# ---------------------------------------------------------------- resets, productions, faults
def _recharge_gtn(produce: bool):
    """Two jobs and a recharge (a reset ``energy = 6`` or a production ``+= 3``) with ⌊t^1.2⌋ time costs."""
    recharge = (make_task("recharge", "charged == 0", "charged = 1;", produces={"energy": 3}) if produce
                else make_task("recharge", "charged == 0", "charged = 1; energy = 6;", consumes={"time": 2}))
    tasks = [
        make_task("job(1)", "done1 == 0", "done1 = 1;", consumes={"energy": 4, "time": 3}, reward=20),
        make_task("job(2)", "done2 == 0", "done2 = 1;", consumes={"energy": 5, "time": "1 + 2 * done1"},
                  reward=25),
        recharge,
        make_task("work", subtasks=["job(1)", "job(2)", "recharge"]),
    ]
    variables = [VarDecl(v, (0,), lo=0, hi=1) for v in ("done1", "done2", "charged")]
    return make_gtn(tasks, "work", variables,
                    resources=[Resource("energy", 6, Conversion("linear", (1.0,))),
                               Resource("time", 9, Conversion.paper(1.0, 1.2))])


@pytest.mark.parametrize("produce", [False, True])
def test_resets_and_productions_of_a_resource_agree_with_the_semantics(produce):
    g = _recharge_gtn(produce)
    enc = TaskMaxSAT(task_problem(g))
    assert enc.resources == ["energy", "time"]  # counted, not one-hot
    r = plan_gtn(g, "maxsat")
    assert r.status is Status.OPTIMAL and r.lambda_ == optimum(g).value
    assert plan_gtn(g, "smt").lambda_ == r.lambda_


def test_a_reachable_fault_is_reported_with_its_trace():
    g = make_gtn([make_task("inc", "x < 3", "x += 2;"), make_task("main", subtasks=["inc"])], "main",
                 [VarDecl("x", (0,), lo=0, hi=3)])
    with pytest.raises(ModelError, match="task inc: effect 1:1: x = 4 is outside its range") as exc:  # as explicit
        plan_gtn(g, "maxsat")
    assert exc.value.trace == ("inc", "inc")


# ---------------------------------------------------------------- invariants
def test_position_invariants_drop_the_leaves_no_state_reaches():
    enc = TaskMaxSAT(task_problem(family.pipeline(3, 0)))
    names = {tuple((enc.cell_name[o], v, pos) for o, v, pos in c) for c in enc.invariants}
    for k in (1, 2, 3):  # only inspect(k) moves to k, and it marks k inspected
        assert (("pos", k, False), (f"inspected[{k}]", 1, True)) in names
    assert (("inspected[0]", 1, False),) in names  # no task writes it
    assert enc.unreachable == 3  # inspect(k) from pos k with k not inspected
    _invariants_hold(family.pipeline(3, 0), enc)


def test_the_invariants_change_no_optimum():
    prob = task_problem(family.pipeline(2, 1))
    without = TaskMaxSAT(prob, invariants=False)
    assert without.invariants == [] and without.unreachable == 0
    values = {TaskMaxSAT(prob, invariants=on).solve()[0][1] for on in (True, False)}
    assert values == {oracle(family.instance(2, 1))[0]}


def test_a_candidate_that_a_task_breaks_is_no_invariant():
    # x = 1 -> y = 1 holds after a, but b then clears y
    g = make_gtn([make_task("a", "x == 0", "x = 1; y = 1;", reward=1), make_task("b", "y == 1", "y = 0;"),
                  make_task("main", subtasks=["a", "b"])], "main",
                 [VarDecl("x", (0,), lo=0, hi=1), VarDecl("y", (0,), lo=0, hi=1)])
    enc = TaskMaxSAT(task_problem(g, 3))
    x, y = enc.layout["x"].offset, enc.layout["y"].offset
    assert ((x, 1, False), (y, 1, True)) not in enc.invariants
    _invariants_hold(g, enc)


# ---------------------------------------------------------------- refusals
def test_a_consumption_that_reads_a_resource_is_refused():
    g = make_gtn([make_task("go", "sent == 0", "sent = 1;", consumes={"energy": "energy / 2 + 1"}, reward=5),
                  make_task("main", subtasks=["go"])], "main", [VarDecl("sent", (0,), lo=0, hi=1)],
                 resources=[Resource("energy", 10, Conversion("linear", (1.0,)))])
    why = r"the guard of go reads energy in \(energy >= \(\(energy / 2\) \+ 1\)\)"
    with pytest.raises(NotApplicable, match=r"maxsat does not apply: energy is written and has no declared "
                                            r"range \(" + why):
        plan_gtn(g, "maxsat")
    assert plan_gtn(g, "smt").lambda_ == optimum(g).value  # smt still answers it


def test_a_written_cell_without_a_finite_range_is_refused():
    g = make_gtn([make_task("inc", "n < 3", "n += 1;", reward=1), make_task("main", subtasks=["inc"])],
                 "main", [VarDecl("n", (0,))])
    with pytest.raises(NotApplicable, match=r"n is written and has no declared range.*var n:\{lo..hi\}"):
        plan_gtn(g, "maxsat")


def test_a_huge_range_is_refused():
    g = make_gtn([make_task("inc", "n < 3", "n += 1;", reward=1), make_task("main", subtasks=["inc"])],
                 "main", [VarDecl("n", (0,), lo=0, hi=100_000)])
    with pytest.raises(NotApplicable, match="n has 100001 values"):
        plan_gtn(g, "maxsat")


def test_an_objective_read_by_an_effect_is_refused():
    g = make_gtn([make_task("a", "x == 0", "x = 1; y = Lambda > 3 ? 1 : 0;", reward=2),
                  make_task("main", subtasks=["a"])], "main",
                 [VarDecl("x", (0,), lo=0, hi=1), VarDecl("y", (0,), lo=0, hi=1)])
    with pytest.raises(NotApplicable, match="the effect of a reads Lambda: Λ is not a sum"):
        plan_gtn(g, "maxsat")


def test_the_refusal_is_bad_input_in_the_cli(tmp_path, capsys):
    from gravitas_smt.cli import main

    src = tmp_path / "m.py"
    src.write_text(
        "from gravitas_smt.gtn import make_gtn, make_task\n"
        "from gravitas_smt.lang.decl import VarDecl\n"
        "mission = make_gtn([make_task('inc', 'n < 3', 'n += 1;', reward=1),"
        " make_task('main', subtasks=['inc'])], 'main', [VarDecl('n', (0,))])\n"
    )
    assert main(["plan", f"{src}:mission", "--engine", "maxsat"]) == 2
    err = capsys.readouterr().err
    assert "maxsat does not apply: n is written and has no declared range" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- phase hints
def test_phase_hints_keep_the_optimum_and_follow_a_plan():
    prob = task_problem(family.pipeline(3, 1))
    want = oracle(family.instance(3, 1))[0]
    plan = plan_gtn(family.pipeline(3, 1), "maxsat").plan
    enc = TaskMaxSAT(prob, phases=plan)
    lits = set(enc._phase_literals())
    assert enc.decode({x for x in lits if x > 0}) == plan  # the hint's model is the plan's
    for hint in (plan, "false", ("transmit", "transmit")):  # the last is no plan: every variable false first
        assert TaskMaxSAT(prob, phases=hint).solve()[0][1] == want
    assert TaskMaxSAT(prob, method="rc2", rc2={"solver": "g4"}, phases=None).solve()[0][1] == want
    assert TaskMaxSAT(prob, method="rc2", phases=plan).solve()[0][1] == want
    assert set(TaskMaxSAT(prob, phases=("transmit", "transmit"))._phase_literals()) == {
        -v for v in range(1, enc.cnf.pool.top + 1)}


# ---------------------------------------------------------------- the linear search
def _jobs(k: int):
    """``k`` optional once-only jobs worth 1, 2, 4, ...: every Λ in 0 .. 2^k - 1 is some plan's."""
    tasks = [make_task(f"job({i})", f"done[{i}] == 0", f"done[{i}] = 1;", reward=2**i) for i in range(k)]
    tasks.append(make_task("work", subtasks=[f"job({i})" for i in range(k)]))
    return make_gtn(tasks, "work", [VarDecl("done", (0,) * k, shape=(k,), lo=0, hi=1)])


@pytest.mark.parametrize("solver", ["g42", "g4", "cd15"])
@pytest.mark.parametrize("k", [2, 3, 4])
def test_the_linear_search_needs_every_cheaper_cost(monkeypatch, k, solver):
    """From a first model one below the optimum, "cost <= c - 1" finds it; a step of 2 claims the wrong one."""
    prob = task_problem(_jobs(k))
    hint = tuple(f"job({i})" for i in range(1, k))  # Λ = 2^k - 2: the first model the hint gives
    best, proven, st = TaskMaxSAT(prob, phases=hint, lsu={"solver": solver}).solve()
    assert proven and best[1] == 2**k - 1 and st["models"] == 2
    monkeypatch.setattr(task_maxsat, "LSU_STEP", 2)  # too strong: skips a cost of one less
    best, proven, _ = TaskMaxSAT(prob, phases=hint, lsu={"solver": solver}).solve()
    assert proven and best[1] == 2**k - 2  # the mutant's wrong "optimum", which the test above rules out


@pytest.mark.parametrize("pb", ["binmerge", "totalizer", "adder", "bdd"])
def test_every_pb_encoding_keeps_the_optimum(pb):
    want = oracle(family.instance(3, 2))[0]
    best, proven, _ = TaskMaxSAT(task_problem(family.pipeline(3, 2)), lsu={"pb": pb}).solve()
    assert proven and best[1] == want


class _Stalls:
    """A pipe end that stops the linear search after its first model (as a time limit would find it)."""

    def __init__(self, conn) -> None:
        self.conn = conn

    def send(self, msg) -> None:
        self.conn.send(msg)
        if msg[0] == "best":
            import time

            time.sleep(120)

    def close(self) -> None:
        self.conn.close()


def test_a_time_limit_answers_the_best_model_so_far_as_feasible(monkeypatch):
    real = task_maxsat._lsu
    monkeypatch.setattr(task_maxsat, "_lsu", lambda hard, softs, conn, *a: real(hard, softs, _Stalls(conn), *a))
    g = family.pipeline(3, 0)
    best, proven, st = TaskMaxSAT(task_problem(g)).solve(timeout=3)
    assert best is not None and not proven and st["models"] == 1
    # the linear search alone: the certificate's search would hand it the optimum, which one unsat call proves
    r = plan_gtn(g, "maxsat", timeout=3, search=False)  # replayed by plan_gtn
    assert r.status is Status.FEASIBLE and "not proven" in r.reason
    assert r.lambda_ <= oracle(family.instance(3, 0))[0]


def test_an_unknown_method_or_pb_encoding_is_refused():
    prob = task_problem(family.pipeline(1, 0))
    with pytest.raises(OptionError, match="unknown maxsat method 'fast'; choose one of lsu, rc2"):
        TaskMaxSAT(prob, method="fast")
    with pytest.raises(OptionError, match="unknown PB encoding 'nope'"):
        plan_gtn(family.pipeline(1, 0), "maxsat", encoding={"lsu": {"pb": "nope"}})


# ---------------------------------------------------------------- window dominance over the leaves
def _two_jobs():
    """Two once-only jobs that commute exactly: either order ends in the same state with the same Λ."""
    tasks = [make_task("a(0)", "done[0] == 0", "done[0] = 1;", consumes={"energy": 4}, reward=9),
             make_task("a(1)", "done[1] == 0", "done[1] = 1;", consumes={"energy": 7}, reward=12),
             make_task("main", subtasks=["a(0)", "a(1)"])]
    return make_gtn(tasks, "main", [VarDecl("done", (0, 0), shape=(2,), lo=0, hi=1)],
                    resources=[Resource("energy", 20, Conversion("linear", (1.0,)))])


def _charge_then_spend():
    """``big`` needs 8 of the 3 units on launch: only ``charge`` (energy = 10) first makes it possible.

    The other order ends with more energy and the same Λ, and comes first lexicographically, but
    needs 8 at the start: it must not dominate.
    """
    tasks = [make_task("big", "b == 0", "b = 1;", consumes={"energy": 8}, reward=20),
             make_task("charge", "c == 0", "c = 1; energy = 10;", consumes={"energy": 1}),
             make_task("main", subtasks=["big", "charge"])]
    return make_gtn(tasks, "main", [VarDecl("b", (0,), lo=0, hi=1), VarDecl("c", (0,), lo=0, hi=1)],
                    resources=[Resource("energy", 3, Conversion("linear", (1.0,)))])


def _value(g, **opts):
    best, proven, _ = TaskMaxSAT(task_problem(g), **opts).solve()
    assert proven
    return None if best is None else best[1]


@pytest.mark.parametrize("make", [_two_jobs, _charge_then_spend])
def test_window_dominance_keeps_the_optimum(make):
    g = make()
    assert _value(g) == _value(g, dominance=False) == optimum(g).value


def test_of_two_equal_orders_exactly_one_is_forbidden(monkeypatch):
    g = _two_jobs()
    enc = TaskMaxSAT(task_problem(g))
    assert len(enc.forbidden) == 1  # a(1) then a(0): a(0) then a(1) is as good and comes first
    assert optimum(g).value == 10 == _value(g)
    monkeypatch.setattr(task_maxsat, "_beats", lambda alt, win, lex: alt >= win)  # no tie-break
    assert _value(g) == 5  # both orders forbidden: the mutant loses the optimum, which the line above rules out


def test_an_alternative_that_needs_more_at_the_start_dominates_nothing(monkeypatch):
    g = _charge_then_spend()
    assert TaskMaxSAT(task_problem(g)).forbidden == []
    assert optimum(g).value == 11 == _value(g)
    real = task_maxsat._no_worse
    monkeypatch.setattr(task_maxsat, "_no_worse",  # ignores what the alternative needs at the start
                        lambda a, w: real({r: (None, *rest) for r, (_, *rest) in a.items()}, w))
    assert TaskMaxSAT(task_problem(g)).forbidden != []
    assert _value(g) < 11  # the mutant forbids the only plan that runs both


def test_window_dominance_changes_no_pipeline_optimum():
    for n, seed in ((3, 0), (4, 2)):
        prob = task_problem(family.pipeline(n, seed))
        enc = TaskMaxSAT(prob)
        assert enc.forbidden  # the family has orders that others beat
        assert {enc.solve()[0][1], TaskMaxSAT(prob, dominance=False).solve()[0][1]} == {
            oracle(family.instance(n, seed))[0]}


def test_a_model_whose_soft_clauses_disagree_with_its_leaves_is_an_internal_error():
    enc = TaskMaxSAT(task_problem(_two_jobs()))
    enc.y_lambda = [(y, lam + 1) for y, lam in enc.y_lambda]  # a wrong objective
    with pytest.raises(InternalError, match="soft clauses cost"):
        enc.solve()


def test_an_amount_that_reads_its_own_counter_says_so():
    # `n = n + 1` reads neither a resource nor Lambda: the counter itself (the third audit's R7)
    g = make_gtn([make_task("inc", "d == 0", "d = 1; n = n + 1;", reward=1), make_task("main", subtasks=["inc"])],
                 "main", [VarDecl("n", (0,)), VarDecl("d", (0,), lo=0, hi=1)])
    with pytest.raises(NotApplicable) as exc:
        plan_gtn(g, "maxsat")
    assert "the amount (n + 1) of n in inc reads n itself (write n += amount or n -= amount)" in str(exc.value)
    assert "a resource or" not in str(exc.value)


# ---------------------------------------------------------------- a task that spends more than its guard requires
def _below_zero(need_u: int):
    # t needs energy >= 3 and spends 3 twice (consumes and by hand): from 5 to -1, the bottom of the order encoding;
    # g gives 2 back once after t (to 1); u, after g, needs energy >= need_u and spends it. Λ: t 5 - 3 (its consumes'
    # conversion), u 3
    t = make_task("t", "energy >= 3 && d == 0", "energy -= 3; d = 1;", consumes={"energy": 3}, reward=5)
    gift = make_task("g", "e == 0 && d == 1", "e = 1; energy += 2;", reward=0)
    u = make_task("u", f"energy >= {need_u} && f == 0 && e == 1", f"energy -= {need_u}; f = 1;", reward=3)
    return make_gtn([t, gift, u, make_task("main", subtasks=["t", "g", "u"])], "main",
                    [VarDecl(n, (0,), lo=0, hi=1) for n in "def"] + [VarDecl("Lambda", (0,))],
                    resources=[Resource("energy", 5)])


@pytest.mark.parametrize(("need_u", "want"), [(1, 5), (2, 2)])
def test_a_resource_spent_below_zero_counts_from_its_bottom(need_u, want):
    # after t, energy is -1 and g makes it 1: u (needs 1) runs, Λ 5; u needing 2 does not (Λ 2). An order encoding
    # clamped at 0 would let g make it 2 and u run: 5 where 2 is the optimum. The bottom is 3 - 6 (t's requirement
    # less what it spends), below the -1 reached
    g = _below_zero(need_u)
    prob = task_problem(g)
    enc = TaskMaxSAT(prob)
    assert enc.bottom["energy"] == -3
    best, proven, _ = enc.solve()
    assert proven and best[1] == want == optimum(g).value
    ex, mx, smt = (plan_gtn(g, e) for e in ("explicit", "maxsat", "smt"))
    assert {(r.status, r.lambda_) for r in (ex, mx, smt)} == {(Status.OPTIMAL, want)}


def test_a_bottom_clamped_at_zero_is_caught():
    g = _below_zero(2)
    enc = TaskMaxSAT(task_problem(g), unroll=False)
    enc.bottom = {r: 0 for r in enc.resources}  # the old encoding's floor: -1 + 2 reads as 2, and u runs
    enc.unroll()
    best, proven, _ = enc.solve()
    assert proven and best[1] == 5 != optimum(g).value


def test_a_spend_without_a_requirement_or_below_a_declared_bound_is_still_refused():
    free = make_task("t", "d == 0", "d = 1;", consumes={"energy": 0}, reward=1)
    spend = make_task("s", "d == 1 && e == 0", "e = 1; energy -= 2;", reward=1)
    g = make_gtn([free, spend, make_task("main", subtasks=["t", "s"])], "main",
                 [VarDecl(n, (0,), lo=0, hi=1) for n in "de"] + [VarDecl("Lambda", (0,))],
                 resources=[Resource("energy", 5)])
    with pytest.raises(NotApplicable, match="s may spend 2 of energy where its guard requires none of it"):
        TaskMaxSAT(task_problem(g))
    t = make_task("t", "fuel >= 3 && d == 0", "fuel -= 3; fuel -= 3; d = 1;", reward=1)
    g = make_gtn([t, make_task("main", subtasks=["t"])], "main",
                 [VarDecl("d", (0,), lo=0, hi=1), VarDecl("fuel", (5,), lo=-2, hi=9), VarDecl("Lambda", (0,))])
    with pytest.raises(NotApplicable, match="below its declared lower bound -2"):
        TaskMaxSAT(task_problem(g))


def _census():
    import importlib.util
    import sys
    from pathlib import Path

    if "task_bound_census" not in sys.modules:
        path = Path(__file__).resolve().parents[2] / "experiments" / "task_bound_census.py"
        spec = importlib.util.spec_from_file_location("task_bound_census", path)
        sys.modules["task_bound_census"] = mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    return sys.modules["task_bound_census"]


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(variant=st.sampled_from("cd"), seed=st.integers(0, 10**6))
def test_maxsat_agrees_with_explicit_on_random_gtns_that_spend_twice_quick(variant, seed):
    # the census's variants c and d: tasks that spend a resource twice (or more than their guard requires)
    import random

    from gravitas_smt.gtn.load import gtn_from_dict

    d = _census().doc(random.Random(seed), variant)
    res = [r["name"] for r in d["resources"]]
    assume(res and any(f"{res[0]} -=" in t.get("effect", "") for t in d["tasks"]))
    g = gtn_from_dict(d, f"<{variant}{seed}>")
    try:
        task_problem(g)
    except OptionError:  # no complete bound: nothing to prove
        assume(False)
    try:
        mx = plan_gtn(g, "maxsat")
    except NotApplicable as exc:
        assert "requires none of it" in str(exc) or "declared" in str(exc) or "no declared range" in str(exc), exc
        return
    ex = plan_gtn(g, "explicit")
    assert (mx.status, mx.lambda_) == (ex.status, ex.lambda_)
    assert mx.status in (Status.OPTIMAL, Status.INFEASIBLE)


test_maxsat_agrees_with_explicit_on_random_gtns_that_spend_twice = slow_twin(
    test_maxsat_agrees_with_explicit_on_random_gtns_that_spend_twice_quick, max_examples=60)


def _spend_below_zero():
    # t: energy 5 -> -1 (needs 3, spends 3 by consumes and 3 by hand); u consumes 1: it cannot follow t
    t = make_task("t", "energy >= 3 && d == 0", "energy -= 3; d = 1;", consumes={"energy": 3}, reward=5)
    u = make_task("u", "e == 0", "e = 1;", consumes={"energy": 1}, reward=1)
    return make_gtn([t, u, make_task("main", subtasks=["t", "u"])], "main",
                    [VarDecl(n, (0,), lo=0, hi=1) for n in "de"] + [VarDecl("Lambda", (0,))],
                    resources=[Resource("energy", 5)])


#: the maxsat engine's three SAT certificates: case by case (concrete), case by case (one query per row), whole
CERTIFICATES = ({}, {"concrete": False}, {"cases": False, "certificate": True})


def test_the_certificate_counts_from_the_bottom_where_a_resource_may_go_below_zero():
    # maxsat_cert / maxsat_cases count a resource's value from its bottom (they were skipped below 0, and the linear
    # search proved it): each certificate proves explicit's 2
    from gravitas_smt.encode.maxsat_cert import SEARCH

    g = _spend_below_zero()
    assert TaskMaxSAT(task_problem(g), unroll=False).bottom["energy"] == -3
    want = plan_gtn(g, "explicit").lambda_
    for kw in CERTIFICATES:
        r = plan_gtn(g, "maxsat", **kw)
        assert (r.status, r.lambda_) == (Status.OPTIMAL, want) and r.stats.search == SEARCH, (kw, r.stats.search)


def _read_at_zero():
    # t: energy 5 -> -1; u needs energy >= 0 and spends none: after t it cannot run, before t it can (Λ 3 + 2)
    t = make_task("t", "energy >= 3 && d == 0", "energy -= 3; d = 1;", consumes={"energy": 3}, reward=5)
    u = make_task("u", "energy >= 0 && e == 0", "e = 1;", reward=3)
    return make_gtn([t, u, make_task("main", subtasks=["t", "u"])], "main",
                    [VarDecl(n, (0,), lo=0, hi=1) for n in "de"] + [VarDecl("Lambda", (0,))],
                    resources=[Resource("energy", 5)])


def test_a_step_encoded_from_a_wrong_floor_fails_the_certificate(monkeypatch):
    # the step's clauses built from a floor of 0 (the old clamp) while the values run from the bottom -3: the
    # certificate, which counts from the bottom, finds no clause for the values -2..0 and refuses (a check counting
    # from 0 would pass the lemma); the linear search still answers
    g = _read_at_zero()
    real = TaskMaxSAT.one_step

    def from_zero(self):
        keep = self.bottom
        self.bottom = {r: 0 for r in keep}
        try:
            one = real(self)
        finally:
            self.bottom = keep
        one.bottom = dict(keep)
        return one

    monkeypatch.setattr(TaskMaxSAT, "one_step", from_zero)
    r = plan_gtn(g, "maxsat")
    assert (r.status, r.lambda_) == (Status.OPTIMAL, plan_gtn(g, "explicit").lambda_)
    assert "lemma: the encoding's step of t (outcome 0) does not bound energy by the outcome's own change" in \
        r.stats.search, r.stats.search


def _double_spend(rnd):
    """2-4 once-only tasks of any order, each needing some energy and spending up to 3 more than it needs."""
    n = rnd.randint(2, 4)
    tasks = []
    for i in range(n):
        need, over = rnd.randint(0, 4), rnd.randint(0, 3)
        cons = rnd.randint(0, need)
        eff = f"f{i} = 1;" + (f" energy -= {need - cons + over};" if need - cons + over else "")
        tasks.append(make_task(f"t{i}", f"energy >= {need} && f{i} == 0", eff,
                               consumes={"energy": cons} if cons else {}, reward=rnd.randint(-2, 6)))
    return make_gtn(tasks + [make_task("main", subtasks=[f"t{i}" for i in range(n)])], "main",
                    [VarDecl(f"f{i}", (0,), lo=0, hi=1) for i in range(n)] + [VarDecl("Lambda", (0,))],
                    resources=[Resource("energy", rnd.randint(2, 8))])


def _certificates_agree(seed: int) -> bool:
    """Each maxsat certificate's answer on ``_double_spend(seed)`` is explicit's and smt's; whether all proved."""
    import random

    from gravitas_smt.encode.maxsat_cert import SEARCH

    g = _double_spend(random.Random(seed))
    ex, sm = plan_gtn(g, "explicit"), plan_gtn(g, "smt")
    assert (ex.status, ex.lambda_) == (sm.status, sm.lambda_)
    proved = True
    for kw in CERTIFICATES:
        r = plan_gtn(g, "maxsat", **kw)
        assert (r.status, r.lambda_) == (ex.status, ex.lambda_), (seed, kw, r.stats.search)
        proved = proved and r.stats.search == SEARCH
    return proved


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6))
def test_maxsat_certificates_agree_on_random_double_spends_quick(seed):
    _certificates_agree(seed)


test_maxsat_certificates_agree_on_random_double_spends = slow_twin(
    test_maxsat_certificates_agree_on_random_double_spends_quick, max_examples=40)


def test_the_certificates_prove_double_spends_below_zero():
    # seeds 0-7 of the generator: every one has a bottom below 0, and every certificate proves it (before: skipped)
    import random

    for seed in range(8):
        assert min(TaskMaxSAT(task_problem(_double_spend(random.Random(seed))), unroll=False).bottom.values()) < 0
        assert _certificates_agree(seed), seed
