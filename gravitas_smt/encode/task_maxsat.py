"""The task-level encoding of a GTN as weighted MaxSAT, propositional from the start, solved by a linear search or RC2.

Applies where Λ is a sum of per-execution terms and every other cell either has a small finite
range or is a *counted resource*; otherwise :class:`NotApplicable` says why (exit 2 in the CLI),
never a silent fallback. Generic over GTNs: nothing here knows a mission family. The encoder takes
:class:`Steps` (kinds of ``(guard, effect)`` parts, an automaton, a horizon and its proof): a GTN's task-level
form (:meth:`Steps.of_task_problem`, ``gravitas plan GTN --engine maxsat``) or a CSP# model's large-block
system (:mod:`.block_maxsat`, ``gravitas check MODEL.csp --engine maxsat``); "task" below is a kind.

- **Steps** as :mod:`.task_smt`: per step one edge literal of the hierarchy automaton
  (:mod:`.task_level`), at most one, the configuration one-hot, unused steps only at the end;
  the horizon is the proven plan-length bound (:mod:`.task_bound`; then ``optimal``) or a given k.
- **Discrete cells** (booleans, ``{lo..hi}`` ranges up to :data:`DOMAIN_LIMIT` values) are one-hot
  per step. Each task's guard and effect are *evaluated concretely* by the reference interpreter
  on a probe that branches on every discrete cell the evaluation reads (a decision tree, at most
  :data:`CUBE_LIMIT` leaves per task): each leaf is a cube "these cells have these values" with a
  concrete outcome (guard false, a fault, or new values, resource amounts and the change of Λ).
  A literal ``y`` per (step, task, leaf) implies its cube and outcome; a firing implies one leaf.
- **Invariants**: one- and two-literal clauses over the discrete cells that hold initially and
  that every leaf keeps (checked on the leaves' concrete writes, an over-approximation of every
  reachable state) are hard clauses at every step, and a leaf whose cube breaks one is dropped:
  the best change of Λ a task can have is then one a reachable state gives (``inspect(k)`` "from
  position ``k``" needs ``k`` inspected), a bound the cores would otherwise have to discover.
- **Window dominance** (``dominance``, on): two or three consecutive leaf executions that another
  order of the same tasks does at least as well from every state where they run (same discrete
  values after, no larger resource needs, no less of any resource and of Λ, ties broken by the
  order of the edges) are excluded by a clause per start step (:meth:`TaskMaxSAT._find_dominance`:
  the check is on the leaves' numbers, no solver; the argument that the optimum survives is there).
- **Λ** is a soft clause per leaf literal, weighted by the leaf's change of Λ (so the MaxSAT cost
  is ``Σ_{v>0} v - Λ``): the ⌊t^1.2⌋ conversions, table lookups and rewards are plain numbers here.
- **Counted resources**: a scalar integer whose every use is monotone: read only by guard or goal
  conjuncts ``r >= amount`` and by its own top-level ``r -= a`` / ``r += a`` / ``r = v`` (amounts
  free of resources and Λ), every consumption under a requirement on what is left (within a
  declared lower bound, whose fault the counting cannot see). Its value per step is order-encoded
  (``r_j >= x``, a sequential weight counter that also takes resets ``energy = E0`` and
  productions) from a *bottom* (at most 0: a task may spend more than its guard requires, two
  spends under one ``energy >= 3``, and end below 0; every such leaf ends at ``need + low`` or
  higher, so nothing reachable is lower) to a top; it is a lower bound of the true value, which is
  exact for the question asked: the guards and the goal only ever want more of it.

Faults (a write outside a range) are leaves too: :meth:`TaskMaxSAT.check_faults` asks a SAT solver
whether one is reachable within the horizon (a ModelError with its trace, as smt does); plans
exclude them.

**Solving** (``method``): ``lsu`` (the default), a linear search SAT-UNSAT (:func:`_lsu`): each
model's cost ``c`` is followed by the hard PB constraint "the falsified softs weigh at most
``c - 1``" (``pysat.pb``, binary merge), so the last model is optimal when the solver says UNSAT;
a time limit leaves the best model so far (``feasible``); given an ``incumbent`` (the Λ of a plan the
caller replayed, :meth:`TaskMaxSAT.solve`) it starts at "cost < the incumbent's", so that where the
incumbent is optimal one UNSAT call is the whole proof. ``rc2``: PySAT's core-guided RC2
(stratified), whose only model is the optimum. The search on this encoding is cheap where the
cores are not (each core's exhaustion steps are hard UNSAT calls of their own). Either runs in a
child process so that the time limit can stop it; ``phases`` gives its solver a first polarity
per variable (a hint, never a clause or a bound). The plan is decoded from the edge literals and
replayed by :func:`gravitas_smt.gtn_plan.plan_gtn` like every other engine's. Figures:
docs/decisions/2026-12-16-task-maxsat-direct.md, docs/decisions/2026-12-17-maxsat-invariants.md,
docs/decisions/2026-12-17-maxsat-arcs.md (what did not help RC2: potentials over the position,
move clauses, ladders), docs/decisions/2026-12-17-maxsat-lsu.md (the linear search) and
docs/decisions/2026-12-17-maxsat-vs-smt.md (window dominance over the leaves; what did not pay),
docs/decisions/2026-12-17-maxsat-certificate.md (the incumbent; :meth:`TaskMaxSAT.one_step` and the
SAT certificate of :mod:`.maxsat_cert`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from pysat.card import CardEnc, EncType
from pysat.formula import IDPool

from ..budget import tick
from ..errors import InternalError, ModelError, OptionError
from ..gtn.model import conjuncts
from ..gtn.scope import names_read
from ..lang.ast import TRUE, Assign, Binary, Block, Name, Op
from ..lang.build import conj
from ..lang.decl import Layout, VarDecl
from ..lang.interp import Env, evaluate, execute
from ..lang.show import show
from ..lang.subst import free_names, written_names
from .task_level import TaskProblem

#: most values of one discrete cell (one-hot per step)
DOMAIN_LIMIT = 256
#: most leaves of one task's decision tree (value combinations of the cells it reads)
CUBE_LIMIT = 4096
#: most order-encoded values of one counted resource
RESOURCE_LIMIT = 20_000
#: how :class:`TaskMaxSAT` solves by default (measured: docs/decisions/2026-12-17-maxsat-lsu.md)
METHOD = "lsu"
METHODS = ("lsu", "rc2")
#: the linear search's SAT solver (a :class:`pysat.solvers.SolverNames` name) and PB encoding of
#: "cost < the last model's" (a :class:`pysat.pb.EncType` name)
LSU_OPTIONS = {"solver": "g42", "pb": "binmerge"}
PB_ENCODINGS = ("binmerge", "totalizer", "adder", "bdd", "seqcounter", "sortnetwrk", "mixedradix", "best")
#: by how much each model's cost must be beaten: 1, so that the last UNSAT call proves the last model
#: optimal (a test checks that a larger step is caught)
LSU_STEP = 1
#: the default first polarity of RC2's solver (:class:`TaskMaxSAT`'s ``phases``)
PHASES = None
#: window dominance over the leaves (:meth:`TaskMaxSAT._find_dominance`) on by default, and the
#: window lengths it examines
DOMINANCE = True
WINDOW_SIZES = (2, 3)
#: most windows of leaves examined (any subset of the dominated windows is sound to forbid)
DOMINANCE_WINDOW_LIMIT = 200_000


_UNSET = object()  # a cell the start of a window leaves open


class NotApplicable(OptionError):
    """The GTN is outside what the MaxSAT encoding expresses exactly; the message says why."""

    def __init__(self, why: str) -> None:
        super().__init__(f"maxsat does not apply: {why}")


@dataclass(frozen=True)
class Steps:
    """What the encoder takes: a system whose every symbolic step is one execution of a *kind*.

    ``kinds`` maps a kind to its *parts*, ``(guard, effect)`` pairs run in sequence (each guard read in the
    state the effects before it left): a GTN task is one part (its guard and effect, :meth:`of_task_problem`),
    a block of the large-block system its chain of original edges (:mod:`.block_maxsat`). The ``automaton``
    (``configs``, ``edges`` with ``src``/``task``/``dst``/``tasks``, ``initial``, ``plan``) says which kind may
    run next: a step takes an edge and runs its kind (``edge.task``); ``edge.tasks`` is what the plan shows.
    ``objective`` is the variable Λ (None: no objective), maximised times ``sense`` (-1: minimised).
    ``horizon`` is the unrolled length, the proven plan-length bound when ``complete`` (``bound_reason``
    says why); ``executions`` bounds some kinds' executions (under the same proof).
    """

    variables: tuple[VarDecl, ...]
    consts: object
    funcs: object
    kinds: dict[str, tuple[tuple[object, Block], ...]]
    goal: object
    objective: str | None
    automaton: object
    horizon: int
    complete: bool
    bound_reason: str
    executions: dict[str, int | None]
    sense: int = 1

    def decl(self, name: str) -> VarDecl:
        return next(d for d in self.variables if d.name == name)

    @classmethod
    def of_task_problem(cls, prob: TaskProblem) -> Steps:
        """The steps of a GTN's task-level form: one kind per task, its guard and effect (:mod:`.task_level`)."""
        g = prob.gtn
        kinds = {t: ((g.tasks[t].guard, g.tasks[t].effect),) for t in sorted({e.task for e in prob.automaton.edges})}
        return cls(tuple(g.variables), g.consts, g.funcs, kinds, g.goal, g.objective, prob.automaton,
                   prob.horizon, prob.complete, prob.bound_reason, dict(prob.bound.executions))


