"""The task-level Z3 encoding of a GTN: one step per task execution, Λ maximised.

Generic for any GTN (nothing here knows a mission family). Over a horizon of ``H`` steps
(:func:`~.task_level.task_problem`: the proven plan-length bound, or a given ``k``):

- per step ``j`` a Boolean per edge of the hierarchy automaton (:mod:`.task_level`) that leaves a
  configuration reached by exactly ``j`` executions, at most one true; an edge at step ``j > 0``
  needs one at step ``j - 1`` that enters its source (so the steps run the automaton from its
  initial configuration); an unused step keeps the state, and only unused steps follow it (so
  the plan is a prefix);
- the data state of step ``j`` is one Z3 term per variable cell that some task writes; the
  executed task's guard must hold in it, and the next state is its effect, both translated
  by symbolic execution exactly as :mod:`gravitas_smt.gtn.semantics` runs them (resources and
  Λ lowered by :mod:`gravitas_smt.gtn.resources`: the same guards and costs), once per task
  over a template state and renamed to each step's variables, and only at the steps where a
  configuration it leaves from is reachable (2.5-4x faster to build than executing every task
  at every step: docs/decisions/2026-12-17-survey-task-level-3x.md);
- whatever would make the interpreter fail (a write outside a range, an index out of bounds)
  is a *fault*: :meth:`TaskSMT.check_faults` proves no reachable step can fault (locally from
  the declared ranges of the step's state and the objective's knapsack range over the
  executions, :meth:`TaskSMT.objective_range`, with a caller's execution groups once
  :meth:`TaskSMT.check_groups` has proven them: by interval arithmetic first, then by Z3 on the
  task's template; the rest on the unrolling) before a plan is
  searched, and reports a model error with its trace otherwise; plans then exclude faulty steps;
- implied, from the bound's argument: each task executes at most its bound's times
  (``counts``); optional prefix relaxations (``cuts``, off: slower where measured);
- the goal holds in the last state, and Λ is the objective's value there;
- for the search of a best plan only (``window``, on): the window-dominance exclusions of
  :mod:`.window_dominance` (consecutive executions that another order of the same tasks does
  at least as well), where its monotonicity proof holds; the first best plan survives them,
  so the optimum is unchanged, but they are never part of :meth:`TaskSMT.check_faults` or
  :meth:`TaskSMT.verify_bound`.

- the solver of the ``Λ > best`` loop (``solver``): ``fd``, the default, is Z3's finite-domain
  solver (bounded integers bit-blasted to SAT), used where :meth:`TaskSMT.finite_bounds` bounds
  every integer of the search (declared ranges, and per-step invariant ranges of the resources
  and Λ); ``lia`` the default Z3 solver (simplex), used otherwise and when the finite-domain
  solver gives up on a caller's constraint. Measured: docs/decisions/2026-12-17-task-arcs.md;
- optional, off (measured slower on the pipeline family, the same record): the arc relaxation of
  :mod:`.step_arcs` as implied linear rows over 0/1 integers linked to the steps (``arcs``);
- a caller's constraints (:attr:`TaskSMT.extra`, plan_gtn's ``constraints``) are first tried with
  the step structure alone (:attr:`TaskSMT.structure`, Booleans) and ``Λ > best``: a subset of the
  search, so its ``unsat`` proves the incumbent optimal without the data state (where the caller's
  constraints carry a branch-and-bound proof over the task positions); only the steps up to the last one whose
  literals the caller took by :meth:`TaskSMT.fire_text` (every step once they went out as terms): the later ones,
  left unused, satisfy their rows, so the answer is the same.

Built in two parts: the step structure eagerly, as SMT-LIB text (parsed in one call where a query needs
its terms); the data state's variables per step, each task's template, the declared ranges, the goal, the step
literals as terms (:attr:`TaskSMT.x`, ``used``, ``fire``), the proven caps and the data state's constraints
(guards, effects, faults over every step) on first use (:meth:`TaskSMT._built`), by whichever query needs
them. A proof that needs only the structure (the structure check, a fault check the interval analysis
settles with its groups proven on the GTN) never builds them; every query that does asks exactly what it
asked when all was built at once (measured: docs/decisions/2026-12-17-survey-task-level-3x.md, the
2026-12-18 section, docs/decisions/2026-12-18-gtn-smt-fixed-cost.md and its -9 sequel).

``optimal`` only when the horizon is the proven bound; otherwise the answer is the best plan
within ``k`` executions. :meth:`TaskSMT.verify_bound` checks a bound independently: no
attempt of the root has ``H + 1`` executions (one unrolling one step longer, asked to use
every step). The engine's answers are replayed on the GTN semantics and on the transition
system by :func:`gravitas_smt.gtn_plan.plan_gtn` before anyone sees them.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence

import z3
from z3.z3 import _to_expr_ref
from z3.z3core import Z3_substitute

from .. import budget
from ..deadline import NEVER, Deadline, solver_time_left
from ..errors import InternalError, ModelError, OptionError
from ..gtn.model import GTN
from ..lang.ast import Assign, Binary, Block, Cond, Const, Index, Name, Op, Unary
from ..lang.decl import Layout
from ..lang.interp import Env
from ..lang.subst import index_chain, written_names
from .ranges import IntervalState
from .task_level import TaskProblem
from .z3expr import IntTerm, SymState, Z3Encoder, _and, _cmp, as_bool, as_int, value_term

METHODS = ("loop", "optimize")
#: the loop's solver: ``fd`` Z3's finite-domain (SAT) solver where every integer is bounded, ``lia`` the default
SOLVERS = ("fd", "lia")
#: the structure check's first solver (:meth:`TaskSMT._structure_refutes`), Z3's SMT core, for a step structure of at
#: most this many characters of SMT-LIB text, within this resource limit (Z3's ``rlimit``; past it the SAT stages):
#: the survey's Level 1 with 8-16 areas and Level 2 with 5 (13 000-48 000 characters, 16 000-180 000 used)
SMALL_STRUCTURE = (60_000, 250_000)
#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
BUILDING = "building the task-level SMT encoding"


class TaskSMT:
    """The Z3 encoding of one :class:`TaskProblem` over ``horizon`` steps (default: the problem's)."""

    def __init__(self, prob: TaskProblem, horizon: int | None = None, counts: bool = True,
                 cuts: bool = False, objective: bool = True, window: bool = True,
                 arcs: bool = False, solver: str = "fd",
                 groups: list[tuple[frozenset[str], int]] | None = None) -> None:
        t0 = time.process_time()
        #: a caller's claimed execution groups (tasks, at most this many executions of them in all), checked
        #: by :meth:`check_groups` before :meth:`check_faults` uses them; never trusted
        self.groups = list(groups or [])
        self.proven_groups: list[tuple[frozenset[str], int]] = []
        #: per proven group, what proved it (:meth:`check_groups`)
        self.group_reasons: dict[frozenset[str], str] = {}
        self._counts = counts
        if solver not in SOLVERS:
            raise OptionError(f"unknown smt solver {solver!r}; choose one of {', '.join(SOLVERS)}")
        self.solver = solver
        self.solver_note = solver
        self.prob = prob
        self.window = window
        self._windows: list[z3.BoolRef] | None = None
        self.dominance = None
        g: GTN = prob.gtn
        self.gtn = g
        H = prob.horizon if horizon is None else horizon
        self.H = H
        aut = prob.automaton
        layout = Layout(g.variables)
        self.layout = layout
        self.enc = Z3Encoder(Env(layout, g.consts, g.funcs))
        tasks = sorted({e.task for e in aut.edges})
        self.tasks = tasks
        written = {n for t in tasks for n in written_names(g.tasks[t].effect)}
        if not objective:  # the objective's changes are kept per step (self.deltas), not as a state
            written.discard(g.objective)
        self.written = written
        self._objective = objective
        ctx = z3.main_ctx()
        sorts = (z3.BoolSort(ctx), z3.IntSort(ctx))
        # the cells no task writes: the same constants at every step
        fixed = {d.name: [value_term(x) for x in d.init] for d in g.variables if d.name not in written}

        def state(j: int | str) -> dict[str, list]:
            """Step ``j``'s state (``"T"``: the template's): fresh variables for the written cells, the
            constants for the others."""
            return {d.name: [_const(ctx, f"{d.name}_{k}@{j}", sorts[not d.is_bool]) for k in range(d.size)]
                    if d.name in written else list(fixed[d.name]) for d in g.variables}

        # every task's guard, faults and effect once, over a template state (fresh variables for the
        # written cells, the constants for the others), then renamed to each step's variables: the
        # symbolic execution of a step is that of the template renamed (the same constants, fresh variables)
        self._T = state("T")
        #: per task, its template (:meth:`_template`), built on first use (:meth:`_task_template`): a fault check
        #: the interval analysis settles and a proof by the step structure need none
        self._tmpl: dict[str, tuple] = {}
        #: per step ``j`` (0..H) its state, each built on first use (:class:`_LazySteps`): the structure check and an
        #: interval-settled fault check ask for the last one only (Λ, a caller's bounds over the end)
        self.S = S = _LazySteps(H + 1, state)
        self._range_terms: dict[str, list[z3.BoolRef]] = {}  # the declared ranges, built on first use (_ranges)
        nq, edges = len(aut.configs), aut.edges
        #: a caller's constraints (plan_gtn's ``constraints``), also in :attr:`base`
        self.extra: list[z3.BoolRef] = []
        #: what the last :meth:`check_faults` did: fault conditions in all, refuted locally, left to the unrolling
        self.fault_stats: dict[str, object] = {}
        #: the last step whose literals a caller took by :meth:`fire_text` (-1: none); :attr:`x`, :attr:`used`,
        #: :attr:`fire`, :attr:`structure` and :attr:`structure_decls` hand out every step's (:meth:`_named_upto`)
        self._named = -1
        self._named_all = False
        # the configurations a plan can be in after exactly j executions (an unused step ends the plan): an
        # edge from any other never fires at step j, so its task's guard and effect are not built there
        out_of: list[list[int]] = [[] for _ in range(nq)]  # per configuration, the edges leaving it
        for k, e in enumerate(edges):
            out_of[e.src].append(k)
        #: per step, the edges from a configuration reached by exactly that many executions (the others never fire)
        self.live_edges: list[set[int]] = []
        reach = {aut.initial}
        for _ in range(H):
            self.live_edges.append({k for q in reach for k in out_of[q]})
            reach = {edges[k].dst for k in self.live_edges[-1]}
        #: per step, the tasks some edge from a configuration reachable there executes (the others never fire)
        self.live: list[set[str]] = [{edges[k].task for k in ks} for ks in self.live_edges]
        # the step structure as SMT-LIB text, parsed only when a query needs its terms (:attr:`structure`); a
        # solver reads the text itself (:meth:`_structure_refutes`). Written as text because building its
        # ~10^4 terms through z3's Python API was most of the encoding's time (40 µs a term against ~1 µs)
        self._literals: tuple | None = None  # x, used, fire as terms, built when first needed (:attr:`x`)
        by_task: dict[str, list[int]] = {t: [] for t in tasks}
        into: list[list[int]] = [[] for _ in range(nq)]
        for k, e in enumerate(edges):
            by_task[e.task].append(k)
            into[e.dst].append(k)
        # only what a plan can reach is declared: at step j the edges from a configuration reached by exactly j
        # executions (:attr:`live_edges`; the others never fire there: the constant false; a third of the edges at
        # Level 2 of the survey). The configuration is not a variable: at step 0 it is the initial one (every live
        # edge leaves it), and an edge at step j > 0 needs one at step j - 1 that enters its source (a used step
        # follows only used steps, so the plan's configuration at j is where its step j - 1 went). With at most one
        # edge a step this is the automaton's run, as the one-hot configuration variables said it before, in half
        # the constraints (the structure check's SAT solver took 5-7 ms at Level 1 with 8 areas mostly on them);
        # where a configuration has many ways in and out (the survey's choice of the next area), one literal
        # ``c{q}@{j}`` stands between them (implied by the edges out, implying one of the edges in)
        # per step j: its declarations (the edge literals, used@j, the c{q}@j) and its rows, kept apart so that the
        # structure check can take the steps up to the last one a caller's constraints name (:meth:`_structure_upto`)
        xdecls = [[f"(declare-const |x{k}@{j}| Bool)" for k in sorted(self.live_edges[j])] for j in range(H)]
        cdecls: list[list[str]] = [[] for _ in range(H)]
        rows: list[list[str]] = [[] for _ in range(H)]
        for j in range(H):
            budget.tick(BUILDING, every=1)
            here = sorted(self.live_edges[j])
            xs = [f"|x{k}@{j}|" for k in here]
            out = rows[j]
            out.append(f"(= |used@{j}| (or {' '.join(xs)}))" if xs else f"(not |used@{j}|)")
            if len(xs) > 1:  # no edge at all (every task folded away): nothing to choose
                out.append(f"((_ at-most 1) {' '.join(xs)})")
            if j == 0:
                continue
            before = self.live_edges[j - 1]
            outs: dict[int, list[int]] = {}
            for k in here:
                outs.setdefault(edges[k].src, []).append(k)
            for q, ks in outs.items():  # q reached at step j: some live edge of step j - 1 enters it
                ins = [f"|x{m}@{j - 1}|" for m in into[q] if m in before]
                came = ins[0] if len(ins) == 1 else f"(or {' '.join(ins)})"
                if len(ks) > 1 and len(ins) > 1:  # many ways in and out: one literal between, not ins x outs
                    cdecls[j].append(f"(declare-const |c{q}@{j}| Bool)")
                    out.append(f"(=> |c{q}@{j}| {came})")
                    came = f"|c{q}@{j}|"
                out += [f"(=> |x{k}@{j}| {came})" for k in ks]
        self._step_text = (xdecls, cdecls, rows)
        #: the step structure alone as SMT-LIB text: the automaton's edges, at most one a step, each from where the
        #: step before went, the plan a prefix (Booleans only; :meth:`solve` tries a caller's constraints against it
        #: first)
        self.structure_text = self._structure_upto(H - 1)
        self._edges_of = by_task
        self._structure: list[z3.BoolRef] | None = None
        self._implied: list[z3.BoolRef] | None = None  # the proven caps, built when first needed (:attr:`implied`)
        self._goal: z3.BoolRef | None = None  # the goal over the last state, built on first use (:attr:`goal`)
        self.lam = as_int(S[H][g.objective][0])
        #: the optional implied rows (the prefix cuts, the arc rows), part of :attr:`implied`
        self.cuts = self._prefix_cuts() if cuts and objective else []
        self.arcs = None
        self.arc_cuts: list[z3.BoolRef] = self._arc_cuts() if arcs and objective else []
        self._data: tuple | None = None  # the data state's constraints, built when first needed (:meth:`_built`)
        self.encode_seconds = time.process_time() - t0

    def _built(self) -> tuple:
        """The data state's constraints, built on first use: ``(constraints, flag constraints, faults, fault
        origins, no-fault implications, objective changes)``.

        Per step ``j`` and live task ``t``: ``fire[j][t]`` implies ``t``'s guard over ``S[j]``, each next cell is
        ``t``'s new value where ``t`` fires and the old one where nothing writing it fires, and ``t``'s fault
        conditions over ``S[j]``; the initial state. Built apart from the step structure because a proof may
        need only the structure (:meth:`solve`'s first check, :meth:`check_faults` when every condition is
        refuted locally and every group statically): the data state then costs nothing. Whichever query needs
        it (:attr:`core`, :attr:`base`, :attr:`no_fault`, :attr:`faults`, :attr:`flag_core`) builds it, so
        every query asks exactly what it asked when everything was built at once.
        """
        if self._data is not None:
            return self._data
        t0 = time.process_time()
        g, H, S, T, written = self.gtn, self.H, self.S, self._T, self.written
        templates, objective = {t: self._task_template(t) for t in self.tasks}, self._objective
        # flags: written cells that are Booleans or declared within 0..1; per task, the conjuncts of its guard
        # over flags alone (their constraints with the flags' updates: a relaxation :meth:`check_groups` tries)
        flags = {d.name for d in g.variables if d.name in written
                 and (d.is_bool or (d.lo is not None and d.hi is not None and d.lo >= 0 and d.hi <= 1))}
        # a term is over flags alone when renaming the other written cells leaves it as it is (C-side, fast)
        away = _renamer([(v, z3.Const(f"{v}~", v.sort())) for name in written - flags for v in T[name]])

        def over_flags(e) -> bool:
            return away(e).eq(e)

        flag_guards = {t: [c for c in _conjuncts(tp[0]) if over_flags(c)] for t, tp in templates.items()}
        # a flag whose new value some task computes from other cells is left out of the relaxation
        tainted = {cell for tp in templates.values() for cell, new in tp[2].items()
                   if cell[0] in flags and not over_flags(new)}
        A: list[z3.BoolRef] = []
        flag_core: list[z3.BoolRef] = []
        faults: list[tuple[int, str, z3.BoolRef, str]] = []
        origin: list[tuple[str, int]] = []  # per entry of faults: (task, template index)
        no_fault: list[z3.BoolRef] = []
        deltas: list[dict[str, object]] = []
        for d in g.variables:
            if d.name in written:
                for v, x in zip(S[0][d.name], d.init, strict=True):
                    A.append(v == (z3.BoolVal(x) if isinstance(x, bool) else z3.IntVal(int(x))))
        for j in range(H):
            cur, nxt, fire = S[j], S[j + 1], self.fire[j]
            here = _renamer([(a, b) for name in written for a, b in zip(T[name], cur[name], strict=True)])
            updates: dict[tuple[str, int], list[tuple[z3.BoolRef, object]]] = {}
            deltas.append({})
            for t in self.tasks:
                budget.tick(BUILDING, every=16)
                if t not in self.live[j]:
                    if not objective:
                        deltas[j][t] = z3.IntVal(0)
                    continue
                guard, tfaults, news, delta = templates[t]
                if not objective:
                    deltas[j][t] = here(delta)
                A.append(z3.Implies(fire[t], here(guard)))
                flag_core += [z3.Implies(fire[t], here(c)) for c in flag_guards[t]]
                for i, (fc, msg) in enumerate(tfaults):
                    fc = here(fc)
                    faults.append((j, t, fc, msg))
                    origin.append((t, i))
                    no_fault.append(z3.Implies(fire[t], z3.Not(fc)))
                for cell, new in news.items():
                    updates.setdefault(cell, []).append((fire[t], here(new)))
            for name in written:
                for k, v in enumerate(nxt[name]):
                    term = cur[name][k]
                    for f, new in updates.get((name, k), []):
                        if z3.is_bool(term) != z3.is_bool(new):
                            new, term = as_int(new), as_int(term)
                        term = z3.If(f, new, term)
                    A.append(v == term)
                    if name in flags and (name, k) not in tainted:
                        flag_core.append(v == term)
        flag_core += [v == (z3.BoolVal(x) if isinstance(x, bool) else z3.IntVal(int(x)))
                      for d in g.variables if d.name in flags for v, x in zip(S[0][d.name], d.init, strict=True)]
        self._data = (A, flag_core, faults, origin, no_fault, deltas)
        self.encode_seconds += time.process_time() - t0
        return self._data

    def _structure_upto(self, last: int) -> str:
        """The step structure of steps ``0..last`` as SMT-LIB text (``last = H - 1``: :attr:`structure_text`), in the
        order of the whole: the edge literals, the ``used`` literals, the ``c`` literals, then the rows by step."""
        rows = self._step_text[2]
        return self._decls_upto(last) + "\n" + "\n".join(f"(assert {r})" for j in range(last + 1) for r in rows[j])

    def _decls_upto(self, last: int) -> str:
        xdecls, cdecls, _ = self._step_text
        steps = range(last + 1)
        decls = [d for j in steps for d in xdecls[j]] + [f"(declare-const |used@{j}| Bool)" for j in steps]
        return "\n".join(decls + [d for j in steps for d in cdecls[j]])

    def _named_upto(self) -> int:
        """The last step whose structure literals a caller has been handed (:attr:`_named`; every step once the
        literals went out as terms or declarations)."""
        return self.H - 1 if self._named_all else self._named

    @property
    def structure_decls(self) -> str:
        """The declarations of the structure's literals (SMT-LIB), for a caller's text over them (:meth:`fire_text`)."""
        self._named_all = True
        return self._decls_upto(self.H - 1)

    def _lits(self) -> tuple:
        """``(x, used, fire)`` as terms, built on first use: a proof by the structure's text alone (the structure
        check, the groups proven on the GTN) needs none of them."""
        self._named_all = True  # the literals of every step handed out as terms (:meth:`_named_upto`)
        if self._literals is None:
            ctx, sort, n = z3.main_ctx(), z3.BoolSort(), len(self.prob.automaton.edges)
            false = z3.BoolVal(False, ctx)  # an edge that never fires at step j (not in the structure's text)
            x = [[_const(ctx, f"x{k}@{j}", sort) if k in self.live_edges[j] else false for k in range(n)]
                 for j in range(self.H)]
            used = [_const(ctx, f"used@{j}", sort) for j in range(self.H)]
            fire = [{t: _any([xs[k] for k in self._edges_of[t] if k in live], ctx) for t in self.tasks}
                    for xs, live in zip(x, self.live_edges, strict=True)]
            self._literals = (x, used, fire)
        return self._literals

    @property
    def goal(self) -> z3.BoolRef:
        """The goal over the last state (built on first use: only the search asks for it)."""
        if self._goal is None:
            last = SymState({k: list(v) for k, v in self.S[self.H].items()})
            self._goal = as_bool(self.enc.expr(self.gtn.goal, last))
        return self._goal

    def _declared(self, which: str) -> list[z3.BoolRef]:
        """The declared ranges of the written integer cells of the template's state (``which`` ``"T"``: what
        :meth:`check_faults` assumes locally) or of every step's (``"S"``: :attr:`base`'s), built on first use."""
        hit = self._range_terms.get(which)
        if hit is None:
            hit = self._range_terms[which] = []
            decls = [d for d in self.gtn.variables if d.name in self.written and not d.is_bool]
            for st in [self._T] if which == "T" else self.S:
                for d in decls:
                    for v in st[d.name]:
                        if d.lo is not None:
                            hit.append(_cmp(v, ">=", d.lo))
                        if d.hi is not None:
                            hit.append(_cmp(v, "<=", d.hi))
        return hit

    @property
    def _template_ranges(self) -> list[z3.BoolRef]:
        return self._declared("T")

    @property
    def _ranges(self) -> list[z3.BoolRef]:
        return self._declared("S")

    @property
    def x(self) -> list[list[z3.BoolRef]]:
        """Per step ``j``, per edge ``k`` of the automaton: edge ``k`` is step ``j``'s (the literal ``x{k}@{j}``; the
        constant false where ``k`` is not in :attr:`live_edges`)."""
        return self._lits()[0]

    @property
    def used(self) -> list[z3.BoolRef]:
        """Per step: some edge is taken there (``used@{j}``)."""
        return self._lits()[1]

    @property
    def fire(self) -> list[dict[str, z3.BoolRef]]:
        """Per step, per task: the task executes there (the disjunction of its edges' literals)."""
        return self._lits()[2]

    @property
    def implied(self) -> list[z3.BoolRef]:
        """The implied constraints over the steps: each task at most its proven bound's executions (on the complete
        horizon, with ``counts``), the optional prefix cuts and arc rows. Built on first use (only the queries over
        the data state ask for them)."""
        if self._implied is None:
            caps = []
            prob, H = self.prob, self.H
            if self._counts and prob.complete and prob.horizon == H:
                for t in self.tasks:
                    ub = prob.bound.executions.get(t)
                    if ub is not None and ub < H:
                        caps.append(z3.AtMost(*[self.fire[j][t] for j in range(H)], ub))
            self._implied = [*caps, *self.cuts, *self.arc_cuts]
        return self._implied

    @property
    def structure(self) -> list[z3.BoolRef]:
        """The step structure's constraints as terms (:attr:`structure_text` parsed, once)."""
        self._named_all = True
        if self._structure is None:
            v = z3.parse_smt2_string(self.structure_text)
            self._structure = [v[i] for i in range(len(v))]
        return self._structure

    @property
    def core(self) -> list[z3.BoolRef]:
        """The step structure, the data state and the implied constraints, without the declared ranges (which hold
        only while nothing faults)."""
        return [*self.structure, *self._built()[0], *self.implied]

    @property
    def base(self) -> list[z3.BoolRef]:
        """:attr:`core`, the declared ranges and the caller's constraints: what every plan of the search satisfies."""
        return [*self.core, *self._ranges, *self.extra]

    @property
    def flag_core(self) -> list[z3.BoolRef]:
        """The constraints over flags alone, with :attr:`structure` a relaxation of :attr:`core`."""
        return self._built()[1]

    @property
    def faults(self) -> list[tuple[int, str, z3.BoolRef, str]]:
        """Every step's fault conditions ``(j, task, condition over S[j], message)``."""
        return self._built()[2]

    @property
    def no_fault(self) -> list[z3.BoolRef]:
        """``fire[j][t] -> not condition`` for every fault condition: plans exclude faulty steps."""
        return self._built()[4]

    @property
    def deltas(self) -> list[dict[str, object]]:
        """Per step, task -> the objective's change by that task there (with ``objective=False``)."""
        return self._built()[5]

    def fire_text(self, j: int, task: str) -> str:
        """``fire[j][task]`` as SMT-LIB text over the names of :attr:`structure_decls` (``false`` where no edge of
        ``task`` is a step ``j`` literal): for a caller that writes its constraints as text."""
        ks = self._edges_of.get(task, []) if 0 <= j < self.H else []
        if ks:
            self._named = max(self._named, j)
        lits = [f"|x{k}@{j}|" for k in ks if k in self.live_edges[j]]
        return "false" if not lits else lits[0] if len(lits) == 1 else f"(or {' '.join(lits)})"

    def constraint_count(self) -> int:
        """How many constraints the queries so far built: the structure, the implied and the caller's, and the
        data state with the declared ranges and the fault exclusions where some query needed them."""
        n = self.structure_text.count("(assert ") + len(self._implied or ()) + len(self.extra)
        n += len(self._windows or ())
        if self._data is not None:
            n += len(self._data[0]) + len(self._ranges) + len(self._data[4])
        return n

    def fault_count(self) -> int:
        """How many fault conditions the steps have (:attr:`faults` without building them)."""
        return sum(len(self._task_template(t)[1]) for j in range(self.H) for t in self.live[j])

    def _task_template(self, t: str) -> tuple:
        """Task ``t``'s template (:meth:`_template`), built once, on first use."""
        hit = self._tmpl.get(t)
        if hit is None:
            hit = self._tmpl[t] = self._template(t, self._T, self._objective)
        return hit

    def _template(self, t: str, T: dict[str, list], objective: bool):
        """Task ``t`` over the template state ``T``: its guard, its fault conditions (guard and fault, those not
        false) with their messages, the cells it changes with their new values, and (``objective`` off) its
        change of the objective."""
        g = self.gtn
        task = g.tasks[t]
        st = SymState({k: list(v) for k, v in T.items()})
        guard = as_bool(self.enc.expr(task.guard, st))
        after = self.enc.block(task.effect, st)
        delta = None if objective else z3.simplify(as_int(after.vals[g.objective][0]))
        faults = []
        for cond, msg in after.faults:
            fc = z3.simplify(_and(guard, cond))
            if not z3.is_false(fc):
                faults.append((fc, msg))
        news = {(name, k): new for name in self.written
                for k, (old, new) in enumerate(zip(T[name], after.vals[name], strict=True)) if not new.eq(old)}
        return guard, faults, news, delta

    @functools.cached_property
    def _objective_gains(self) -> dict[str, tuple[int, int] | None]:
        """Per task, the sound (lo, hi) change of the objective by one execution (:func:`~.task_bound.objective_gain`;
        None: unknown), derived once for the prefix cuts and the objective's range, from the writes the bound read
        (:attr:`~.task_bound.TaskBound.writes`; of the same resolved GTN)."""
        from .task_bound import objective_gain

        writes = self.prob.bound.writes
        return {t: objective_gain(self.gtn, t, writes.get(t)) for t in self.tasks}

    def _prefix_cuts(self) -> list[z3.BoolRef]:
        """Implied relaxations: what the steps from ``j`` on can still add to Λ, or spend.

        For every step ``j``: ``Λ_H <= Λ_j + Σ_t gain_t · (executions of t from j on)`` with
        ``gain_t`` the most one execution of ``t`` adds to Λ (:func:`~.task_bound.objective_gain`);
        and for every variable only ever spent (:func:`~.task_bound.spent_resources`) ``Σ_t
        m_t · (executions of t from j on) <= r_j``. Both are sums of sound per-execution bounds
        over the plan's own later steps, so they remove no plan.
        """
        from .task_bound import spent_resources

        g, H = self.gtn, self.H
        gains = self._objective_gains
        spend = spent_resources(g)
        out: list[z3.BoolRef] = []
        later: dict[str, z3.ArithRef] = {t: z3.IntVal(0) for t in self.tasks}
        for j in range(H - 1, -1, -1):
            for t in self.tasks:
                c = z3.Int(f"later_{t}@{j}")
                out.append(c == later[t] + z3.If(self.fire[j][t], 1, 0))
                later[t] = c
            if all(v is not None for v in gains.values()):
                rest = [gains[t][1] * later[t] for t in self.tasks if gains[t][1] != 0]
                out.append(self.lam <= as_int(self.S[j][g.objective][0]) + z3.Sum(rest) if rest else
                           self.lam <= as_int(self.S[j][g.objective][0]))
            for r, (_, amounts) in spend.items():
                terms = [m * later[t] for t, m in amounts.items() if m > 0 and t in later]
                if terms and r in self.written:
                    out.append(z3.Sum(terms) <= self.S[j][r][0])
        return out

    def _arc_cuts(self) -> list[z3.BoolRef]:
        """The rows of :mod:`.step_arcs` over this unrolling, linked to the steps by 0/1 integers.

        ``z[j, a, σ] = [a fires at j with the arc cell at σ]`` (bounded ``0..1``, so Z3's simplex
        sees the box before the Booleans are decided), ``x[a, σ] = Σ_j z``, ``n[a] = Σ_j [a fires
        at j]``, ``end[σ] = [the cell is σ after the last step]``, ``lam = Λ_H - Λ_0``. Every row
        holds on every fault-free run (the module's argument), so they remove no plan.
        """
        from .step_arcs import task_arcs

        arcs = task_arcs(self.prob)
        self.arcs = arcs
        if not arcs.ok:
            return []
        g, H = self.gtn, self.H
        hi = {a: self.prob.bound.executions.get(a) for a in arcs.actions}
        hi = {a: H if h is None else min(h, H) for a, h in hi.items()}
        out: list[z3.BoolRef] = []

        def val(v):
            return z3.BoolVal(v) if isinstance(v, bool) else z3.IntVal(int(v))

        def at(j: int, cells, sigma) -> list[z3.BoolRef]:
            return [self.S[j][c[0]][c[1]] == val(v) for c, v in zip(cells, sigma, strict=True) if v is not None]

        def zero_one(name: str, cond) -> z3.ArithRef:
            z = z3.Int(name)
            out.extend([z >= 0, z <= 1, z == z3.If(cond, 1, 0)])
            return z

        term: dict = {("lam",): as_int(self.lam) - as_int(self.S[0][g.objective][0])}
        for a in arcs.actions:
            term[("n", a)] = z3.Sum([zero_one(f"n_{a}@{j}", self.fire[j][a]) for j in range(H)]) if H else z3.IntVal(0)
        for ac in arcs.cells:
            tag = ac.name()
            for a, sigma in ac.arcs():
                zs = [zero_one(f"arc_{tag}_{a}_{sigma}@{j}", z3.And(self.fire[j][a], *at(j, ac.cells, sigma)))
                      for j in range(H)]
                term[("x", ac.cells, a, sigma)] = z3.Sum(zs) if zs else z3.IntVal(0)
            for sigma in ac.values:
                term[("end", ac.cells, sigma)] = zero_one(f"end_{tag}_{sigma}", z3.And(at(H, ac.cells, sigma)))
        for r in arcs.rows(hi):
            lhs = z3.Sum([c * term[k] for k, c in r.coef]) if r.coef else z3.IntVal(0)
            out.append(lhs <= r.rhs if r.sense == "<=" else lhs == r.rhs)
        return out

    def windows(self, deadline: Deadline = NEVER) -> list[z3.BoolRef]:
        """The window-dominance exclusions (:mod:`.window_dominance`) over this unrolling.

        Implied for the optimum only (the first best plan survives them), so they go into the
        search for a best plan, never into :meth:`check_faults` or :meth:`verify_bound`. Empty
        when ``window`` is off or the analysis finds the GTN not monotone in its resources.
        ``deadline`` stops the analysis and the constraints early (any subset is sound).
        """
        if self._windows is None:
            from .window_dominance import grouped, task_dominance

            def val(v):
                return z3.BoolVal(v) if isinstance(v, bool) else z3.IntVal(v)

            self._windows = []
            if self.window:
                self.dominance = task_dominance(self.prob, deadline=deadline)
                for chain, fixed, cell, values in grouped(self.dominance):
                    if deadline.expired():
                        break
                    for j in range(self.H - len(chain) + 1):
                        lits = [self.x[j + i][k] for i, k in enumerate(chain)]
                        lits += [self.S[j][n][k] == val(v) for (n, k), v in fixed]
                        if cell is not None:
                            t = self.S[j][cell[0]][cell[1]]
                            lits.append(z3.Or([t == val(v) for v in values]))
                        self._windows.append(z3.Not(z3.And(lits)))
        return self._windows

    def _solver(self, search: list, bounds: list | None, best) -> z3.Solver:
        """The solver of the ``Λ > best`` loop: Z3's finite-domain (SAT) solver when ``bounds``
        bound every integer term, else the default one (faster than ``QF_LIA`` here:
        docs/decisions/2026-12-16-task-level-smt.md)."""
        s = z3.SolverFor("QF_FD") if bounds is not None else z3.Solver()
        s.add(search + (bounds or []))
        if best is not None:
            s.add(self.lam > best[1])
        return s

    def finite_bounds(self) -> tuple[list[z3.BoolRef] | None, str]:
        """Bounds on every written integer cell at every step, or None with the reason.

        Declared ranges are in :attr:`base` already; a resource or the objective without one is
        bounded by :meth:`~.step_relax.StepSummary.step_range` (and its floor) at step ``j``:
        invariants of every fault-free run, so they remove no plan. With them every integer of
        the search is bounded and Z3's finite-domain solver (bit-blasting to SAT) applies.
        """
        from .step_relax import INF, task_summary

        rel = task_summary(self.prob)
        out: list[z3.BoolRef] = []
        for d in self.gtn.variables:
            if d.name not in self.written or d.is_bool or (d.lo is not None and d.hi is not None):
                continue
            for k in range(d.size):
                c = (d.name, k)
                rng = rel.step_range(c) if rel.ok and c in rel.an.R else None
                if rng is None:
                    return None, f"lia ({d.name} has no bound)"
                lo, dlo, hi, dhi = rng
                floor = rel.floor.get(c, -INF)
                for j in range(self.H + 1):
                    low, high = lo + j * dlo, hi + j * dhi
                    if d.lo is not None:
                        low = max(low, d.lo)
                    if floor != -INF:
                        low = max(low, int(floor))
                    if d.hi is not None:
                        high = min(high, d.hi)
                    v = as_int(self.S[j][d.name][k])
                    out += [v >= low, v <= high]
        return out, "finite domain (sat)"

    # ---------------------------------------------------------------- queries
    def _structure_refutes(self, best: int, deadline: float | None) -> bool:
        """Whether the step structure, the caller's constraints and ``Λ > best`` are unsatisfiable alone: a subset
        of the search's constraints (no data state, no goal), so their ``unsat`` is the search's. Cheap where the
        caller's constraints carry the proof (a closed branch-and-bound tree over the task positions)."""
        # first Z3's SAT solver on the propositional abstraction (each arithmetic atom a free Boolean: fewer
        # constraints, so its unsat holds; it gives up rather than answer sat with atoms left; 2-3x faster than
        # eliminating first at Level 1 / 20 and Level 2 / 10 areas; without Z3's simplifier first, which cost 25-35%
        # more where the SAT solver refutes: the decision record 2026-12-18-gtn-smt-fixed-cost-10); then
        # propositional once the unconstrained integers are eliminated (Λ, a caller's sums over the last state), the
        # simplifier first; where arithmetic is left the SAT solver gives up again, and the default solver decides.
        # The last stage is complete, so the stages change only how soon the answer comes (and a time limit's reach)
        # Before them, on a small structure, Z3's SMT core under a resource limit (:data:`SMALL_STRUCTURE`): complete,
        # and without the SAT solver's fixed cost (the SAT tactic sets up a term manager of its own each check, 8 MB
        # of fresh pages: 2 000 page faults, about 5 ms of a fresh process, more than its search at Level 1 with 8-12
        # areas); past its limit the stages as above
        # (without relevancy propagation, a heuristic of the SMT core for formulas with many Boolean connectives: the
        # same verdicts, 5-25% less time on the survey's structure checks at Level 1 with 8-16 areas, the record -11;
        # and without the value propagation of its preprocessing, which rewrites every assertion by the unit ones
        # before the search: the same verdicts, 10-25% less time on the same checks, the record -12)
        # Only the steps up to the last one whose literals the caller's constraints were given (:meth:`_named_upto`):
        # the rows of a later step are satisfied by leaving it and every step after it unused (no edge literal true,
        # used false, each c literal false), whatever the steps before do, and they share no literal with the
        # constraints or with Λ (free here); so the query without them has the same answer. It is a subset of the
        # search's constraints either way, so its unsat is the search's whatever a caller named (the survey's closed
        # tree names the steps up to its depth: 12 of 16 at Level 1 with 8 areas, 18 of 24 with 12)
        last = self._named_upto()
        text = self.structure_text if last >= self.H - 1 else self._structure_upto(max(last, 0))
        if len(text) <= SMALL_STRUCTURE[0]:
            s = z3.SimpleSolver()
            s.set("timeout", _timeout_ms(deadline))
            s.set("rlimit", SMALL_STRUCTURE[1])
            s.set("relevancy", 0)
            s.set("propagate_values", False)
            s.from_string(text)
            s.add(self.extra + [self.lam > best])
            r = s.check()
            if r != z3.unknown:
                return r == z3.unsat
            if deadline is not None and time.monotonic() >= deadline:
                return False
        stages = (z3.Tactic("sat"), z3.Then("simplify", "elim-uncnstr", "simplify", "sat"), None)
        for i, tactic in enumerate(stages):
            s = z3.Solver() if tactic is None else tactic.solver()
            s.set("timeout", _timeout_ms(deadline))
            s.from_string(text)
            s.add(self.extra + [self.lam > best])
            r = s.check()
            if r == z3.unsat:
                return True
            if _ran_out(s) or (i > 0 and r == z3.sat):
                return False
        return False

    def decode(self, model: z3.ModelRef) -> tuple[str, ...]:
        return self.prob.automaton.plan(
            (z3.is_true(model.eval(b, model_completion=True)) for b in xs) for xs in self.x)

    def check_faults(self, timeout: float | None = None) -> None:
        """Raise ModelError (with the trace) when some reachable step within the horizon faults.

        Local first: a fault condition (a task's guard and the condition of one of its faults over
        the state of step ``j``) that is unsatisfiable with the declared ranges of that state alone
        can never be the *first* fault of a run: before its first fault a run writes every cell
        within its declared range (a write outside is a fault), and the initial state is in range,
        so that state satisfies the ranges, and the objective's bound of :meth:`objective_range`
        (with the caller's groups that :meth:`check_groups` proves). A step's conditions are its
        task's template conditions renamed (the encoding's construction), so each is checked once,
        on the template with its ranges; before that, without a template, by interval arithmetic over
        the same box (:func:`_interval_free`: where it proves that the task cannot fault from any state
        of the box, its conditions are unsatisfiable there). Only the conditions left go to one query on
        the unrolling without the declared ranges (:attr:`core`): the first fault of any faulting run is
        among them, so ``unsat`` there proves that no step faults. :attr:`fault_stats` says what each
        part decided. ``timeout`` covers both parts.
        """
        live = sorted(set().union(*self.live)) if self.live else []
        self.fault_stats = {"tasks": len(live), "interval": 0, "conditions": 0, "local": 0, "unrolled": 0}
        if not live:
            return
        t0 = time.process_time()
        deadline = None if timeout is None else time.monotonic() + timeout
        if self.groups:
            self.check_groups(deadline)
            self.fault_stats.update(groups=len(self.groups), proven_groups=len(self.proven_groups),
                                    static_groups=sum(r not in _QUERIED for r in self.group_reasons.values()),
                                    group_seconds=round(time.process_time() - t0, 4))
        t1 = time.process_time()
        left, count = self._local_faults(live, deadline)
        self.fault_stats.update(conditions=count, local=count - len(left), unrolled=len(left),
                                local_seconds=round(time.process_time() - t1, 4))
        if not left:
            return
        s = z3.Solver()
        if deadline is not None:
            rest = deadline - time.monotonic()
            if rest <= 0:
                raise ModelError("could not decide within the time limit whether a task can fault")
            s.set("timeout", max(1, int(rest * 1000)))
        s.add(self.core)
        s.add(z3.Or([z3.And(self.fire[j][t], fc) for j, t, fc, _ in left]))
        r = s.check()
        if r == z3.sat:
            m = s.model()
            for j, t, fc, msg in self.faults:  # the earliest that holds: a run's first fault (see above)
                if z3.is_true(m.eval(z3.And(self.fire[j][t], fc), model_completion=True)):
                    trace = self.decode(m)
                    raise ModelError(f"task {t}: {msg}", None, tuple(trace))
            raise InternalError("a fault model that no fault condition explains")
        if r != z3.unsat:
            raise ModelError("could not decide within the time limit whether a task can fault")

    def _local_faults(self, live: list[str], deadline: float | None) -> tuple[list[tuple[int, str, z3.BoolRef, str]],
                                                                              int]:
        """The fault conditions the declared ranges of their own step do not refute (:meth:`check_faults`), and
        how many the steps of the tasks the interval analysis left have: each ``live`` task first by interval
        arithmetic over its template's box (:func:`_interval_free`, no template built), then, where that does
        not settle it, its template conditions once, with the template's declared ranges (a step's condition
        and ranges are the template's renamed, so they are refuted together): all of a task's at once, then
        one by one where that query is not ``unsat``."""
        rng = self.objective_range()
        box = self._box(rng)
        caches: tuple[dict, dict] = ({}, {})  # the constant tables' shapes and reads, shared by the tasks' checks
        left = [t for t in live if box is None or not _interval_free(self.enc.env, self.gtn.tasks[t], box, caches)]
        self.fault_stats["interval"] = len(live) - len(left)
        refuted: dict[tuple[str, int], bool] = {}
        count = sum(len(self._task_template(t)[1]) for j in range(self.H) for t in self.live[j] if t in left)
        if not count:
            return [], 0
        local = list(self._template_ranges)
        if rng is not None:
            v = as_int(self._T[self.gtn.objective][0])
            local += [v >= rng[0], v <= rng[1]]
        fast = z3.SolverFor("QF_LIA")  # 30% faster per query than the default solver (L2 / 14 areas)
        fast.add(local)
        general = None  # the default solver, where QF_LIA gives up (a non-linear term, say)

        def unsat(cond) -> bool:
            nonlocal general
            for s in (fast, general):
                if s is None:
                    general = s = z3.Solver()
                    s.add(local)
                s.set("timeout", _timeout_ms(deadline))
                s.push()
                s.add(cond)
                r = s.check()
                out = r == z3.unsat
                if r != z3.unknown or _ran_out(s):
                    s.pop()
                    return out
                s.pop()
            return False

        for t in left:
            faults = self._task_template(t)[1]
            if not faults:
                continue
            # a task's conditions at once first (the usual case: all refuted; one query per task is 4x faster
            # than one over every task's at L2 / 10 areas, 0.2 against 0.86 s), one by one where that fails
            if unsat(z3.Or([fc for fc, _ in faults])):
                refuted.update({(t, i): True for i in range(len(faults))})
                continue
            for i, (fc, _) in enumerate(faults):
                refuted[(t, i)] = unsat(fc)
        if all(refuted.values()):  # the usual case: the steps' conditions (the data state) are not needed
            return [], count
        _, _, faults, origin, _, _ = self._built()
        return [f for f, o in zip(faults, origin, strict=True) if not refuted.get(o, True)], count

    def _box(self, rng: tuple[int, int] | None) -> dict[str, list] | None:
        """The template's state as intervals (:mod:`.ranges`' :data:`~.ranges.Ranges`): a written integer cell its
        declared range (None where it has none), the objective that cut by ``rng`` (:meth:`objective_range`), a cell
        no task writes its value; exactly what the local query assumes (the template's ranges and ``rng``)."""
        g = self.gtn
        out: dict[str, list] = {}
        for d in g.variables:
            if d.is_bool:
                continue
            if d.name not in self.written:
                out[d.name] = [(int(x), int(x)) for x in d.init]
                continue
            lo, hi = d.lo, d.hi
            if d.name == g.objective and rng is not None:
                lo = rng[0] if lo is None else max(lo, rng[0])
                hi = rng[1] if hi is None else min(hi, rng[1])
                if lo > hi:  # no state of the box: leave it to the template's query
                    return None
            out[d.name] = [(lo, hi) if lo is not None and hi is not None else None] * d.size
        return out

    def objective_range(self) -> tuple[int, int] | None:
        """Bounds on the objective in every state a task executes from (None: no bound found).

        Such a state follows at most ``H - 1`` executions, each task's at most its cap (the proven
        bound's executions, with ``counts`` on a complete horizon; else ``H``), and the tasks of a
        proven group (:meth:`check_groups`) at most its cap in all; one execution of ``t`` changes
        the objective by :func:`~.task_bound.objective_gain` at most. So the objective is its
        initial value plus at most the largest ``H - 1`` such positive changes, and at least the
        most negative ones: a knapsack of the executions, which :meth:`check_faults` assumes with the
        declared ranges (where the objective's own range needs more than one step to refute).
        """
        g, H = self.gtn, self.H
        d = next((v for v in g.variables if v.name == g.objective), None)
        if d is None or d.is_bool or d.size != 1 or g.objective not in self.written or H == 0:
            return None
        gains = self._objective_gains
        if any(v is None for v in gains.values()):
            return None
        capped = self._counts and self.prob.complete and self.prob.horizon == H
        cap = {t: min(H, (self.prob.bound.executions.get(t) if capped else None) or H) for t in self.tasks}
        group_of: dict[str, int] = {}
        for i, (tasks, _) in enumerate(self.proven_groups):
            for t in tasks:
                group_of.setdefault(t, i)
        n = H - 1
        out = []
        for side in (1, 0):  # the highest changes, then the lowest
            sign = 1 if side else -1
            singles, grouped = [], [[] for _ in self.proven_groups]
            for t in self.tasks:
                v = gains[t][side] * sign
                if v > 0:
                    (grouped[group_of[t]] if t in group_of else singles).extend([v] * cap[t])
            for (_, c), vs in zip(self.proven_groups, grouped, strict=True):
                singles += sorted(vs, reverse=True)[:c]
            out.append(int(d.init[0]) + sign * sum(sorted(singles, reverse=True)[:n]))
        return out[1], out[0]

    def check_groups(self, deadline: float | None = None) -> list[tuple[frozenset[str], int]]:
        """The caller's groups that hold: no run within the horizon executes more of a group's tasks than its
        cap. Proven by the once-flag argument over the group (:func:`~.task_bound.group_bounds`, on the GTN
        alone) where it applies, else by one query each on the step structure and the flags, then on the
        unrolling without the declared ranges (both supersets of the runs: ``unsat`` proves it). Those
        undecided or refuted are dropped; the proven ones are :attr:`proven_groups`, with how in
        :attr:`group_reasons`."""
        from .task_bound import group_bounds

        self.proven_groups = []
        self.group_reasons = {}
        if not self.groups:
            return []
        relaxed = s = None
        statics = group_bounds(self.gtn, [tasks for tasks, _ in self.groups], self.prob.bound.executions)
        for (tasks, c), static in zip(self.groups, statics, strict=True):
            live = [(j, t) for j in range(self.H) for t in tasks if t in self._edges_of]
            if len(live) <= c:
                self.proven_groups.append((frozenset(tasks), c))
                self.group_reasons[frozenset(tasks)] = "fewer live steps than its cap"
                continue
            if static is not None and static[0] <= c:  # the once-flag argument: no unrolling needed
                self.proven_groups.append((frozenset(tasks), c))
                self.group_reasons[frozenset(tasks)] = static[1]
                continue
            if relaxed is None:  # the step structure and the flags alone first: a subset of the core, so unsat holds
                relaxed = z3.Solver()
                relaxed.add(self.structure + self.flag_core)
            if deadline is not None and deadline <= time.monotonic():
                break
            more = z3.PbGe([(self.fire[j][t], 1) for j, t in live], c + 1)
            relaxed.set("timeout", _timeout_ms(deadline))
            if relaxed.check(more) == z3.unsat:
                self.proven_groups.append((frozenset(tasks), c))
                self.group_reasons[frozenset(tasks)] = _QUERIED[0]
                continue
            if s is None:
                s = z3.Solver()
                s.add(self.core)
            s.set("timeout", _timeout_ms(deadline))
            if s.check(more) == z3.unsat:
                self.proven_groups.append((frozenset(tasks), c))
                self.group_reasons[frozenset(tasks)] = _QUERIED[1]
        return self.proven_groups

    def verify_bound(self, timeout: float | None = None) -> bool | None:
        """True when no attempt has ``H + 1`` executions (so ``H`` bounds every plan); None: undecided."""
        longer = TaskSMT(self.prob, self.H + 1, counts=False, window=False)
        s = z3.Solver()
        if timeout is not None:
            s.set("timeout", max(1, int(timeout * 1000)))
        s.add(longer.base)
        s.add(longer.no_fault)
        s.add(longer.used[self.H])
        r = s.check()
        return True if r == z3.unsat else (False if r == z3.sat else None)

    def solve(self, method: str = "loop", timeout: float | None = None,
              incumbent: tuple[tuple[str, ...], int] | None = None):
        """Maximise Λ: ``(best (tasks, Λ) or None, proven, statistics dict)``.

        ``proven`` means no plan of the encoding beats the answer (or, with none, that there
        is no plan at all); ``incumbent``, a replayed plan and its Λ, is the value to beat.
        """
        t0 = time.process_time()
        deadline = None if timeout is None else time.monotonic() + timeout
        best = incumbent
        proven = False
        models = 0
        if method == "optimize":
            opt = z3.Optimize()
            if timeout is not None:
                opt.set("timeout", max(1, int(timeout * 1000)))
            opt.add(self.base + self.no_fault + [self.goal] + self.windows(Deadline(timeout)))
            if incumbent is not None:
                opt.add(self.lam > incumbent[1])
            opt.maximize(self.lam)
            r = opt.check()
            if r == z3.sat:
                m = opt.model()
                best, proven, models = (self.decode(m), m.eval(self.lam).as_long()), True, 1
            elif r == z3.unsat:
                proven = True
        elif best is not None and self.extra and self._structure_refutes(best[1], deadline):
            proven, self.solver_note = True, f"{self.solver}; the step structure and the caller's constraints alone"
        else:
            search = self.base + self.no_fault + [self.goal] + self.windows(Deadline(timeout))
            bounds, self.solver_note = self.finite_bounds() if self.solver == "fd" else (None, "lia")
            s = self._solver(search, bounds, best)
            while True:
                if not solver_time_left(s, deadline):
                    break
                r = s.check()
                if r == z3.unknown and bounds is not None and not _ran_out(s):
                    # the finite-domain solver met an unbounded term (a caller's constraint): lia
                    bounds, self.solver_note = None, f"lia (the finite-domain solver gave up: {s.reason_unknown()})"
                    s = self._solver(search, None, best)
                    continue
                if r == z3.unsat:
                    proven = True
                    break
                if r != z3.sat:
                    break
                m = s.model()
                models += 1
                best = (self.decode(m), m.eval(self.lam).as_long())
                s.add(self.lam > best[1])
        stats = {
            "solve_seconds": time.process_time() - t0,
            "encode_seconds": self.encode_seconds,
            "models": models,
            "variables": self.H * (len(self.prob.automaton.edges) + sum(len(v) for k, v in self.S[0].items()
                                                                       if k in self.written)),
            "clauses": self.constraint_count(),
            "solver": self.solver_note,
        }
        if self.dominance is not None:
            stats["window_dominance"] = {"sound": self.dominance.sound, "reason": self.dominance.reason,
                                         "forbidden": len(self.dominance.forbidden),
                                         "exclusions": len(self._windows),
                                         "seconds": round(self.dominance.stats.get("seconds", 0.0), 3)}
        return best, proven, stats


class _LazySteps(Sequence):
    """The steps' states ``0..n-1`` as a sequence, state ``j`` made by ``make(j)`` when first read (the same fresh
    variables, by name, whenever it is made: Z3 shares equal constants). The run's budget is ticked per state made
    (:data:`BUILDING`, as the eager construction did)."""

    def __init__(self, n: int, make) -> None:
        self._made: list = [None] * n
        self._make = make

    def __len__(self) -> int:
        return len(self._made)

    def __getitem__(self, j):
        if isinstance(j, slice):
            return [self[i] for i in range(*j.indices(len(self._made)))]
        hit = self._made[j]
        if hit is None:
            budget.tick(BUILDING, every=1)
            hit = self._made[j] = self._make(j % len(self._made))
        return hit


def _interval_free(env: Env, task, box: dict[str, list], caches: tuple[dict, dict] | None = None) -> bool:
    """Whether interval arithmetic proves that ``task`` cannot fault from any state of ``box`` (:meth:`TaskSMT._box`).

    Its guard is read within bounds in every state of the box; then, refined by the guard's conjuncts (with the
    ``x >= e`` facts of :class:`~.ranges.IntervalState`, which keep ``x -= e`` at or above 0), each assignment of
    its effect in turn reads and writes within bounds and writes within the declared range. A sound
    over-approximation of the runs from the box where the guard holds (the intervals of :mod:`.ranges`), so
    True means that every fault condition of the task's template is unsatisfiable with the box: the template's
    local query would be ``unsat``. Only plain code is taken (assignments with ``=``, ``+=``, ``-=``, ``*=``, no
    ``if``, loop, local, call, fold, division or bitwise operator); anything else is False, and the template's
    query decides, as it would raise any error the encoder raises. ``caches``: the constant tables' shapes and
    reads (:class:`_BoxState`), shared by the calls of one check."""
    tables, reads = caches if caches is not None else ({}, {})
    st = _BoxState(env, {n: list(v) for n, v in box.items()}, tables, reads)
    if not _reads_within(st, task.guard):
        return False
    if not st.guard(task.guard):  # no state of the box satisfies the guard: the task never fires from it
        return True
    layout = env.layout
    todo = [task.effect]
    while todo:
        s = todo.pop()
        if type(s) is Block:
            todo.extend(reversed(s.stmts))
            continue
        if type(s) is not Assign or s.op not in ("=", "+=", "-=", "*=") or not _reads_within(st, s.value):
            return False
        base, idx = index_chain(s.target)
        if type(base) is not Name or base.name not in layout:
            return False
        name = base.name
        d = layout[name].decl
        if not _indices_within(st, idx, d.shape):
            return False
        if d.is_bool and s.op != "=":
            return False
        _, written = st.assign(s)  # per cell it may write, the value before the cut to the declared range
        if not d.is_bool and (d.lo is not None or d.hi is not None):  # without one, no write is outside it
            for v in written.values():
                if v is None or (d.lo is not None and v[0] < d.lo) or (d.hi is not None and v[1] > d.hi):
                    return False
    return True


class _BoxState(IntervalState):
    """:class:`~.ranges.IntervalState` with its constant table reads kept by their index intervals (``reads``,
    shared by the tasks of one check, as ``tables``: the survey's transits read the same columns of its tables at
    the same position ranges): a read of a constant table is a function of the table and those intervals alone."""

    def __init__(self, env: Env, vals: dict, tables: dict, reads: dict) -> None:
        super().__init__(env, vals, tables)
        self.reads = reads

    def element(self, e: Index):
        base, idx = index_chain(e)
        if type(base) is not Name or base.name in self.env.layout or base.name in self.local:
            return super().element(e)
        key = (base.name, *(self.value(i) for i in idx))
        hit = self.reads.get(key, _MISSING)
        if hit is _MISSING:
            hit = self.reads[key] = super().element(e)
        return hit


_MISSING = object()


def _indices_within(st, idx: list, shape: tuple[int, ...]) -> bool:
    """Whether the index expressions ``idx`` read within bounds and lie within ``shape`` in every state of ``st``."""
    if len(idx) != len(shape):
        return False
    for i, n in zip(idx, shape, strict=True):
        if not _reads_within(st, i):
            return False
        v = st.value(i)
        if v is None or v[0] < 0 or v[1] >= n:
            return False
    return True


_UNSAFE_OPS = frozenset({Op.DIV, Op.MOD, Op.XOR, Op.BAND, Op.BOR})


def _reads_within(st, e) -> bool:
    """Whether evaluating ``e`` cannot fault in any state of the interval state ``st``: every index within its
    bounds, only scalars read by name, no division, call, fold or bitwise operator (False: not shown)."""
    env = st.env
    todo = [e]
    while todo:
        x = todo.pop()
        k = type(x)
        if k is Const:
            continue
        if k is Name:
            n = x.name
            if n in env.layout:
                if env.layout[n].decl.shape:
                    return False
            elif n not in env.bound and isinstance(env.consts.get(n, ()), tuple | list):
                return False
        elif k is Unary:
            todo.append(x.operand)
        elif k is Binary:
            if x.op in _UNSAFE_OPS:
                return False
            todo += [x.left, x.right]
        elif k is Cond:
            todo += [x.test, x.then, x.orelse]
        elif k is Index:
            base, idx = index_chain(x)
            if type(base) is not Name:
                return False
            n = base.name
            shape = env.layout[n].decl.shape if n in env.layout else st.table(n)[0]
            if shape is None or not _indices_within(st, idx, shape):
                return False
        else:
            return False
    return True


#: how :meth:`TaskSMT.check_groups` proved a group by a query (the others: on the GTN, without one)
_QUERIED = ("the step structure and the flags", "the unrolling")


def _const(ctx: z3.Context, name: str, sort: z3.SortRef) -> z3.ExprRef:
    """``z3.Bool(name)`` or ``z3.Int(name)`` (``sort``) through the low-level interface (the wrapper's checks cost
    more than the term)."""
    kind = z3.BoolRef if isinstance(sort, z3.BoolSortRef) else IntTerm
    return kind(z3.Z3_mk_const(ctx.ref(), z3.Z3_mk_string_symbol(ctx.ref(), name), sort.ast), ctx)


def _any(args: list[z3.BoolRef], ctx: z3.Context) -> z3.BoolRef:
    """``z3.Or(args)`` (``False`` for none, the literal itself for one) through the low-level interface."""
    if len(args) < 2:
        return args[0] if args else z3.BoolVal(False, ctx)
    return z3.BoolRef(z3.Z3_mk_or(ctx.ref(), len(args), (z3.Ast * len(args))(*(a.as_ast() for a in args))), ctx)


def _timeout_ms(deadline: float | None) -> int:
    """A solver's ``timeout`` (ms) for the :func:`time.monotonic` instant ``deadline`` (None: Z3's own, none)."""
    return 4294967295 if deadline is None else max(1, int((deadline - time.monotonic()) * 1000))


def _conjuncts(e: z3.BoolRef) -> list[z3.BoolRef]:
    """The top-level conjuncts of ``e``."""
    if z3.is_and(e):
        return [c for a in e.children() for c in _conjuncts(a)]
    return [e]


def _renamer(pairs: list[tuple[z3.ExprRef, z3.ExprRef]]):
    """``e -> e`` with each variable ``a`` of ``pairs`` replaced by its ``b`` (same sorts): :func:`z3.substitute`
    with the arrays built once (its per-call checks of every pair's sorts were most of the encoding's time)."""
    if not pairs:
        return lambda e: e
    ctx = pairs[0][0].ctx
    n = len(pairs)
    src, dst = (z3.Ast * n)(), (z3.Ast * n)()
    for i, (a, b) in enumerate(pairs):
        if not a.sort().eq(b.sort()):
            raise InternalError(f"renaming {a} to {b}: the sorts differ")
        src[i], dst[i] = a.as_ast(), b.as_ast()

    def rename(e, _keep=pairs):  # the pairs kept alive: the arrays hold their ASTs, not references
        return _to_expr_ref(Z3_substitute(ctx.ref(), e.as_ast(), n, src, dst), ctx)

    return rename


def _ran_out(s: z3.Solver) -> bool:
    """Whether an ``unknown`` from ``s`` is the time limit (or an interruption), not a give-up."""
    why = s.reason_unknown()
    return any(w in why for w in ("timeout", "canceled", "resource", "interrupted"))
