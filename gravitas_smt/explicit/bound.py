"""The admissible bound of branch and bound for ``reaches … with max/min``, and when it may be used.

:func:`bound_for` gives the :class:`~gravitas_smt.ts.gains.Gains` of a query
(what the objective can still gain from a concrete state, an upper bound for
``max``, a lower one for ``min``) or says why none; its stats say too whether the
route relaxation (:mod:`gravitas_smt.ts.route`) tightens it (``bound_route``: True, or why
not). Pruning a state by its bound leaves its future unexplored, so a range fault, an index
out of bounds or a division by zero there would go unreported where the exhaustive search
reports it; the bound is therefore used only where :func:`fault_free` proves
that no step of the model can fault:

- every write of a variable with a declared range stays inside it: a small
  range checked on every value the projection (:mod:`~gravitas_smt.ts.gains`)
  allows at the edge's source, under its guard; a proven resource
  (:mod:`~gravitas_smt.ts.resources`, which refuses one that can pass its worse
  bound) that no edge moves the better way (a budget) or, for the objective,
  whose every gain still possible from the initial state keeps it inside;
- every index into an array not by a constant reads variables of small
  declared range, each of whose values lands inside the array;
- no division or remainder by a non-constant, no function call.
"""

from __future__ import annotations

import itertools

from .. import budget
from ..budget import tick
from ..lang.ast import TRUE, Assign, Binary, Call, Const, Expr, Index, Name, Op
from ..lang.build import conjuncts
from ..lang.subst import index_chain, target_name, written_names
from ..lang.walk import STMT_NODES, children  # noqa: F401 - STMT_NODES: the statement kinds the check knows are Assign and Block
from ..ts.gains import Cells, Gains, NoBound, Projections, analyse_gains, stmts
from ..ts.resources import analyse
from ..ts.system import System, TransitionSystem

#: whether ``branch_and_bound=None`` (the default) uses the bound where it is allowed; see
#: docs/decisions/2026-12-17-explicit-best-first.md for the measurements behind it
ON_BY_DEFAULT = True
#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
_WHERE = "checking that no step of the model can fault (the bound's condition)"
#: at most this many index valuations are enumerated per array access
MAX_INDEX_VALUATIONS = 4096


def bound_for(system: System, goal: Expr | None, objective: Expr | None, sense: str | None,
              *, enabled: bool | None = True) -> tuple[Gains | None, dict]:
    """The bound for the query and the stats that say whether it is used (``branch_and_bound``) and why not."""
    if enabled is None:
        enabled = ON_BY_DEFAULT
        if not enabled:
            return None, {"branch_and_bound": False, "bound_reason": "off by default (--branch-and-bound turns it on)"}
    if enabled is False:
        return None, {"branch_and_bound": False, "bound_reason": "turned off (--no-branch-and-bound)"}
    if not isinstance(system, TransitionSystem):
        return None, {"branch_and_bound": False, "bound_reason": "explored on process terms"}
    try:
        gains = analyse_gains(system, goal, objective, sense)
        fault_free(system, goal, objective, sense, gains)
    except NoBound as exc:
        return None, {"branch_and_bound": False, "bound_reason": exc.reason}
    return gains, {
        "branch_and_bound": True,
        "bound_flags": len(gains.flags),
        "bound_budgets": [b.name for b in gains.budgets],
        "bound_route": True if gains.route is not None else gains.route_reason,
    }


#: the share of the time left that :func:`bound_for_within` gives the analysis before the search runs without it
BOUND_SHARE = 0.5


def bound_for_within(system: System, goal: Expr | None, objective: Expr | None, sense: str | None,
                     left: float | None, *, enabled: bool | None = True) -> tuple[Gains | None, dict]:
    """:func:`bound_for` within :data:`BOUND_SHARE` of ``left`` seconds (None: no limit); past it, no bound
    (the bound only prunes: the search goes on without it), and the stats say why."""
    try:
        with budget.limited(None if left is None else BOUND_SHARE * left):
            return bound_for(system, goal, objective, sense, enabled=enabled)
    except budget.LimitReached as exc:
        return None, {"branch_and_bound": False,
                      "bound_reason": f"its analysis passed {BOUND_SHARE:.0%} of the time left "
                                      f"(while {exc.where or 'analysing the bound'})"}


def fault_free(ts: TransitionSystem, goal: Expr | None, objective: Expr | None, sense: str | None,
               gains: Gains) -> None:
    """Raise :class:`~gravitas_smt.ts.gains.NoBound` unless no step of ``ts`` can fault (module docstring)."""
    if gains.proj is not None and gains.proj.ts is ts:  # the projections analyse_gains computed already
        cells, proj = gains.cells, gains.proj
    else:
        cells = Cells(ts)
        proj = Projections(ts, cells)
    lay = ts.layout
    an = analyse(ts, goal, objective, sense, exhaustive=True)
    resources = {r.name: r.polarity for r in an.resources}
    budgets = {b.name for b in gains.budgets}
    init = ts.initial()[1]
    for e in ts.edges:
        tick(_WHERE, every=4)
        for x in (e.guard, *_exprs_of(e.update)):
            _check_expr(x, ts, cells, e.src, proj)
        for s in stmts(e.update):
            if not isinstance(s, Assign):
                if any(n in lay and _ranged(lay[n].decl) for n in written_names(s)):
                    raise NoBound(f"edge {e.label}: a {type(s).__name__} statement writes a ranged variable")
                continue
            c = cells.element(s.target)
            if c is None:
                n = target_name(s.target)
                if n in lay and _ranged(lay[n].decl):
                    raise NoBound(f"edge {e.label}: a write into {n} at an index not known")
                continue
            name, _, d = cells.decl[c]
            if not _ranged(d):
                continue
            if cells.domain(c) is not None and _written_in_range(e, s, c, cells, proj):
                continue
            if objective is not None and type(objective) is Name and name == objective.name:
                if name in resources and _objective_stays(gains, init, d):
                    continue
                raise NoBound(f"the objective {name} may leave its range {{{d.lo}..{d.hi}}}")
            if name in budgets and name in resources and resources[name] == 1 and init[c] <= d.hi:
                continue
            raise NoBound(f"edge {e.label}: the write of {name} is not proven inside {{{d.lo}..{d.hi}}}")