# ------------------------------------------------------------------ analysis of the steps
def _split(cond, res) -> tuple:
    """``cond`` as (the conjunction of its conjuncts that read no resource, the ``_bound_of`` of the others)."""
    logic, reqs = [], []
    for c in conjuncts(cond):
        if names_read(c) & res:
            r, amount, plus = _bound_of(c)  # _monotone_violation allows no other form
            reqs.append((r, amount, plus))
        elif c != TRUE:
            logic.append(c)
    return (conj(*logic) if logic else TRUE), reqs


def _bound_of(c):
    """``(r, amount, plus)`` for ``r >= amount`` (``r > amount``: plus 1), either side; else None."""
    if not isinstance(c, Binary):
        return None
    if c.op in (Op.GE, Op.GT) and isinstance(c.left, Name):
        return c.left.name, c.right, int(c.op is Op.GT)
    if c.op in (Op.LE, Op.LT) and isinstance(c.right, Name):
        return c.right.name, c.left, int(c.op is Op.LT)
    return None


def _is_update_of(s, name: str) -> bool:
    return type(s) is Assign and type(s.target) is Name and s.target.name == name


def _read_what(hit: list[str], r: str, objective: str | None) -> str:
    """What the names ``hit`` an amount of ``r`` reads are: ``r`` itself, the objective, or another counter."""
    return ", ".join(f"{h} itself (write {r} += amount or {r} -= amount)" if h == r
                     else f"the objective {h}" if h == objective
                     else f"{h}, another counter (a resource candidate)" for h in hit)


def _monotone_violation(g: Steps, tasks, r: str, special: set[str]) -> str | None:
    """Why ``r`` is not a counted resource (None when it is one), see the module docstring."""
    d = g.decl(r)
    if not isinstance(d.init[0], int) or d.init[0] < 0:
        return f"{r} starts negative"
    for n in tasks:
        for guard, effect in g.kinds[n]:
            for c in conjuncts(guard):
                if r in names_read(c):
                    b = _bound_of(c)
                    if b is None or b[0] != r or names_read(b[1]) & special:
                        return f"the guard of {n} reads {r} in {show(c)}"
            for s in effect.stmts:
                if _is_update_of(s, r):
                    if s.op not in ("=", "+=", "-="):
                        return f"{n} updates {r} by {s.op}"
                    hit = names_read(s.value) & special
                    if hit:
                        what = _read_what(sorted(hit), r, g.objective)
                        return f"the amount {show(s.value)} of {r} in {n} reads {what}"
                elif r in free_names(s):
                    return f"{n} reads or writes {r} other than by a top-level update of its own"
    for c in conjuncts(g.goal):
        if r in names_read(c):
            b = _bound_of(c)
            if b is None or b[0] != r or names_read(b[1]) & special:
                return f"the goal reads {r} in {show(c)}"
    return None


def _check_objective(g: Steps, tasks) -> None:
    obj = g.objective
    if obj is None:
        return
    d = g.decl(obj)
    if d.shape or d.is_bool:
        raise NotApplicable(f"{obj} is {'an array' if d.shape else 'a boolean'}: Λ must be an integer variable")
    if d.lo is not None or d.hi is not None:
        raise NotApplicable(f"{obj} has a declared range (Λ is not a sum of per-execution terms then)")
    for n in tasks:
        for guard, effect in g.kinds[n]:
            if obj in names_read(guard):
                raise NotApplicable(f"the guard of {n} reads {obj}: Λ is not a sum of per-execution terms")
            for s in effect.stmts:
                if _is_update_of(s, obj):
                    if s.op not in ("+=", "-=") or obj in names_read(s.value):
                        raise NotApplicable(f"{n} changes {obj} other than by += / -= of an amount "
                                            "that does not read it: Λ is not a sum of per-execution terms")
                elif obj in free_names(s):
                    raise NotApplicable(f"the effect of {n} reads {obj}: Λ is not a sum of per-execution terms")
    if obj in names_read(g.goal):
        raise NotApplicable(f"the goal reads {obj}: Λ is not a sum of per-execution terms")


@dataclass(frozen=True, slots=True)
class _Ok:
    """A leaf whose task fires: discrete writes, resource outcomes, requirements, change of Λ."""

    writes: tuple[tuple[int, object], ...]
    res: tuple[tuple[str, str, int], ...]  # (resource, "d" delta | "s" set, value)
    req: tuple[tuple[str, int], ...]  # (resource, least amount needed)
    lam: int


@dataclass(frozen=True, slots=True)
class _Fault:
    message: str
    in_guard: bool
    req: tuple[tuple[str, int], ...] = ()


class _Need(BaseException):  # noqa: N818 - control flow of the probe, never seen outside
    def __init__(self, offset: int) -> None:
        self.offset = offset


class _Probe:
    """The values an evaluation sees: fixed discrete cells, constants, and its own writes."""

    __slots__ = ("fixed", "written", "owner")

    def __init__(self, owner: _Cells, fixed: dict[int, object]) -> None:
        self.owner = owner
        self.fixed = fixed
        self.written: dict[int, object] = {}

    def __getitem__(self, i: int):
        if i in self.written:
            return self.written[i]
        if i in self.fixed:
            return self.fixed[i]
        if i in self.owner.domain:
            raise _Need(i)
        if i in self.owner.const:
            return self.owner.const[i]
        raise InternalError(f"maxsat: an evaluation read cell {i}, which the analysis said nothing reads")

    def __setitem__(self, i: int, v) -> None:
        self.written[i] = v


class _Cells:
    """Which cell is what: discrete (with its values), constant, resource, the objective."""

    def __init__(self, domain: dict[int, tuple], const: dict[int, object]) -> None:
        self.domain = domain
        self.const = const


def _leaves(cells: _Cells, run) -> list[tuple[dict[int, object], object]]:
    """Every leaf of ``run``'s decision tree over the discrete cells it reads: (cube, outcome)."""
    out: list[tuple[dict[int, object], object]] = []
    todo: list[dict[int, object]] = [{}]
    while todo:
        fixed = todo.pop()
        try:
            res = run(_Probe(cells, fixed))
        except _Need as need:
            todo.extend({**fixed, need.offset: v} for v in reversed(cells.domain[need.offset]))
            if len(out) + len(todo) > CUBE_LIMIT:
                return None  # type: ignore[return-value]
            continue
        out.append((fixed, res))
    return out


