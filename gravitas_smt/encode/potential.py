"""How much an objective variable can still gain from a state: a bound that prunes the optimisation.

For ``reaches C with max(v)`` (``min``: the same for ``-v``) over a variable
``v``, :func:`potential` gives a term ``pot(j)`` over the state at step
``j`` with ``v_end <= v_j + pot(j)`` on every run from there, built from

- each edge's largest gain ``max(v' - v)`` wherever it fires, by
  ``z3.Optimize`` over the declared ranges (an unbounded gain: no potential);
- how often an edge with a positive gain can still fire: a run crosses the
  DAG of the location graph's components once, along one path (the heaviest
  path from the current location's component counts); an edge
  inside one needs a *once-flag*, an element ``f`` that it requires to be
  ``a`` and sets to ``b != a`` while no edge of the system ever makes ``f``
  equal ``a`` again, so it fires at most once, and not at all once
  ``f != a`` (the GTN template's ``done`` flags and ``once`` tasks). Edges
  with one flag fire at most once between them: the flag contributes its
  largest gain. An edge with a positive gain inside a cycle and no flag: no
  potential.

Then ``pot(j) = the heaviest crossing from loc_j + sum over the flags
still at a of their gain``, and a plan that beats ``best`` has
``v_j + pot(j) > best`` at every step ``j`` on its way. Tighter, a knapsack:
the flags a plan still closes must fit, by their least costs, in every
*budget* (a variable no edge leaves below 0 that only once-flagged edges
raise, e.g. time, or energy with a once-only recharge): what is left at ``j``
plus the refills still open. :meth:`Potential.beats` states that with one
fresh Bool per flag and step. That is a redundant
constraint :func:`gravitas_smt.encode.bmc.bmc_reaches` adds while it
optimises (branch and bound inside the solver), and adds to its relaxed
suffix, which may then prove a horizon complete. It is sound for any
transition system, also large-block ones.

The questions are asked with the edge left free, as the ranking bound's are
(:mod:`.bounds`), not one ``z3.Optimize`` per edge (a compiled CSP# process has
tens of thousands of block edges, and re-adding their step relation to each
took seconds): an edge whose statements only move ``v`` the other way gains
nothing without a query (:func:`gravitas_smt.ts.effects.gains_nothing`); the others are grouped by
the term their step leaves ``v`` at (:meth:`.Unrolling.effects`) and by what
their answer is for (one pair of components crossed, or an edge inside one,
which needs its own flag and is named by the model of each answer); one
solver and one optimiser hold the step relation, each question in a scope of
its own; steps of the first reachable states answer before any query. The
answers are the edge-by-edge ones (tested against them).

:class:`GainsBound` is the other form, used where the complete horizon is
encoded at once: the bound of :mod:`gravitas_smt.ts.gains` (the explicit
engine's branch and bound) stated at every step, ``v_K <= v_j + what the state
at j can still gain``, independent of the best value, so it is added once. Its
gains are taken over the values the projections allow (an entry into a flag's
task from where that flag is already closed does not count), which the
declared ranges above cannot see; that is why it prunes where :class:`Potential`
did not (``docs/decisions/2026-12-17-bmc-profile.md``).
"""

from __future__ import annotations

import networkx as nx
import z3

from .. import budget
from ..errors import GravitasError
from ..lang.ast import Expr, Name
from ..ts.blocks import chain
from ..ts.effects import gains_nothing
from .bounds import change_of, location_components, step_witnesses, takes_one_of

#: milliseconds per Z3 query while the potential is built
TIMEOUT_MS = 2000
#: whether edges whose statements only move the objective the other way are passed over without Z3
#: (:func:`_gains_nothing`; False: asked as the others, for the tests)
AT_SIGHT = True
_WHERE = "bounding what the objective can still gain (the potential)"


