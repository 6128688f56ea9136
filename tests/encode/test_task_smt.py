"""The task-level encoding's fault check, local first (:meth:`TaskSMT.check_faults`), against the whole unrolling."""

from __future__ import annotations

import pytest
import z3

from gravitas_smt.encode.task_level import task_problem
from gravitas_smt.encode.task_smt import TaskSMT
from gravitas_smt.errors import ModelError
from gravitas_smt.gtn import make_gtn, make_task
from gravitas_smt.lang.decl import VarDecl
from gravitas_smt.mission.build import mission_gtn
from gravitas_smt.survey.decisions import decision_problem
from gravitas_smt.survey.task_level import survey_horizon, survey_pruning
from tests.gtn.pipeline_oracle import family


def _whole(enc: TaskSMT) -> bool:
    """Whether some step within the horizon faults: every condition on the unrolling (the check before)."""
    if not enc.faults:
        return False
    s = z3.Solver()
    s.add(enc.core)
    s.add(z3.Or([z3.And(enc.fire[j][t], fc) for j, t, fc, _ in enc.faults]))
    r = s.check()
    assert r != z3.unknown
    return r == z3.sat


def _local_check(enc: TaskSMT) -> bool:
    try:
        enc.check_faults()
    except ModelError as exc:
        assert exc.trace  # a fault found comes with the run that reaches it
        return True
    return False


def _gtns():
    """Small GTNs with faults that are: reachable at once, reachable only later, locally possible but never
    reached (the unrolling must refute them), and none."""
    x3 = [VarDecl("x", (0,), lo=0, hi=3)]
    yield "at once", make_gtn([make_task("bump", "x < 3", "x += 2;"), make_task("main", subtasks=["bump"])],
                              "main", x3)
    # two executions of inc before bump: the fault (x = 4) only at the third step
    inc = make_task("inc", "x < 2", "x += 1;")
    big = make_task("big", "x == 2", "x += 2;")
    yield "later", make_gtn([inc, big, make_task("main", subtasks=["inc", "big"])], "main",
                            x3 + [VarDecl("n", (0,), lo=0, hi=5)])
    # y + 3 is out of range from y = 1 locally, but y is 0 whenever once fires (the flag): never reached
    once = make_task("once", "f == 0", "f = 1; y += 3;")
    yield "unreached", make_gtn([once, make_task("main", subtasks=["once"])], "main",
                                [VarDecl("f", (0,), lo=0, hi=1), VarDecl("y", (0,), lo=0, hi=3)])
    yield "none", make_gtn([make_task("dec", "x > 0", "x -= 1;"), make_task("main", subtasks=["dec"])], "main",
                           [VarDecl("x", (3,), lo=0, hi=3)])
    yield "pipeline", family.pipeline(2, 1)


@pytest.mark.parametrize("name,g", list(_gtns()), ids=[n for n, _ in _gtns()])
def test_the_local_first_fault_check_agrees_with_the_whole_unrolling(name, g):
    prob = task_problem(g, 4) if name != "pipeline" else task_problem(g)
    want = _whole(TaskSMT(prob))
    enc = TaskSMT(prob)
    assert _local_check(enc) == want
    assert want == (name in ("at once", "later"))
    st = enc.fault_stats
    assert st["local"] + st["unrolled"] == st["conditions"] <= len(enc.faults)
    if name == "unreached":  # locally possible: only the unrolling refutes it
        assert st["unrolled"] > 0


def test_a_later_fault_is_reported_at_its_step():
    g = dict(_gtns())["later"]
    with pytest.raises(ModelError, match="outside its range") as exc:
        TaskSMT(task_problem(g, 4)).check_faults()
    assert exc.value.trace[-3:] == ("inc", "inc", "big")


