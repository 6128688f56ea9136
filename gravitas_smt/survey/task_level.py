"""What the survey knows, given to the generic task-level encoding of its GTN as providers.

The survey mission is planned here as any GTN is: ``mission_gtn(mission, level)``
(:mod:`gravitas_smt.mission.build`) through :func:`gravitas_smt.gtn_plan.plan_gtn`, whose
task-level encodings (:mod:`gravitas_smt.encode.task_smt`, :mod:`~gravitas_smt.encode.task_maxsat`)
know nothing of missions. The survey's own analysis (:mod:`.decisions`, :mod:`.dominance`, and
the survey stage of :func:`survey_stage`: labels, local search, the walk bound's prefix tree)
comes in through plan_gtn's documented keyword arguments:

``pruning`` (:func:`survey_pruning`)
    the plan-length bound from the decision problem: a task-level plan is a run of survey
    decisions, each a transit task then its survey task, then the report's three tasks and
    the final transit and rendezvous; a dead-end transit may end an attempt. So every
    attempt has at most ``2 k + 2 (+ 3 with a report)`` executions, ``k`` the bound on survey
    decisions of :func:`.decisions.mission_bound` (each area once, and the energy of the
    ``k + 1`` cheapest areas). It replaces the generic bound (a sum over the 8 patterns of
    every area at Level 2) with that argument as ``bound_reason``.
``constraints`` (:func:`survey_constraints`, :func:`tree_constraints`, smt only)
    over the encoding's own terms, all keeping some optimal plan (the arguments are those of
    :mod:`.decisions` and :mod:`.dominance`, which the survey's own encodings use together):
    the survey tasks of pruned options never fire; a dominated single decision or pair of
    consecutive decisions (:func:`.dominance.dominated_pairs`) is a forbidden window of
    consecutive tasks from the position before it; the knapsack relaxation bounds Λ and the
    energy by the surveyed areas' best gains and least energies, at the end and (optional
    prefix cuts) at every decision boundary (``busy == 0``). Where the survey stage's prefix
    tree closes, its clauses (and the pruned options' exclusions) instead of the pair windows and
    the knapsack bounds, mapped from decision ``j`` to task step ``2 j + 1`` and each implied by
    ``Λ > lower`` (the tree's contract, argued at :func:`tree_constraints`); the task-level loop
    then refutes them with its step structure alone
    (:meth:`~gravitas_smt.encode.task_smt.TaskSMT.solve`).
``incumbent`` (:func:`survey_incumbent`, smt only)
    the survey stage's best plan, scored by the spec's arithmetic and written as the GTN's task
    names (the mission's events, one task each). plan_gtn replays it and takes it only with the Λ
    it is claimed to have; it is the ``Λ > best`` loop's first bound, never part of a proof.
``groups`` (:func:`survey_groups`, smt only)
    at Level 2 the eight survey tasks of one area execute once at most in all; the encoding
    proves it (the generic once-flag argument over a group, :func:`~gravitas_smt.encode.task_bound.group_bounds`:
    each needs ``done[i] == 0`` to start and sets it to 1; else on the unrolling; a claim it cannot prove is
    dropped) and its fault check then bounds Λ locally
    (:meth:`~gravitas_smt.encode.task_smt.TaskSMT.objective_range`).

:func:`plan_task_level` is the planning engine behind ``gravitas plan --engine gtn-smt``
(the task-level maxsat refuses the mission GTN: its Λ has a declared range); its plan is
replayed on the GTN (by plan_gtn) and on the mission model (by
:func:`gravitas_smt.planning.plan`). Measured: ``docs/decisions/2026-12-16-survey-task-level.md``,
``docs/decisions/2026-12-17-survey-task-level-3x.md``.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import z3

from ..deadline import Deadline, TimeUp
from ..encode import task_bound as _task_bound  # noqa: F401 - see below
from ..errors import InternalError, ModelError
from ..gtn_plan import plan_gtn
from ..mission.build import mission_gtn
from ..mission.evaluate import evaluate_plan
from ..mission.plan import plan_from_trace, trace_from_plan
from ..mission.spec import Mission
from ..mission.tables import FINAL
from ..result import PlanResult, Status
from .decisions import Decision, DecisionProblem, decision_problem, plan_of
from .dominance import dominated_pairs
from .smtlib import _or
from .walk_tree import PrefixTree

# ``_task_bound``: the generic plan-length bound that every plan_gtn call computes (task_problem imports it on first
# use) is loaded with this engine's module, as the survey's own stages are, not inside its first planning call (a
# fresh process: 2.5-3 ms of the call)

#: the report's tasks in the GTN: ``surface``, ``dive`` and ``report``'s own transition
REPORT_TASKS = 3


def task_names(level: int, o: Decision) -> tuple[str, str]:
    """The GTN tasks of one decision: its transit and its survey (:func:`~gravitas_smt.mission.build.mission_gtn`).

    >>> task_names(2, Decision(3, 5, 0, 0, 0, 0)), task_names(1, Decision(3, 0, 0, 0, 0, 0))
    (('goto_3_2', 'survey_3_2_1'), ('goto_3', 'survey_3'))
    """
    if level == 1:
        return f"goto_{o.area}", f"survey_{o.area}"
    c, orient = divmod(o.pattern, 2)
    return f"goto_{o.area}_{c}", f"survey_{o.area}_{c}_{orient}"


def survey_horizon(prob: DecisionProblem) -> tuple[int, str]:
    """The most task executions of any attempt of the mission GTN's root, with the argument."""
    report = REPORT_TASKS if prob.mission.report != "none" else 0
    h = 2 * prob.horizon + 2 + report
    why = (f"survey decisions: {prob.bound_reason}; each is a transit then its survey (2 tasks), "
           f"then {'the report (3 tasks), ' if report else ''}the final transit and the rendezvous, "
           f"or one dead-end transit: at most {h} task executions")
    return h, why


