"""The checks of :mod:`.certificate` as sound case splits (its module docstring says which and why).

:class:`Members` builds R's groups as flat formulas at steps 0 and 1 from
shared atoms; :func:`by_cases` runs the checks, each case on a fresh solver or
in a frame of an incremental one, and says which failed; the bound's cases per
edge and R's groups go through :mod:`.cert_edges` first (:data:`EDGE_CASES`,
:data:`SIMULATION`), the bound's cases through :mod:`.cert_rows` before that where
the certificate gives them (``rows``), and on a system of many edges through
:mod:`.cert_groups` (:data:`GROUPED`) before any of that.
"""

from __future__ import annotations

import time

import z3

from .z3expr import as_bool, as_int

#: the step's cases as frames of one incremental solver that holds ``Base ∧ T ∧ Base' ∧ ¬P'`` (False: a fresh
#: solver per edge and per location, as before; for comparison): Z3 preprocesses the transition relation once
#: instead of once per case (on the survey models 2-5 ms a case against 30-50 ms,
#: ``docs/decisions/2026-12-17-certificate-survey.md``)
SHARED = True
#: with SHARED, the bound's cases are frames of the shared solver only on a system of at least this many edges
#: (the survey's Level 2: 124-196); with fewer (the pipeline's 27, Level 1's 28-40) fresh solvers, which
#: preprocess each case with its edge known, measured as fast or faster
SHARED_EDGES = 64
#: with SHARED, a location with at least this many groups still gets a solver of its own (its preprocessing
#: pays off over many groups: the pipeline's locations hold hundreds)
OWN_SOLVER = 48
#: the bound's cases per edge specialised to that edge and its two locations (:class:`.cert_edges.EdgeSteps`),
#: each on a fresh solver of :data:`.cert_edges.TACTIC` (False: as before, SHARED decides; for comparison)
EDGE_CASES = True
#: the faults' check as cases per location a disjunct of the fault runs from (the bound part specialised there,
#: the hull of R's groups there, then those groups) and the goal's check with M per location of R beyond
#: LOCATION_GROUPS groups (False: M ∨ P as one query, as before; for comparison): at Level 1 with 12 survey
#: areas that one query over 53 thousand groups took 100 s (``docs/decisions/2026-12-17-certificate-search.md``)
BY_LOCATION = True
#: with BY_LOCATION, the goal's M is still one query up to this many groups (cheaper than a case per location)
LOCATION_GROUPS = 4000
#: with BY_LOCATION, the faults' case of a location that R has groups at as one query, the bound part there or
#: the hull of those groups (False: two queries, the bound part then the hull, as before; for comparison)
FAULT_CASES_MERGED = True
#: R's group cases closed by the simulation of :mod:`.cert_edges` where it holds, the rest by their queries
#: (False: every group by its query, as before; for comparison)
SIMULATION = True
#: the bound's cases on a system of at least GROUP_EDGES edges asked per group of edges first (:mod:`.cert_groups`:
#: one query per group in a scope of one solver that holds the relation; an edge a group does not close goes
#: through the edge-by-edge path; False: every edge by itself, as before; for comparison)
GROUPED = True
GROUP_EDGES = 1024


def limited(s: z3.Solver, deadline: float | None) -> z3.Solver | None:
    """``s`` limited to the time left before ``deadline``, None when none is."""
    if deadline is not None:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        s.set("timeout", max(1, int(left * 1000)))
    return s


def solver_until(deadline: float | None) -> z3.Solver | None:
    """A QF_LIA solver limited to the time left, None when none is."""
    return limited(z3.SolverFor("QF_LIA"), deadline)


def big_solver(deadline: float | None) -> z3.Solver | None:
    """The solver of ``Base ∧ T ⇒ Base'`` on a relation of at least :data:`GROUP_EDGES` edges: Z3's ``smt``
    tactic, limited to the time left (return_home's 36,599 conjuncts: 4.2 CPU s and +219 MB RSS against 6.0 s
    and +240 MB with the QF_LIA solver, 4.5-4.9 s and +225 MB with simplify or solve-eqs before it;
    ``docs/decisions/2026-12-18-certificate-groups-12.md``)."""
    return limited(z3.Tactic("smt").solver(), deadline)