class _Tally:
    """What a kind's parts do to the counted resources and Λ, part by part (one leaf's evaluation).

    Per resource: the least start value the requirements met so far need (a requirement read after an
    ``r = v`` of an earlier part is decided on the value itself), and the change from the start (``"d"``)
    or the value an ``=`` set (``"s"``). Every consumption must be covered by the requirements read before
    it (the module docstring); a value an ``=`` sets outside the range is a fault.
    """

    def __init__(self, enc: TaskMaxSAT, kind: str) -> None:
        self.enc, self.kind = enc, kind
        self.need: dict[str, int] = {}
        self.cur: dict[str, tuple[bool, int]] = {}
        self.low: dict[str, int] = {}
        self.lam = 0

    def require(self, amounts) -> bool:
        """Add a part's requirements ``(r, least amount)``; False when one on a set value fails."""
        for r, a in amounts:
            absolute, v = self.cur.get(r, (False, 0))
            if absolute:
                if v < a:
                    return False
            else:  # relative to the start; no default of 0 (the resource may be below 0: its bottom)
                self.need[r] = max(self.need[r], a - v) if r in self.need else a - v
        return True

    def req(self) -> tuple[tuple[str, int], ...]:
        return tuple(sorted(self.need.items()))

    def res(self) -> tuple[tuple[str, str, int], ...]:
        return tuple((r, "s" if self.cur[r][0] else "d", self.cur[r][1]) for r in self.enc.resources
                     if r in self.cur)

    def run(self, ops) -> _Fault | None:
        """Apply a part's updates ``(name, op, amount)`` of the resources and Λ; a fault, or None."""
        n, steps = self.kind, self.enc.steps
        for r in self.enc.resources:
            mine = [(op, a) for name, op, a in ops if name == r]
            if not mine:
                continue
            d = steps.decl(r)
            absolute, cur = self.cur.get(r, (False, 0))
            low = self.low.get(r, 0)
            lowest = self.enc.lowest
            for op, a in mine:
                if op == "=":
                    absolute, cur = True, a
                else:
                    cur = cur - a if op == "-=" else cur + a
                    if not absolute and op == "+=" and d.hi is not None:
                        raise NotApplicable(f"{n} produces {r}, which has a declared upper bound "
                                            "(a fault the counting encoding cannot see)")
                if absolute:
                    if (d.lo is not None and cur < d.lo) or (d.hi is not None and cur > d.hi):
                        return _Fault(f"{r} = {cur} is outside its range", False, self.req())
                    lowest[r] = min(lowest.get(r, 0), cur)
                else:
                    low = min(low, cur)
            if low < 0:
                # from a start r >= need (the requirements so far), r never goes below need + low in this execution
                need = self.need.get(r)
                if need is None:
                    raise NotApplicable(f"{n} may spend {-low} of {r} where its guard requires none of it "
                                        "(every consumption must have a requirement on what is left)")
                if d.lo is not None and need + low < d.lo:
                    raise NotApplicable(f"{n} may spend {-low} of {r} where its guard requires only {need}, "
                                        f"below its declared lower bound {d.lo} (a fault the counting encoding "
                                        "cannot see)")
                lowest[r] = min(lowest.get(r, 0), need + low)
            self.cur[r], self.low[r] = (absolute, cur), low
        for name, op, a in ops:
            if name == steps.objective:
                self.lam += a if op == "+=" else -a
        return None


# ------------------------------------------------------------------ the CNF
class _Clauses:
    """Hard clauses over an IDPool; ``True``/``False`` in a clause are folded away."""

    def __init__(self) -> None:
        self.pool = IDPool()
        self.true = self.pool.id("__true__")
        self.hard: list[list[int]] = [[self.true]]
        self.unsat = False

    def var(self, key) -> int:
        return self.pool.id(key)

    def add(self, clause) -> None:
        out = []
        for x in clause:
            if x is True:
                return
            if x is False:
                continue
            out.append(x)
        if not out:
            self.unsat = True
            out = [-self.true]
        self.hard.append(out)

    def any_of(self, key, lits: list) -> int:
        """The variable ``key``, made equivalent to the disjunction of ``lits``."""
        v = self.var(key)
        self.add([-v, *lits])
        for x in lits:
            self.add([-x, v])
        return v

    def lit(self, x) -> int:
        """A literal for ``x`` (constants become the true literal or its negation)."""
        if x is True:
            return self.true
        if x is False:
            return -self.true
        return x

    def card(self, lits: list, bound: int, exactly: bool = False) -> None:
        lits = [self.lit(x) for x in lits if x is not False]
        if len(lits) <= bound and not exactly:
            return
        enc = CardEnc.equals if exactly else CardEnc.atmost
        for c in enc(lits=lits, bound=bound, vpool=self.pool, encoding=EncType.seqcounter).clauses:
            self.hard.append(list(c))


def _neg(x):
    """The negation of a literal or of a constant."""
    return (not x) if isinstance(x, bool) else -x


