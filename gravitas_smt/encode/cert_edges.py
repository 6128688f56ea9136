"""The certificate's step cases per edge, specialised, and R's group cases closed by a simulation.

:class:`EdgeSteps` gives ``T ∧ edge = i`` of an :class:`.unroll.Unrolling`'s
step 0 -> 1 as the conjuncts that still say something once the edge is known
(the other edges' implications and exclusions drop out; the rest is the same
formula with the edge substituted), and the invariant's location-dependent parts
with the step's two locations substituted when the edge's own conjuncts fix
them (checked on the formula, never assumed). Z3 then preprocesses one edge of
one location instead of the whole relation: on the survey's Level 2 models
7 ms a case against 40 (``docs/decisions/2026-12-17-certificate-faster.md``).
The relation is read on its raw ASTs (:class:`Raw`), without a Python wrapper per
term read.

:class:`Simulation` closes the step case of R's groups (``Base ∧ M_g ∧ T ∧
Base' ∧ ¬P' ∧ ¬M'``) without a query per group. With ``σ ⪰ s`` (same location
and other cells, no less of every resource; unread cells free) Z3 proves once
per edge ``i`` that when ``s`` takes ``i`` to ``t``, ``σ`` takes ``i`` too,
to a ``t_σ ⪰ t`` (:meth:`Simulation.edge_holds`), and once that the bound
part ``P`` is closed downwards in ``⪰`` (:meth:`Simulation.bound_closed`).
Then a group is closed when every successor ``t_σ`` of every state ``σ`` of
its antichain, computed by the concrete evaluator (the interpreter's
semantics, :mod:`gravitas_smt.lang.codegen`), is in ``M`` (a group of R holds
it) or satisfies ``P`` (the very formula, evaluated at its values): any ``s``
of the group is ``⪯`` some such ``σ``, its successor ``t ⪯ t_σ``, and ``M``
and ``P`` are closed downwards, so ``t`` is in ``M ∨ P``. A group whose
check fails (or whose location has an edge the lemma does not hold for) is
left to its query, so the verdict is the same either way.
"""

from __future__ import annotations

import weakref

import z3

from .. import budget
from .cert_cases import and_all, limited

#: the tactic each specialised case runs: the edge's frame equations substituted away before the search
#: (``SolverFor("QF_LIA")`` on the same cases: 1.5-2x slower, ``docs/decisions/2026-12-17-certificate-faster.md``)
TACTIC = ("simplify", "propagate-values", "solve-eqs", "smt")
_WHERE = "running encode.cert_edges.EdgeSteps over the unrolled step relation"
#: :meth:`EdgeSteps.of`'s, per unrolling
_OF: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def case_solver(deadline: float | None) -> z3.Solver | None:
    """A solver for one specialised case (:data:`TACTIC`), limited to the time left; None when none is."""
    return limited(z3.Then(*TACTIC).solver(), deadline)


