"""The certificate's bound cases over many block edges: one query per group of edges, not one per edge.

The bound's step case of an edge ``i`` (:mod:`.cert_cases`: ``Base ∧ P ∧ T ∧
edge = i ∧ Base' ∧ ¬P'``) is asked for a group ``G`` of edges at once, with
the edge left free among ``G``:

    Base ∧ P_G ∧ T ∧ edge ∈ G ∧ Base' ∧ ¬P'_G

in a scope of one solver that holds ``Base ∧ T ∧ Base'`` (built once), each
query with the time limit's share of :data:`QUERY_MS`. Edges are grouped as
:mod:`.potential` groups them: by the terms their step leaves the cells ``P``
reads at (:meth:`.Unrolling.effects`, through :func:`.bounds.change_of`) and
by role, here ``P`` with the source substituted for ``loc@0`` and ``P'`` with
the target for ``loc@1`` (:meth:`.cert_edges.EdgeSteps.at`: locations whose
tables agree give the same term), so that ``P_G`` and ``P'_G`` are those of
every edge of ``G``; an edge whose step does not fix both of its
locations (:meth:`.cert_edges.EdgeSteps.reach`) is not grouped.

First, where every member's step says how it leaves the cells ``P'`` reads
(a conjunct ``c@1 == t`` of its own body or of its end's shared frame, with
``t`` the term its key was taken from: :meth:`.cert_edges.EdgeSteps.says`,
read on the formula, never assumed), the group is asked without the relation:
``Base ∧ P_G ∧ ⋀ c@1 == c@0 + change_c ∧ ¬P'_G``. Each member's case implies
that formula (it only drops hypotheses: the guards, ``Base'``, the other
cells), so ``unsat`` closes the group; return_home's two groups close so.
Otherwise the query above, over the relation.

Why that is the edge-by-edge answer: under ``edge = i`` the step fixes
``loc@0`` and ``loc@1`` to edge ``i``'s locations, where ``P_G`` is ``P`` and
``P'_G`` is ``P'``; so the group's case is the disjunction of its edges'
cases. ``unsat`` closes all of them. ``sat``: the model names an edge of
``G`` whose own case is ``sat``; that edge goes to the caller's edge-by-edge
path (whose fallback with ``¬M'`` may still close it) and leaves ``G``,
which is asked again. ``unknown``: every edge left in ``G`` goes to that path.
So wherever Z3 answers, an edge is closed exactly when the edge-by-edge
check closes it (tested against it).

Why: omar-thompson's return_home compiles to 32,346 block edges; its
certificate (value 0, bound 0 at the root, no state to expand) stopped in
the first of those per-edge cases, each of which specialises the whole step
relation to its edge (``docs/decisions/2026-12-18-potential-groups.md``).
"""

from __future__ import annotations

import time

import z3

from .. import budget
from .bounds import change_of, takes_one_of
from .cert_cases import solver_until
from .z3expr import free_constants

#: milliseconds per group query at most (less when less time is left); a group that runs out goes edge by edge
QUERY_MS = 10_000
#: a group whose members' steps all say how they leave the cells ``P'`` reads asked first without the relation:
#: ``Base ∧ P_G ∧ (c@1 == t)... ∧ ¬P'_G`` (False: every group over the relation; for comparison)
EFFECTS = True
#: a group's edges as the disjunction of their ``edge@0 == i`` atoms (False: as ranges of indices,
#: :func:`.bounds.takes_one_of`)
ATOMS = True
_WHERE = "proving the certificate's step by groups of edges"


def read_cells(u, f: z3.ExprRef, j: int) -> list[tuple[str, int]]:
    """The cells ``(name, index)`` of ``u``'s state at step ``j`` that ``f`` reads, in the layout's order."""
    st = u.state(j)
    slot = {t.get_id(): (name, k) for name in u.written for k, t in enumerate(st.vals[name])}
    found = {slot[v.get_id()] for v in free_constants(f) if v.get_id() in slot}
    order = {c: n for n, c in enumerate(slot.values())}
    return sorted(found, key=order.__getitem__)


def group_edges(u, split, p0, p1, edges) -> tuple[list[tuple[list[int], list | None]], list[int]]:
    """``(groups, loose)``: ``edges`` grouped by the terms their step leaves the cells of ``p1`` at and by ``P`` at
    their source and ``P'`` at their target (module docstring), each group with its *effect* (the equations
    ``c@1 == t`` of those cells, where every member's step says them: :meth:`.cert_edges.EdgeSteps.says`;
    else None); ``loose`` the edges not grouped (their locations not fixed by their step), each list in the
    order of ``edges``."""
    cells = read_cells(u, p1, 1)
    pre, post = u.state(0).vals, u.state(1).vals
    flat = {c: n for n, c in enumerate((name, k) for name in u.written for k in range(len(post[name])))}
    effects = u.effects(0)
    changes: dict[int, tuple] = {}  # id of an edge's effects -> the change of each cell read
    by: dict[tuple, list[int]] = {}
    loose = []
    for i in edges:
        src, dst = split.reach(i)
        if src is None or dst is None:
            loose.append(i)
            continue
        eff = effects[i]
        ch = changes.get(id(eff))
        if ch is None:
            ch = changes[id(eff)] = tuple(change_of(eff[name][k], pre[name][k]).get_id() for name, k in cells)
        told = all(split.tells(i, post[name][k], flat[(name, k)], eff[name][k]) for name, k in cells)
        by.setdefault((ch, split.at(p0, 0, src).get_id(), split.at(p1, 1, dst).get_id(), told), []).append(i)
    out = []
    for (_, _, _, told), members in by.items():
        eff = effects[members[0]]
        # every member leaves each cell at the same change from it: c@1 == c@0 + change (the first's term where
        # the change is not a number at sight, and then the same term for all)
        eqs = None
        if told:
            eqs = []
            for name, k in cells:
                ch = change_of(eff[name][k], pre[name][k])
                same = eff[name][k] if not z3.is_int_value(ch) or z3.is_bool(pre[name][k]) else pre[name][k] + ch
                eqs.append(post[name][k] == same)
        out.append((members, eqs))
    return out, loose