def survey_pruning(prob: DecisionProblem) -> Callable:
    """plan_gtn's ``pruning``: the task problem under the survey's bound, or the generic one if tighter.

    The generic analysis may find no bound at all (the report's ``surface``/``dive`` pair),
    so plan_gtn is given ``horizon=`` the survey's bound (:func:`plan_task_level` does) and
    this makes the problem complete with the survey's argument. A horizon below the bound
    is left as given: an answer is then the best within it.
    """
    h, why = survey_horizon(prob)

    def prune(tp):
        if tp.horizon < h:
            return tp
        generic = tp.bound.horizon
        if generic is not None and generic <= h:
            return replace(tp, horizon=generic, complete=True, bound_reason=tp.bound.reason)
        return replace(tp, horizon=h, complete=True, bound_reason=why)

    return prune


def survey_constraints(prob: DecisionProblem, pairs: bool = True, cuts: bool = False, pruned: bool = True) -> Callable:
    """plan_gtn's ``constraints``: pruned options, dominance windows and the knapsack bounds.

    ``cuts``: the prefix cuts too (off: slower where measured, the decision record). ``pruned`` off: without
    the pruned options' exclusions (:func:`tree_constraints` writes them as text with its clauses).
    """

    def build(enc) -> list[z3.BoolRef]:
        return _constraints(prob, enc, pairs, cuts, pruned)

    return build


def _pruned(prob: DecisionProblem, enc) -> list[str]:
    """The survey tasks of the encoding that belong to options no optimal plan needs (unaffordable or dominated)."""
    kept = {task_names(prob.level, o)[1] for o in prob.options}
    return [t for t in enc.tasks if t.startswith("survey_") and t not in kept]


def _int(t) -> z3.ArithRef:
    return z3.If(t, z3.IntVal(1), z3.IntVal(0)) if z3.is_bool(t) else t