class Potential:
    """What the objective can still gain from step ``j``: :meth:`beats` says a plan may still beat a value."""

    def __init__(self, u, sign: int, ahead: dict[int, list[int]], flagged: dict[tuple, int],
                 costs: dict[str, dict[tuple, int]], budgets: dict[str, dict[tuple, int]]) -> None:
        self.u, self.sign, self.ahead, self.flagged, self.costs = u, sign, ahead, flagged, costs
        self.budgets = budgets
        self._picks: dict[int, tuple[dict[tuple, z3.BoolRef], list]] = {}

    def between(self, j: int) -> z3.ArithRef:
        """The heaviest crossing of the component DAG still ahead of ``loc@j``."""
        loc = self.u.loc(j)
        top = max(self.ahead)
        t: z3.ArithRef = z3.IntVal(top)
        for value, locs in sorted(self.ahead.items()):
            if value != top:
                t = z3.If(z3.Or([loc == x for x in locs]), value, t)
        return t

    def _open(self, j: int, flag: tuple) -> z3.BoolRef:
        name, idx, a = flag
        t = self.u.var(name, j, idx)
        return t == (z3.BoolVal(a) if z3.is_bool(t) else a)

    def beats(self, j: int, obj_j: z3.ArithRef, v: int) -> list[z3.BoolRef]:
        """Constraints that hold on the way of every plan whose final objective beats ``v``.

        Some set of still-open flags (one fresh Bool per flag and step) whose
        gains lift ``obj_j`` past ``v`` and whose least costs fit in what is left
        of every resource at step ``j``.
        """
        hit = self._picks.get(j)
        if hit is None:
            picks = {f: z3.Bool(f"@pick{n}@{j}") for n, f in enumerate(self.flagged)}
            base = [z3.Implies(x, self._open(j, f)) for f, x in picks.items()]
            for res, cost in self.costs.items():
                spent = [z3.If(picks[f], c, 0) for f, c in cost.items() if c > 0]
                if spent:
                    refills = self.budgets[res].items()
                    left = [self.u.var(res, j)] + [z3.If(self._open(j, f), up, 0) for f, up in refills]
                    base.append(z3.Sum(spent) <= z3.Sum(left))
            hit = self._picks[j] = (picks, base)
        picks, base = hit
        gain = z3.Sum([self.between(j)] + [z3.If(x, self.flagged[f], 0) for f, x in picks.items()])
        if self.sign > 0:
            return [*base, obj_j + gain > v]
        return [*base, obj_j - gain < v]


def potential(system, u, objective: Expr | None, sense: str | None) -> Potential | None:
    """The potential of ``objective`` on the unrolling ``u`` of ``system`` (module docstring), or None."""
    if not isinstance(objective, Name) or sense not in ("max", "min") or objective.name not in u.written:
        return None
    if system.layout[objective.name].decl.shape or system.layout[objective.name].decl.is_bool:
        return None
    sign = 1 if sense == "max" else -1
    g, sccs, comp = location_components(system)
    # an edge between components counts once per pair of components (its largest gain), one inside a
    # component needs its own once-flag: asked about alone (None)
    role = [(comp[e.src], comp[e.dst]) if comp[e.src] != comp[e.dst] else None for e in system.edges]
    q = _Step(system)
    found = q.gains(objective.name, sign, role)
    if found is None:
        return None
    crossing: dict[tuple[int, int], int] = {}  # (component, component) -> largest gain of an edge between
    flagged: dict[tuple, int] = {}  # (name, index, a) -> largest gain of an edge it guards
    guarded: dict[tuple, list[int]] = {}  # the edges of each flag
    for members, gain in found:
        key = role[members[0]]
        if key is not None:
            crossing[key] = max(crossing.get(key, 0), gain)
            continue
        (i,) = members
        flag = q.once_flag(i)
        if flag is None:
            return None
        flagged[flag] = max(flagged.get(flag, 0), gain)
        guarded.setdefault(flag, []).append(i)

    # a run crosses the component DAG once along a path: the heaviest path from each component
    cond = nx.condensation(nx.DiGraph(g), sccs)
    ahead: dict[int, int] = {}
    for c in reversed(list(nx.topological_sort(cond))):
        ahead[c] = max((crossing.get((c, d), 0) + ahead[d] for d in cond.successors(c)), default=0)
    by_value: dict[int, list[int]] = {}
    for loc in range(len(system.locations)):
        by_value.setdefault(ahead[comp[loc]], []).append(loc)
    budgets = q.resources(objective.name) if flagged else {}
    costs = {r: {f: q.least_cost(sorted(edges), r) for f, edges in guarded.items()} for r in budgets}
    return Potential(u, sign, by_value, flagged, costs, budgets)