def why_not(s: z3.Solver, r) -> str:
    """The result of a check that did not close it, with Z3's reason when it is ``unknown``."""
    return f"{r}" + (f" ({s.reason_unknown()})" if r == z3.unknown else "")


def _flat(mk, args: list) -> z3.BoolRef:
    """``mk`` (``Z3_mk_and`` or ``Z3_mk_or``) of ``args``, without the Python wrapper's checks of every argument
    (thousands are built here)."""
    if len(args) == 1:
        return args[0]
    ctx = z3.main_ctx() if not args else args[0].ctx
    arr = (z3.Ast * len(args))(*(a.as_ast() for a in args))
    return z3.BoolRef(mk(ctx.ref(), len(args), arr), ctx)


def and_all(args: list) -> z3.BoolRef:
    """``z3.And(args)``, built as :func:`_flat` does."""
    return _flat(z3.Z3_mk_and, args)


def or_any(args: list) -> z3.BoolRef:
    """``z3.Or(args)``, built as :func:`_flat` does."""
    return _flat(z3.Z3_mk_or, args)


class Members:
    """R's groups as flat formulas: :meth:`at` ``(key, j)``: the state at step ``j`` is in group ``key`` (its
    location and other cells, resources no better than one of its rows); ``M(j)`` is their disjunction.
    ``moves(state)`` gives a state's ``(events, successor)`` pairs where ``successors`` has none.

    Built from shared atoms (``pos@0 == 3``, ``energy@0 <= 41``), at steps 0 and 1 by the same code, so that
    the invariant is the same predicate at both ends of the step. :meth:`targets` of a group: the groups its
    states' successors fall in (a guess, never trusted: a case whose target is missed fails its check)."""

    def __init__(self, u, disc, res, pol, groups: dict, state_of: dict, moves, successors: dict | None) -> None:
        self.u, self.groups, self.state_of, self.moves = u, groups, state_of, moves
        self.successors = {} if successors is None else successors
        self.disc_offsets = [o for _, o in disc]
        self._d = [[u.var(name, j, i) for (name, i), _ in disc] for j in (0, 1)]
        self._r = [[pol[o] * u.var(name, j, i) for (name, i), o in res] for j in (0, 1)]
        self._atoms: dict = {}
        self._at: list[dict] = [{}, {}]

    def _atom(self, j: int, kind: int, n: int, v) -> z3.BoolRef:
        key = (j, kind, n, v)
        a = self._atoms.get(key)
        if a is None:
            if kind == 0:
                a = self.u.loc(j) == v
            elif kind == 1:
                t = self._d[j][n]
                a = t == (z3.BoolVal(bool(v)) if z3.is_bool(t) else z3.IntVal(int(v)))
            else:
                a = self._r[j][n] <= v
            self._atoms[key] = a
        return a

    def at(self, key, j: int) -> z3.BoolRef:
        f = self._at[j].get(key)
        if f is None:
            loc, dv = key
            parts = [self._atom(j, 0, 0, loc)] + [self._atom(j, 1, n, v) for n, v in enumerate(dv)]
            if self._r[j]:
                rows = self.groups[key]
                parts.append(or_any([and_all([self._atom(j, 2, n, v) for n, v in enumerate(r)]) for r in rows]))
            f = self._at[j][key] = and_all(parts)
        return f

    def hull(self, loc, j: int) -> z3.BoolRef:
        """A superset of the groups at ``loc`` at step ``j``: each other cell one of the values they give it, each
        resource no better than the best of their rows."""
        keys = [k for k in self.groups if k[0] == loc]
        parts = [self._atom(j, 0, 0, loc)]
        for n in range(len(self._d[j])):
            vals = sorted({k[1][n] for k in keys})
            parts.append(or_any([self._atom(j, 1, n, v) for v in vals]))
        for n in range(len(self._r[j])):
            parts.append(self._atom(j, 2, n, max(r[n] for k in keys for r in self.groups[k])))
        return and_all(parts)

    def any(self, j: int, keys=None) -> z3.BoolRef:
        """Some group of ``keys`` (all: ``M(j)``) holds at step ``j``."""
        alts = [self.at(k, j) for k in (self.groups if keys is None else keys)]
        return or_any(alts) if alts else z3.BoolVal(False)

    def targets(self, key) -> list:
        out: dict = {}
        for r in self.groups[key]:
            st = self.state_of[(key, r)]
            nxt = self.successors.get(st)
            if nxt is None:
                nxt = [t for _, t in self.moves(st)]
            for t in nxt:
                k = (t[0], tuple(t[1][o] for o in self.disc_offsets))
                if k in self.groups:
                    out[k] = None
        return list(out)