class TaskMaxSAT:
    """The weighted CNF of one :class:`TaskProblem`; :meth:`solve` runs the linear search or RC2."""

    def __init__(self, prob: TaskProblem, *, invariants: bool = True, method: str = METHOD,
                 rc2: dict | None = None, lsu: dict | None = None, phases=PHASES,
                 dominance=DOMINANCE, unroll: bool = True) -> None:
        t0 = time.process_time()
        if method not in METHODS:
            raise OptionError(f"unknown maxsat method {method!r}; choose one of {', '.join(METHODS)}")
        #: how :meth:`solve` answers: "lsu" (:func:`_lsu`) or "rc2" (:func:`_rc2`)
        self.method = method
        #: RC2's options for this encoding (:data:`RC2_OPTIONS`, updated by ``rc2``)
        self.rc2_options = {**RC2_OPTIONS, **(rc2 or {})}
        #: the linear search's options (:data:`LSU_OPTIONS`, updated by ``lsu``)
        self.lsu_options = {**LSU_OPTIONS, **(lsu or {})}
        if self.lsu_options["pb"] not in PB_ENCODINGS:
            raise OptionError(f"unknown PB encoding {self.lsu_options['pb']!r}; choose one of "
                              f"{', '.join(PB_ENCODINGS)}")
        #: the first polarity of each variable in RC2's solver, a hint and never a clause: None (the
        #: solver's own), "false" (every variable false first) or a plan (task names) whose model is taken
        self.phases = phases
        self.prob = prob
        #: the invariant clauses found (:meth:`_find_invariants`), literals ``(cell, value, equal)``
        self.invariants: list[tuple[tuple, ...]] = []
        self.unreachable = 0
        g = prob if isinstance(prob, Steps) else Steps.of_task_problem(prob)
        #: the steps encoded (:class:`Steps`); ``gtn``: the GTN of a task-level problem (None for other steps)
        self.steps = g
        self.gtn = getattr(prob, "gtn", None)
        self.aut = g.automaton
        self.horizon, self.complete, self.executions = g.horizon, g.complete, g.executions
        tasks = sorted({e.task for e in self.aut.edges})
        self.tasks = tasks
        _check_objective(g, tasks)
        written = {n for t in tasks for _, effect in g.kinds[t] for n in written_names(effect)}
        obj = g.objective
        why: dict[str, str] = {}
        res = {d.name for d in g.variables if d.name in written and not d.shape and not d.is_bool
               and d.name != obj}
        first = True  # first each alone, then together (an amount may not read another resource)
        while True:
            bad = {}
            for r in res:
                v = _monotone_violation(g, tasks, r, ({r} if first else res) | {obj})
                if v is not None:
                    bad[r] = v
            if not bad and not first:
                break
            first = False
            why.update(bad)
            res -= set(bad)
        self.resources = sorted(res)
        special = res | ({obj} if obj is not None else set())
        # --- cells
        pseudo: list[VarDecl] = []
        plans: dict[str, list] = {}
        for n in tasks:
            plans[n] = []
            for guard, effect in g.kinds[n]:
                logic, reqs = _split(guard, res)
                stmts, ops = [], []
                for s in effect.stmts:
                    if type(s) is Assign and type(s.target) is Name and s.target.name in special:
                        p = f"__maxsat_amount_{len(pseudo)}"
                        pseudo.append(VarDecl(p, (0,)))
                        ops.append((s.target.name, s.op, p))
                        stmts.append(Assign(Name(p), "=", s.value, s.span))
                    else:
                        stmts.append(s)
                plans[n].append((logic, reqs, Block(tuple(stmts), effect.span), ops))
        layout = Layout(list(g.variables) + pseudo)
        self.layout = layout
        env = Env(layout, g.consts, g.funcs)
        domain: dict[int, tuple] = {}
        const: dict[int, object] = {}
        self.cell_name: dict[int, str] = {}
        for d in g.variables:
            s = layout[d.name]
            for k in range(d.size):
                o = s.offset + k
                self.cell_name[o] = d.name if not d.shape else f"{d.name}[{k}]"
                if d.name in special:
                    continue
                if d.name not in written:
                    const[o] = d.init[k]
                elif d.is_bool:
                    domain[o] = (False, True)
                elif d.lo is not None and d.hi is not None:
                    if d.hi - d.lo + 1 > DOMAIN_LIMIT:
                        raise NotApplicable(f"{d.name} has {d.hi - d.lo + 1} values, more than the "
                                            f"{DOMAIN_LIMIT} the encoding takes one-hot per step")
                    domain[o] = tuple(range(d.lo, d.hi + 1))
                else:
                    extra = f" ({why[d.name]}, so it is not a counted resource)" if d.name in why else ""
                    raise NotApplicable(f"{d.name} is written and has no declared range{extra}; "
                                        f"declare it as var {d.name}:{{lo..hi}}")
        cells = _Cells(domain, const)
        self.cells = cells
        self.init = {o: v for d in g.variables for o, v in
                     zip(range(layout[d.name].offset, layout[d.name].offset + d.size), d.init, strict=True)}
        offs = {n: layout[n].offset for n in special | {p.name for p in pseudo}}

        # --- per kind: the leaves of its parts' guards and effects
        #: per counted resource, the least value a leaf's evaluation reached (:class:`_Tally`); the bottom of
        #: its order encoding is ``min(0, that)``
        self.lowest: dict[str, int] = {}
        self.leaves: dict[str, list] = {}
        for n in tasks:

            def run(probe, parts=plans[n], n=n):
                tick("building the maxsat encoding's leaves", every=64)  # 0.9 s on pipeline(30, s), before the rest
                tally = _Tally(self, n)
                for logic, reqs, effect, ops in parts:
                    try:
                        if not evaluate(logic, env, probe):
                            return False
                        amounts = [(r, int(evaluate(amount, env, probe)) + plus) for r, amount, plus in reqs]
                    except ModelError as exc:
                        return _Fault(exc.message, True, tally.req())
                    if not tally.require(amounts):
                        return False  # a requirement on a resource an earlier part set, not met
                    try:
                        execute(effect, env, probe)
                    except ModelError as exc:
                        return _Fault(exc.message, False, tally.req())
                    fault = tally.run([(name, op, int(probe.written[offs[p]])) for name, op, p in ops])
                    if fault is not None:
                        return fault
                writes = tuple(sorted((o, v) for o, v in probe.written.items() if o in cells.domain))
                return _Ok(writes, tally.res(), tally.req(), g.sense * tally.lam)

            lv = _leaves(cells, run)
            if lv is None:
                raise NotApplicable(f"the guard and effect of {n} read more than {CUBE_LIMIT} "
                                    "value combinations of discrete cells")
            self.leaves[n] = lv
        goal_logic, goal_reqs = _split(g.goal, res)

        def run_goal(probe):
            try:
                if not evaluate(goal_logic, env, probe):
                    return False
                return tuple((r, int(evaluate(a, env, probe)) + plus) for r, a, plus in goal_reqs)
            except ModelError:
                return False  # a goal that cannot be evaluated does not hold

        goal_leaves = _leaves(cells, run_goal)
        if goal_leaves is None:
            raise NotApplicable(f"the goal reads more than {CUBE_LIMIT} value combinations of discrete cells")
        if invariants:
            self._find_invariants()
        self._resource_tops()
        #: forbidden windows (:meth:`_find_dominance`): (edge indices, leaf indices) per window
        self.forbidden: list[tuple[tuple[int, ...], tuple[int, ...]]] = []
        self.dominance_seconds = 0.0
        #: the goal's leaves (cube, resource requirements or False)
        self.goal_leaves = goal_leaves
        self.lambda0 = g.sense * int(g.decl(obj).init[0]) if obj is not None else 0
        self._dominance = dominance
        self.encode_seconds = time.process_time() - t0
        self.unrolled = False
        if unroll:
            self.unroll()

    def unroll(self) -> None:
        """The window dominance and the CNF over the horizon (``unroll=False`` in the constructor defers them:
        a caller that may not need them, the SAT certificate of :mod:`.maxsat_cert`, builds them on demand)."""
        if self.unrolled:
            return
        t0 = time.process_time()
        dominance = self._dominance
        if dominance:
            self._find_dominance(tuple(dominance) if not isinstance(dominance, bool) else WINDOW_SIZES)
            self.dominance_seconds = time.process_time() - t0
        self._encode(self.goal_leaves)
        self.unrolled = True
        self.encode_seconds += time.process_time() - t0

    # ---------------------------------------------------------------- invariants
    def _find_invariants(self) -> None:
        """One- and two-literal invariants over the discrete cells; leaves whose cube breaks one go.

        A candidate ``a`` or ``a ∨ b`` (literals "cell = value" or "cell != value" of two cells) that
        holds initially and that every leaf of every task keeps, on its own (the leaf's cube and
        the clause before, its concrete writes after), holds in every state any sequence of
        task executions reaches, whatever the hierarchy and the resources allow: an
        over-approximation, so each such clause is a true invariant. A leaf whose cube falsifies
        one can never fire; dropping it makes a task's best change of Λ (:meth:`_objective`)
        the best over leaves that can happen, which the cores then need not discover.
        """
        dom = self.cells.domain
        lits = []
        for o, vals in sorted(dom.items()):
            for v in (vals[1:] if len(vals) == 2 else vals):
                lits += [(o, v, True), (o, v, False)]
        init = self.init

        def holds0(lit):
            return (init[lit[0]] == lit[1]) == lit[2]

        oks = [(cube, dict(out.writes)) for n in self.tasks for cube, out in self.leaves[n]
               if isinstance(out, _Ok)]
        by_cell: dict[int, list[int]] = {}
        for i, (_, w) in enumerate(oks):
            for o in w:
                by_cell.setdefault(o, []).append(i)

        def post(lit, cube, w):
            o, v, pos = lit
            if o in w:
                return (w[o] == v) == pos
            if o in cube:
                return (cube[o] == v) == pos
            return None

        def pre(lit, cube):
            return (cube[lit[0]] == lit[1]) == lit[2] if lit[0] in cube else None

        found = []
        for a in lits:  # units: a literal every leaf that writes its cell keeps
            if holds0(a) and all(post(a, *oks[i]) is True or pre(a, oks[i][0]) is False
                                 for i in by_cell.get(a[0], ())):
                found.append((a,))
        units = {a[0] for (a,) in found}
        for x in range(len(lits)):
            tick("finding the maxsat encoding's invariants", every=1)  # pairs x leaves: minutes on some models
            a = lits[x]
            for b in lits[x + 1:]:
                if b[0] == a[0] or a[0] in units or b[0] in units or not (holds0(a) or holds0(b)):
                    continue
                ok = True
                for i in sorted(set(by_cell.get(a[0], ())) | set(by_cell.get(b[0], ()))):
                    cube, w = oks[i]
                    if pre(a, cube) is False and pre(b, cube) is False:
                        continue  # the cube itself breaks the clause: never fires where it holds
                    pa, pb = post(a, cube, w), post(b, cube, w)
                    if pa is True or pb is True or (pa is None and pb is None):
                        continue
                    if pa is False and pb is False:
                        ok = False
                    elif pa is False:
                        ok = pre(a, cube) is False
                    else:
                        ok = pre(b, cube) is False
                    if not ok:
                        break
                if ok:
                    found.append((a, b))
        self.invariants = found
        # leaves whose cube breaks an invariant are unreachable
        def breaks(cube) -> bool:
            return any(all(pre(a, cube) is False for a in clause) for clause in found)

        self.unreachable = 0
        for n in self.tasks:
            lv = self.leaves[n]
            for i, (cube, out) in enumerate(lv):
                if out is not False and breaks(cube):
                    lv[i] = (cube, False)
                    self.unreachable += 1

    # ---------------------------------------------------------------- window dominance
    def _find_dominance(self, sizes: tuple[int, ...]) -> None:
        """Windows of consecutive leaf executions that another order of the same tasks does at least as well.

        A window ``W`` is ``m`` consecutive steps: automaton edges ``e_1..e_m`` from configuration
        ``q`` to ``q'`` and, for each, the leaf of its task that fires (so the discrete cells its
        cubes read are fixed, ``σ``, and every outcome is a number). An alternative ``A`` (edges
        ``e'_1..e'_m`` from ``q`` to ``q'`` whose tasks are a permutation of ``W``'s) *dominates*
        ``W`` when, from every state where ``W`` runs: the leaf of each of ``A``'s tasks is fixed
        by ``σ`` and ``A``'s writes and fires (no fault); ``A`` ends in the same discrete values;
        for each counted resource, ``A``'s prefix needs are no larger and it ends with no less;
        and ``Λ_A > Λ_W``, or ``Λ_A = Λ_W`` and ``A``'s edge sequence is lexicographically
        smaller (:func:`_beats`). Counted resources are monotone (guards only ``r >= a``, amounts
        free of resources), so the rest of a plan runs the same leaves after ``A`` from no less
        of every resource and reaches the goal with no less Λ. Among the best plans take the
        lexicographically first: replacing a dominated window would give a plan of the same
        length that is better or earlier, so that plan contains no dominated window, and all
        of them may be excluded together (as clauses over the step's edge and leaf literals).
        Whatever the check cannot fix (a cube reading a cell ``σ`` leaves open) dominates nothing.
        """
        aut = self.aut
        edges = aut.edges
        out_of: dict[int, list[int]] = {}
        for k, e in enumerate(edges):
            out_of.setdefault(e.src, []).append(k)
        leaves = self.leaves
        live = {t: [i for i, (_, o) in enumerate(leaves[t]) if isinstance(o, _Ok)] for t in self.tasks}
        live_set = {t: set(v) for t, v in live.items()}
        resources = self.resources
        found: list[tuple[tuple[int, ...], tuple[int, ...]]] = []
        budget = [DOMINANCE_WINDOW_LIMIT]

        def fire(state: dict, sigma: dict | None, t: str, i: int):
            """The state after leaf ``i`` of ``t`` (``sigma`` collects what the start must fix), or None."""
            cube, out = leaves[t][i]
            for o, v in cube.items():
                if o in state:
                    if state[o] != v:
                        return None
                elif sigma is None:
                    return None
            st = dict(state)
            for o, v in cube.items():
                if o not in st:
                    sigma[o] = v
                    st[o] = v
            for o, v in out.writes:
                st[o] = v
            return st

        reads = {t: sorted({o for cube, _ in leaves[t] for o in cube}) for t in self.tasks}
        memo: dict[tuple, int | None] = {}

        def which(state: dict, t: str):
            """The leaf of ``t`` that fires in ``state`` (its cube fixed by ``state``), or None."""
            key = (t, *(state.get(o, _UNSET) for o in reads[t]))
            if key in memo:
                return memo[key]
            found = None
            for i, (cube, _) in enumerate(leaves[t]):
                ok = True
                for o, v in cube.items():
                    if o not in state:
                        memo[key] = None
                        return None  # the start does not fix what this leaf reads
                    if state[o] != v:
                        ok = False
                        break
                if ok:
                    found = i if isinstance(leaves[t][i][1], _Ok) else None
                    break
            memo[key] = found
            return found

        sums: dict[tuple, dict | None] = {}
        wrote = {(t, i): frozenset(o for o, _ in out.writes) for t in self.tasks
                 for i, (_, out) in enumerate(leaves[t]) if isinstance(out, _Ok)}

        def summary(seq: tuple[tuple[str, int], ...]):
            """Per resource ``(need, kind, value)``: the start needs ``r >= need``; the end is
            ``r + value`` ("a") or ``value`` ("c"); None when it can never run."""
            if seq not in sums:
                sums[seq] = _summary(seq)
            return sums[seq]

        def _summary(seq):
            res = {}
            for r in resources:
                need, off, const = None, 0, None
                bottom = self.bottom[r]  # a requirement at or below it always holds
                for t, i in seq:
                    out = leaves[t][i][1]
                    req = dict(out.req).get(r, bottom)
                    if const is None:
                        if req > bottom or need is not None:
                            need = req - off if need is None else max(need, req - off)
                    elif const < req:
                        return None
                    for name, kind, v in out.res:
                        if name != r:
                            continue
                        if kind == "s":
                            const = v
                        elif const is None:
                            off += v
                        else:
                            const += v
                res[r] = (need, "a", off) if const is None else (need, "c", const)
            return res

        alt_memo: dict[tuple[int, ...], list[tuple[int, ...]]] = {}

        def alts(q: int, left: list[str], acc: tuple[int, ...], last: int):
            """Edge chains from ``q`` to ``last`` whose tasks are ``left`` in some order."""
            if not left:
                if q == last:
                    yield acc
                return
            for k in out_of.get(q, ()):
                t = edges[k].task
                if t in left:
                    rest = list(left)
                    rest.remove(t)
                    yield from alts(edges[k].dst, rest, (*acc, k), last)

        def check(chain: tuple[int, ...], picks: tuple[int, ...], sigma: dict, end: dict) -> None:
            wseq = tuple((edges[k].task, i) for k, i in zip(chain, picks, strict=True))
            wsum = summary(wseq)
            if wsum is None:
                return
            wlam = sum(leaves[t][i][1].lam for t, i in wseq)
            tasks = sorted(edges[k].task for k in chain)
            written = frozenset().union(*(wrote[x] for x in wseq))

            if chain not in alt_memo:
                alt_memo[chain] = list(alts(edges[chain[0]].src, tasks, (), edges[chain[-1]].dst))
            for alt in alt_memo[chain]:
                if alt == chain:
                    continue
                lex = alt < chain
                st, seq, aw = dict(sigma), [], set()
                for k in alt:
                    t = edges[k].task
                    i = which(st, t)
                    if i is None:
                        break
                    seq.append((t, i))
                    aw |= wrote[t, i]
                    st = fire(st, None, t, i)
                    if st is None:
                        break
                else:
                    if any(st.get(o, sigma.get(o)) != end.get(o, sigma.get(o)) or
                           (o not in sigma and (o not in written or o not in aw)) for o in written | aw):
                        continue
                    alam = sum(leaves[t][i][1].lam for t, i in seq)
                    if not _beats(alam, wlam, lex):
                        continue
                    asum = summary(tuple(seq))
                    if asum is not None and _no_worse(asum, wsum):
                        found.append((chain, picks))
                        return

        def extend(m: int, chain: tuple[int, ...], picks: tuple[int, ...], sigma: dict, state: dict) -> None:
            tick("finding the maxsat encoding's window dominance", every=64)
            if len(chain) == m:
                budget[0] -= 1
                if budget[0] >= 0 and not any((chain[a:b], picks[a:b]) in done
                                              for a in range(m) for b in range(a + 2, m + 1) if b - a < m):
                    check(chain, picks, sigma, state)
                return
            if len(chain) >= 2 and (chain, picks) in done:
                return  # a window that holds a forbidden one is excluded already
            q = edges[chain[-1]].dst if chain else aut.initial
            starts = out_of.get(q, ()) if chain else range(len(edges))
            for k in starts:
                t = edges[k].task
                if all(o in state for o in reads[t]):  # the state fixes the leaf
                    i = which(state, t)
                    if i is not None and i in live_set[t]:
                        extend(m, (*chain, k), (*picks, i), sigma, fire(state, None, t, i))
                    continue
                for i in live[t]:
                    sg = dict(sigma)
                    st = fire(state, sg, t, i)
                    if st is not None:
                        extend(m, (*chain, k), (*picks, i), sg, st)

        done: set = set()
        for m in sorted(sizes):
            extend(m, (), (), {}, {})
            done = set(found)
        self.forbidden = found

    # ---------------------------------------------------------------- execution bounds from the leaves
    def leaf_bounds(self) -> dict[str, tuple[int, str]]:
        """Per kind, a bound on its executions in any run, from the live leaves alone, and its argument.

        Each live leaf is exact over the discrete cells (its cube and its writes), so two arguments hold
        of every run whatever the automaton and the resources allow:

        - *counter*: every live leaf of ``k`` reads a cell ``o`` and writes it strictly higher, and no live
          leaf of any kind writes ``o`` lower or without reading it: ``o`` never falls, each execution of
          ``k`` raises it, and ``k`` fires only where ``o <= m`` (the largest value its cubes read), so
          ``exec(k) <= m - o0 + 1`` (0 when ``m < o0``);
        - *flag*: every live leaf of ``k`` reads ``o`` in a set ``A`` and writes it outside ``A``: between
          two executions some other kind must write ``o`` back into ``A``, so ``exec(k) <= [o0 ∈ A] +
          Σ exec(w)`` over the kinds ``w`` with a live leaf that does (iterated to a fixpoint);
        - *acyclic*: no edge of ``k`` lies on a cycle of the automaton, so a run takes at most the most of
          them on one path of the DAG of its strongly connected components.

        Used by the block system's engine (:mod:`.block_maxsat`) to bound the horizon by their sum; the
        GTN's task bound (:mod:`.task_bound`) argues on the syntax instead.
        """
        live = {t: [(cube, dict(out.writes)) for cube, out in self.leaves[t] if isinstance(out, _Ok)]
                for t in self.tasks}
        order = {o: {v: i for i, v in enumerate(vals)} for o, vals in self.cells.domain.items()}
        init = self.init
        out: dict[str, tuple[int, str]] = {}
        for t, lv in live.items():
            if not lv:
                out[t] = (0, "no leaf fires")
                continue
            for o, rank in order.items():
                if not all(o in c and o in w and rank[w[o]] > rank[c[o]] for c, w in lv):
                    continue
                if all(o not in w or (o in c and rank[w[o]] >= rank[c[o]]) for u in self.tasks for c, w in live[u]):
                    m = max(rank[c[o]] for c, _ in lv)
                    b = max(0, m - rank[init[o]] + 1)
                    if t not in out or b < out[t][0]:
                        out[t] = (b, f"counter {self.cell_name[o]}")
        flags = {}
        for t, lv in live.items():
            for o in order:
                if lv and all(o in c and o in w for c, w in lv):
                    a = {c[o] for c, _ in lv}
                    if not any(w[o] in a for _, w in lv):
                        writers = {u for u in self.tasks if u != t and any(w.get(o, _UNSET) in a for _, w in live[u])}
                        flags.setdefault(t, []).append((o, int(init[o] in a), writers))
        import networkx as nx

        graph = nx.MultiDiGraph()
        graph.add_nodes_from(range(len(self.aut.configs)))
        graph.add_edges_from((e.src, e.dst) for e in self.aut.edges)
        sccs = list(nx.strongly_connected_components(graph))
        comp = {q: i for i, c in enumerate(sccs) for q in c}
        dag = nx.condensation(nx.DiGraph(graph), sccs)
        topo = list(reversed(list(nx.topological_sort(dag))))
        for t in self.tasks:
            mine = [e for e in self.aut.edges if e.task == t]
            if any(comp[e.src] == comp[e.dst] for e in mine):
                continue
            # the most edges of t on one path of the components' DAG
            most: dict[int, int] = {}
            for c in topo:
                most[c] = max((most[d] for d in dag.successors(c)), default=0)
                most[c] = max([most[c]] + [1 + most[comp[e.dst]] for e in mine if comp[e.src] == c])
            b = most[comp[self.aut.initial]]
            if t not in out or b < out[t][0]:
                out[t] = (b, "acyclic")
        changed = True
        while changed:
            changed = False
            for t, options in flags.items():
                for o, start, writers in options:
                    if all(w in out for w in writers):
                        b = start + sum(out[w][0] for w in writers)
                        if t not in out or b < out[t][0]:
                            via = f" + executions of {', '.join(sorted(writers))}" if writers else ""
                            out[t] = (b, f"flag {self.cell_name[o]}{via}")
                            changed = True
        return out

    def bound_executions(self, steps: Steps) -> None:
        """Take ``steps``, the same kinds with a shorter horizon, its proof and execution bounds (before
        :meth:`unroll`; :mod:`.block_maxsat` after :meth:`leaf_bounds`)."""
        if self.unrolled or steps.kinds is not self.steps.kinds:
            raise InternalError("bound_executions takes the same kinds, before the unrolling")
        self.steps = steps
        self.horizon, self.complete, self.executions = steps.horizon, steps.complete, steps.executions
        self._resource_tops()

    def _resource_tops(self) -> None:
        """The largest value each counted resource can take (the top of its order encoding), and the least
        (:attr:`bottom`, at most 0): every leaf that lowers ``r`` requires ``r >= need`` and reaches ``need + low``
        at the least from a start ``r >= need`` (:class:`_Tally`), one that does not lower it ends no lower than it
        started, and a set value is itself: by induction over the steps from ``r0 >= 0``, no value reached, after a
        step or inside one, is below the least of these and 0."""
        g = self.steps
        #: the least value of each counted resource (``at_least(r, j, x)`` is true for ``x <= bottom[r]``)
        self.bottom = {r: min(0, self.lowest.get(r, 0)) for r in self.resources}
        self.top: dict[str, int] = {}
        for r in self.resources:
            top = int(g.decl(r).init[0])
            grow = 0
            for n in self.tasks:
                most = 0
                for _, out in self.leaves[n]:
                    if isinstance(out, _Ok):
                        for name, kind, v in out.res:
                            if name == r and kind == "s":
                                top = max(top, v)
                            elif name == r and v > 0:
                                most = max(most, v)
                if most:
                    ub = self.executions.get(n) if self.complete else None
                    ub = self.horizon if ub is None else min(ub, self.horizon)
                    grow += ub * most
            top += grow
            if top > RESOURCE_LIMIT:
                raise NotApplicable(f"{r} can reach {top}, more than the {RESOURCE_LIMIT} values "
                                    "the order encoding takes")
            self.top[r] = top

    # ---------------------------------------------------------------- encoding
    #: step 0 is the initial state (False: a free state, in :meth:`one_step`'s copy)
    fixed_start = True
    #: what a kind is called in messages (a fault's "task dive: ..."; "block" for the block system's)
    kind_word = "task"

    def cell(self, o: int, j: int, v):
        """The literal "cell ``o`` has value ``v`` before step ``j``" (a constant at step 0)."""
        if j == 0 and self.fixed_start:
            return self.init[o] == v
        dom = self.cells.domain[o]
        if len(dom) == 1:
            return True
        if len(dom) == 2:
            x = self.cnf.var(("c", o, j))
            return x if v == dom[1] else -x
        return self.cnf.var(("c", o, j, v))

    def at_least(self, r: str, j: int, x: int):
        """The literal "resource ``r`` is at least ``x`` before step ``j``" (order encoding over
        ``bottom[r]..top[r]``)."""
        if x <= self.bottom[r]:
            return True
        if x > self.top[r]:
            return False
        if j == 0 and self.fixed_start:
            return int(self.steps.decl(r).init[0]) >= x
        return self.cnf.var(("r", r, j, x))

    def one_step(self) -> TaskMaxSAT:
        """A copy whose CNF is one step (a task fires, or none: :attr:`used0`) from a *free* state: any
        configuration, any value of every discrete cell and counted resource at step 0 (one-hot,
        order-encoded), step 1 after it.

        The same clauses as every step of the unrolling (:meth:`_step`); the free start makes it the
        transition relation ``T`` of the task-level system, which :mod:`.maxsat_cert` checks an inductive
        invariant against. Fault leaves are in :attr:`faults` (not excluded here); no invariant clause,
        window or execution bound is added (the caller states what it assumes).
        """
        import copy

        one = copy.copy(self)  # a resource's values from its bottom, as in the unrolling (the certificates too)
        one.fixed_start = False
        cnf = one.cnf = _Clauses()
        one.x, one.faults, one.y_lambda = [], [], []
        nq = len(self.aut.configs)
        conf0 = [cnf.var(("q", q, 0)) for q in range(nq)]
        cnf.add(conf0)
        cnf.card(conf0, 1)
        for j in (0, 1):
            one._state_clauses(j)
        nxt, used = one._step(0, conf0, True, {})
        #: "a task fires" (false: the state stays, which a check of a single state assumes)
        one.used0 = used
        one.conf = [conf0, nxt]
        one.H = 1
        return one

    def _lit(self, lit, j: int):
        o, v, pos = lit
        x = self.cell(o, j, v)
        return x if pos else _neg(x)

    def _cube(self, cube: dict, j: int) -> list:
        return [self.cell(o, j, v) for o, v in cube.items()]

    def _state_clauses(self, j: int) -> None:
        """Step ``j``'s cells one-hot (those of more than two values) and its resources order-encoded."""
        for o, vals in self.cells.domain.items():
            if len(vals) > 2:
                lits = [self.cell(o, j, v) for v in vals]
                self.cnf.add(lits)
                self.cnf.card(lits, 1)
        for r in self.resources:
            for x in range(self.bottom[r] + 1, self.top[r]):
                self.cnf.add([_neg(self.at_least(r, j, x + 1)), self.at_least(r, j, x)])

    def _encode(self, goal_leaves) -> None:
        cnf = _Clauses()
        self.cnf = cnf
        aut = self.aut
        H = self.horizon
        self.H = H
        # one-hot cells and order-encoded resources, steps 1..H
        for j in range(1, H + 1):
            self._state_clauses(j)
        for clause in self.invariants:
            for j in range(1, H + 1):
                cnf.add([self._lit(a, j) for a in clause])
        nq = len(aut.configs)
        conf = [[q == aut.initial for q in range(nq)]]
        self.x: list[list[int]] = []
        self.softs: list[tuple[list[int], int]] = []
        self.offset = 0
        self.faults: list[tuple[int, str, int, str]] = []
        used_prev = True
        gains: dict[str, list[tuple[int, int, int]]] = {}  # task -> (step, leaf literal, change of Λ)
        #: every leaf literal with its own change of Λ (a plan's exact Λ from its model)
        self.y_lambda: list[tuple[int, int]] = []
        for j in range(H):
            nxt, used_prev = self._step(j, conf[j], used_prev, gains)
            conf.append(nxt)
        # window dominance: no dominated window of leaves at any step (a leaf literal implies its
        # task's edge when the task has one: the clause is then over the leaves alone, and shorter)
        single = {}
        for e in aut.edges:
            single[e.task] = e.task not in single
        for chain, picks in self.forbidden:
            for j in range(H - len(chain) + 1):
                clause = []
                for d, (k, i) in enumerate(zip(chain, picks, strict=True)):
                    t = aut.edges[k].task
                    clause.append(-cnf.var(("y", t, j + d, i)))
                    if not single[t]:
                        clause.append(-self.x[j + d][k])
                cnf.add(clause)
        # implied: each task executes at most its bound's times
        if self.complete:
            for t in self.tasks:
                ub = self.executions.get(t)
                if ub is not None and ub < H:
                    cnf.card([cnf.var(("fire", t, j)) for j in range(H)], ub)
        self._objective(gains)
        self.base = list(cnf.hard)
        goal = []
        for i, (cube, out) in enumerate(goal_leaves):
            if out is False:
                continue
            gl = cnf.var(("goal", i))
            goal.append(gl)
            for lit in self._cube(cube, H):
                cnf.add([-gl, lit])
            for r, amount in out:
                cnf.add([-gl, self.at_least(r, H, amount)])
        cnf.add(goal)
        for _, _, y, _ in self.faults:
            cnf.add([-y])
        self.hard = cnf.hard

    def _step(self, j: int, conf_j: list, used_prev, gains: dict) -> tuple[list[int], int]:
        """The clauses of step ``j`` from the configuration literals ``conf_j``: its edge, leaf, cell and
        resource literals (the state before it is step ``j``'s, after it step ``j + 1``'s); returns the
        configuration literals after it and the step's "used" literal. Shared by :meth:`_encode` and
        :meth:`one_step` (the one-step form of the SAT certificate, :mod:`.maxsat_cert`)."""
        tick("encoding the maxsat steps", every=1)
        cnf, aut = self.cnf, self.aut
        dom = self.cells.domain
        nq = len(aut.configs)
        conf = {j: conf_j}
        xs = [cnf.var(("x", k, j)) for k in range(len(aut.edges))]
        self.x.append(xs)
        used = cnf.any_of(("used", j), xs)
        cnf.card(xs, 1)
        cnf.add([-used, used_prev])
        used_prev = used
        nxt = [cnf.var(("q", q, j + 1)) for q in range(nq)]
        into: dict[int, list[int]] = {q: [] for q in range(nq)}
        for k, e in enumerate(aut.edges):
            cnf.add([-xs[k], conf[j][e.src]])
            cnf.add([-xs[k], nxt[e.dst]])
            into[e.dst].append(xs[k])
        for q in range(nq):
            cnf.add([_neg(conf[j][q]), used, nxt[q]])
            cnf.add([-nxt[q], *into[q], conf[j][q]])
            cnf.add([-nxt[q], *into[q], -used])
        writers: dict[int, list[int]] = {}
        res_step: dict[str, dict] = {r: {"d": {}, "jump": []} for r in self.resources}
        for t in self.tasks:
            fire = cnf.any_of(("fire", t, j), [xs[k] for k, e in enumerate(aut.edges) if e.task == t])
            alts = []
            for i, (cube, out) in enumerate(self.leaves[t]):
                if out is False:
                    continue
                y = cnf.var(("y", t, j, i))
                alts.append(y)
                cnf.add([-y, fire])
                for lit in self._cube(cube, j):
                    cnf.add([-y, lit])
                for r, amount in out.req:
                    cnf.add([-y, self.at_least(r, j, amount)])
                if isinstance(out, _Fault):
                    self.faults.append((j, t, y, out.message))
                    continue
                for o, v in out.writes:
                    cnf.add([-y, self.cell(o, j + 1, v)])
                    writers.setdefault(o, []).append(y)
                for r, kind, v in out.res:
                    if kind == "s":
                        cnf.add([-y, _neg(self.at_least(r, j + 1, v + 1))])
                        res_step[r]["jump"].append(y)
                    elif v != 0:
                        res_step[r]["d"].setdefault(-v, []).append(y)
                        if v > 0:
                            res_step[r]["jump"].append(y)
                gains.setdefault(t, []).append((j, y, out.lam))
                self.y_lambda.append((y, out.lam))
            cnf.add([-fire, *alts])
        # frame: a cell no leaf of this step writes keeps its value
        for o, vals in dom.items():
            ws = writers.get(o, [])
            w = cnf.any_of(("w", o, j), ws) if ws else False
            for v in vals:
                cnf.add([_neg(self.cell(o, j, v)), w, self.cell(o, j + 1, v)])
        # resources: r_{j+1} >= x needs r_j >= x + c for the amount c this step spends
        for r in self.resources:
            top = self.top[r]
            jump = res_step[r]["jump"]
            pj = cnf.any_of(("jump", r, j), jump) if jump else False
            values = range(self.bottom[r] + 1, top + 1)
            for x in values:
                cnf.add([_neg(self.at_least(r, j + 1, x)), pj, self.at_least(r, j, x)])
            for c, ys in sorted(res_step[r]["d"].items()):
                dc = cnf.var(("spend", r, j, c))
                for y in ys:
                    cnf.add([-y, dc])
                for x in values:
                    cnf.add([-dc, _neg(self.at_least(r, j + 1, x)), self.at_least(r, j, x + c)])
        return nxt, used

    def _objective(self, gains: dict[str, list[tuple[int, int, int]]]) -> None:
        """Soft clauses whose cost is ``offset - Λ``: few rewards, many costs.

        A task's best change of Λ over its leaves, ``b``, is a soft "the task runs" of weight
        ``b`` (one per task that runs at most once by the bound, else one per step), and each
        leaf pays ``b - v`` when it is the one that runs: RC2 then meets few positive weights,
        and every leaf's own term is a cost that not running it avoids.
        """
        cnf = self.cnf
        for t, items in gains.items():
            best = max(v for _, _, v in items)
            if best > 0:
                once = self.complete and (self.executions.get(t) or 2) <= 1
                if once:
                    ran = cnf.any_of(("ran", t), [cnf.var(("fire", t, j)) for j in range(self.H)])
                    self.softs.append(([ran], best))
                    self.offset += best
                else:
                    for j in sorted({j for j, _, _ in items}):
                        self.softs.append(([cnf.var(("fire", t, j))], best))
                        self.offset += best
            else:
                best = 0
                once = self.complete and (self.executions.get(t) or 2) <= 1
            if once:  # one soft per leaf, over the steps: at most one of its literals is true
                by_leaf: dict[int, list[int]] = {}
                for _, y, v in items:
                    if v < best:
                        by_leaf.setdefault(best - v, []).append(y)
                for k, (w, ys) in enumerate(sorted(by_leaf.items())):
                    z = cnf.any_of(("pays", t, k), ys)
                    self.softs.append(([-z], w))
                continue
            for _, y, v in items:
                if v < best:
                    self.softs.append(([-y], best - v))

    # ---------------------------------------------------------------- queries
    def decode(self, true: set[int]) -> tuple[str, ...]:
        return self.aut.plan((x in true for x in xs) for xs in self.x)

    def check_faults(self, timeout: float | None = None) -> None:
        """Raise ModelError when some reachable step within the horizon faults: the earliest such step ``j``
        (one solver call per step in turn, as breadth first meets it), the message ``{kind_word} {kind}: ...``,
        the trace the run's first ``j + 1`` steps (the faulting one last: what follows it in the model is free),
        ``fault_step`` ``j`` and ``before`` the trace of the ``j`` steps before it."""
        self.unroll()
        if not self.faults:
            return
        import threading

        from pysat.solvers import Solver

        at: dict[int, list] = {}
        for j, t, y, msg in self.faults:
            at.setdefault(j, []).append((t, y, msg))
        with Solver(name="g4", bootstrap_with=self.base) as s:
            s.add_clause([y for _, _, y, _ in self.faults])  # implied by each step's clause below: one unsat ends it
            timer = threading.Timer(timeout, s.interrupt) if timeout is not None else None
            if timer is not None:
                timer.start()
            try:
                for j in sorted(at):
                    pick = self.cnf.var(("fault at", j))
                    s.add_clause([-pick, *(y for _, y, _ in at[j])])
                    r = s.solve_limited(assumptions=[pick], expect_interrupt=True)
                    if r is None:
                        raise ModelError("could not decide within the time limit whether a task can fault")
                    if r:
                        break
                    s.add_clause([-y for _, y, _ in at[j]])  # no run faults there: the later steps need not ask
                else:
                    return
            finally:
                if timer is not None:
                    timer.cancel()
            true = {v for v in s.get_model() if v > 0}
            for t, y, msg in at[j]:
                if y in true:
                    trace = self.aut.plan((x in true for x in xs) for xs in self.x[:j + 1])
                    exc = ModelError(f"{self.kind_word} {t}: {msg}", None, tuple(trace))
                    exc.fault_step = j
                    exc.before = tuple(self.aut.plan((x in true for x in xs) for xs in self.x[:j]))
                    raise exc
            raise InternalError("a fault model that no fault literal explains")

    def _phase_literals(self) -> list[int] | None:
        """The literals of :attr:`phases` (a plan's: the model of its edges, when the encoding has it)."""
        if self.phases is None:
            return None
        none = [-v for v in range(1, self.cnf.pool.top + 1)]
        if self.phases == "false":
            return none
        from pysat.solvers import Solver

        aut, plan, assume, q = self.aut, tuple(self.phases), [], self.aut.initial
        while plan and len(assume) < self.H:
            k = next((k for k, e in enumerate(aut.edges) if e.src == q and plan[:len(e.tasks)] == e.tasks), None)
            if k is None:
                return none
            assume.append(self.x[len(assume)][k])
            q, plan = aut.edges[k].dst, plan[len(aut.edges[k].tasks):]
        if plan:
            return none
        if len(assume) < self.H:
            assume.append(-self.cnf.var(("used", len(assume))))
        with Solver(name="g4", bootstrap_with=self.hard) as s:
            return s.get_model() if s.solve(assumptions=assume) else none

    def solve(self, timeout: float | None = None, incumbent: int | None = None):
        """``(best (tasks, Λ) or None, proven, statistics)``; the solver runs in a child process.

        ``proven`` says that nothing beats ``best`` within the horizon (with ``best`` None: no plan
        at all). Stopped by the time limit, the answer is the best model the linear search sent
        so far (RC2 sends none before its proof), with ``proven`` False.

        ``incumbent`` (the linear search only): the Λ of a plan the caller holds (replayed); the
        search starts from "cost < its cost", so its first UNSAT proves that nothing within the
        horizon beats it. ``best`` is then None with ``proven`` True, and ``stats["incumbent"]``
        says so ("optimal": nothing beats it; "beaten": the models beat it).
        """
        if self.unrolled is False:
            self.unroll()
        import multiprocessing as mp

        t0 = time.process_time()
        start = time.monotonic()
        stats = {"encode_seconds": self.encode_seconds, "variables": self.cnf.pool.top,
                 "clauses": len(self.hard), "softs": len(self.softs), "models": 0,
                 "search": (f"pysat linear search ({self.lsu_options['solver']}, "
                            f"PB {self.lsu_options['pb']})" if self.method == "lsu" else "pysat rc2")}
        if self.cnf.unsat:
            stats["solve_seconds"] = 0.0
            return None, True, stats
        ctx = mp.get_context("fork")
        recv, send = ctx.Pipe(duplex=False)
        target, options = (_lsu, self.lsu_options) if self.method == "lsu" else (_rc2, self.rc2_options)
        exact = (self.offset, self.y_lambda)
        args = (self.hard, self.softs, send, options, self._phase_literals(), exact)
        if incumbent is not None and self.method == "lsu":
            first = self.offset - (incumbent - self.lambda0)  # the incumbent's cost
            stats["search"] += f", from a plan of Λ {incumbent}"
            if first < LSU_STEP:  # nothing has a smaller cost
                stats["solve_seconds"] = 0.0
                stats["incumbent"] = "optimal"
                return None, True, stats
            args = (*args, first)
        proc = ctx.Process(target=target, args=args, daemon=True)
        proc.start()
        send.close()
        best, proven = None, False
        try:
            while True:
                left = None if timeout is None else max(0.0, timeout - (time.monotonic() - start))
                if not recv.poll(left):
                    break  # the time limit
                kind, *msg = recv.recv()
                if kind == "end":
                    proven = True
                    break
                if kind == "error":
                    raise InternalError(f"maxsat: {msg[0]}")
                best = msg
                stats["models"] += 1
        except EOFError:  # the child ended without its end message: the solver itself failed
            proc.join()
            raise InternalError(f"maxsat: the {self.method} process ended without an answer "
                                f"(exit {proc.exitcode})") from None
        if proc.is_alive():
            proc.terminate()
        proc.join()
        stats["solve_seconds"] = time.process_time() - t0
        if len(args) > 6:
            stats["incumbent"] = "beaten" if best is not None else "optimal" if proven else "open"
        if best is None:
            return None, proven, stats
        model, cost = best
        true = {v for v in model if v > 0}
        return (self.decode(true), self.lambda0 + self.offset - cost), proven, stats