class GroupCases:
    """The bound's step cases of ``edges`` by groups (module docstring); ``per_edge(i)`` is the caller's
    edge-by-edge check (None when it closes edge ``i``, else why not). :meth:`run` gives None when every edge
    is closed, else why not; ``stats`` what it took."""

    def __init__(self, u, split, b0: list, p0, b1: list, p1, deadline: float | None, per_edge) -> None:
        self.u, self.split, self.deadline, self.per_edge = u, split, deadline, per_edge
        self.b0, self.p0, self.b1, self.p1 = b0, p0, b1, p1
        self._solvers: dict = {}
        self.stats = {"groups": 0, "effect_closed": 0, "group_queries": 0, "group_sat": 0, "group_unknown": 0,
                      "by_edge": 0}

    def _solver(self, kind: str) -> z3.Solver | None:
        """The solver of the effect queries (``Base`` alone) or of the relation (``Base ∧ T ∧ Base'``), built on
        its first question."""
        s = self._solvers.get(kind)
        if s is None:
            s = solver_until(self.deadline)
            if s is None:
                return None
            if kind == "effect":
                s.add(*self.b0)
            else:
                s.add(*self.b0, *self.u.trans(0), *self.b1)
            self._solvers[kind] = s
        return s

    def _ask(self, kind: str, facts: list):
        """``check()`` of ``facts`` in a scope of the ``kind`` solver, and its model where ``sat`` (None: no time
        left)."""
        s = self._solver(kind)
        left = None if self.deadline is None else self.deadline - time.monotonic()
        if s is None or (left is not None and left <= 0):
            return None, None
        ms = budget.query_ms(_WHERE, QUERY_MS)
        s.set("timeout", ms if left is None else max(1, min(ms, int(left * 1000))))
        self.stats["group_queries"] += 1
        s.push()
        try:
            s.add(*facts)
            r = s.check()
            return r, (s.model() if r == z3.sat else None)
        finally:
            s.pop()

    def _among(self, members: list[int]) -> z3.BoolRef:
        """The step takes one of ``members``: with :data:`ATOMS`, the disjunction of the relation's own atoms
        ``edge@0 == i`` (a clause), else as ranges of indices (:func:`.bounds.takes_one_of`)."""
        if ATOMS or self.u.choice != "int":
            return z3.Or([self.u.takes(0, i) for i in members]) if len(members) > 1 else self.u.takes(0, members[0])
        return takes_one_of(self.u, members)

    def _edge(self, i: int) -> str | None:
        self.stats["by_edge"] += 1
        return self.per_edge(i)

    def _named(self, m: z3.ModelRef, rest: list[int]) -> int:
        if self.u.choice == "int":
            return m.eval(self.u.edge(0), model_completion=True).as_long()
        return next((j for j in rest if z3.is_true(m.eval(self.u.takes(0, j), model_completion=True))), -1)

    def run(self, edges) -> str | None:
        groups, loose = group_edges(self.u, self.split, self.p0, self.p1, edges)
        self.stats["groups"] = len(groups)
        self.stats["loose"] = len(loose)
        for members, eqs in groups:
            src, dst = self.split.reach(members[0])
            p_g, p1_g = self.split.at(self.p0, 0, src), self.split.at(self.p1, 1, dst)
            if EFFECTS and eqs is not None and self._ask("effect", [p_g, *eqs, z3.Not(p1_g)])[0] == z3.unsat:
                self.stats["effect_closed"] += 1
                continue
            rest = list(members)
            while rest:
                r, m = self._ask("relation", [p_g, z3.Not(p1_g), self._among(rest)])
                if r == z3.unsat:
                    break
                if r != z3.sat:  # unknown, or no time left: the edges on their own
                    self.stats["group_unknown"] += r is not None
                    for i in rest:
                        why = self._edge(i)
                        if why is not None:
                            return why
                    break
                self.stats["group_sat"] += 1
                i = self._named(m, rest)
                if i not in rest:  # not a model of the scope's own question: no claim from it
                    return f"a group's model names edge {i}, outside the group"
                why = self._edge(i)
                if why is not None:
                    return why
                rest.remove(i)
        for i in loose:
            why = self._edge(i)
            if why is not None:
                return why
        return None