def _constraints(prob: DecisionProblem, enc, pairs: bool, cuts: bool, pruned: bool = True) -> list[z3.BoolRef]:
    m, level, opts, H = prob.mission, prob.level, prob.options, enc.H
    S = enc.S
    out: list[z3.BoolRef] = []

    def fires(j: int, task: str) -> z3.BoolRef:
        return enc.fire[j][task] if 0 <= j < H and task in enc.fire[j] else z3.BoolVal(False)

    # 1. the survey tasks of options no optimal plan needs (unaffordable or dominated) never fire
    if pruned:
        for t in _pruned(prob, enc):
            out += [z3.Not(enc.fire[j][t]) for j in range(H)]
    # 2. dominance between consecutive decisions: a decision starts at an even step (only
    #    decisions come before the report and the rendezvous, two tasks each)
    if pairs:
        grouped: dict[int, dict[int, list[int]]] = {}
        for p, ps in dominated_pairs(prob).items():
            for n1, n2 in ps:
                grouped.setdefault(p, {}).setdefault(n1, []).append(n2)
        for j in range(0, H - 1, 2):
            pos = _int(S[j]["pos"][0])
            for p, by_first in grouped.items():
                for n1, n2s in by_first.items():
                    go1, sv1 = task_names(level, opts[n1])
                    first = z3.And(pos == p, fires(j, go1), fires(j + 1, sv1))
                    if -1 in n2s:
                        out.append(z3.Not(first))
                    elif j + 3 < H:
                        then = z3.Or([fires(j + 3, task_names(level, opts[n])[1]) for n in n2s])
                        out.append(z3.Implies(first, z3.Not(then)))
    # 3. the knapsack relaxation: what the surveyed areas can add to Λ at most, spend at least
    best_gain, least_energy, rend_gain, rend_energy = _knapsack(prob)
    done_H = {i: _int(S[H]["done"][i]) == 1 for i in best_gain}
    rdv_H = _int(S[H]["rdv"][0]) == 1
    lam_H = _int(S[H]["Lambda"][0])

    def rest(j: int | None):
        """Λ the areas surveyed after step ``j`` (all, for None) add at most, and energy they spend."""
        def later(i):
            return done_H[i] if j is None else z3.And(done_H[i], _int(S[j]["done"][i]) == 0)

        rend = rdv_H if j is None else z3.And(rdv_H, _int(S[j]["rdv"][0]) == 0)
        gain = z3.Sum([z3.If(later(i), best_gain[i], 0) for i in best_gain] + [z3.If(rend, rend_gain, 0)])
        spend = z3.Sum([z3.If(later(i), least_energy[i], 0) for i in best_gain] + [z3.If(rend, rend_energy, 0)])
        return gain, spend

    gain, spend = rest(None)
    out.append(lam_H <= gain)
    out.append(spend <= m.energy)
    if cuts:
        for j in range(2, H, 2):
            gain, spend = rest(j)
            boundary = _int(S[j]["busy"][0]) == 0
            out.append(z3.Implies(boundary, lam_H <= _int(S[j]["Lambda"][0]) + gain))
            out.append(z3.Implies(boundary, spend <= _int(S[j]["energy"][0])))
    return out


def _knapsack(prob: DecisionProblem) -> tuple[dict[int, int], dict[int, int], int, int]:
    """The knapsack relaxation's items: per area the most its survey (with its best way in) adds to Λ and the
    least energy it spends, and the rendezvous' gain and energy (its cheapest final leg)."""
    best_gain: dict[int, int] = {}
    least_energy: dict[int, int] = {}
    for o in prob.options:
        src = prob.sources(o)
        if not src:
            continue
        g = o.gain - min(prob.leg_cost[p][o.entry] for p in src)
        e = o.cons + min(prob.leg_cons[p][o.entry] for p in src)
        best_gain[o.area] = max(best_gain.get(o.area, g), g)
        least_energy[o.area] = min(least_energy.get(o.area, e), e)
    n = len(prob.near)
    fin = [prob.leg_cons[p][FINAL] for p in range(n) if prob.leg_ok(p, FINAL)]
    fcost = [prob.leg_cost[p][FINAL] for p in range(n) if prob.leg_ok(p, FINAL)]
    return best_gain, least_energy, prob.mission.reward_rendezvous - min(fcost, default=0), min(fin, default=0)