def _no_worse(alt: dict, window: dict) -> bool:
    """Whether an alternative's resource summary is no worse than a window's, for every start.

    Each summary maps a resource to ``(need, kind, value)``: the steps run from a start value
    ``r0`` iff ``r0 >= need`` (None: always), and end at ``r0 + value`` (kind "a") or ``value``
    ("c"). The alternative must need no more and end with no less wherever the window runs
    (a test checks that ignoring the needs is caught).
    """
    for r, (na, ka, va) in alt.items():
        nw, kw, vw = window[r]
        if na is not None and (nw is None or na > nw):
            return False
        if ka == kw:
            ok = va >= vw
        elif ka == "a":  # the alternative adds to the start, the window ends at a constant
            ok = nw is not None and nw + va >= vw
        else:  # the alternative ends at a constant, the window grows with the start
            ok = False
        if not ok:
            return False
    return True


def _beats(alt_lambda: int, window_lambda: int, lex_smaller: bool) -> bool:
    """Whether an alternative with Λ change ``alt_lambda`` may replace a window with ``window_lambda``:
    strictly better, or as good and lexicographically earlier (the tie-break that keeps one of two
    equal orders; a test checks that dropping it is caught)."""
    return alt_lambda > window_lambda or (alt_lambda == window_lambda and lex_smaller)