def by_cases(u, mem: Members, base, pruned, inv, goal, objective, sign: int, opt: int, start, deadline,
              stats: dict, sim_parts: tuple | None = None, rows=None, fault_free: list | None = None) -> bool:
    """The checks of the module docstring as the sound case splits described there; ``stats`` gets their
    times, their number of queries and of cases that needed their fallback, or why one failed.

    ``sim_parts`` (``(disc, res, pol, unread)`` of :func:`.certificate.prove`): with :data:`SIMULATION`, R's
    groups are first closed by :class:`.cert_edges.Simulation`. ``rows`` (:class:`.cert_rows.EdgeRows`): the
    bound's case of an edge it closes needs no query with ``P``. ``fault_free``: the ids of a ``Base`` the caller
    found to admit no fault (``Base ∧ fault`` unsat); where ``base(0)`` is that very list, it is not asked again."""
    from .cert_edges import EdgeSteps, case_solver

    t0 = time.process_time()
    queries = [0, 0]  # queries, fallbacks

    def fail(why: str) -> bool:
        stats["failed"] = why
        stats["queries"], stats["fallbacks"] = queries
        return False

    def holds(s, cons) -> str | None:
        """None when ``cons`` is unsat on ``s`` (in a frame of its own), else why not."""
        queries[0] += 1
        s.push()
        s.add(*cons)
        r = s.check()
        s.pop()
        return None if r == z3.unsat else why_not(s, r)

    def closed(common: list, *alternatives, solver=solver_until) -> str | None:
        """``common ∧ alternatives[k]`` unsat for some k, tried in turn (each at least as strong an obligation
        as the one it stands for; a list, or a function that builds it when it is tried), each on a fresh
        solver (Z3 preprocesses a query it is given at once, not one in a pushed frame): None, else why not."""
        why = "no alternative"
        for k, cons in enumerate(alternatives):
            s = solver(deadline)
            if s is None:
                return "the time limit"
            queries[0] += 1
            queries[1] += k > 0
            s.add(*common, *(cons if isinstance(cons, list) else cons()))
            r = s.check()
            if r == z3.unsat:
                return None
            why = why_not(s, r)
        return why

    b0, b1 = base(0), base(1)
    p0, p1 = pruned(0), pruned(1)
    # initial: init => base, and the initial state's own group or the bound (then M or the bound)
    own = [mem.at(start, 0)] if start in mem.groups else []
    why = closed([u.init()], [z3.Not(and_all([*b0, or_any([*own, p0])]))], lambda: [z3.Not(inv(0))])
    stats["initial_seconds"] = round(time.process_time() - t0, 3)
    if why is not None:
        return fail(f"initial: {why}")
    locs: dict = {}
    for key in mem.groups:
        locs.setdefault(key[0], []).append(key)

    def m_closed(common: list) -> str | None:
        """``common ∧ M`` unsat: as one query while R is small, else as its cases per location of R (the location
        alone, the hull of its groups, its groups). None, else why not; the alternatives are counted in
        ``stats["hull_cases"]``, not as the step's fallbacks."""
        if len(mem.groups) <= LOCATION_GROUPS:
            return closed(common, [mem.any(0)])
        before = queries[1]
        why = None
        for loc, keys in locs.items():
            at = u.loc(0) == loc
            why = closed([*common, at], [], lambda: [mem.hull(loc, 0)], lambda: [mem.any(0, keys)])  # noqa: B023
            if why is not None:
                break
        stats["hull_cases"] = stats.get("hull_cases", 0) + queries[1] - before
        queries[1] = before
        return why

    def faults_by_source(parts: dict) -> str | None:
        """``Base ∧ (P ∨ M) ∧ fault`` unsat as cases per location ``l`` that a disjunct of the fault runs from
        (``parts``: :func:`_by_source`; every other disjunct is false there): ``P`` with ``loc@0`` substituted
        and simplified (its tables by location collapse), then, where R has groups at ``l``, their hull, else
        the groups; each on the edge cases' solver. None, else why not."""
        from .cert_edges import EdgeSteps, case_solver

        at = EdgeSteps.of(u).at
        before = queries[1]
        why = None
        for loc in sorted(parts):
            here = [*b0, or_any(parts[loc]), u.loc(0) == loc]
            if FAULT_CASES_MERGED and loc in locs:  # P and the hull in one query, else P and the groups
                keys = locs[loc]
                p_at = at(p0, 0, loc)
                why = closed(here, [or_any([p_at, mem.hull(loc, 0)])],
                             lambda: [or_any([p_at, mem.any(0, keys)])], solver=case_solver)  # noqa: B023
            else:
                why = closed([*here, at(p0, 0, loc)], [], solver=case_solver)
                if why is None and loc in locs:
                    keys = locs[loc]
                    why = closed(here, [mem.hull(loc, 0)], lambda: [mem.any(0, keys)], solver=case_solver)  # noqa: B023
            if why is not None:
                break
        stats["hull_cases"] = stats.get("hull_cases", 0) + queries[1] - before
        queries[1] = before
        return why

    # faults: none from the base alone, or else none from the invariant
    fault = u.fault(0)
    if not z3.is_false(fault):
        # the base alone (``fault_free``: the caller asked that very query already), else by the locations the
        # fault runs from, else with the invariant as one query
        known = fault_free is not None and fault_free == [c.get_id() for c in b0]
        why = None if known else closed([*b0, fault], [])
        if why is not None:
            parts = _by_source(u, fault) if BY_LOCATION else None
            if parts is not None:
                why = faults_by_source(parts)
            else:
                queries[1] += 1  # the invariant's alternative, counted as a fallback as before
                why = closed([*b0, fault], [or_any([mem.any(0), p0])])
        if why is not None:
            return fail(f"faults: {why}")
    stats["faults_seconds"] = round(time.process_time() - t0, 3)
    # goal: two cases, the bound and M
    better = [*b0, as_bool(u.prop(goal, 0)), sign * as_int(u.prop(objective, 0)) > opt]
    for case in (p0, mem.any(0)):
        why = m_closed(better) if BY_LOCATION and case is not p0 else closed(better, [case])
        if why is not None:
            return fail(f"goal: {why}")
    stats["goal_seconds"] = round(time.process_time() - t0, 3)
    # step, the base: inductive on its own
    trans = u.trans(0)
    edges = len(u.system.edges)
    # on a large relation with Z3's smt tactic alone (:func:`big_solver`)
    why = closed([*b0, *trans], [z3.Not(and_all(b1))], solver=big_solver if edges >= GROUP_EDGES else solver_until)
    stats["step_base_seconds"] = round(time.process_time() - t0, 3)
    if why is not None:  # the base needs the rest: the step as one query
        why = closed([inv(0), *trans], [z3.Not(inv(1))])
        return fail(f"step: {why}") if why is not None else True
    # step, the bound: per edge taken (trans keeps the edge in 0..E-1), P' (else M')
    after = [*b0, *trans, *b1, z3.Not(p1)]
    shared = None

    def the_shared() -> z3.Solver | None:
        nonlocal shared
        if shared is None:
            shared = solver_until(deadline)
            if shared is not None:
                shared.add(*after)
        return shared

    split = EdgeSteps.of(u) if EDGE_CASES or SIMULATION or GROUPED else None

    def per_edge(i: int) -> str | None:
        """The bound's step case of edge ``i``: None when closed, else why not."""
        if EDGE_CASES:
            if rows is not None and rows.closes(i, b0, b1, deadline):
                return None
            return closed(split.case(i, b0, p0, b1, p1), [], lambda: [z3.Not(mem.any(1))], solver=case_solver)
        if SHARED and edges >= SHARED_EDGES:
            s = the_shared()
            if s is None:
                return "the time limit"
            queries[0] += 1
            if s.check(p0, u.takes(0, i)) == z3.unsat:
                return None
        return closed([*after, p0, u.takes(0, i)], [], lambda: [z3.Not(mem.any(1))])

    if GROUPED and edges >= GROUP_EDGES:
        from .cert_groups import GroupCases

        named: list = []  # the edge a failure is about

        def by_edge(i: int) -> str | None:
            named[:] = [i]
            return per_edge(i)

        cases = GroupCases(u, split, b0, p0, b1, p1, deadline, by_edge)
        why = cases.run(range(edges))
        stats["edge_groups"] = cases.stats
        queries[0] += cases.stats["group_queries"]
        if why is not None:
            return fail(f"step (the bound, edge {named[0] if named else '?'}): {why}")
    else:
        for i in range(edges):
            why = per_edge(i)
            if why is not None:
                return fail(f"step (the bound, edge {i}): {why}")
    stats["step_bound_seconds"] = round(time.process_time() - t0, 3)
    # step, M: per location (one solver each, the location known from the start; with SHARED a frame of the
    # shared solver), then per group of R there, its targets (else all of M')
    by_loc: dict = {}
    done = set()
    if SIMULATION and sim_parts is not None and mem.groups:
        done = _simulated(u, mem, split, sim_parts, b1, p1, deadline, stats)
        stats["simulated_seconds"] = round(time.process_time() - t0, 3)
    for key in mem.groups:
        if key not in done:
            by_loc.setdefault(key[0], []).append(key)
    for loc, keys in by_loc.items():
        at = [*after, u.loc(0) == loc]
        if SHARED and len(keys) < OWN_SOLVER:
            if the_shared() is None:
                return fail("step: the time limit")
            queries[0] += 1
            shared.push()
            shared.add(u.loc(0) == loc)
            if shared.check() == z3.unsat:
                shared.pop()
                continue
            s = shared
        else:
            if closed(at, []) is None:
                continue
            s = solver_until(deadline)
            if s is None:
                return fail("step: the time limit")
            s.add(*at)
        for key in keys:
            if deadline is not None and time.monotonic() >= deadline:
                return fail("step: the time limit")
            hit = mem.targets(key)
            why = holds(s, [mem.at(key, 0), *(z3.Not(mem.at(h, 1)) for h in hit)])
            if why is not None:
                queries[1] += 1
                why = holds(s, [mem.at(key, 0), z3.Not(mem.any(1))])
            if why is not None:
                return fail(f"step (a group at location {loc}): {why}")
        if s is shared and shared is not None:
            shared.pop()
        stats.setdefault("groups_seconds", {})[loc] = (len(keys), round(time.process_time() - t0, 3))
    stats["step_seconds"] = round(time.process_time() - t0, 3)
    stats["queries"], stats["fallbacks"] = queries
    return True