class EdgeSteps:
    """``T ∧ takes(0, i)`` per edge ``i`` of ``u``'s step 0 -> 1 (``trans``: ``u.trans(0)``), specialised;
    :meth:`of` the one of an unrolling."""

    @classmethod
    def of(cls, u) -> EdgeSteps:
        hit = _OF.get(u)
        if hit is None:
            hit = _OF[u] = cls(u, u.trans(0))
        return hit

    def __init__(self, u, trans: list) -> None:
        self.u = u
        n = len(u.system.edges)
        self.n = n
        self._bodies: dict[int, z3.BoolRef] = {}
        self._guarded: dict[int, list] = {}
        self._rest: list = []
        self._dst: dict[int, int] = {}  # edge -> loc@1 as a shared frame of its end fixes it
        self._frame: dict[int, z3.BoolRef] = {}  # edge -> the consequent of that frame
        self._memo: dict = {}
        ctx = u.loc(0).ctx
        self._raw = raw = Raw(ctx)
        # the relation is read on the raw ASTs (:class:`Raw`; through the Python wrappers this took 7.7 CPU s on
        # return_home's 32,346 edges, on them 2.6: ``docs/decisions/2026-12-18-certificate-groups-12.md``); a
        # wrapper is made only for what is kept
        if u.choice == "int":  # ``edge@0 == i`` as ``u.takes`` builds it (Z3 shares equal terms: the same ids)
            edge = u.edge(0)
            e, sort = edge.as_ast(), z3.Z3_get_sort(raw.c, edge.as_ast())
            takes = [raw.wrap(z3.Z3_mk_eq(raw.c, e, z3.Z3_mk_int(raw.c, i, sort))) for i in range(n)]
            self._fix = lambda i: [(edge, z3.IntVal(i))]
        else:
            takes = [u.takes(0, i) for i in range(n)]
            self._fix = lambda i: [(t, z3.BoolVal(j == i)) for j, t in enumerate(takes)]
        self._takes = takes  # held: an id stays theirs while they live
        self._index = {t.get_id(): i for i, t in enumerate(takes)}
        nxt = raw.id(u.loc(1).as_ast())
        self._loc_ids = {raw.id(u.loc(0).as_ast()): 0, nxt: 1}
        op, arg, nargs, wrap = raw.op, raw.arg, raw.nargs, raw.wrap

        def fault_part(d) -> None:  # one disjunct of an excluded fault: ``takes(j) ∧ X`` is only edge j's
            k = nargs(d)
            j = self._edge_of(arg(d, 0)) if op(d) == z3.Z3_OP_AND and k >= 2 else None
            if j is not None:
                rest = [arg(d, m) for m in range(1, k)]
                self._guarded.setdefault(j, []).append(wrap(raw.not_(rest[0] if k == 2 else raw.and_(rest))))
            else:
                self._rest.append(wrap(raw.not_(d)))

        def frame_part(c) -> None:  # ``(takes(a) | takes(b) | ...) -> (loc@1 == dst & ...)``: a shared frame
            then = arg(c, 1)
            if op(then) != z3.Z3_OP_AND or nargs(then) == 0:
                return
            dst = raw.other(arg(then, 0), nxt)
            if dst is None or not raw.is_int(dst):
                return
            who = arg(c, 0)
            mine = [self._edge_of(a) for a in (raw.args(who) if op(who) == z3.Z3_OP_OR else [who])]
            if all(j is not None for j in mine):
                value, frame = raw.int_value(dst), None
                for j in mine:
                    if j not in self._dst:
                        self._dst[j] = value
                    if j not in self._frame:
                        frame = wrap(then) if frame is None else frame
                        self._frame[j] = frame

        for conj in trans:
            budget.tick(_WHERE)  # as the unrolling's own loops over the relation: stopped at the run's limit
            c = conj.as_ast()
            kind = op(c)
            if kind == z3.Z3_OP_IMPLIES:
                j = self._edge_of(arg(c, 0))
                if j is not None and j not in self._bodies:
                    self._bodies[j] = wrap(arg(c, 1))
                    continue
                frame_part(c)
                self._rest.append(conj)
            elif kind == z3.Z3_OP_NOT:
                inner = arg(c, 0)
                for d in raw.args(inner) if op(inner) == z3.Z3_OP_OR else [inner]:
                    fault_part(d)
            else:
                self._rest.append(conj)

    def _edge_of(self, a) -> int | None:
        """The edge ``i`` when the raw AST ``a`` is the unrolling's ``takes(0, i)``, else None."""
        return self._index.get(self._raw.id(a))

    def step(self, i: int) -> list:
        """Conjuncts equivalent to ``T ∧ takes(0, i)``: edge ``i``'s implication's body, its own excluded faults,
        and every other conjunct with the edge substituted (the other edges' implications hold vacuously, their
        exclusions are false)."""
        hit = self._memo.get(("step", i))
        if hit is None:
            fix = self._fix(i)
            own = [self._bodies[i]] if i in self._bodies else []
            hit = [*own, *self._guarded.get(i, ()), *(z3.substitute(c, *fix) for c in self._rest)]
            if i not in self._bodies:  # not of the form the unrolling builds: the edge's choice stays a conjunct
                hit.append(self.u.takes(0, i))
            self._memo[("step", i)] = hit
        return hit

    def own(self, i: int) -> list | None:
        """Edge ``i``'s implication's body and its own excluded faults (implied by :meth:`step`), None when the
        step is not of that form."""
        if i not in self._bodies:
            return None
        return [self._bodies[i], *self._guarded.get(i, ())]

    def ends(self, i: int) -> tuple[int | None, int | None]:
        """``(loc@0, loc@1)`` as edge ``i``'s own conjuncts fix them (an ``And`` with ``loc@0 == src`` and
        ``loc@1 == dst`` among its arguments), None where they do not."""
        hit = self._memo.get(("ends", i))
        if hit is None:
            found = [None, None]
            body = self._bodies.get(i)
            raw = self._raw
            if body is not None and raw.op(body.as_ast()) == z3.Z3_OP_AND:
                locs = self._loc_ids
                for c in raw.args(body.as_ast()):
                    if raw.op(c) == z3.Z3_OP_EQ:
                        v = raw.arg(c, 1)
                        if raw.is_int(v):
                            j = locs.get(raw.id(raw.arg(c, 0)))
                            if j is not None and found[j] is None:
                                found[j] = raw.int_value(v)
            hit = self._memo[("ends", i)] = tuple(found)
        return hit

    def reach(self, i: int) -> tuple[int | None, int | None]:
        """``(loc@0, loc@1)`` as :meth:`step` fixes them: :meth:`ends`, the target also from a shared frame
        (``(takes(i) | ...) -> (loc@1 == dst & ...)``, a conjunct of the step that edge ``i`` makes hold), None
        where neither does."""
        src, dst = self.ends(i)
        return src, (self._dst.get(i) if dst is None else dst)

    def says(self, i: int, post: z3.ExprRef, index: int | None = None) -> z3.ExprRef | None:
        """The term ``t`` of a conjunct ``post == t`` (``post``: a cell's term at step 1, the ``index``-th of the
        written cells) of the shared frame of edge ``i``'s end or of its own body (each holds whenever edge ``i``
        is taken), None when neither has one. A shared frame is ``loc@1 == dst`` and then one equation per cell
        in order, so its ``1 + index``-th conjunct is read first (and checked), else every conjunct is."""
        t = self._says(i, self._raw.id(post.as_ast()), index)
        return None if t is None else z3.z3._to_expr_ref(t, post.ctx)

    def tells(self, i: int, post: z3.ExprRef, index: int | None, term: z3.ExprRef) -> bool:
        """:meth:`says` gives ``term`` (compared on the ASTs, without a wrapper)."""
        t = self._says(i, self._raw.id(post.as_ast()), index)
        return t is not None and self._raw.id(t) == self._raw.id(term.as_ast())

    def _says(self, i: int, post: int, index: int | None):
        """:meth:`says` on the raw ASTs (``post``: the id of the cell's term)."""
        raw = self._raw
        frame, body = self._frame.get(i), self._bodies.get(i)
        if frame is not None and index is not None:
            f = frame.as_ast()
            if raw.nargs(f) > 1 + index:
                t = raw.other(raw.arg(f, 1 + index), post)
                if t is not None:
                    return t
        for part in (frame, body):
            if part is not None:
                a = part.as_ast()
                for c in raw.args(a) if raw.op(a) == z3.Z3_OP_AND else [a]:
                    t = raw.other(c, post)
                    if t is not None:
                        return t
        return None

    def at(self, f: z3.BoolRef, j: int, loc: int | None) -> z3.BoolRef:
        """``f`` (over step ``j``) with ``loc@j`` replaced by ``loc`` and simplified (``f`` itself when ``loc`` is
        None): sound wherever ``loc@j == loc`` holds."""
        if loc is None:
            return f
        free = self._memo.get(("free", f.get_id(), j))
        if free is None:  # whether f reads loc@j at all (P without location tables, return_home's: one term)
            free = self._memo[("free", f.get_id(), j)] = (f, z3.substitute(f, (self.u.loc(j), z3.IntVal(0))).eq(f))
        if free[1]:
            return f
        key = (f.get_id(), j, loc)
        hit = self._memo.get(key)
        if hit is None:  # the formula is kept with its specialisation, so that its id is not reused
            hit = self._memo[key] = (f, z3.simplify(z3.substitute(f, (self.u.loc(j), z3.IntVal(loc)))))
        return hit[1]

    def case(self, i: int, b0: list, p0, b1: list, p1) -> list:
        """``Base ∧ P ∧ T ∧ edge = i ∧ Base' ∧ ¬P'`` specialised to edge ``i``."""
        src, dst = self.ends(i)
        return [self.at(and_all(b0), 0, src), self.at(p0, 0, src), *self.step(i),
                self.at(and_all(b1), 1, dst), z3.Not(self.at(p1, 1, dst))]


