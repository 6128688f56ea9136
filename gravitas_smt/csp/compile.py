"""From a CSP# process to something an engine can explore.

:func:`compile_system` explores the control structure of a process
symbolically, with :meth:`Semantics.steps` called without data: every term
reached becomes a :class:`~gravitas_smt.ts.system.Location`, every symbolic
step an :class:`~gravitas_smt.ts.system.Edge` whose guard and update stay
expressions. That works whenever no step needs the state's values (call
arguments constant or built from parameters only, no channels, no
``atomic``); the result is the finite guarded transition system the Z3
encoder consumes too.

Where it does not, :class:`TermSystem` explores the same semantics on process
terms directly, through the :class:`~gravitas_smt.ts.system.System` protocol:
terms are interned to integer ids, and a term's symbolic steps are computed
once and cached (with compiled guards and updates) unless they depend on the
data. A running parallel composition is a state's location as a tuple of
small ints (a frame: the flattened composition's alphabets, and each
component's term numbered per position), never interned as a whole term, and
its steps are not cached: a search expands each state once, so per-state
caches would only cost memory. :func:`build_system` picks one or the other.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

from .. import budget
from ..lang.ast import Block, Stmt
from ..lang.build import conj
from ..lang.codegen import Closures
from ..lang.interp import Env, evaluate, execute
from ..ts.system import TAU, Edge, Location, NotExpanded, State, TransitionSystem
from .ast import Model, Proc
from .semantics import NeedsData, Semantics
from .terms import Done, Par, show_proc

#: a static compilation with more control locations than this falls back to term-level exploration
MAX_LOCATIONS = 20_000
#: a static compilation that meets a term this many process nodes larger than the largest process
#: body falls back to term-level exploration (a growing term has no finite transition system, and
#: exploring its terms on the fly finds what lies near the start without building the rest)
COMPILE_GROWTH = 100


def proc_span(p: Proc):
    return getattr(p, "span", None)


def compile_system(sem: Semantics, proc: Proc, name: str = "", max_locations: int = MAX_LOCATIONS):
    """The finite guarded transition system of ``proc``, or None where the structure needs data.

    >>> from gravitas_smt.csp.ast import Model, Prefix, EventRef, ProcCall, ProcDef
    >>> m = Model((), {}, {}, {"P": ProcDef("P", (), Prefix(EventRef("a"), ProcCall("P")))}, ())
    >>> ts = compile_system(Semantics(m), ProcCall("P"))
    >>> [(e.src, e.label, e.dst) for e in ts.edges]
    [(0, 'a', 0)]
    """
    start = sem.intern(sem.start(proc))
    ids: dict[int, int] = {start: 0}  # term id -> location
    terms = [start]
    edges: list[Edge] = []
    i = 0
    try:
        while i < len(terms):
            budget.tick("compiling the process to a transition system", every=64)
            for s in sem.steps_of(terms[i]):
                if s.prio or s.push or s.pop or s.chan is not None:
                    return None
                t = sem.intern(s.target)
                dst = ids.get(t)
                if dst is None:
                    if len(terms) >= max_locations or s.target.size > sem.base_size + COMPILE_GROWTH:
                        return None
                    dst = ids[t] = len(terms)
                    terms.append(t)
                stmts: tuple[Stmt, ...] = tuple(st for b in s.blocks for st in b.stmts)
                edges.append(
                    Edge(i, dst, s.label, conj(*s.guard), Block(stmts), tau=s.label == TAU)
                )
            i += 1
    except NeedsData:
        return None
    except budget.LimitReached as exc:  # say how far the compilation got
        raise budget.LimitReached(f"{exc.reason} ({i} locations compiled, {len(terms)} found)") from None
    locations = tuple(Location(show_proc(sem.terms[t], sem), isinstance(sem.terms[t], Done)) for t in terms)
    return TransitionSystem(sem.layout, sem.env, locations, tuple(edges), 0, None, name)


@dataclass(frozen=True, slots=True)
class _CStep:
    """A cached step: label, compiled guard and update, target term id."""

    label: str
    guard: object
    update: object
    target: int
    prio: bool
    #: the target term is past the term-size limit
    large: bool = False


class TermSystem:
    """The semantics explored on process terms (a :class:`System`).

    A state is ``(location, values)``; the location is the interned id of the
    process term, paired with the channel buffers when the model has buffered
    channels. Without buffered channels a running parallel composition is a
    tuple ``(frame, i1, ..., ik)`` instead (see :meth:`locate`): nested
    compositions of the same kind are flattened into one (``(P || Q) || R`` is
    ``P || Q || R`` when the outer alphabet of ``P || Q`` is the union of
    theirs, as it is unless ``#alphabet`` says otherwise), and ``ij`` numbers
    component j's term among the terms met at position j.

    >>> from gravitas_smt.csp import parse_model
    >>> from gravitas_smt.csp.ast import ProcCall
    >>> ts = TermSystem(Semantics(parse_model("channel c 1; P() = c!7 -> c?x -> P();")), ProcCall("P"))
    >>> [label for label, _ in ts.successors(ts.initial())]
    ['c!7']
    """

    def __init__(self, sem: Semantics, proc: Proc, name: str = "") -> None:
        self.sem = sem
        self.layout = sem.layout
        self.env: Env = sem.env
        self.name = name
        self.terms = sem.terms
        self._cache: dict[int, list[_CStep] | None] = {}
        self._closures = Closures(self.env)
        self.buffered = tuple(sem.channel_elements())
        self._start = self.intern(sem.start(proc))
        #: frames of running parallel compositions: (alphabets, interleave, per position: term ids, id -> index)
        self._frames: list[tuple] = []
        self._frame_ids: dict[tuple, int] = {}
        self._known: dict[tuple, int] = {}  # (id of a frame's alphabets, interleave, width) -> frame
        self._splice: dict[tuple, bool] = {}

    def intern(self, p: Proc) -> int:
        return self.sem.intern(p)

    def term(self, state: State) -> Proc:
        loc = state[0]
        if self.buffered:
            return self.terms[loc[0]]  # type: ignore[index]
        return self._par_of(loc) if type(loc) is tuple else self.terms[loc]  # type: ignore[index]

    def locate(self, p: Proc) -> Hashable:
        """The location of term ``p`` (without buffered channels): a term id, or a frame tuple for a ``Par``."""
        if type(p) is not Par:
            return self.intern(p)
        f = self._known.get((id(p.alphas), p.interleave, len(p.procs)))
        if f is not None:  # a step of a frame's composition: the same alphabets, components numbered already
            try:
                return (f, *[index[c] for index, c in zip(self._frames[f][3], p.procs, strict=True)])
            except KeyError:
                pass  # a term new at its position (perhaps a composition to splice in)
        procs, alphas = self._flatten(p)
        key = (alphas, p.interleave, len(procs))
        f = self._frame_ids.get(key)
        if f is None:
            f = self._frame_ids[key] = len(self._frames)
            self._frames.append((alphas, p.interleave, tuple([] for _ in procs), tuple({} for _ in procs)))
            self._known[(id(alphas), p.interleave, len(procs))] = f  # the frame keeps ``alphas`` alive
            self.sem.base_size = max(self.sem.base_size, 1 + 2 * len(procs))  # as wide as the model makes it
        out = [f]
        for ids, index, c in zip(self._frames[f][2], self._frames[f][3], procs, strict=True):
            k = index.get(c)
            if k is None:
                k = index[c] = len(ids)
                ids.append(c)
            out.append(k)
        return tuple(out)

    def _flatten(self, p: Par) -> tuple[tuple[int, ...], tuple]:
        """The components and alphabets of ``p`` with nested compositions of its kind spliced in."""
        terms, inter = self.terms, p.interleave
        if not any(type(terms[c]) is Par for c in p.procs):
            return p.procs, p.alphas
        procs: list[int] = []
        alphas: list = []
        stack = [(c, p.alphas[i] if not inter else None) for i, c in enumerate(p.procs)][::-1]
        while stack:
            c, alpha = stack.pop()
            q = terms[c]
            if type(q) is Par and self._spliceable(c, q, inter, alpha):
                stack.extend([(d, q.alphas[j] if not inter else None) for j, d in enumerate(q.procs)][::-1])
                continue
            procs.append(c)
            if not inter:
                alphas.append(alpha)
        return tuple(procs), tuple(alphas)

    def _spliceable(self, c: int, q: Par, inter: bool, alpha) -> bool:
        """Whether composition ``q`` (term ``c``) is spliced into its parent: of the same kind, the same
        alphabet, and wider than two processes or holding a composition (a pair of processes stays one
        component: its few terms and their cached steps are cheaper than a wider flat product)."""
        key = (c, inter, alpha)
        got = self._splice.get(key)
        if got is None:
            got = self._splice[key] = (
                q.interleave == inter
                and (inter or alpha == frozenset().union(*q.alphas))
                and (len(q.procs) > 2 or any(type(self.terms[d]) is Par for d in q.procs))
            )
        return got

    def _par_of(self, loc: tuple) -> Par:
        alphas, inter, ids, _ = self._frames[loc[0]]
        return Par(tuple([t[k] for t, k in zip(ids, loc[1:], strict=True)]), alphas, inter)

    def initial(self) -> State:
        loc: Hashable = (self._start, tuple(() for _ in self.buffered)) if self.buffered else self._start
        return (loc, self.layout.initial())

    def terminated(self, state: State) -> bool:
        return isinstance(self.term(state), Done)

    def key(self, state: State) -> Hashable:
        loc, values = state
        vis = self.layout.visible
        return (loc, values if len(vis) == len(values) else tuple(values[i] for i in vis))

    def describe(self, state: State) -> str:
        loc, values = state
        tail = f"  channels {dict(zip(self.buffered, loc[1], strict=True))}" if self.buffered else ""  # type: ignore[index]
        return f"{show_proc(self.term(state), self.sem)}  {self.layout.describe(values)}{tail}"

    def _cached(self, tid: int) -> list[_CStep] | None:
        try:
            return self._cache[tid]
        except KeyError:
            pass
        try:
            raw = self.sem.steps_of(tid)
        except NeedsData:
            self._cache[tid] = None
            return None
        out = self._compiled(raw)
        self._cache[tid] = out
        return out

    def _compiled(self, raw) -> list[_CStep] | None:
        """Symbolic steps with their guards and updates compiled (None when one needs a channel)."""
        if any(s.chan is not None or s.push or s.pop for s in raw):
            return None
        c = self._closures
        lim = self.sem.term_limit
        where = self.intern if self.buffered else self.locate
        return [
            _CStep(s.label, c.guard(s.guard), c.update(s.blocks), where(s.target), s.prio, s.target.size > lim)
            for s in raw
        ]

    def _fresh(self, par: Par) -> list[_CStep] | None:
        """The compiled steps of a running composition, computed anew (a state is expanded once)."""
        try:
            return self._compiled(self.sem.steps(par))
        except NeedsData:
            return None

    def _too_large(self) -> str:
        return f"process term past the term-size limit of {self.sem.term_limit} nodes (the term grows without bound)"

    def successors(self, state: State) -> list[tuple[str, State]]:
        loc, values = state
        par = None
        if self.buffered:
            tid, bufs = loc  # type: ignore[misc]
            cached = self._cached(tid)  # type: ignore[arg-type]
        elif type(loc) is tuple:
            tid, bufs = -1, None
            par = self._par_of(loc)  # type: ignore[arg-type]
            cached = self._fresh(par)
        else:
            tid, bufs = loc, None
            cached = self._cached(tid)  # type: ignore[arg-type]
        out: list[tuple[str, State]] = []
        prio = False
        if cached is not None:
            for s in cached:
                if s.guard is None or s.guard(values):
                    if s.large:
                        raise NotExpanded(self._too_large())
                    new = values if s.update is None else s.update(values)
                    if s.prio and not prio:
                        prio, out = True, []
                    elif prio and not s.prio:
                        continue
                    out.append((s.label, ((s.target, bufs) if self.buffered else s.target, new)))
            return out
        bufmap = dict(zip(self.buffered, bufs, strict=True)) if self.buffered else {}
        lim = self.sem.term_limit
        raw = self.sem.steps_of(tid, values, bufmap) if par is None else self.sem.steps(par, values, bufmap)
        for s in raw:  # type: ignore[arg-type]
            if s.chan is not None:
                continue  # a synchronous channel end nobody meets
            if not all(evaluate(g, self.env, values) for g in s.guard):
                continue
            if s.target.size > lim:
                raise NotExpanded(self._too_large())
            if s.prio and not prio:
                prio, out = True, []
            elif prio and not s.prio:
                continue
            new = list(values)
            for b in s.blocks:
                execute(b, self.env, new)
            if self.buffered:
                nb = dict(bufmap)
                if s.pop:
                    nb[s.pop[0]] = nb[s.pop[0]][1:]
                if s.push:
                    nb[s.push[0]] = nb[s.push[0]] + (s.push[1],)
                loc2: Hashable = (self.intern(s.target), tuple(nb[c] for c in self.buffered))
            else:
                loc2 = self.locate(s.target)
            out.append((s.label, (loc2, tuple(new))))
        return out


def build_system(model: Model, proc: Proc, *, compiled: bool | None = None, name: str = ""):
    """The system to explore for ``proc``: compiled where possible (``compiled=None``), or as asked.

    ``compiled=True`` insists on a :class:`TransitionSystem` (None if impossible);
    ``compiled=False`` always gives the term-level :class:`TermSystem`.

    >>> from gravitas_smt.csp import parse_model
    >>> m = parse_model("channel c 1; P() = c!1 -> c?x -> P(); Q() = a -> Q();")
    >>> from gravitas_smt.csp.ast import ProcCall
    >>> type(build_system(m, ProcCall("Q"))).__name__, type(build_system(m, ProcCall("P"))).__name__
    ('TransitionSystem', 'TermSystem')
    """
    sem = Semantics(model)
    if compiled is False:
        return TermSystem(sem, proc, name)
    ts = compile_system(sem, proc, name)
    if ts is not None or compiled:
        return ts
    return TermSystem(Semantics(model), proc, name)  # afresh: the terms the compilation interned are garbage