def _by_source(u, fault) -> dict | None:
    """The disjuncts of ``fault`` by the location their first conjunct ``loc@0 == l`` names (each is false
    elsewhere), None when one does not have that form. Read on the raw ASTs (:class:`.cert_edges.Raw`)."""
    from .cert_edges import Raw

    raw = Raw(fault.ctx)
    out: dict = {}
    loc = raw.id(u.loc(0).as_ast())
    f = fault.as_ast()
    for d in raw.args(f) if raw.op(f) == z3.Z3_OP_OR else [f]:
        first = raw.arg(d, 0) if raw.op(d) == z3.Z3_OP_AND and raw.nargs(d) > 0 else d
        if raw.op(first) != z3.Z3_OP_EQ or raw.id(raw.arg(first, 0)) != loc or not raw.is_int(raw.arg(first, 1)):
            return None
        out.setdefault(raw.int_value(raw.arg(first, 1)), []).append(raw.wrap(d))
    return out


def _simulated(u, mem: Members, split, sim_parts: tuple, b1: list, p1, deadline, stats: dict) -> set:
    """The groups of ``mem`` that :class:`.cert_edges.Simulation` closes (its lemmas proven, its concrete check
    passed); ``stats["simulation"]`` says how many and what it took."""
    from .cert_edges import Simulation

    disc, res, pol, unread = sim_parts
    sim = Simulation(u, mem, split, disc, res, pol, unread, p1, mem.moves, deadline)
    system = u.system
    locs = {key[0] for key in mem.groups}
    out: set = set()
    if all(split.ends(i) == (e.src, e.dst) for i, e in enumerate(system.edges)):
        bad = {e.src for i, e in enumerate(system.edges) if e.src in locs and not sim.edge_holds(i)}
        bound_ok = sim.bound_closed(b1)
        for key in mem.groups:
            if key[0] not in bad and sim.closes(key, bound_ok):
                out.add(key)
        sim.stats["bound_closed"] = bound_ok
    stats["simulation"] = {**sim.stats, "closed": len(out), "groups": len(mem.groups)}
    return out