def test_the_survey_gtn_index_faults_are_refuted_locally():
    from gravitas_smt.mission.spec import Area, Mission

    m = Mission((0, 0), (100, 0), 400, (Area("A", (10, 0), 30, 30, 500), Area("B", (60, 40), 20, 20, 300)))
    for level in (1, 2):
        d = decision_problem(m, level)
        prob = survey_pruning(d)(task_problem(mission_gtn(m, level), survey_horizon(d)[0]))
        enc = TaskSMT(prob)
        try:
            enc.check_faults(30)
        except ModelError as exc:  # Λ's range may stay undecided on a loaded machine; nothing is found
            assert not exc.trace, exc
        left, count = enc._local_faults(sorted(set().union(*enc.live)), None)
        assert left and {msg.split(" ")[0] for _, _, _, msg in left} == {"Lambda"}  # only Λ's global range
        assert enc.fault_stats["local"] == count - len(left)


def _two_gains():
    """Λ:{0..3} and a task adding 2 at most twice (its counter): the second execution faults (Λ = 4)."""
    gain = make_task("gain", "n < 2", "n += 1; Lambda += 2;")
    return make_gtn([gain, make_task("main", subtasks=["gain"])], "main",
                    [VarDecl("n", (0,), lo=0, hi=2), VarDecl("Lambda", (0,), lo=0, hi=3)])


def test_the_objective_range_counts_executions_under_their_caps():
    enc = TaskSMT(task_problem(_two_gains()))
    assert enc.H == 2 and enc.objective_range() == (0, 2)  # before the last step: one execution at most
    with pytest.raises(ModelError, match="Lambda written outside its range"):
        enc.check_faults()


def test_a_wrong_group_is_not_trusted_by_the_fault_check():
    # claimed: gain never executes (cap 0). Trusted, the objective's range would be {0..0} and the fault
    # (Λ = 4 at the second execution) refuted locally; check_groups refutes the claim and drops it
    prob = task_problem(_two_gains())
    enc = TaskSMT(prob, groups=[(frozenset({"gain"}), 0)])
    with pytest.raises(ModelError, match="Lambda written outside its range") as exc:
        enc.check_faults()
    assert enc.proven_groups == [] and exc.value.trace == ("gain", "gain")
    right = TaskSMT(prob, groups=[(frozenset({"gain"}), 2)])
    assert right.check_groups() == [(frozenset({"gain"}), 2)]


@pytest.mark.parametrize("name,g", list(_gtns())[2:], ids=[n for n, _ in list(_gtns())[2:]])
def test_the_structure_and_the_flags_are_implied_by_the_core(name, g):
    # both relaxations (check_groups' and solve's first check) must be subsets of what the unrolling says
    enc = TaskSMT(task_problem(g, 4) if name != "pipeline" else task_problem(g))
    s = z3.Solver()
    s.add(enc.core)
    s.add(z3.Not(z3.And(enc.structure + enc.flag_core)))
    assert s.check() == z3.unsat
    assert enc.flag_core or name == "none"


def test_the_structure_check_proves_only_what_its_constraints_refute():
    # solve's first check: the step structure, the caller's constraints and Λ > best alone (a subset of the search)
    enc = TaskSMT(task_problem(family.pipeline(2, 1)))
    q = z3.Int("q")
    enc.extra = [enc.lam < 50, q * 3 == enc.lam]  # some Λ in 11..49 is a multiple of 3: not refuted
    assert enc._structure_refutes(10, None) is False
    enc.extra = [2 * enc.lam + 3 * q == 7, q > enc.lam]  # arithmetic left after elimination: the default solver
    assert enc._structure_refutes(10, None) is True
    enc.extra = [z3.Not(enc.used[0])]  # the data state is not part of it: Λ is free there, nothing refuted
    assert enc._structure_refutes(10, None) is False
    enc.extra = [z3.Not(enc.used[0]), enc.used[1]]  # against the structure itself (a plan is a prefix)
    assert enc._structure_refutes(10, None) is True


def _small_survey(level: int):
    from gravitas_smt.mission.spec import Area, Mission

    m = Mission((0, 0), (100, 0), 400, (Area("A", (10, 0), 30, 30, 500), Area("B", (60, 40), 20, 20, 300)))
    return mission_gtn(m, level)


_RUNS = [*list(_gtns())[1:], ("survey L1", _small_survey(1)), ("survey L2", _small_survey(2))]


# the Level 2 survey (the dearest run count; Level 1 takes the same path fast) in the slow tier
@pytest.mark.parametrize("name,g", [pytest.param(n, g, marks=pytest.mark.slow) if n == "survey L2" else (n, g)
                                    for n, g in _RUNS], ids=[n for n, _ in _RUNS])
