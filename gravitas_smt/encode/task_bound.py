"""A plan-length bound for a GTN, derived from its tasks, with the argument that gives it.

For every task ``t`` an upper bound on the executions of its own transition in any attempt of
the root, and on the *starts* of its runs, from these arguments (each sound on its own; the
bound of a task is the least that applies, iterated to a fixpoint because arguments refer to
each other's bounds):

- *hierarchy*: the root starts once; a sub-task of ordered parents starts at most (its
  multiplicity x the parent's starts) times summed over parents; under an unordered parent
  nothing structural bounds it. A run executes its own transition at most once, and at most
  one run of a compound task is still open at the end (runs of one task never overlap: the
  hierarchy is acyclic), so ``exec <= starts <= exec + 1`` (``starts = exec`` for a primitive);
- *once-flag / token*: the first event of every run of ``t`` needs a condition ``C(x)`` on one
  cell ``x`` (a conjunct of the guard of the task that fires first: ``t`` itself, or the first
  sub-task of an ordered ``t``, recursively), and ``t``'s own effect ends with ``x = b`` where
  ``C(b)`` is false. Between two starts something else must make ``C(x)`` true again, so
  ``starts(t) <= [C(x0)] + Σ exec(w)`` over the other tasks ``w`` that may write ``x`` a value
  satisfying ``C``;
- *counter*: the first event needs ``x < c`` (``x <= c``), ``t`` adds a constant ``d > 0`` to
  ``x`` and every other write of ``x`` adds a non-negative constant: ``starts(t) <=
  ⌈(c - x0) / d⌉``; down alike (``x > c``, every write subtracts). ``x = x + d``, ``x = d + x`` and
  ``x = x - d`` are read as ``x += d`` and ``x -= d`` (on the parsed tree: the target and the operand
  equal);
- *a resource every execution strictly spends*: a variable that every task only decreases by
  a non-negative amount ``a``, each time guarded by ``r >= a``, stays non-negative, so the
  tasks that spend at least ``m_t > 0`` of it satisfy ``Σ m_t exec(t) <= r0``; per task
  ``exec(t) <= r0 // m_t``, and together at most as many as a greedy fill of ``r0`` with the
  cheapest amounts first.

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
from ..lang.ast import TRUE, Assign, Binary, Block, Const, Expr, Index, Local, Name, Op, Stmt
from ..lang.subst import assignments, index_chain, target_name

Cell = tuple[str, int]  # variable name, flat offset within it


@dataclass(frozen=True)
class TaskBound:
    """Execution bounds per task (None: unbounded), the horizon (None: no complete bound), why."""

    executions: dict[str, int | None]
    horizon: int | None
    reasons: dict[str, str] = field(default_factory=dict)
    resource: str | None = None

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
    """The writes of ``s`` in source order; one inside a branch or a loop has the operator ``"?"``."""
    plain: set[int] = set()  # the assignments reached through blocks alone
    todo = [s]
    while todo:
        t = todo.pop()
        if type(t) is Block:
            todo.extend(t.stmts)
        elif type(t) is Assign:
            plain.add(id(t))
    out: list[_Write] = []
    for a in assignments(s):
        b = target_name(a.target)
        if b is not None:
            op, value = _increment(a) or (a.op, a.value)
            out.append(_Write(b, _cell(gtn, a.target), op if id(a) in plain else "?", value))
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
    parents: dict[str, list[tuple[str, int]]] = {n: [] for n in names}
    for n, t in tasks.items():
        for s in set(t.subtasks):
            parents[s].append((n, t.subtasks.count(s)))

    tokens: dict[str, list[tuple[Cell, Op, int, int]]] = {}  # cell, op, k, [C(x0)]
    counters: dict[str, tuple[int, str]] = {}  # the count and the argument's words
    for n in names:
        for g in _first_guard(tasks, n):
            cond = _condition(gtn, g)
            if cond is None:
                continue
            c, op, k = cond
            b = _last_set(gtn, writes[n], c)
            if b is not None and not _TEST[op](b, k):
                tokens.setdefault(n, []).append((c, op, k, int(_TEST[op](_init(gtn, c), k))))
            if op in (Op.LT, Op.LE, Op.GT, Op.GE):
                # up (x < c, x <= c): t adds d > 0, every other write adds >= 0; down (x > c, x >= c): subtracts
                step = "+=" if op in (Op.LT, Op.LE) else "-="
                ws = [w for w in writes[n] if _may_write(w, c)]
                d = _constant(gtn, ws[0].value) if len(ws) == 1 and ws[0].op == step and ws[0].cell == c else None
                others_ok = all(
                    w.op == step and (_constant(gtn, w.value) if _constant(gtn, w.value) is not None else -1) >= 0
                    for m in names
                    if m != n
                    for w in writes[m]
                    if _may_write(w, c)
                )
                if d is not None and d > 0 and others_ok:
                    x0 = _init(gtn, c)
                    # the distance to the first value that fails: x0, x0 +- d, ... all pass before it
                    gap = {Op.LT: k - x0, Op.LE: k + 1 - x0, Op.GT: x0 - k, Op.GE: x0 - k + 1}[op]
                    cnt = max(0, math.ceil(gap / d))
                    if n not in counters or cnt < counters[n][0]:
                        cell = f"{c[0]}[{c[1]}]" if gtn.decl(c[0]).shape else c[0]
                        counters[n] = (cnt, f"counter: {cell} {op.value} {k} needed, {cell} {step} {d} by its effect")

    spend = _spent_resources(gtn, tasks, writes)
    exec_: dict[str, int | None] = {n: None for n in names}
    starts: dict[str, int | None] = {n: None for n in names}
    why: dict[str, str] = {}

    def lt(a: int | None, b: int | None) -> bool:
        return a is not None and (b is None or a < b)

    for _ in range(4 * len(names) + 4):
        changed = False
        for n in names:
            t = tasks[n]
            cands: list[tuple[int | None, str]] = []
            if n == gtn.root:
                cands.append((1, "the root starts once"))
            elif parents[n] and all(tasks[p].ordered for p, _ in parents[n]):
                tot = 0
                for p, mult in parents[n]:
                    if starts[p] is None:
                        tot = None
                        break
                    tot += mult * starts[p]
                cands.append((tot, "hierarchy: sub-task of ordered " + ", ".join(p for p, _ in parents[n])))
            for c, op, k, first in tokens.get(n, []):
                tot = first
                others = _restorers(gtn, names, writes, {n}, (c, op, k))
                for m in others:
                    if exec_[m] is None:
                        tot = None
                        break
                    tot += exec_[m]
                cell = f"{c[0]}[{c[1]}]" if gtn.decl(c[0]).shape else c[0]
                cands.append((tot, f"{cell} {op.value} {k} needed, made false by its effect"
                               + (f", made true again only by {', '.join(others)}" if others else "")))
            if n in counters:
                cands.append(counters[n])
            e = exec_[n]
            if e is not None:
                cands.append((e if not t.subtasks else e + 1, "its executions"))
            for v, r in cands:
                if lt(v, starts[n]):
                    starts[n] = v
                    changed = True
                    if r != "its executions":
                        why[n] = r
            new = starts[n]
            for r, (r0, amounts) in spend.items():
                m = amounts.get(n)
                if m:
                    v = r0 // m
                    if lt(v, new):
                        new = v
                        why[n] = f"spends at least {m} of {r} (starts at {r0}, never restored)"
            if lt(new, exec_[n]):
                exec_[n] = new
                changed = True
        if not changed:
            break
    if any(v is None for v in exec_.values()):
        return TaskBound(exec_, None, why)
    counted = [n for n in names if tasks[n].guard != TRUE or tasks[n].effect.stmts]
    # each resource bounds the runs on its own: its covered tasks together at most ``count`` times, every other
    # task at most its own bound; so each joint bound starts from the plain sum, never from another's lowered one
    plain = sum(exec_[n] for n in counted)  # type: ignore[misc]
    horizon, best_r = plain, None
    for r, (r0, amounts) in spend.items():
        covered = {n: m for n, m in amounts.items() if m > 0 and n in counted}
        left, count = r0, 0
        for n, m in sorted(covered.items(), key=lambda kv: kv[1]):
            take = min(exec_[n], left // m)  # type: ignore[type-var]
            count += take
            left -= take * m
        joint = plain - sum(exec_[n] for n in covered) + count  # type: ignore[misc]
        if joint < horizon:
            horizon, best_r = joint, r
    return TaskBound(exec_, horizon, why, best_r)


def _first_guard(tasks, n: str) -> list[Expr]:
    """The conjuncts of the guard of the first event of every run of ``n``: its own for a primitive task, its first
    sub-task's for an ordered one (recursively), none for an unordered one (any sub-task may go first)."""
    t = tasks[n]
    if not t.subtasks:
        return conjuncts(t.guard)
    if t.ordered:
        return _first_guard(tasks, t.subtasks[0])
    return []