#: the survey stage's prefix tree (:func:`survey_stage`): subgradient steps on the walk bound, the prefixes of the
#: first tree (knapsack, walk and, at Level 1, the label search's child bound) and, when it leaves some open, of the
#: second, with the LP of :mod:`.lp_bound` (node LPs by level, as the survey smt: :mod:`.smt`)
STAGE_WALK_STEPS = 20
#: ... of which before the first tree, by level (the rest before the LP tree): at Level 1 the first trees that close
#: need no more than 6 (8-12 areas: the same or a few more prefixes, 6-12 ms less), the LP tree's size wants all 20
STAGE_FIRST_WALK = {1: 6}
STAGE_TREE = 200_000
#: ... and the other steps (by level; all 20 where the first tree had no budget and so no walk) only where the LP
#: tree's root LP (over the better plans only) leaves a gap above the incumbent of more than this share of its Λ:
#: at Level 1 with 16-20 areas, below ~1 % the tree is the same or up to a quarter larger without them (none at all
#: where the LP closes it at the root), and the steps cost 30-60 ms; above ~1.5 % they save up to half the tree
#: (L1/20 seed 5: 8 408 -> 4 090 prefixes)
STAGE_WALK_GAP = {1: 0.012}
#: ... the first tree's budget by level: at Level 1 the trees that close without the LP within 2 000 prefixes are
#: the small ones (8-14 areas); past that the LP tree closes with fewer prefixes (L1/16: 14 000 without the LP, a few
#: hundred to 10 000 with it), and its clauses are what the task-level proof checks
STAGE_FIRST_TREE = {1: 2_000, 2: 200_000}
STAGE_NODE_DEPTH = {1: 8, 2: 0}
#: ... the second tree over the plans better than the incumbent only (:func:`~.labels.better_only`: probing and
#: reduced-cost fixing, as the label search's LP round): at Level 1 with 20 areas 2.4-3.4x fewer prefixes
STAGE_BETTER_ONLY = {1: True, 2: False}
#: ... and from this many areas on (by level) the LP tree at once (a first tree of no prefixes): at Level 1 with 16
#: areas 4 of 5 seeds' first trees run into the budget, with 20 all 5 (10-30 ms each)
STAGE_LP_FROM = {1: 16}


@dataclass
class SurveyStage:
    """What the survey's own analysis hands the task-level path: its best plan (decision steps, Λ) and, when the
    walk bound's prefix tree closed (no frontier), the tree, whose clauses hold for plans above ``tree.lower``."""

    plan: tuple | None = None
    lambda_: int | None = None
    tree: PrefixTree | None = None
    seconds: float = 0.0
    note: str = ""