def test_the_step_structure_is_the_automatons_runs(name, g):
    # the structure's models, on the edge literals, are exactly the runs of the task automaton of at most H edges
    # from its initial configuration, each a prefix (the configuration follows the edge of the step before)
    prob = task_problem(g, 3 if name == "pipeline" else 4)
    enc = TaskSMT(prob)
    aut, H = prob.automaton, enc.H
    want, todo = set(), [(aut.initial, ())]
    while todo:
        q, run = todo.pop()
        want.add(run)
        if len(run) < H:
            todo += [(e.dst, (*run, k)) for k, e in enumerate(aut.edges) if e.src == q]
    s = z3.Solver()
    s.add(enc.structure)
    lits = [(j, k, enc.x[j][k]) for j in range(H) for k in range(len(aut.edges)) if not z3.is_false(enc.x[j][k])]
    got = set()
    while s.check() == z3.sat:
        m = s.model()
        on = {(j, k) for j, k, x in lits if z3.is_true(m.eval(x, model_completion=True))}
        run = []
        for j in range(H):
            ks = [k for k in range(len(aut.edges)) if (j, k) in on]
            assert len(ks) <= 1
            if not ks:
                break
            run.append(ks[0])
        assert len(run) == len(on)  # a used step follows only used steps
        got.add(tuple(run))
        s.add(z3.Or([z3.Not(x) if (j, k) in on else x for j, k, x in lits]))
    assert got == want


@pytest.mark.parametrize("level,areas,seed", [(1, 6, 1), (1, 8, 4), (2, 4, 2)])
def test_the_structure_checks_stages_answer_as_one_complete_solver(monkeypatch, level, areas, seed):
    # solve's first check on the survey's own query (the step structure, the survey stage's tree clauses, Λ > best):
    # its staged solvers (the SAT solver alone first) give the verdict of Z3's default solver on the same query, at
    # the front end's bound and around it
    from gravitas_smt import planning
    from gravitas_smt.mission.generate import generate_mission

    seen = []
    real = TaskSMT._structure_refutes

    def spy(self, best, deadline):
        seen.append((self, best))
        return real(self, best, deadline)

    monkeypatch.setattr(TaskSMT, "_structure_refutes", spy)
    r = planning.plan(generate_mission(areas, seed * 1000 + areas), level, engine="gtn-smt", timeout=60)
    assert r.status.value == "optimal" and seen
    enc, best = seen[0]
    for bound in (best, best - 1, best - 1000, best + 1000):
        s = z3.Solver()
        s.from_string(enc.structure_text)
        s.add(enc.extra + [enc.lam > bound])
        want = s.check()
        assert want != z3.unknown
        assert real(enc, bound, None) is (want == z3.unsat), bound
    assert real(enc, best, None) is True  # the survey's proof: the tree's clauses refute every better plan


def test_the_structure_check_takes_the_steps_up_to_the_last_one_the_constraints_name():
    # the rows of the steps after the last one a caller's text names (fire_text) are left out of the structure check
    # (equisatisfiable: those steps stay unused); literals handed out as terms or declarations name every step
    enc = TaskSMT(task_problem(family.pipeline(2, 1)))
    H = enc.H
    assert enc._structure_upto(H - 1) == enc.structure_text and enc._named_upto() == -1
    t = next(t for t in enc.tasks if enc.fire_text(1, t) != "false")
    assert enc._named_upto() == 1 and len(enc._structure_upto(1)) < len(enc.structure_text)
    lit = z3.Bool(enc.fire_text(1, t).strip("|")) if enc.fire_text(1, t).startswith("|") else None
    if lit is not None:  # one edge: the literal itself; a plan may use step 1 (nothing refuted), not step 1 alone
        enc.extra = [lit]
        assert enc._structure_refutes(-10**9, None) is False
    enc.extra = [z3.Not(enc.used[0]), enc.used[1]]  # the terms name every step: the whole structure refutes it
    assert enc._named_upto() == H - 1
    assert enc._structure_refutes(10, None) is True