def _query_ms() -> int:
    """Each query's timeout: :data:`TIMEOUT_MS`, at most the time left (none begins past the limit)."""
    return budget.query_ms(_WHERE, TIMEOUT_MS)


def _gains_nothing(system, i: int, name: str, sign: int) -> bool:
    """Edge ``i``'s statements only move ``sign * name`` down or leave it, from the statements alone
    (:func:`gravitas_smt.ts.effects.gains_nothing`): it gains at most 0, no query."""
    return gains_nothing((part.update for part in chain(system, i)), name, sign)


class _Step:
    """The questions the potential asks about one step of ``system``, each over the edges left free.

    One solver and one optimiser hold the declared ranges and the step relation of a one-step unrolling
    (added once, each question in a scope of its own; a fresh ``z3.Optimize`` per edge re-added the relation
    each time: 32,346 times on a compiled CSP# process), built on the first question that needs them, and
    steps of the first reachable states (:func:`.bounds.step_witnesses`) answer what they can before any query.
    """

    def __init__(self, system) -> None:
        self.system = system
        self._one = self._solver = self._opt = self._seen = None
        self._made: dict[tuple, bool] = {}

    @property
    def one(self):
        if self._one is None:
            from .unroll import Unrolling

            self._one = Unrolling(self.system, stutter=False, prefix="@pot:")
        return self._one

    def _scoped(self, s, facts: list, ask):
        s.set("timeout", _query_ms())
        s.push()
        try:
            s.add(*facts)
            return ask(s)
        finally:
            s.pop()

    def check(self, *facts, model: bool = False):
        """``check()`` of the step with ``facts``: the result, or with ``model`` the model where ``sat``."""
        if self._solver is None:
            self._solver = z3.Solver()
            self._solver.add(*self.one.ranges(0), *self.one.trans(0))

        def ask(s):
            r = s.check()
            return s.model() if model and r == z3.sat else r

        return self._scoped(self._solver, list(facts), ask)

    def optimum(self, term, facts: list, sense: int):
        """The largest (``sense`` 1) or least (-1) ``term`` over the step with ``facts``: ``(result, value, model)``,
        ``value`` an int where bounded (else None)."""
        if self._opt is None:
            self._opt = z3.Optimize()
            self._opt.add(*self.one.ranges(0), *self.one.trans(0))

        def ask(s):
            h = s.maximize(term) if sense > 0 else s.minimize(term)
            r = s.check()
            if r != z3.sat:
                return r, None, None
            v = s.upper(h) if sense > 0 else s.lower(h)
            return r, (v.as_long() if z3.is_int_value(v) else None), s.model()

        return self._scoped(self._opt, facts, ask)

    def among(self, edges: list[int]) -> z3.BoolRef:
        return takes_one_of(self.one, edges)

    def edge_of(self, m: z3.ModelRef) -> int:
        return m.eval(self.one.edge(0), model_completion=True).as_long()

    @property
    def seen(self) -> list[tuple[int, tuple, tuple]]:
        """Steps ``(edge, values before, values after)`` of the relation, run by the interpreter."""
        if self._seen is None:
            self._seen = step_witnesses(self.system, set(range(len(self.system.edges))))
        return self._seen

    def gains(self, name: str, sign: int, role: list) -> list[tuple[list[int], int]] | None:
        """The positive largest gains of ``sign * (name' - name)``: ``(edges, gain)``, or None where one is unbounded
        or unknown.

        Edges whose statements only move ``name`` the other way or not at all gain nothing (:func:`_gains_nothing`, no
        query). The others are grouped by the term their step leaves ``name`` at (:meth:`.Unrolling.effects`)
        and by ``role``: a group of one role shares one answer, its largest gain (one query); where the role is
        None each edge's own gain is wanted, so the model of each answer names an edge that attains it, which
        leaves the group, until the rest gains nothing (one query per edge with a positive gain, and one).
        """
        todo = [i for i in range(len(self.system.edges)) if not AT_SIGHT or not _gains_nothing(self.system, i, name,
                                                                                                sign)]
        if not todo:
            return []
        effects = self.one.effects(0)
        pre = self.one.var(name, 0)
        changes: dict[int, z3.ArithRef] = {}
        groups: dict[tuple, list[int]] = {}
        for i in todo:
            ch = changes.get(id(effects[i]))
            if ch is None:
                ch = changes[id(effects[i])] = change_of(effects[i][name][0], pre)
            groups.setdefault((ch.get_id(), role[i]), []).append(i)
        out: list[tuple[list[int], int]] = []
        for (_, key), members in groups.items():
            ch = changes[id(effects[members[0]])]
            if z3.is_int_value(ch):
                found = self._fired(members, sign * ch.as_long(), key is None)
            else:
                found = self._largest(members, sign * ch, key is None)
            if found is None:
                return None
            out += found
        return out

    def _fired(self, members: list[int], gain: int, alone: bool) -> list | None:
        """A gain the same number wherever the group fires: which of its edges fire (``alone``: each)."""
        if gain <= 0:
            return []
        fired = {i for i, _, _ in self.seen}
        if not alone:
            if fired.intersection(members):
                return [(members, gain)]
            r = self.check(self.among(members))
            return None if r == z3.unknown else [(members, gain)] if r == z3.sat else []
        out = [([i], gain) for i in members if i in fired]
        rest = [i for i in members if i not in fired]
        while rest:
            m = self.check(self.among(rest), model=True)
            if m == z3.unsat:
                break
            if not isinstance(m, z3.ModelRef):
                return None
            i = self.edge_of(m)
            out.append(([i], gain))
            rest.remove(i)
        return out

    def _largest(self, members: list[int], gain, alone: bool) -> list | None:
        """A symbolic gain: its largest value over the group (``alone``: over each of its edges)."""
        out = []
        rest = list(members)
        while rest:
            r, v, m = self.optimum(gain, [self.among(rest)], 1)
            if r == z3.unsat:
                break
            if r != z3.sat or v is None:
                return None
            if v <= 0:
                break
            if not alone:
                return [(rest, v)]
            i = self.edge_of(m)
            own = m.eval(gain, model_completion=True)
            if not (z3.is_int_value(own) and own.as_long() == v):  # the model does not attain it: ask the edge
                r, v, _ = self.optimum(gain, [self.among([i])], 1)
                if r != z3.sat or v is None:
                    return None
            if v > 0:
                out.append(([i], v))
            rest.remove(i)
        return out

    def once_flag(self, i: int) -> tuple | None:
        """``(name, index, a)``: an element edge ``i`` needs at ``a`` and leaves elsewhere, that no edge makes ``a``."""
        one, system = self.one, self.system
        m = self.check(self.among([i]), model=True)
        if not isinstance(m, z3.ModelRef):
            return None
        mine = [(b, a) for j, b, a in self.seen if j == i]
        for name in one.written:
            d = system.layout[name].decl
            if not d.is_bool and (d.lo is None or d.hi is None):
                continue
            off = system.layout[name].offset
            for idx in range(d.size):
                x0, x1 = one.var(name, 0, idx), one.var(name, 1, idx)
                a, b = m.eval(x0, model_completion=True), m.eval(x1, model_completion=True)
                if a.eq(b):
                    continue
                va, vb = _py(a), _py(b)
                if any(before[off + idx] != va or after[off + idx] != vb for before, after in mine):
                    continue  # a step of the edge that goes otherwise: not always from a to b
                fixed = self.check(self.among([i]), z3.Or(x0 != a, x1 != b)) == z3.unsat
                if fixed and not self.made(name, idx, a):
                    return (name, idx, va)
        return None

    def made(self, name: str, idx: int, a) -> bool:
        """Some edge can make element ``idx`` of ``name`` equal ``a`` from another value (one query, the edge free)."""
        key = (name, idx, str(a))
        hit = self._made.get(key)
        if hit is None:
            off, va = self.system.layout[name].offset + idx, _py(a)
            if any(b[off] != va and x[off] == va for _, b, x in self.seen):
                hit = True
            else:
                x0, x1 = self.one.var(name, 0, idx), self.one.var(name, 1, idx)
                hit = self.check(x0 != a, x1 == a) != z3.unsat
            self._made[key] = hit
        return hit

    def resources(self, objective: str) -> dict[str, dict[tuple, int]]:
        """Budgets: scalar integers every edge leaves at least 0 and only once-flagged edges raise.

        For each, the once-flags of the edges that raise it and by how much at most
        (a refill, e.g. a once-only recharge): what is left at step ``j`` plus the
        refills still open bounds what every later step can spend.
        """
        out: dict[str, dict[tuple, int]] = {}
        one, system = self.one, self.system
        alone = [None] * len(system.edges)
        for name in one.written:
            d = system.layout[name].decl
            if name == objective or d.shape or d.is_bool:
                continue
            off = system.layout[name].offset
            if any(x[off] < b[off] and x[off] < 0 for _, b, x in self.seen):
                continue  # a step that leaves it below 0
            x0, x1 = one.var(name, 0), one.var(name, 1)
            if self.check(x1 < x0, x1 < 0) != z3.unsat:
                continue
            ups = self.gains(name, 1, alone)
            if ups is None:
                continue
            refills: dict[tuple, int] | None = {}
            for (j,), up in ups:
                flag = self.once_flag(j)
                if flag is None:
                    refills = None
                    break
                refills[flag] = max(refills.get(flag, 0), up)
            if refills is not None:
                out[name] = refills
        return out

    def least_cost(self, edges: list[int], res: str) -> int:
        """The least amount of ``res`` any of ``edges`` (each fires) spends when it fires (0 when unknown)."""
        r, v, _ = self.optimum(self.one.var(res, 0) - self.one.var(res, 1), [self.among(edges)], -1)
        return max(0, v) if r == z3.sat and v is not None else 0