class Raw:
    """The few reads and builds of :class:`EdgeSteps` on raw ASTs of ``ctx`` (no Python wrapper per term)."""

    def __init__(self, ctx) -> None:
        self.ctx = ctx
        self.c = ctx.ref()

    def id(self, a) -> int:
        return z3.Z3_get_ast_id(self.c, a)

    def op(self, a) -> int | None:
        """The declaration kind of an application (``Z3_OP_AND`` ...), None for anything else."""
        c = self.c
        if z3.Z3_get_ast_kind(c, a) != z3.Z3_APP_AST:
            return None
        return z3.Z3_get_decl_kind(c, z3.Z3_get_app_decl(c, a))

    def nargs(self, a) -> int:
        return z3.Z3_get_app_num_args(self.c, a)

    def arg(self, a, k: int):
        return z3.Z3_get_app_arg(self.c, a, k)

    def args(self, a) -> list:
        c = self.c
        return [z3.Z3_get_app_arg(c, a, k) for k in range(z3.Z3_get_app_num_args(c, a))]

    def is_int(self, a) -> bool:
        """An integer numeral."""
        c = self.c
        return (z3.Z3_get_ast_kind(c, a) == z3.Z3_NUMERAL_AST
                and z3.Z3_get_sort_kind(c, z3.Z3_get_sort(c, a)) == z3.Z3_INT_SORT)

    def int_value(self, a) -> int:
        return int(z3.Z3_get_numeral_string(self.c, a))

    def other(self, a, t: int):
        """``u`` where ``a`` is the equation ``t == u`` or ``u == t`` (``t``: an AST's id), else None."""
        if self.op(a) != z3.Z3_OP_EQ:
            return None
        x, y = self.arg(a, 0), self.arg(a, 1)
        return y if self.id(x) == t else x if self.id(y) == t else None

    def not_(self, a):
        return z3.Z3_mk_not(self.c, a)

    def and_(self, args: list):
        return z3.Z3_mk_and(self.c, len(args), (z3.Ast * len(args))(*args))

    def wrap(self, a) -> z3.BoolRef:
        """A Boolean AST as a wrapper that holds its reference (call it on a fresh AST before any other call)."""
        return z3.BoolRef(a, self.ctx)