def _ranged(d) -> bool:
    return not d.is_bool and (d.lo is not None or d.hi is not None)


def _exprs_of(update) -> list[Expr]:
    out = []
    for s in stmts(update):
        if isinstance(s, Assign):
            out += [s.value, s.target]
        else:
            out += [v for v in children(s) if isinstance(v, Expr)]
    return out


def _objective_stays(gains: Gains, init: tuple, d) -> bool:
    """Whether every gain still possible from the start keeps the objective inside its better bound."""
    top = max(0, max((a for a in gains.ahead if a is not None), default=0))
    total = top + sum(max(0, f.gain) for f in gains.flags)
    v0 = init[gains.cell]
    if gains.sign > 0:
        return d.hi is None or v0 + total <= d.hi
    return d.lo is None or v0 - total >= d.lo


def _written_in_range(e, s: Assign, c: int, cells: Cells, proj: Projections) -> bool:
    """Every value the assignment can write (the projection at the source, under the guard) lies in range."""
    _, _, d = cells.decl[c]
    reads = cells.reads(s.value) | ({c} if s.op != "=" else set())
    # statements before it must not write what it reads
    before: set[int] = set()
    for t in stmts(e.update):
        if t is s:
            break
        from ..ts.gains import writes

        before |= writes(t, cells)
    if reads & before or any(cells.domain(x) is None for x in reads):
        return False
    track = tuple(sorted(reads))
    f = proj.fn(s.value)
    tests = [proj.fn(p) for p in (conjuncts(e.guard) if e.guard != TRUE else ()) if cells.reads(p) <= set(track)]
    vals = proj.base[:]
    from ..lang.interp import c_div, c_mod

    ops = {"+=": lambda a, b: a + b, "-=": lambda a, b: a - b, "*=": lambda a, b: a * b, "/=": c_div, "%=": c_mod}
    tuples = proj.at(track)[e.src] if track else [()]
    for tup in tuples:
        tick(_WHERE)
        for x, v in zip(track, tup, strict=True):
            vals[x] = v
        try:
            if not all(t(vals) for t in tests):
                continue
            v = f(vals)
            if s.op != "=":
                v = ops[s.op](vals[c], v)
        except Exception:  # noqa: BLE001 - the expression itself faults: checked by _check_expr
            return False
        if (d.lo is not None and v < d.lo) or (d.hi is not None and v > d.hi):
            return False
    return True


def _check_expr(e: Expr, ts: TransitionSystem, cells: Cells, src: int, proj: Projections) -> None:
    """No division by a non-constant, no call, every non-constant index inside its array."""
    lay = ts.layout

    todo = [e]
    while todo:  # an explicit stack: expressions may nest deeper than Python's frames
        x = todo.pop()
        if type(x) is Call:
            raise NoBound(f"a function call ({x.name if hasattr(x, 'name') else 'call'}) may fault")
        if type(x) is Binary and x.op in (Op.DIV, Op.MOD) and type(x.right) is not Const:
            raise NoBound("a division by a non-constant may fault")
        if type(x) is Index:
            t, chain = index_chain(x)
            if type(t) is Name and t.name in lay:
                shape = lay[t.name].decl.shape
                for k, idx in enumerate(chain):
                    if k < len(shape):
                        _index_in(idx, shape[k], cells)
            todo.extend(chain)
            continue
        todo.extend(children(x))


def _index_in(idx: Expr, size: int, cells: Cells) -> None:
    if type(idx) is Const:
        if not (isinstance(idx.value, int) and 0 <= idx.value < size):
            raise NoBound(f"an index {idx.value} outside an array of {size}")
        return
    reads = sorted(cells.reads(idx))
    doms = [cells.domain(c) for c in reads]
    if any(d is None for d in doms):
        raise NoBound("an index over a variable of wide or no declared range")
    n = 1
    for d in doms:
        n *= len(d)  # type: ignore[arg-type]
    if n > MAX_INDEX_VALUATIONS:
        raise NoBound("an index over too many valuations")
    from ..lang.codegen import compile_expr

    f = compile_expr(idx, cells.ts.env)
    vals = list(cells.ts.initial()[1])
    for combo in itertools.product(*doms):  # type: ignore[arg-type]
        tick(_WHERE)
        for c, v in zip(reads, combo, strict=True):
            vals[c] = v
        try:
            k = f(vals)
        except Exception:  # noqa: BLE001
            raise NoBound("an index expression may fault") from None
        if not 0 <= k < size:
            raise NoBound(f"an index may fall outside an array of {size}")