def _py(v):
    """A Z3 value as the interpreter's (a bool or an int)."""
    return z3.is_true(v) if z3.is_bool(v) else v.as_long()


class GainsBound:
    """``Λ_K`` no better than ``Λ_j`` plus what the state at step ``j`` can still gain: :mod:`gravitas_smt.ts.gains`.

    The symbolic form of :meth:`~gravitas_smt.ts.gains.Gains.bound` without its
    knapsack (which never exceeds the sum it is taken over): for ``max``
    (``min``: the same for ``-v``), at every step ``j`` of an unrolling whose
    goal holds at step ``K``,
    ``v_K <= v_j + ahead(loc_j) + Σ_f [f open at j] · value_f(loc_j)``, where
    ``ahead`` is the heaviest crossing of the component DAG to a goal location
    and ``value_f`` an open once-flag's largest net gain from there (closing
    edge and entry edge, the gains taken over the values the projections allow,
    so that an entry from a position where ``f`` is already closed does not
    count); a location from which no goal location can be reached is excluded.
    ``v_K`` is reached from the state at ``j``, so every run satisfies it
    (runs are fault free: :mod:`.bmc` reports a reachable fault before any
    answer); unlike :class:`Potential` it does not depend on the best value
    found, so it is added once, and Z3 prunes with it whenever ``v_K > best``
    is asserted. ``root`` is the bound at the initial state (for the statistics).
    """

    def __init__(self, ts, gains, sign: int) -> None:
        self.gains, self.sign = gains, sign
        lay = ts.layout
        self._cell = {lay[d.name].offset + i: (d.name, i) for d in lay.decls for i in range(d.size)}
        self.root = gains.bound(ts.initial())
        self._rows: list | None = None

    @staticmethod
    def _value(f, loc: int) -> int:
        if loc in f.region:
            return f.gain
        entry = f.entry_gain
        if f.tables:
            entry = max([entry] + [t[0] for t in f.tables.values()])
        return f.gain + entry

    def _locations(self, system) -> list[int]:
        return [loc for loc in range(len(system.locations)) if loc not in getattr(system, "eliminated", ())]

    def ahead(self, u, j: int) -> tuple[list[z3.BoolRef], z3.ArithRef]:
        """``(locations excluded, gain)`` at step ``j``: no goal location is reachable from an excluded one, and
        from any other ``sign * v`` can still gain at most ``gain``."""
        g = self.gains
        locs = self._locations(u.system)
        loc = u.loc(j)
        out: list[z3.BoolRef] = [loc != x for x in locs if g.ahead[x] is None]
        terms = [by_location(loc, {x: g.ahead[x] for x in locs if g.ahead[x] is not None})]
        for f in g.flags:
            vals = {x: max(0, self._value(f, x)) for x in locs}
            if not any(vals.values()):
                continue
            name, idx = self._cell[f.cell]
            t = u.var(name, j, idx)
            is_open = t == (z3.BoolVal(bool(f.open)) if z3.is_bool(t) else z3.IntVal(int(f.open)))
            terms.append(z3.If(is_open, by_location(loc, vals), 0))
        return out, z3.Sum(terms)

    def concrete(self, system, state) -> int | None:
        """:meth:`ahead` on a concrete state of ``system`` at a location it keeps, plus ``sign * v``: the bound
        (None at an excluded location)."""
        loc, values = state
        g = self.gains
        if g.ahead[loc] is None:
            return None
        if self._rows is None:
            locs = self._locations(system)
            top = max((g.ahead[x] for x in locs if g.ahead[x] is not None), default=0)
            self._rows = []
            for f in g.flags:
                vals = {x: max(0, self._value(f, x)) for x in locs}
                if any(vals.values()):
                    self._rows.append((f.cell, f.open, vals))
            self._top = top
        out = self.sign * values[g.cell] + g.ahead[loc]
        for cell, is_open, vals in self._rows:
            if values[cell] == is_open:
                out += vals[loc]
        return out

    def at(self, u, j: int, obj_j: z3.ArithRef, obj_k: z3.ArithRef) -> list[z3.BoolRef]:
        """The constraints of step ``j`` (``obj_j``, ``obj_k``: the objective at ``j`` and at the goal step)."""
        out, gain = self.ahead(u, j)
        if self.sign > 0:
            out.append(obj_k <= obj_j + gain)
        else:
            out.append(obj_k >= obj_j - gain)
        return out