class Simulation:
    """The lemmas and the concrete check of the module docstring, for the groups of ``mem``
    (:class:`.cert_cases.Members`) over the unrolling ``u``; ``moves(state)`` the concrete successors."""

    def __init__(self, u, mem, edges: EdgeSteps, disc, res, pol, unread, p1, moves, deadline) -> None:
        self.u, self.mem, self.edges, self.moves, self.deadline = u, mem, edges, moves, deadline
        self.system = u.system
        self.disc, self.res, self.pol = disc, res, pol
        lay = u.system.layout
        written = set(u.written)
        self.fresh_cells = [(name, i) for (name, i), _ in res] + [
            (d.name, i) for d in lay.decls if d.name in unread and d.name in written for i in range(d.size)]
        self.p1 = p1
        self._p_eval: dict = {}
        self._after = None
        self._sigma = self._fresh("s", 0)  # σ's resources and unread cells; the rest are s's own terms
        self._as_sigma = _Renaming([(u.var(name, 0, k), t) for (name, k), t in self._sigma.items()])
        self.stats = {"lemma_queries": 0, "lemma_failed": 0, "concrete_states": 0}

    def _fresh(self, tag: str, j: int) -> dict:
        """``(name, index) -> term``: fresh constants for the resources and unread cells at step ``j``."""
        lay = self.system.layout
        out = {}
        for name, i in self.fresh_cells:
            d = lay[name].decl
            full = f"@sim{tag}:{name}[{i}]@{j}"
            out[(name, i)] = z3.Bool(full) if d.is_bool else z3.Int(full)
        return out

    def _ranges(self, terms: dict) -> list:
        lay = self.system.layout
        out = []
        for (name, _), t in terms.items():
            d = lay[name].decl
            if d.is_bool:
                continue
            if d.lo is not None:
                out.append(t >= d.lo)
            if d.hi is not None:
                out.append(t <= d.hi)
        return out

    def _solve(self, cons: list) -> bool:
        s = case_solver(self.deadline)
        if s is None:
            return False
        self.stats["lemma_queries"] += 1
        s.add(*cons)
        ok = s.check() == z3.unsat
        self.stats["lemma_failed"] += not ok
        return ok

    def edge_holds(self, i: int) -> bool:
        """Z3: from ``s`` taking edge ``i`` to ``t`` and ``σ ⪰ s``, ``σ`` takes edge ``i`` to a state ``⪰ t`` at
        ``t``'s location. ``σ``'s step is the unrolling's own: edge ``i``'s guards and next-state terms (its
        implication's ``post == term`` conjuncts) with ``s``'s resources and unread cells renamed to ``σ``'s;
        an edge whose step is not of that form is not simulated (its groups keep their queries)."""
        u, edges = self.u, self.edges
        src, dst = self.system.edges[i].src, self.system.edges[i].dst
        own = edges.own(i)
        if own is None or edges.ends(i) != (src, dst):  # the step's own conjuncts say where it runs (``hyp``)
            return False
        if self._after is None:  # a term that mentions step 1 changes under this renaming
            terms = [u.loc(1)] + [t for name in u.written for t in u.state(1).vals[name]]
            self._after = _Renaming([(t, z3.FreshConst(t.sort(), "@sim")) for t in terms])
            self._post_of = {u.var(name, 1, k).get_id(): (name, k) for name in u.written
                             for k in range(len(u.state(1).vals[name]))}
            self._sigma_ranges = self._ranges(self._sigma)
            self._sigma_above = [self.pol[o] * self._sigma[c] >= self.pol[o] * u.var(c[0], 0, c[1])
                                 for c, o in self.res]
        post_of = self._post_of

        def mentions(t) -> bool:
            return not self._after(t).eq(t)

        post: dict = {}
        cond = []
        for c in own[0].children() if z3.is_and(own[0]) else [own[0]]:
            if z3.is_eq(c) and (c.arg(0).eq(u.loc(1)) or c.arg(1).eq(u.loc(1))):
                continue  # ``loc@1 == dst``: the lemma asks for it again
            if z3.is_eq(c):
                k = next((k for k in (0, 1) if c.arg(k).get_id() in post_of), None)
                if k is not None and post_of[c.arg(k).get_id()] not in post:
                    post[post_of[c.arg(k).get_id()]] = c.arg(1 - k)
                    continue
            cond.append(c)
        # the guards and the next-state terms must be about the state the step starts from
        if len(post) != len(post_of) or mentions(and_all([*cond, *(t == t for t in post.values())])):
            return False
        as_sigma = self._as_sigma

        hyp = [*own, u.loc(0) == src, *self._sigma_ranges, *self._sigma_above]
        after = [as_sigma(c) for c in cond] + [u.loc(1) == dst]
        after += [as_sigma(post[c]) == u.var(c[0], 1, c[1]) for c, _ in self.disc]
        after += [self.pol[o] * as_sigma(post[c]) >= self.pol[o] * u.var(c[0], 1, c[1]) for c, o in self.res]
        return self._solve([*hyp, z3.Not(and_all(after))])

    def bound_closed(self, b1: list) -> bool:
        """Z3: ``P`` at step 1 is closed downwards in ``⪯`` (under ``Base'`` of the lower state)."""
        u = self.u
        fresh = self._fresh("y", 1)
        pairs = [(u.var(name, 1, k), t) for (name, k), t in fresh.items()]
        py = z3.substitute(self.p1, *pairs) if pairs else self.p1
        cons = [*b1, z3.Not(self.p1), py, *self._ranges(fresh)]
        cons += [self.pol[o] * fresh[c] >= self.pol[o] * u.var(c[0], 1, c[1]) for c, o in self.res]
        return self._solve(cons)

    def bound_at(self, state) -> bool:
        """``P`` (step 1's formula, specialised to the state's location) evaluated at the concrete ``state``, as
        a compiled Python function of it (:func:`compiled`), or where that does not translate, by Z3's
        simplifier (True only when it gives true)."""
        loc, values = state
        fn = self._p_eval.get(loc)
        if fn is None:
            f = self.edges.at(self.p1, 1, loc)
            u = self.u
            lay = self.system.layout
            slots = {u.loc(1).get_id(): "loc"}
            for name in u.written:
                off = lay[name].offset
                for k, t in enumerate(u.state(1).vals[name]):
                    slots[t.get_id()] = f"v[{off + k}]"
            try:
                fn = compiled(f, slots)
            except Unsupported:
                fn = self._simplified(f)
            self._p_eval[loc] = fn
        return fn(loc, values) is True

    def _simplified(self, f):
        """``f`` at a concrete state by substitution and Z3's simplifier."""
        u = self.u
        lay = self.system.layout

        def fn(loc, values):
            pairs = [(u.loc(1), z3.IntVal(loc))]
            for name in u.written:
                off = lay[name].offset
                for k, t in enumerate(u.state(1).vals[name]):
                    v = values[off + k]
                    pairs.append((t, z3.BoolVal(bool(v)) if z3.is_bool(t) else z3.IntVal(int(v))))
            return z3.is_true(z3.simplify(z3.substitute(f, *pairs)))

        return fn

    def in_range(self, state) -> bool:
        """The concrete ``state``'s resources and unread cells are within their declared ranges."""
        lay = self.system.layout
        for name, k in self.fresh_cells:
            d = lay[name].decl
            v = state[1][lay[name].offset + k]
            if not d.is_bool and ((d.lo is not None and v < d.lo) or (d.hi is not None and v > d.hi)):
                return False
        return True

    def member(self, state) -> bool:
        """The concrete ``state`` is in ``M``: its group's rows hold one no worse in every resource."""
        key = (state[0], tuple(state[1][o] for _, o in self.disc))
        rows = self.mem.groups.get(key)
        if rows is None:
            return False
        mine = [self.pol[o] * state[1][o] for _, o in self.res]
        return any(all(a >= b for a, b in zip(r, mine, strict=True)) for r in rows)

    def closes(self, key, bound_ok: bool) -> bool:
        """Every successor of every state of group ``key``'s antichain is in ``M``, or in ``P`` (``bound_ok``:
        :meth:`bound_closed` held), by the concrete evaluator; each state within its ranges."""
        for r in self.mem.groups[key]:
            st = self.mem.state_of[(key, r)]
            if not self.in_range(st):
                return False
            for _, t in self.moves(st):
                self.stats["concrete_states"] += 1
                if not self.member(t) and not (bound_ok and self.in_range(t) and self.bound_at(t)):
                    return False
        return True


