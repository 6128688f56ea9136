"""A plan-length bound for a GTN, derived from its tasks, with the argument that gives it.

In any attempt of the root (:mod:`gravitas_smt.gtn.semantics`) ``exec(t)`` counts the executions of
task ``t``'s own transition and ``starts(t)`` its runs with at least one event. Runs of one task never
overlap and only the innermost open runs of the attempt's one chain of them are incomplete, so at most
one run of ``t`` is incomplete: ``exec <= starts <= exec + 1`` (``starts = exec`` for a primitive). The
bound of a task is the least each of these arguments gives (each sound on its own), iterated to a
fixpoint because they refer to each other's bounds, up and down the hierarchy:

- *root*: ``starts(root) <= 1``;
- *down* (hierarchy): a sub-task ``s`` whose parents are all ordered: ``starts(s) <= Σ m·starts(p)``
  over them, ``m`` its multiplicity in ``p``'s list (a run of ``p`` runs each entry at most once); an
  unordered parent repeats its sub-tasks at will, so nothing structural bounds them there;
- *up, first sub-task*: every run of an ordered ``t`` with an event begins with a run of its first
  sub-task ``f`` (a complete run of ``f`` ends with ``f``'s transition, so the first event is in it), a
  complete run of ``t`` has ``m`` runs of ``f`` (``m`` its multiplicity) and the one incomplete run at
  least one: ``starts(t) <= ⌈starts(f) / m⌉``;
- *up, repetition*: an execution of an ordered ``t`` ends a complete run, which holds ``m`` complete runs,
  so ``m`` executions, of each sub-task ``s`` (``m`` its multiplicity), disjoint for distinct runs:
  ``exec(t) <= ⌊exec(s) / m⌋``. An unordered task runs none of its sub-tasks necessarily, so they bound
  nothing of it;
- *once-flag / token*: an event needs ``C(x)`` on one cell ``x`` (a conjunct of its guard) and ``t``'s own
  effect's only write of ``x`` is ``x = b`` at its top level, ``C(b)`` false. Between two such events of
  ``t``, ``t``'s own transition leaves ``¬C(x)`` (for the first events of two runs: the earlier run ended in
  between) and something else must make ``C(x)`` true again before the later one, so their number is
  ``<= [C(x0)] + Σ exec(w)`` over the other tasks ``w`` that may write ``x`` a value satisfying ``C``
  (:func:`_restorers`; each of their executions falls in one gap). The event is the first of every run
  of ``t`` (the guard of ``t`` itself, or of the first sub-task of an ordered ``t``, recursively; for an
  unordered ``t`` a conjunct of its own guard that is also one of every sub-task's first guard: the first
  event is ``t``'s own transition or a sub-task run's first), bounding ``starts(t)``; for a compound ``t``
  also its own transition, bounding ``exec(t)``;
- *counter*: the event needs ``x < c`` (``x <= c``), ``t`` adds a constant ``d > 0`` to ``x`` and every
  other write of ``x`` adds a non-negative constant: at most ``⌈(c - x0) / d⌉`` such events (the first event
  of a run, for ``starts``, or a compound's own transition, for ``exec``); down alike (``x > c``, every write
  subtracts). ``x = x + d``, ``x = d + x`` and ``x = x - d`` are read as ``x += d`` and ``x -= d`` (on the
  parsed tree: the target and the operand equal);
- *a resource every execution strictly spends* (:func:`_resource_flows`): a variable only spent (``r -= a``,
  ``a >= 0``; ``m_t`` the least a task's spends add up to per execution) and given back (``r += p``, ``0 <= p
  <= P_t``): ``Σ_t m_t·exec(t) <= r0 - floor + Σ_t P_t·exec(t)``, the floor the declared lower bound of ``r``
  (every write is range-checked, so ``r >= lo`` after the last spend) or, where every spender's guard has
  ``r >= g``, ``min(0, min_t (g_t - m_t))`` (before the last spend ``r >= g``; 0 for ``consumes``, whose guard
  is its one amount; two spends under one guard count with their slack); a task whose least net spend ``m_t -
  P_t`` is positive executes at most ``(r0 - floor + Σ_{w≠t} P_w·exec(w)) // (m_t - P_t)`` times, and those
  tasks together at most as many as a greedy fill of that budget with the cheapest first (``P = 0`` everywhere:
  the resource is never restored). A strict ``r > g`` is read as ``r >= g + 1`` (every cell is an integer).

The horizon is the sum of the execution bounds of the tasks that take a step (a trivial
transition, guard true and no effect, rides on the next step's edge: :mod:`.task_level`),
the resource arguments applied jointly to the tasks they cover. Any task without a finite
bound leaves the GTN without a complete bound: an engine then answers "best within k" for the
``k`` it is given, never ``optimal``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import product

from ..gtn.model import GTN, conjuncts
from ..lang.ast import TRUE, Assign, Binary, Block, Const, Expr, If, Index, Local, Name, Op, Stmt, While
from ..lang.subst import index_chain, target_name

Cell = tuple[str, int]  # variable name, flat offset within it


@dataclass(frozen=True)
class TaskBound:
    """Execution bounds per task (None: unbounded), the horizon (None: no complete bound), why; and the bounds of
    the runs begun with an event (``starts``, the fixpoint's other half)."""

    executions: dict[str, int | None]
    horizon: int | None
    reasons: dict[str, str] = field(default_factory=dict)
    resource: str | None = None
    starts: dict[str, int | None] = field(default_factory=dict)
    #: per reachable task, the writes of its effect the bound was derived from (:func:`objective_gain` reads them
    #: instead of deriving them again)
    writes: dict[str, list[_Write]] = field(default_factory=dict, repr=False, compare=False)

    @property
    def reason(self) -> str:
        if self.horizon is None:
            free = [t for t, b in self.executions.items() if b is None]
            return f"no complete bound: nothing bounds the executions of {', '.join(free)}"
        parts = [f"{t} <= {self.executions[t]} ({self.reasons.get(t, '')})" for t in self.executions]
        tail = f"; jointly bounded by {self.resource}" if self.resource else ""
        return "sum of per-task bounds " + "; ".join(parts) + tail


# ------------------------------------------------------------------ syntax helpers
def _cell(gtn: GTN, e: Expr) -> Cell | None:
    """``(name, offset)`` of a scalar variable or an array element with constant indices."""
    if type(e) is Name:  # the common case, without the chain and the exception of an unknown name
        for d in gtn.variables:
            if d.name == e.name:
                return None if d.shape else (e.name, 0)
        return None
    base, path = index_chain(e)
    if not isinstance(base, Name) or not all(isinstance(i, Const) and not isinstance(i.value, bool) for i in path):
        return None
    try:
        d = gtn.decl(base.name)
    except Exception:
        return None
    idx = [int(i.value) for i in path]  # type: ignore[attr-defined]
    if len(idx) != len(d.shape):
        return None
    off = 0
    for i, n in zip(idx, d.shape, strict=True):
        if not 0 <= i < n:
            return None
        off = off * n + i
    return (base.name, off)


def _init(gtn: GTN, c: Cell):
    return gtn.decl(c[0]).init[c[1]]


_FLIP = {Op.LT: Op.GT, Op.LE: Op.GE, Op.GT: Op.LT, Op.GE: Op.LE, Op.EQ: Op.EQ, Op.NE: Op.NE}
_TEST = {
    Op.EQ: lambda a, b: a == b,
    Op.NE: lambda a, b: a != b,
    Op.LT: lambda a, b: a < b,
    Op.LE: lambda a, b: a <= b,
    Op.GT: lambda a, b: a > b,
    Op.GE: lambda a, b: a >= b,
}


def _condition(gtn: GTN, e: Expr) -> tuple[Cell, Op, int] | None:
    """``x op c`` (cell, operator, constant) for a comparison of a cell with a constant."""
    if not isinstance(e, Binary) or e.op not in _FLIP:
        return None
    for a, b, op in ((e.left, e.right, e.op), (e.right, e.left, _FLIP[e.op])):
        c = _cell(gtn, a)
        k = _constant(gtn, b)
        if c is not None and k is not None:
            return c, op, k
    return None


def _constant(gtn: GTN, e: Expr) -> int | None:
    if isinstance(e, Const):
        return int(e.value)
    if isinstance(e, Name) and isinstance(gtn.consts.get(e.name), int | bool):
        return int(gtn.consts[e.name])
    return None


@dataclass(frozen=True, slots=True)
class _Write:
    base: str
    cell: Cell | None  # None: an element not known statically
    op: str  # "=", "+=", "-=", ... ; "?" for a write inside a branch or loop
    value: Expr | None


def _writes(gtn: GTN, s: Stmt) -> list[_Write]:
    """The writes of ``s`` in source order; one inside a branch or a loop has the operator ``"?"``.

    One pre-order walk (as :func:`~gravitas_smt.lang.subst.statements`), each statement with whether only blocks
    lead to it."""
    out: list[_Write] = []
    todo: list[tuple[Stmt, bool]] = [(s, True)]
    while todo:
        t, plain = todo.pop()
        k = type(t)
        if k is Block:
            todo.extend((c, plain) for c in reversed(t.stmts))  # type: ignore[attr-defined]
        elif k is Assign:
            b = target_name(t.target)  # type: ignore[attr-defined]
            if b is not None:
                op, value = _increment(t) or (t.op, t.value)  # type: ignore[arg-type, attr-defined]
                out.append(_Write(b, _cell(gtn, t.target), op if plain else "?", value))  # type: ignore[attr-defined]
        elif k is If:
            if t.orelse is not None:  # type: ignore[attr-defined]
                todo.append((t.orelse, False))  # type: ignore[attr-defined]
            todo.append((t.then, False))  # type: ignore[attr-defined]
        elif k is While:
            todo.append((t.body, False))  # type: ignore[attr-defined]
    return out


def _increment(a: Assign) -> tuple[str, Expr] | None:
    """``x = x + e`` and ``x = e + x`` as ``("+=", e)``, ``x = x - e`` as ``("-=", e)``: the same target read and
    written (equal trees), so the two forms mean the same; None for any other assignment.

    >>> from gravitas_smt.gtn.build import block
    >>> [_increment(block(t).stmts[0]) for t in ("n = n + 1;", "n = 2 + n;", "n = n - 3;", "n = 1 - n;")]
    [('+=', Const(value=1)), ('+=', Const(value=2)), ('-=', Const(value=3)), None]
    """
    v = a.value
    if a.op != "=" or not isinstance(v, Binary):
        return None
    if v.op is Op.ADD and v.left == a.target:
        return "+=", v.right
    if v.op is Op.ADD and v.right == a.target:
        return "+=", v.left
    if v.op is Op.SUB and v.left == a.target:
        return "-=", v.right
    return None


def _locals(s: Stmt) -> dict[str, Expr]:
    out: dict[str, Expr] = {}
    if isinstance(s, Block):
        for t in s.stmts:
            if isinstance(t, Local) and t.init is not None and not t.size:
                out[t.name] = t.init
    return out


def _may_write(w: _Write, c: Cell) -> bool:
    return w.base == c[0] and (w.cell is None or w.cell == c)


# ------------------------------------------------------------------ intervals
def _interval(gtn: GTN, e: Expr, local: dict[str, Expr]) -> tuple[int, int] | None:
    """Sound (lo, hi) of ``e`` from declared ranges and constant tables (entries it can read)."""
    if isinstance(e, Const):
        return int(e.value), int(e.value)
    if isinstance(e, Name):
        if e.name in local:
            return _interval(gtn, local[e.name], local)
        k = _constant(gtn, e)
        if k is not None:
            return k, k
        try:
            d = gtn.decl(e.name)
        except Exception:
            return None
        if d.shape or d.lo is None or d.hi is None:
            return None
        return d.lo, d.hi
    if isinstance(e, Index):
        b, path = index_chain(e)
        if not isinstance(b, Name):
            return None
        table = gtn.consts.get(b.name)
        if not isinstance(table, tuple):
            d = None
            try:
                d = gtn.decl(b.name)
            except Exception:
                return None
            return (d.lo, d.hi) if d.lo is not None and d.hi is not None else None
        ranges = []
        node = table
        for ix in path:
            if not isinstance(node, tuple):
                return None
            r = _interval(gtn, ix, local)
            lo, hi = (0, len(node) - 1) if r is None else (max(r[0], 0), min(r[1], len(node) - 1))
            if lo > hi:
                return None
            ranges.append(range(lo, hi + 1))
            node = node[0]
        vals = []
        for combo in product(*ranges):
            v = table
            for i in combo:
                v = v[i]
            if isinstance(v, tuple):
                return None
            vals.append(int(v))
        return (min(vals), max(vals)) if vals else None
    if isinstance(e, Binary) and e.op in (Op.ADD, Op.SUB, Op.MUL):
        a, b2 = _interval(gtn, e.left, local), _interval(gtn, e.right, local)
        if a is None or b2 is None:
            return None
        if e.op is Op.ADD:
            return a[0] + b2[0], a[1] + b2[1]
        if e.op is Op.SUB:
            return a[0] - b2[1], a[1] - b2[0]
        ps = [x * y for x in a for y in b2]
        return min(ps), max(ps)
    return None


# ------------------------------------------------------------------ the bound
def task_bound(gtn: GTN) -> TaskBound:
    """The bounds of :func:`gravitas_smt.gtn.semantics.resolve`-d ``gtn`` (see the module docstring).

    >>> from gravitas_smt.gtn.build import make_gtn, make_task
    >>> from gravitas_smt.lang.decl import VarDecl
    >>> a = make_task("a", "done == 0", "done = 1;")
    >>> g = make_gtn([a, make_task("main", subtasks=["a"])], "main", [VarDecl("done", (0,), lo=0, hi=1)])
    >>> b = task_bound(g)
    >>> b.executions, b.horizon  # main is trivial (guard true, no effect): it rides on a's step
    ({'main': 1, 'a': 1}, 1)
    """
    names = gtn.reachable_tasks()
    tasks = {n: gtn.tasks[n] for n in names}
    writes = {n: _writes(gtn, t.effect) for n, t in tasks.items()}
    by_base = _by_base(writes)
    parents: dict[str, list[tuple[str, int]]] = {n: [] for n in names}
    for n, t in tasks.items():
        for s in set(t.subtasks):
            parents[s].append((n, t.subtasks.count(s)))
    # per task: the once-flags and counters of the first event of its runs (bounding its starts) and, for a
    # compound task, of its own transition (bounding its executions; a primitive's are the same conjuncts)
    first = {n: _guard_arguments(gtn, by_base, writes, n, _first_guard(tasks, n)) for n in names}
    own = {n: _guard_arguments(gtn, by_base, writes, n, conjuncts(tasks[n].guard)) if tasks[n].subtasks
           else ([], []) for n in names}
    flows = _resource_flows(gtn, tasks, by_base)
    exec_: dict[str, int | None] = {n: None for n in names}
    starts: dict[str, int | None] = {n: None for n in names}
    why: dict[str, str] = {}  # the argument of exec_[n]
    why_starts: dict[str, str] = {}

    def lt(a: int | None, b: int | None) -> bool:
        return a is not None and (b is None or a < b)

    def total(bounds) -> int | None:
        return None if any(v is None for v in bounds) else sum(bounds)

    def worded(args, words: str):  # the once-flags with their reasons (fixed: written once, not every round)
        tokens, counters = args
        return [(at_start, others, f"{_cell_text(gtn, c)} {op.value} {k} needed{words}, made false by its effect"
                 + (f", made true again only by {', '.join(others)}" if others else ""))
                for c, op, k, at_start, others in tokens], counters

    first = {n: worded(a, "") for n, a in first.items()}
    own = {n: worded(a, " by its own transition") for n, a in own.items()}
    # the sub-tasks of ordered parents only: their parents' starts bound theirs
    down = {n: "hierarchy: sub-task of ordered " + ", ".join(p for p, _ in parents[n])
            for n in names if n != gtn.root and parents[n] and all(tasks[p].ordered for p, _ in parents[n])}

    def flags(n: str, args) -> list[tuple[int | None, str]]:
        tokens, counters = args
        return [(total([at_start, *(exec_[m] for m in others)]), text) for at_start, others, text in tokens] + counters

    # a candidate's reason is a string or, where it depends on the round's bounds, a function that writes it: only
    # the chosen ones are written

    for _ in range(4 * len(names) + 4):
        changed = False
        for n in names:
            t = tasks[n]
            # -- starts: the runs of n begun (with at least one event)
            cands: list[tuple[int | None, str]] = []
            if n == gtn.root:
                cands.append((1, "the root starts once"))
            elif n in down:
                cands.append((total([mult * starts[p] if starts[p] is not None else None for p, mult in parents[n]]),
                              down[n]))
            cands += flags(n, first[n])
            if t.ordered and t.subtasks:  # every run begins with a run of its first sub-task, a complete run has m
                f = t.subtasks[0]
                m = t.subtasks.count(f)
                if starts[f] is not None:
                    cands.append((-(-starts[f] // m), lambda f=f, m=m: f"each run begins with a run of its first "
                                  f"sub-task {f}" + (f", {m} in a complete run" if m > 1 else "")
                                  + f", which starts at most {_times(starts[f])}"))
            if exec_[n] is not None:
                cands.append((exec_[n] + 1 if t.subtasks else exec_[n], ""))
            for v, r in cands:
                if lt(v, starts[n]):
                    starts[n], changed = v, True
                    if r:
                        why_starts[n] = r if type(r) is str else r()
                    elif not t.subtasks:
                        why_starts[n] = why[n]
            # -- executions of n's own transition
            cands = [(starts[n], why_starts.get(n, ""))]
            if t.subtasks:
                cands += flags(n, own[n])
            if t.ordered:  # an execution ends a complete run, which has m complete runs of each sub-task s
                for s in dict.fromkeys(t.subtasks):
                    m = t.subtasks.count(s)
                    if exec_[s] is not None:
                        cands.append((exec_[s] // m, lambda s=s, m=m: f"each execution completes {m} "
                                      f"run{'s' if m > 1 else ''} of its sub-task {s}, which executes at most "
                                      f"{_times(exec_[s])}"))
            for r, (r0, floor, spend, produce) in flows.items():
                m = spend.get(n, 0) - produce.get(n, 0)  # the least net spend of one execution
                if m > 0:
                    back = total([p * exec_[w] if exec_[w] is not None else None
                                  for w, p in produce.items() if w != n])
                    if back is not None:
                        cands.append(((r0 - floor + back) // m, lambda a=(r, m, r0, floor, produce, back, n):
                                      _spend_text(*a)))
            for v, r in cands:
                if lt(v, exec_[n]):
                    exec_[n], changed, why[n] = v, True, r if type(r) is str else r()
        if not changed:
            break
    if any(v is None for v in exec_.values()):
        return TaskBound(exec_, None, why, starts=starts, writes=writes)
    counted = [n for n in names if tasks[n].guard != TRUE or tasks[n].effect.stmts]
    # each resource bounds the runs on its own: its covered tasks together at most ``count`` times, every other
    # task at most its own bound; so each joint bound starts from the plain sum, never from another's lowered one
    plain = sum(exec_[n] for n in counted)  # type: ignore[misc]
    horizon, best_r = plain, None
    for r, (r0, floor, spend, produce) in flows.items():
        net = {n: m - produce.get(n, 0) for n, m in spend.items()}
        covered = {n: m for n, m in net.items() if m > 0 and n in counted}
        left = r0 - floor + sum(p * exec_[w] for w, p in produce.items() if w not in covered)  # type: ignore[operator]
        count = 0
        for n, m in sorted(covered.items(), key=lambda kv: kv[1]):
            take = min(exec_[n], left // m)  # type: ignore[type-var]
            count += take
            left -= take * m
        joint = plain - sum(exec_[n] for n in covered) + count  # type: ignore[misc]
        if joint < horizon:
            horizon, best_r = joint, r
    return TaskBound(exec_, horizon, why, best_r, starts, writes)


def _times(k: int) -> str:
    return "once" if k == 1 else f"{k} times"


def _cell_text(gtn: GTN, c: Cell) -> str:
    return f"{c[0]}[{c[1]}]" if gtn.decl(c[0]).shape else c[0]


def _spend_text(r: str, m: int, r0: int, floor: int, produce: dict[str, int], back: int, n: str) -> str:
    net = " net" if n in produce else ""
    others = [w for w in produce if w != n]
    start = f"starts at {r0}" + (f", spent down to {floor} at most" if floor else "")
    if not others:
        return f"spends at least {m}{net} of {r} ({start}, never restored{' by another task' if net else ''})"
    return f"spends at least {m}{net} of {r} ({start}, given back at most {back} in all by {', '.join(others)})"


def _by_base(writes: dict[str, list[_Write]]) -> dict[str, list[tuple[str, _Write]]]:
    """Per variable, ``(task, write)`` of every write of it, in the order of ``writes`` (tasks, then source)."""
    out: dict[str, list[tuple[str, _Write]]] = {}
    for n, ws in writes.items():
        for w in ws:
            out.setdefault(w.base, []).append((n, w))
    return out


def _guard_arguments(gtn: GTN, by_base, writes, n: str, guard: list[Expr]):
    """The once-flags ``(cell, op, k, [C(x0)], restorers)`` and counters ``(count, words)`` of ``guard``, conjuncts
    an event of ``n`` needs, against ``n``'s own effect (its writes) and every other task's writes (``by_base``:
    :func:`_by_base`)."""
    tokens: list[tuple[Cell, Op, int, int, list[str]]] = []
    counters: list[tuple[int, str]] = []
    for g in guard:
        cond = _condition(gtn, g)
        if cond is None:
            continue
        c, op, k = cond
        b = _last_set(gtn, writes[n], c)
        if b is not None and not _TEST[op](b, k):
            tokens.append((c, op, k, int(_TEST[op](_init(gtn, c), k)), _restorers(gtn, by_base, {n}, cond)))
        if op in (Op.LT, Op.LE, Op.GT, Op.GE):
            # up (x < c, x <= c): n adds d > 0, every other write adds >= 0; down (x > c, x >= c): subtracts
            step = "+=" if op in (Op.LT, Op.LE) else "-="
            ws = [w for w in writes[n] if _may_write(w, c)]
            d = _constant(gtn, ws[0].value) if len(ws) == 1 and ws[0].op == step and ws[0].cell == c else None
            others_ok = all(
                w.op == step and (_constant(gtn, w.value) if _constant(gtn, w.value) is not None else -1) >= 0
                for m, w in by_base.get(c[0], ())
                if m != n and _may_write(w, c)
            )
            if d is not None and d > 0 and others_ok:
                x0 = _init(gtn, c)
                # the distance to the first value that fails: x0, x0 +- d, ... all pass before it
                gap = {Op.LT: k - x0, Op.LE: k + 1 - x0, Op.GT: x0 - k, Op.GE: x0 - k + 1}[op]
                cell = _cell_text(gtn, c)
                counters.append((max(0, math.ceil(gap / d)),
                                 f"counter: {cell} {op.value} {k} needed, {cell} {step} {d} by its effect"))
    return tokens, counters


def _first_guard(tasks, n: str) -> list[Expr]:
    """The conjuncts of the guard of the first event of every run of ``n``: its own for a primitive task, its first
    sub-task's for an ordered one (recursively); for an unordered one those of its own guard that are also in
    every sub-task's (recursively): its first event is its own transition (no sub-task run) or the first event of
    a sub-task's run, whichever goes first."""
    t = tasks[n]
    if not t.subtasks:
        return conjuncts(t.guard)
    if t.ordered:
        return _first_guard(tasks, t.subtasks[0])
    common = conjuncts(t.guard)
    for s in dict.fromkeys(t.subtasks):
        if not common:
            break
        theirs = _first_guard(tasks, s)
        common = [c for c in common if c in theirs]
    return common


def _last_set(gtn: GTN, writes: list[_Write], c: Cell) -> int | None:
    """The constant an effect (its ``writes``) leaves in ``c`` when its only write of ``c`` is ``c = b``."""
    ws = [w for w in writes if _may_write(w, c)]
    if len(ws) == 1 and ws[0].cell == c and ws[0].op == "=":
        return _constant(gtn, ws[0].value)
    return None


def _restorers(gtn: GTN, by_base, group: set[str], cond: tuple[Cell, Op, int]) -> list[str]:
    """The tasks outside ``group`` that may write the cell of ``cond`` a value satisfying it (every write but a
    constant one to exactly that cell that fails it), in the order of ``by_base`` (:func:`_by_base`)."""
    c, op, k = cond
    out: dict[str, None] = {}
    for m, w in by_base.get(c[0], ()):
        if m in group or m in out or not _may_write(w, c):
            continue
        v = _constant(gtn, w.value) if w.op == "=" and w.cell == c else None
        if v is None or _TEST[op](v, k):
            out[m] = None
    return list(out)


def group_bounds(gtn: GTN, groups, executions: dict[str, int | None] | None = None) -> list[tuple[int, str] | None]:
    """Per group of tasks, the most executions its tasks have *in all* in any attempt of the root, by the
    once-flag argument over a set of tasks, with its reason; None where it does not apply.

    It applies when one condition ``C(x)`` on one cell is a conjunct of the guard of the first event of every
    run of every task of the group (:func:`_first_guard`), each of their own effects ends with ``x = b`` where
    ``C(b)`` is false (its only write of ``x``), and no task of the group is below another in the hierarchy.
    Then the runs of the group's tasks never overlap (runs nest, and none contains another), each needs ``C(x)``
    when it starts and leaves ``¬C(x)`` when it executes its own transition, so between two executions some task
    outside the group that may write ``x`` a value satisfying ``C`` (:func:`_restorers`) executes:
    ``executions(group) <= [C(x0)] + Σ executions(w)`` over those ``w`` (their bounds from ``executions``, e.g.
    :attr:`TaskBound.executions`; one unbounded and the condition gives no bound). Over a ``resolve``-d GTN.

    >>> from gravitas_smt.gtn.build import make_gtn, make_task
    >>> from gravitas_smt.lang.decl import VarDecl
    >>> a, b = make_task("a", "f == 0", "f = 1;"), make_task("b", "f == 0", "f = 1;")
    >>> g = make_gtn([a, b, make_task("main", subtasks=["a", "b"])], "main", [VarDecl("f", (0,), lo=0, hi=1)])
    >>> group_bounds(g, [{"a", "b"}])[0][0]
    1
    """
    import networkx as nx

    names = gtn.reachable_tasks()
    tasks = {n: gtn.tasks[n] for n in names}
    hier = gtn.hierarchy()
    writes = {n: _writes(gtn, t.effect) for n, t in tasks.items()}
    by_base = _by_base(writes)
    once: dict[str, set[tuple[Cell, Op, int]]] = {}  # per task: the conditions its first event needs, it falsifies
    for n in names:
        once[n] = set()
        for e in _first_guard(tasks, n):
            cond = _condition(gtn, e)
            if cond is None:
                continue
            b = _last_set(gtn, writes[n], cond[0])
            if b is not None and not _TEST[cond[1]](b, cond[2]):
                once[n].add(cond)

    def bound(group) -> tuple[int, str] | None:
        members = {t for t in group if t in tasks}
        if not members:
            return 0, "no task of the group is below the root"
        if any(nx.descendants(hier, t) & members for t in members):
            return None
        common = set.intersection(*(once[n] for n in members))
        best = None
        for c, op, k in sorted(common, key=lambda x: (x[0], x[1].value, x[2])):
            others = _restorers(gtn, by_base, members, (c, op, k))
            bounds = [(executions or {}).get(m) for m in others]
            if any(v is None for v in bounds):
                continue
            tot = int(_TEST[op](_init(gtn, c), k)) + sum(bounds)
            if best is None or tot < best[0]:
                cell = f"{c[0]}[{c[1]}]" if gtn.decl(c[0]).shape else c[0]
                best = (tot, f"{cell} {op.value} {k} needed to start each, made false by each"
                        + (f", made true again only by {', '.join(others)}" if others else ", never made true again"))
        return best

    return [bound(g) for g in groups]


def _resource_flows(gtn: GTN, tasks, by_base) -> dict[str, tuple[int, int, dict[str, int], dict[str, int]]]:
    """Variables spent by bounded amounts and given back by bounded ones: ``r -> (r0, floor, {task: least amount
    spent}, {task: most amount given back})``, per execution, where ``Σ_t spent_t·exec(t) <= r0 - floor +
    Σ_t given_t·exec(t)`` in every attempt.

    ``r`` (a scalar, not the objective) qualifies when every write of it, all at the top level of the effects,
    is a *spend* ``r -= a`` (``a >= 0`` in every state; a task's spends add up to its least spend ``s_t``) or a
    *gift* ``r += p`` (``0 <= p <= P_t``), so ``r`` is always ``r0 + given - spent``, and a floor holds:

    - *declared*: ``r`` has a declared lower bound ``lo``. Every write is checked against its range (a write
      outside is a fault: no step), so after the last spending execution ``r >= lo``: the spends in all are at
      most ``r0 - lo + given``. Unguarded spends count here;
    - *guarded*: every spending task ``t`` needs ``r >= g`` (a conjunct of its guard, ``g >= g_t`` in every state;
      ``r > g`` is ``r >= g + 1``).
      Before the last spending execution (of ``u``), ``r >= g_u``, so what was spent before it is at most ``r0 +
      given - g_u``, and it spends ``s_u`` more: the floor is ``min(0, min_t (g_t - s_t))``. One spend guarded by
      its own amount (``r >= a``, ``r -= a``: the lowered ``consumes``) has ``g_t = s_t``, floor 0. Two spends in
      one effect with one guard (``energy >= 3``, ``energy -= 3`` twice) may end ``s_t - g_t`` below 0, so their
      sum counts only with that slack: from 5 the bound is ``(5 + 3) // 6 = 1``, the true most (5 -> -1).

    The floor is the larger where both hold; ``r0 - floor >= 0`` is required (then the bound also holds in an
    attempt that spends nothing).
    """
    out: dict[str, tuple[int, int, dict[str, int], dict[str, int]]] = {}
    for d in gtn.variables:
        if d.shape or d.is_bool or d.name == gtn.objective:
            continue
        r = d.name
        r0 = d.init[0]
        if not isinstance(r0, int):
            continue
        spend: dict[str, int] = {}
        produce: dict[str, int] = {}
        guarded = 0  # the guarded floor so far (None: a spending task without a guard on r)
        ok = True
        mine: dict[str, list[_Write]] = {}  # per task, its writes of r (by_base: :func:`_by_base`)
        for n, w in by_base.get(r, ()):
            mine.setdefault(n, []).append(w)
        for n, ws in mine.items():
            t = tasks[n]
            local = _locals(t.effect)
            for w in ws:
                amount = w.value
                if isinstance(amount, Name) and amount.name in local:
                    amount = local[amount.name]
                iv = None if amount is None else _interval(gtn, amount, local)
                if iv is None or iv[0] < 0 or w.op not in ("-=", "+="):
                    ok = False
                    break
                if w.op == "+=":
                    produce[n] = produce.get(n, 0) + iv[1]
                else:
                    spend[n] = spend.get(n, 0) + iv[0]
            if not ok:
                break
            if n in spend and guarded is not None:
                g = _guarded_amount(gtn, r, t.guard)
                guarded = None if g is None else min(guarded, g - spend[n])
        floors = [f for f in (d.lo, guarded) if f is not None]
        if ok and spend and floors and r0 - max(floors) >= 0:
            out[r] = (r0, max(floors), spend, produce)
    return out


def _guarded_amount(gtn: GTN, r: str, guard: Expr) -> int | None:
    """The largest ``g_lo`` over the conjuncts ``r >= g`` (or ``g <= r``) of ``guard``, ``g >= g_lo`` in every
    state (:func:`_interval`), a strict ``r > g`` (or ``g < r``) as ``r >= g + 1`` (integers); None where there is
    none."""
    best = None
    for c in conjuncts(guard):
        if not isinstance(c, Binary):
            continue
        if c.op in (Op.GE, Op.GT) and c.left == Name(r):
            g = c.right
        elif c.op in (Op.LE, Op.LT) and c.right == Name(r):
            g = c.left
        else:
            continue
        iv = _interval(gtn, g, {})
        if iv is not None:
            lo = iv[0] + (c.op in (Op.GT, Op.LT))
            if best is None or lo > best:
                best = lo
    return best


def objective_gain(gtn: GTN, name: str, writes: list[_Write] | None = None) -> tuple[int, int] | None:
    """Sound (lo, hi) of the change of the objective by one execution of ``name`` (None: unknown).

    Read off the (lowered) effect: every write of the objective must be ``+=`` or ``-=`` of an
    amount with a known interval (a constant, a cost-table lookup); anything else is unknown.
    ``writes``: the effect's writes where the caller has them (:attr:`TaskBound.writes`), else derived here.
    """
    t = gtn.tasks[name]
    local = _locals(t.effect)
    lo = hi = 0
    for w in _writes(gtn, t.effect) if writes is None else writes:
        if w.base != gtn.objective:
            continue
        if w.op not in ("+=", "-=") or w.value is None:
            return None
        iv = _interval(gtn, w.value, local)
        if iv is None:
            return None
        if w.op == "+=":
            lo, hi = lo + iv[0], hi + iv[1]
        else:
            lo, hi = lo - iv[1], hi - iv[0]
    return lo, hi


def spent_resources(gtn: GTN) -> dict[str, tuple[int, dict[str, int]]]:
    """Variables only ever decreased, by non-negative amounts, never below 0 after a spending execution's guard:
    ``r -> (r0, {task: least amount})``, so ``Σ_t m_t·exec(t) <= r0`` (:func:`_resource_flows` without gifts,
    floor at least 0)."""
    names = gtn.reachable_tasks()
    tasks = {n: gtn.tasks[n] for n in names}
    flows = _resource_flows(gtn, tasks, _by_base({n: _writes(gtn, t.effect) for n, t in tasks.items()}))
    return {r: (r0, spend) for r, (r0, floor, spend, produce) in flows.items() if not produce and floor >= 0}