def _exact_cost(holds: set[int], claimed: int, exact) -> int | str:
    """A model's cost checked against its leaf literals (``exact``: the offset and each leaf's change of Λ).

    The soft clauses' cost must be the plan's own (``offset - Σ λ`` over the leaves that fire);
    a model whose soft clauses say otherwise is an error of the encoding, said as a string.
    """
    if exact is None:
        return claimed
    offset, pairs = exact
    cost = offset - sum(lam for y, lam in pairs if y in holds)
    if claimed != cost:
        return f"a model's soft clauses cost {claimed}, its plan's leaves {cost}"
    return cost


def _lsu(hard, softs, conn, options=LSU_OPTIONS, phases=None, exact=None, first=None) -> None:
    """Linear search SAT-UNSAT: each model, then "cost <= its cost - 1" as a hard PB constraint.

    ``first``: the cost of a plan the caller holds; the search starts with "cost <= first - 1".

    Sends ``("best", model, cost)`` for each model, each cheaper than the one before, and
    ``("end",)`` when the formula is unsatisfiable (no plan, or nothing beats the last model:
    its cost is the optimum). The cost of a model is the weight of the soft clauses it
    falsifies; a soft clause of more than one literal gets a fresh literal that it implies
    when violated. The PB constraints only tighten, so they stay in the solver as hard clauses
    and the solver keeps what it learnt.
    """
    from pysat.pb import EncType, PBEnc
    from pysat.solvers import Solver

    top = max((abs(x) for c in hard for x in c), default=0)
    top = max(top, max((abs(x) for c, _ in softs for x in c), default=0))
    viol, weights, extra = [], [], []
    for c, w in softs:
        if len(c) == 1:
            viol.append(-c[0])
        else:
            top += 1
            extra.append([*c, top])
            viol.append(top)
        weights.append(w)
    pb = getattr(EncType, options["pb"])
    with Solver(name=options["solver"], bootstrap_with=hard) as s:
        for c in extra:
            s.add_clause(c)
        if phases:
            s.set_phases(phases)
        if first is not None:
            enc = PBEnc.leq(lits=viol, weights=weights, bound=first - LSU_STEP, top_id=top, encoding=pb)
            top = max(top, enc.nv)
            for c in enc.clauses:
                s.add_clause(c)
        while s.solve():
            model = s.get_model()
            holds = set(model)
            cost = _exact_cost(holds, sum(w for x, w in zip(viol, weights, strict=True) if x in holds), exact)
            if isinstance(cost, str):
                conn.send(("error", cost))
                conn.close()
                return
            conn.send(("best", model, cost))
            if cost < LSU_STEP:
                break
            enc = PBEnc.leq(lits=viol, weights=weights, bound=cost - LSU_STEP, top_id=top, encoding=pb)
            top = max(top, enc.nv)
            for c in enc.clauses:
                s.add_clause(c)
    conn.send(("end",))
    conn.close()


#: RC2's configuration: stratified by weight, adaptive AtMost1 detection, core exhaustion, CaDiCaL
#: (measured: docs/decisions/2026-12-16-task-maxsat-direct.md)
RC2_OPTIONS = {"solver": "cd15", "adapt": True, "exhaust": True}


def _rc2(hard, softs, conn, options=RC2_OPTIONS, phases=None, exact=None) -> None:
    from pysat.examples.rc2 import RC2, RC2Stratified
    from pysat.formula import WCNF

    w = WCNF()
    for c in hard:
        w.append(c)
    for c, wt in softs:
        w.append(c, weight=wt)
    with (RC2Stratified if softs else RC2)(w, **options) as rc2:  # stratification needs a weight
        if phases:
            rc2.oracle.set_phases(phases)
        m = rc2.compute()
        if m is not None:
            cost = _exact_cost(set(m), rc2.cost, exact)
            if isinstance(cost, str):
                conn.send(("error", cost))
                conn.close()
                return
            conn.send(("best", m, cost))
        conn.send(("end",))
    conn.close()