class _Renaming:
    """``z3.substitute`` with fixed pairs converted once (the Python wrapper checks every pair per call)."""

    def __init__(self, pairs: list) -> None:
        self.n = len(pairs)
        self.frm = (z3.Ast * self.n)(*(a.as_ast() for a, _ in pairs))
        self.to = (z3.Ast * self.n)(*(b.as_ast() for _, b in pairs))
        self.keep = pairs  # the Python objects own the references the arrays point to

    def __call__(self, e):
        if not self.n:
            return e
        ctx = e.ctx
        return z3.z3._to_expr_ref(z3.Z3_substitute(ctx.ref(), e.as_ast(), self.n, self.frm, self.to), ctx)


class Unsupported(Exception):
    """A Z3 term :func:`compiled` does not translate (the caller then evaluates it with Z3, or not at all)."""


_BINARY = {z3.Z3_OP_LE: "<=", z3.Z3_OP_GE: ">=", z3.Z3_OP_LT: "<", z3.Z3_OP_GT: ">", z3.Z3_OP_EQ: "=="}
_NARY = {z3.Z3_OP_ADD: " + ", z3.Z3_OP_MUL: " * ", z3.Z3_OP_SUB: " - ", z3.Z3_OP_AND: " and ", z3.Z3_OP_OR: " or "}