def by_location(loc: z3.ArithRef, values: dict[int, int]) -> z3.ArithRef:
    """``values[loc]`` as an ``If`` chain (the largest value for any other location)."""
    if not values:
        return z3.IntVal(0)
    top = max(values.values())
    t: z3.ArithRef = z3.IntVal(top)
    for x, v in sorted(values.items()):
        if v != top:
            t = z3.If(loc == x, v, t)
    return t


#: whether :func:`gains_bound` has the gains analysis build its route relaxation (:mod:`gravitas_smt.ts.route`):
#: :class:`GainsBound` never reads it (only its ``root``, a statistic, is lower with it), and it costs a SciPy
#: import and the route's tables, ~1 s of every ``check --engine smt`` on a survey (False: skipped)
ROUTE = False


def gains_bound(ts, objective: Expr | None, goal: Expr | None, sense: str | None) -> GainsBound | str:
    """The :class:`GainsBound` of ``reaches goal with sense(objective)`` on ``ts`` (the original system), or why
    none."""
    from ..ts.gains import NoBound, analyse_gains

    if sense not in ("max", "min") or not isinstance(objective, Name):
        return "the objective is not max or min of a variable"
    try:
        gains = analyse_gains(ts, goal, objective, sense, with_route=ROUTE)
    except NoBound as exc:
        return exc.reason
    except GravitasError as exc:  # a construct the concrete analysis cannot evaluate: no bound, not an error
        return f"the gains analysis does not apply: {exc}"
    return GainsBound(ts, gains, 1 if sense == "max" else -1)