def survey_stage(prob: DecisionProblem, deadline: Deadline, tree: bool = True) -> SurveyStage:
    """The survey stage: a short label search and local search (:mod:`.labels`, :mod:`.local_search`, as
    :mod:`.smt` starts), then (``tree``) the walk bound's depth-first prefix tree (:mod:`.walk_tree`, with
    ``improve``: a better plan it meets raises its ``lower``), and, when that tree leaves prefixes open,
    the tree again with the LP bound, at Level 1 over the plans better than the incumbent only (the moves
    and areas of :func:`~.labels.better_only`: every plan it leaves out has Λ at most the incumbent's, so the
    tree's clauses are still implied by ``Λ > lower``). The walk bound's subgradient steps are spent where they
    pay (:data:`STAGE_FIRST_WALK`, :data:`STAGE_WALK_GAP`); any penalties give an admissible bound, so how many
    are taken changes the tree's size only. Every plan is scored by the spec's arithmetic; the
    tree is kept only when it closed. The deadline stops it with what it has (no tree)."""
    from .labels import FIRST_LABELS, LP_MARGIN, LabelSearch, better_only, prepare_node_lps
    from .local_search import local_search
    from .lp_bound import LPBound
    from .walk_tree import prefix_tree

    t0 = time.process_time()
    m, level = prob.mission, prob.level
    out = SurveyStage()

    def scored(options, rendezvous, where: str) -> None:
        steps = plan_of(prob, [prob.options[n] for n in options], m.report == "required", rendezvous)
        ev = evaluate_plan(m, level, steps)
        if ev.ok and (out.lambda_ is None or ev.lambda_ > out.lambda_):
            out.plan, out.lambda_, out.note = steps, ev.lambda_, where

    search = LabelSearch(prob)
    if search.impossible:
        return out
    try:
        first = search.run(deadline, limit=FIRST_LABELS)
        if first.options is not None:
            scored(first.options, first.rendezvous, "the label search")
        for start in () if first.proven else (first.options, None):
            found = local_search(search, start)
            if found is not None:
                scored(found[0], found[1], "local search")
        if tree and out.lambda_ is not None:
            first_budget = STAGE_FIRST_TREE[level] if len(search.areas) < STAGE_LP_FROM.get(level, 1 << 30) else 0
            # the walk for a first tree that has a budget (else for the LP tree only, where its gap asks for it)
            first_walk = STAGE_FIRST_WALK.get(level, STAGE_WALK_STEPS) if first_budget else 0
            wb = _walk(search, out.lambda_, first_walk, deadline) if first_walk else None
            t = prefix_tree(search, wb, out.lambda_, prob.horizon, first_budget, child=level == 1,
                            improve=True, deadline=deadline)
            if t.frontier:
                if t.best is not None:
                    scored(t.best[0], t.best[1], "the prefix tree")
                lp = LPBound(search)
                lp.solve(deadline=deadline)
                ts, depth = search, STAGE_NODE_DEPTH[level]
                if lp.ok and STAGE_BETTER_ONLY[level]:
                    # the tree over the moves and areas the plans above the incumbent can take: its clauses are
                    # implied by Λ > lower all the same (a plan with a dropped move is at most the incumbent)
                    ts, lp = better_only(search, lp, out.lambda_, deadline, depth > 0)
                    if ts.impossible:
                        ts = search
                    if lp is not None and depth:
                        prepare_node_lps(lp)
                if lp is not None and lp.ok:
                    # the walk's other steps only where the LP leaves a gap they pay for (the tree's bound is the
                    # smaller of the two; the steps do not change the LP)
                    share = STAGE_WALK_GAP.get(level)
                    if share is None or math.floor(lp.value + LP_MARGIN) - out.lambda_ > share * abs(out.lambda_):
                        if not first_walk:
                            wb = _walk(search, out.lambda_, STAGE_WALK_STEPS, deadline)
                        elif wb is not None and wb.steps < STAGE_WALK_STEPS:
                            wb.more(out.lambda_, STAGE_WALK_STEPS - wb.steps, deadline)
                    t = prefix_tree(ts, wb, out.lambda_, prob.horizon, STAGE_TREE, child=level == 1,
                                    lp=lp, node_depth=depth, improve=True, deadline=deadline)
            if t.best is not None:
                scored(t.best[0], t.best[1], "the prefix tree")
                if out.lambda_ != t.lower:
                    raise InternalError(f"the prefix tree's plan scores {out.lambda_}, not its Λ {t.lower}")
            if not t.frontier and t.lower <= out.lambda_:
                out.tree = t
    except TimeUp:
        pass
    out.seconds = time.process_time() - t0
    return out


def _walk(search, lower: int, iters: int, deadline: Deadline):
    """The walk bound of ``search`` after ``iters`` subgradient steps towards ``lower``, or None where it has none."""
    from .walk_bound import WalkBound

    wb = WalkBound(search)
    if not wb.ok:
        return None
    wb.optimise(lower, iters=iters, deadline=deadline)
    return wb


def task_plan(prob: DecisionProblem, gtn, steps) -> tuple[str, ...]:
    """Decision steps (:func:`.decisions.plan_of`) as the task names of the mission GTN ``gtn``: the mission's
    events (:func:`~gravitas_smt.mission.plan.trace_from_plan`) are its tasks' events, one task each."""
    task_of = {t.event: name for name, t in gtn.tasks.items()}
    return tuple(task_of[e] for e in trace_from_plan(prob.mission, prob.level, steps))


def survey_incumbent(prob: DecisionProblem, gtn, stage: SurveyStage | None = None) -> Callable:
    """plan_gtn's ``incumbent``: the survey stage's best plan (``stage``, else :func:`survey_stage` without its
    tree, run when called) as task names of the mission GTN ``gtn`` with its Λ, or None."""

    def make(deadline: float | None):
        st = stage if stage is not None else survey_stage(
            prob, Deadline(None if deadline is None else max(0.0, deadline - time.monotonic())), tree=False)
        return None if st.plan is None else (task_plan(prob, gtn, st.plan), st.lambda_)

    return make