def _last_set(gtn: GTN, writes: list[_Write], c: Cell) -> int | None:
    """The constant an effect (its ``writes``) leaves in ``c`` when its only write of ``c`` is ``c = b``."""
    ws = [w for w in writes if _may_write(w, c)]
    if len(ws) == 1 and ws[0].cell == c and ws[0].op == "=":
        return _constant(gtn, ws[0].value)
    return None


def _restorers(gtn: GTN, names, writes, group: set[str], cond: tuple[Cell, Op, int]) -> list[str]:
    """The tasks outside ``group`` that may write the cell of ``cond`` a value satisfying it (every write but a
    constant one to exactly that cell that fails it)."""
    c, op, k = cond
    out = []
    for m in names:
        if m in group:
            continue
        for w in writes[m]:
            if not _may_write(w, c):
                continue
            v = _constant(gtn, w.value) if w.op == "=" and w.cell == c else None
            if v is not None and not _TEST[op](v, k):
                continue
            out.append(m)
            break
    return out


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
            others = _restorers(gtn, names, writes, members, (c, op, k))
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


def _spent_resources(gtn: GTN, tasks, writes) -> dict[str, tuple[int, dict[str, int]]]:
    """Variables only ever decreased (by guarded non-negative amounts): ``r -> (r0, {task: m})``."""
    out: dict[str, tuple[int, dict[str, int]]] = {}
    for d in gtn.variables:
        if d.shape or d.is_bool or d.name == gtn.objective:
            continue
        r = d.name
        r0 = d.init[0]
        if not isinstance(r0, int) or r0 < 0:
            continue
        amounts: dict[str, int] = {}
        ok = True
        for n, t in tasks.items():
            local = _locals(t.effect)
            ws = [w for w in writes[n] if w.base == r]
            if not ws:
                continue
            guards = conjuncts(t.guard)
            for w in ws:
                if w.op != "-=" or w.value is None:
                    ok = False
                    break
                amount = w.value
                if isinstance(amount, Name) and amount.name in local:
                    amount = local[amount.name]
                iv = _interval(gtn, amount, local)
                if iv is None or iv[0] < 0:
                    ok = False
                    break
                if Binary(Op.GE, Name(r), amount) not in guards:
                    ok = False
                    break
                amounts[n] = amounts.get(n, 0) + iv[0]
            if not ok:
                break
        if ok and amounts:
            out[r] = (r0, amounts)
    return out


def objective_gain(gtn: GTN, name: str) -> tuple[int, int] | None:
    """Sound (lo, hi) of the change of the objective by one execution of ``name`` (None: unknown).

    Read off the (lowered) effect: every write of the objective must be ``+=`` or ``-=`` of an
    amount with a known interval (a constant, a cost-table lookup); anything else is unknown.
    """
    t = gtn.tasks[name]
    local = _locals(t.effect)
    lo = hi = 0
    for w in _writes(gtn, t.effect):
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
    """Variables only ever decreased, by guarded non-negative amounts: ``r -> (r0, {task: least amount})``."""
    names = gtn.reachable_tasks()
    tasks = {n: gtn.tasks[n] for n in names}
    return _spent_resources(gtn, tasks, {n: _writes(gtn, t.effect) for n, t in tasks.items()})