def compiled(f: z3.ExprRef, slots: dict):
    """``f`` (Booleans and integers: ``and or not => ite = distinct <= < >= > + - * unary-`` and numerals over
    the constants of ``slots``, a map from a constant's id to the Python expression of its value, e.g.
    ``"v[3]"``) as a Python function of ``(loc, v)`` with Z3's value; :class:`Unsupported` for anything else."""
    lines: list[str] = []
    names: dict[int, str] = {}
    ctx = f.ctx
    c = ctx.ref()
    # the raw API on the ASTs: the Python wrappers (an ExprRef per child, its reference counts) cost several
    # times what the walk does (``docs/decisions/2026-12-17-certificate-fixed-costs.md``)
    ast_id, ast_kind = z3.Z3_get_ast_id, z3.Z3_get_ast_kind
    app_decl, decl_kind = z3.Z3_get_app_decl, z3.Z3_get_decl_kind
    num_args, app_arg = z3.Z3_get_app_num_args, z3.Z3_get_app_arg
    int_sort = z3.Z3_INT_SORT

    def go(a) -> str:
        k = ast_id(c, a)
        hit = names.get(k)
        if hit is not None:
            return hit
        kind = ast_kind(c, a)
        if kind == z3.Z3_NUMERAL_AST:
            if z3.Z3_get_sort_kind(c, z3.Z3_get_sort(c, a)) != int_sort:
                raise Unsupported("a numeral that is not an integer")
            out = z3.Z3_get_numeral_string(c, a)
        elif kind != z3.Z3_APP_AST:
            raise Unsupported("a quantifier or variable")
        else:
            op = decl_kind(c, app_decl(c, a))
            n = num_args(c, a)
            if op == z3.Z3_OP_TRUE or op == z3.Z3_OP_FALSE:
                out = str(op == z3.Z3_OP_TRUE)
            elif op == z3.Z3_OP_UNINTERPRETED and n == 0:
                if k not in slots:
                    raise Unsupported(f"free constant {z3.Z3_ast_to_string(c, a)}")
                out = slots[k]
            else:
                args = [go(app_arg(c, a, i)) for i in range(n)]
                if op in _BINARY and len(args) == 2:
                    out = f"({args[0]} {_BINARY[op]} {args[1]})"
                elif op in _NARY and args:
                    out = "(" + _NARY[op].join(args) + ")"
                elif op == z3.Z3_OP_NOT:
                    out = f"(not {args[0]})"
                elif op == z3.Z3_OP_UMINUS:
                    out = f"(-{args[0]})"
                elif op == z3.Z3_OP_ITE:
                    out = f"({args[1]} if {args[0]} else {args[2]})"
                elif op == z3.Z3_OP_IMPLIES:
                    out = f"((not {args[0]}) or {args[1]})"
                elif op == z3.Z3_OP_DISTINCT:
                    out = "(len({" + ", ".join(args) + "}) == " + str(len(args)) + ")"
                else:
                    raise Unsupported(f"operator {z3.Z3_get_symbol_string(c, z3.Z3_get_decl_name(c, app_decl(c, a)))}")
        if len(out) > 24:  # shared subterms once, as locals
            name = f"t{len(lines)}"
            lines.append(f"    {name} = {out}")
            out = name
        names[k] = out
        return out

    result = go(f.as_ast())
    src = "def f(loc, v):\n" + "\n".join(lines) + f"\n    return {result}\n"
    scope: dict = {}
    exec(compile(src, "<cert_edges.compiled>", "exec"), scope)  # noqa: S102 - our own straight-line code
    return scope["f"]