def survey_groups(prob: DecisionProblem) -> Callable:
    """plan_gtn's ``groups``: at Level 2 the survey tasks of one area (its 8 patterns) execute at most once in all
    (each area once: ``done``), which the encoding checks; at Level 1 each area has one survey task, which the
    generic bound already caps (no groups)."""
    areas: dict[int, set[str]] = {}
    if prob.level == 2:
        for i in range(len(prob.mission.areas)):
            areas[i] = {task_names(2, Decision(i, k, 0, 0, 0, 0))[1] for k in range(8)}

    def make(tp) -> list[tuple[frozenset[str], int]]:
        return [(frozenset(ts), 1) for ts in areas.values()]

    return make


#: an SMT-LIB quoted symbol (the step literals of :meth:`~gravitas_smt.encode.task_smt.TaskSMT.fire_text`)
_QUOTED = re.compile(r"\|[^|]*\|")


def tree_constraints(prob: DecisionProblem, tree: PrefixTree) -> Callable:
    """plan_gtn's ``constraints`` from a closed prefix tree: its clauses over the task positions, each implied by
    ``Λ > tree.lower``.

    Decision ``j`` of a plan is its ``j``-th transit and survey, task steps ``2 j`` and ``2 j + 1`` (only
    decisions come before the report and the rendezvous, :func:`survey_horizon`), so the tree's literal
    ``x{j}_{n}`` (option ``n`` is decision ``j``) is "option ``n``'s survey task fires at step ``2 j + 1``" and
    ``used{j}`` "a survey task of a kept option fires there" (the pruned options' never do: the text
    says so too, as :func:`survey_constraints` does). The tree's contract (:mod:`.walk_tree`): if some plan has Λ above
    ``lower``, one with no smaller Λ satisfies its clauses (with no frontier), so a search for ``Λ > best``
    with ``best >= lower`` keeps an optimal plan; each clause is asserted as ``Λ > lower -> clause``, so
    plans at or below ``lower`` are not touched whatever the loop's bound. The tree keeps one of two
    prefixes as the label search does, so it goes without the survey's pair dominance and without the
    generic window dominance (:func:`plan_task_level` turns both off), which could keep the other.
    """
    level, opts = prob.level, prob.options

    def build(enc) -> list[z3.BoolRef]:
        # one SMT-LIB text over the encoding's literals (fire_text) and the tree's own fresh names (x{j}_{n},
        # used{j}, t{i}: none of the encoding's), parsed in one call into two terms: the links and the clauses
        # (building ~10^4 clauses through z3's Python API took 1-3 s at Level 1 / 20 areas)
        # the pruned options' survey tasks never fire (as :func:`survey_constraints`, here as text)
        links = [f"(not {enc.fire_text(j, t)})" for t in _pruned(prob, enc) for j in range(enc.H)]
        # only the names the clauses use: the literals x{j}_{n} they name and used{j} to their deepest node (a
        # definition of a name nothing else reads changes nothing), and the encoding's literals those read
        surveys = [task_names(level, o)[1] for o in opts]
        decls = []
        for j, n in sorted(tree.lits):
            links.append(f"(= x{j}_{n} {enc.fire_text(2 * j + 1, surveys[n])})")
            decls.append(f"(declare-const x{j}_{n} Bool)")
        for j in range(min(prob.horizon, tree.depth + 1)):
            links.append(f"(= used{j} {_or([enc.fire_text(2 * j + 1, t) for t in surveys])})")
            decls.append(f"(declare-const used{j} Bool)")
        fires = sorted(set(_QUOTED.findall(" ".join(links))))  # the step literals: Booleans (fire_text)
        above = f"lambda_above_{tree.lower}"  # one atom: the clauses stay propositional
        lam = enc.lam.sexpr()
        text = "\n".join([*(f"(declare-const {f} Bool)" for f in fires), f"(declare-const {lam} Int)",
                          f"(declare-const {above} Bool)", *decls, *tree.decls])
        text += f"\n(assert (and {' '.join(links)} (= {above} (> {lam} {tree.lower}))))"
        text += f"\n(assert (=> {above} (and true {' '.join(tree.clauses)})))"
        return list(z3.parse_smt2_string(text))

    return build


def _both(*makers: Callable) -> Callable:
    def build(enc) -> list[z3.BoolRef]:
        return [c for mk in makers for c in mk(enc)]

    return build


#: how the task-level encoding's fault check says that it ran out of time
UNDECIDED = "could not decide within the time limit"

#: the share of ``timeout`` the survey stage (:func:`survey_stage`) may take
STAGE_SHARE = 0.5

#: planning engine name -> the GTN engine it runs
GTN_ENGINE_OF = {"gtn-smt": "smt"}


def plan_task_level(mission: Mission, level: int, engine: str = "smt", *, timeout: float | None = None,
                    providers: bool = True, name: str | None = None, certificate: bool = True,
                    incumbent: bool = True, tree: bool = True) -> PlanResult:
    """Plan ``mission`` through its GTN and the task-level ``engine`` (``smt`` or ``maxsat``).

    ``providers``: give the survey's pruning (and, for smt, its constraints and, with
    ``incumbent``, its best plan) to plan_gtn; without them the generic analysis alone. ``tree``
    (smt, with providers): the survey stage's prefix tree (:func:`survey_stage`); where it closes, the
    task-level loop carries the proof with its clauses (:func:`tree_constraints`), from the stage's plan,
    and the certificate is not tried first.
    ``certificate`` (smt): plan_gtn's certificate over the mission GTN's model before the
    task-level loop (``False``: the loop alone). The answer is the survey report's
    :class:`~gravitas_smt.result.PlanResult`, its plan decoded from the replayed trace.
    """
    options: dict = {}
    start = time.monotonic()
    gtn = mission_gtn(mission, level)
    stage = None
    if providers:
        prob = decision_problem(mission, level)
        options["pruning"] = survey_pruning(prob)
        options["horizon"] = survey_horizon(prob)[0]
        if engine == "smt":
            options["groups"] = survey_groups(prob)
            if tree:
                stage = survey_stage(prob, Deadline(None if timeout is None else STAGE_SHARE * timeout))
            if stage is not None and stage.tree is not None:
                # the task-level loop carries the proof, from the stage's plan, with the tree's clauses (without
                # the dominance rules that could keep another plan than the tree's): the certificate not first. The
                # closed tree's clauses alone contradict Λ > its lower (>= the incumbent's Λ) with the step structure,
                # so no knapsack bound beside them: it made the structure check's query arithmetic (L1/8-12 1-2.5 ms
                # more, its text and terms 0.5-0.8 ms; the decision record 2026-12-18-gtn-smt-survey-stage-11)
                options.update(constraints=tree_constraints(prob, stage.tree), window=False,
                               warm_start=False, certificate=False, solver="lia")
            else:
                options["constraints"] = survey_constraints(prob)
            if incumbent:
                options["incumbent"] = survey_incumbent(prob, gtn, stage)
    if engine == "smt" and not certificate:
        options["certificate"] = False
    label = name or f"gtn-{engine}"
    try:
        # the survey stage's time comes out of the caller's limit
        left = None if timeout is None else max(0.001, timeout - (time.monotonic() - start))
        g = plan_gtn(gtn, engine=engine, timeout=left, **options)
    except ModelError as exc:
        # the generic fault check (every attempt within the horizon) ran out of time: no
        # claim either way, so no plan; a fault it found (with its trace) is a real model error
        if exc.trace or not str(exc).startswith(UNDECIDED):
            raise
        limit = "z3 gave up" if timeout is None else f"time limit of {timeout:g} s"
        return PlanResult(Status.UNKNOWN, label, level, reason=f"{limit}: {exc} (the generic fault check)")
    stats = replace(g.stats, engine=label) if g.stats is not None else None
    if g.plan is None:
        return PlanResult(g.status, label, level, stats=stats, reason=g.reason, seconds=g.seconds)
    reason = None if g.status is Status.OPTIMAL else g.reason
    return PlanResult(g.status, label, level, plan_from_trace(mission, level, g.trace), g.lambda_,
                      trace=g.trace, seconds=g.seconds, stats=stats, reason=reason)
