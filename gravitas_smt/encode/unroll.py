"""Bounded unrolling of a :class:`~gravitas_smt.ts.system.TransitionSystem` into Z3.

Bounded model checking from pure functions (STYLE.md 12): ``init()`` is the
constraint on step 0, ``trans(k)`` the step ``k -> k+1``, ``prop(expr, k)`` a
lang expression at step ``k``. Every per-step term comes from one pool keyed
by ``(name, step)`` and :meth:`Unrolling.decode` turns a model back into the
chosen edges, the event trace and the states.

Per step ``k`` there are: ``loc@k`` (the control location, an Int), the
choice of the edge taken from step ``k`` to ``k+1``, and one term per
element of every variable some edge writes. Variables no edge writes are the
constants of their initial values, not variables (and arrays among them are
read like constant tables).

Encoding choices (constructor options, or :func:`encoding` for unrollings
that other modules build): ``choice`` (``int``, the default: ``edge@k`` an
Int in ``-1..E-1``; ``onehot``: one Bool per edge and the stutter step),
``tables`` (how a read with a symbolic index is encoded, see
:class:`~.z3expr.Z3Encoder`) and ``build`` (``substitute``, the default: the
step ``0 -> 1`` of a template unrolling shared per system and options,
renamed to step ``k``; ``encode``: every step built again). The formulas of
both builds are identical term for term (tested); which choice pays, and
by how much, is measured by ``experiments/bench_unroll.py`` and recorded in
``docs/decisions/2026-12-13-unroll-encoding.md``.

The system may be a large-block system (:mod:`gravitas_smt.ts.blocks`): a
block edge runs its original edges in sequence, each guard in the state the
earlier updates left; :meth:`decode` gives the original events.

``edge@k == -1`` is the *stutter* ("done") step: nothing changes, and every
later step stutters too (symmetry breaking: an unused step stays unused), so
a goal asserted at the last step of a bound ``K`` covers every plan of length
at most ``K``.

An edge whose guard or update would go wrong in the interpreter (division by
zero, index out of bounds, a write outside ``{lo..hi}``) has a *fault*;
``trans`` excludes faulty steps (so decoded witnesses replay) and
:meth:`fault` exposes the condition so that a caller can ask whether the
model can go wrong within a bound.

>>> from gravitas_smt.lang.build import eq
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import Layout, VarDecl
>>> from gravitas_smt.lang.interp import Env
>>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
>>> lay = Layout([VarDecl("x", (0,), lo=0, hi=5)])
>>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
>>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "inc", update=inc),))
>>> u = Unrolling(ts)
>>> s = z3.Solver()
>>> s.add(u.init(), *u.trans(0), *u.trans(1), *u.trans(2), u.prop(eq(Name("x"), 2), 3))
>>> s.check() == z3.sat
True
>>> d = u.decode(s.model(), 3)
>>> d.trace, d.states[-1]
(('inc', 'inc'), (0, (2,)))
"""

from __future__ import annotations

import inspect
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import z3

from .. import budget
from ..errors import OptionError
from ..lang.ast import Expr, Stmt
from ..lang.ast import Value as LangValue
from ..lang.subst import written_names as _written_names
from ..ts.blocks import BlockSystem, base_system
from ..ts.system import State, TransitionSystem
from .z3expr import TABLE_MODES, SymState, Z3Encoder, as_bool, value_term

#: the value of ``edge@k`` for a stutter ("done") step
STUTTER = -1
#: how the edge of a step is chosen (see the module docstring)
CHOICES = ("int", "onehot")


#: how the steps are built (see the module docstring)
BUILDS = ("encode", "substitute")
#: how a step's next state is tied to the chosen edge (see the module docstring)
FRAMES = ("implies", "ite")


@dataclass(frozen=True, slots=True)
class Encoding:
    """The encoding choices an :class:`Unrolling` takes when its constructor is not told."""

    choice: str = "int"
    tables: str = "ite"
    build: str = "substitute"
    frame: str = "implies"


#: template unrollings by (id(system), stutter, choice, tables); the system is kept to check the id
_TEMPLATES: dict[tuple, tuple[TransitionSystem, Unrolling]] = {}
_TEMPLATE_CACHE = 8


_ENCODING: ContextVar[Encoding] = ContextVar("gravitas_unroll_encoding", default=Encoding())  # noqa: B039 (frozen)


@contextmanager
def encoding(choice: str | None = None, tables: str | None = None, build: str | None = None,
             frame: str | None = None) -> Iterator[Encoding]:
    """Within the block, every :class:`Unrolling` built without options uses these choices.

    For benchmarks and tests that reach the unrolling through other modules
    (bmc, the goals checker, k-induction, the completeness bounds).

    >>> with encoding(choice="onehot") as e:
    ...     e.choice, e.tables, e.build
    ('onehot', 'ite', 'substitute')
    """
    cur = _ENCODING.get()
    new = Encoding(
        cur.choice if choice is None else choice,
        cur.tables if tables is None else tables,
        cur.build if build is None else build,
        cur.frame if frame is None else frame,
    )
    if new.choice not in CHOICES:
        raise OptionError(f"choice must be one of {', '.join(CHOICES)}, not {new.choice!r}")
    if new.tables not in TABLE_MODES:
        raise OptionError(f"tables must be one of {', '.join(TABLE_MODES)}, not {new.tables!r}")
    if new.build not in BUILDS:
        raise OptionError(f"build must be one of {', '.join(BUILDS)}, not {new.build!r}")
    if new.frame not in FRAMES:
        raise OptionError(f"frame must be one of {', '.join(FRAMES)}, not {new.frame!r}")
    token = _ENCODING.set(new)
    try:
        yield new
    finally:
        _ENCODING.reset(token)


@dataclass(frozen=True, slots=True)
class Decoded:
    """A model of the unrolling read back: edges taken, their events, every state on the way."""

    edges: tuple[int, ...]
    trace: tuple[str, ...]
    states: tuple[State, ...]


def written_names(stmt: Stmt, out: set[str] | None = None) -> set[str]:
    """The variables a statement may assign (:func:`gravitas_smt.lang.subst.written_names`), added to ``out``."""
    out = set() if out is None else out
    out.update(_written_names(stmt))
    return out


class Unrolling:
    """The BMC unrolling of one transition system; terms are created lazily per step.

    ``stutter=False`` drops the stutter step (every step fires an edge), which
    k-induction and loop-free-path checks use.
    """

    def __init__(
        self,
        system: TransitionSystem,
        *,
        stutter: bool = True,
        prefix: str = "",
        choice: str | None = None,
        tables: str | None = None,
        build: str | None = None,
        frame: str | None = None,
    ) -> None:
        default = _ENCODING.get()
        choice = default.choice if choice is None else choice
        if choice not in CHOICES:
            raise OptionError(f"choice must be one of {', '.join(CHOICES)}, not {choice!r}")
        self.system = system
        self.layout = system.layout
        self.choice = choice
        self.stutter = stutter
        self.prefix = prefix
        written: set[str] = set()
        for e in base_system(system).edges:
            written_names(e.update, written)
        #: names of the variables that some edge writes (the rest are constants)
        self.written = tuple(d.name for d in self.layout.decls if d.name in written)
        self._init_values = system.initial()[1]
        frozen = {
            d.name: self._init_values[self.layout[d.name].offset : self.layout[d.name].offset + d.size]
            for d in self.layout.decls
            if d.shape and d.name not in written
        }
        self.tables = default.tables if tables is None else tables
        self.build = default.build if build is None else build
        if self.build not in BUILDS:
            raise OptionError(f"build must be one of {', '.join(BUILDS)}, not {self.build!r}")
        self.frame = default.frame if frame is None else frame
        if self.frame not in FRAMES:
            raise OptionError(f"frame must be one of {', '.join(FRAMES)}, not {self.frame!r}")
        self.enc = Z3Encoder(system.env, self.tables, frozen)
        self.pool: dict[tuple[str, int], z3.ExprRef] = {}
        self._edge_terms: dict[int, z3.ExprRef] = {}
        self._states: dict[int, SymState] = {}
        self._steps: dict[int, tuple[list, z3.BoolRef, z3.BoolRef]] = {}
        self._effects: dict[int, list[dict[str, list]]] = {}  # step -> per edge, the written cells after it
        self._block_exclusions: list = []
        self._template: Unrolling | None = None
        self._props: dict[Expr, z3.ExprRef] = {}
        self._renamings: dict[int, _Renaming] = {}

    # ------------------------------------------------------------ the pool
    def term(self, name: str, step: int, is_bool: bool = False) -> z3.ExprRef:
        """The pooled Z3 constant for ``(name, step)``; named ``name@step``."""
        key = (name, step)
        t = self.pool.get(key)
        if t is None:
            full = f"{self.prefix}{name}@{step}"
            t = z3.Bool(full) if is_bool else z3.Int(full)
            self.pool[key] = t
        return t

    def loc(self, k: int) -> z3.ArithRef:
        """The control location at step ``k``."""
        return self.term("@loc", k)  # type: ignore[return-value]

    def edge(self, k: int) -> z3.ArithRef:
        """The edge taken from step ``k`` to ``k+1`` (``STUTTER`` for none), as an Int term.

        With ``choice="onehot"`` this is a term over the step's Booleans
        (``If(@e0@k, 0, If(@e1@k, 1, ... -1))``), so ``edge(k) == i`` still
        means "edge ``i`` is taken"; :meth:`takes` gives that Boolean directly.
        Raises :class:`~gravitas_smt.budget.LimitReached` when the run's time is up (:func:`_on_time`).
        """
        _on_time()
        return self._edge(k)

    def _edge(self, k: int) -> z3.ArithRef:
        if self.choice == "int":
            return self.term("@edge", k)  # type: ignore[return-value]
        t = self._edge_terms.get(k)
        if t is None:
            bits = self._bits(k)
            t = z3.IntVal(STUTTER) if self.stutter else z3.IntVal(len(bits) - 1)
            for i in range(len(bits) - 2, -1, -1):
                t = z3.If(bits[i], i, t)
            self._edge_terms[k] = t
        return t  # type: ignore[return-value]

    def takes(self, k: int, i: int) -> z3.BoolRef:
        """Step ``k`` takes edge ``i`` (``i == STUTTER``: the step stutters)."""
        if self.choice == "int":
            return self.edge(k) == i
        _on_time()
        return self._bits(k)[i]

    def _bits(self, k: int) -> list[z3.BoolRef]:
        """One-hot choice of step ``k``: one Bool per edge, then the stutter Bool (if any)."""
        n = len(self.system.edges)
        bits = [self.term(f"@e{i}", k, True) for i in range(n)]
        if self.stutter:
            bits.append(self.term("@stutter", k, True))
        return bits  # type: ignore[return-value]

    def fired(self, k: int) -> z3.BoolRef:
        """True when step ``k`` takes a real edge."""
        if self.choice == "int":
            return self.edge(k) != STUTTER
        return z3.Not(self._bits(k)[-1]) if self.stutter else z3.BoolVal(True)

    def state(self, k: int) -> SymState:
        """The variables at step ``k`` (constants for never-written ones)."""
        st = self._states.get(k)
        if st is None:
            vals: dict[str, list] = {}
            for d in self.layout.decls:
                slot = self.layout[d.name]
                if d.name in self.written:
                    if d.shape:
                        vals[d.name] = [
                            self.term(f"{d.name}[{i}]", k, d.is_bool) for i in range(d.size)
                        ]
                    else:
                        vals[d.name] = [self.term(d.name, k, d.is_bool)]
                else:
                    vals[d.name] = [
                        value_term(self._init_values[slot.offset + i]) for i in range(d.size)
                    ]
            st = SymState(vals)
            self._states[k] = st
        return st

    def var(self, name: str, k: int, index: int = 0) -> z3.ExprRef:
        """Element ``index`` (flat, row-major) of variable ``name`` at step ``k``."""
        return self.state(k).vals[name][index]

    # ------------------------------------------------------------ constraints
    def ranges(self, k: int) -> list[z3.BoolRef]:
        """Declared ranges of the written variables at step ``k`` (redundant for reachable states)."""
        out: list[z3.BoolRef] = [self.loc(k) >= 0, self.loc(k) < len(self.system.locations)]
        for name in self.written:
            d = self.layout[name].decl
            if d.is_bool:
                continue
            for t in self.state(k).vals[name]:
                if d.lo is not None:
                    out.append(t >= d.lo)
                if d.hi is not None:
                    out.append(t <= d.hi)
        return out

    def init(self) -> z3.BoolRef:
        """Step 0 is the initial state."""
        loc0, values = self.system.initial()
        parts = [self.loc(0) == loc0]
        st = self.state(0)
        for name in self.written:
            off = self.layout[name].offset
            for i, t in enumerate(st.vals[name]):
                parts.append(t == value_term(values[off + i]))
        return z3.And(parts)

    def _step(self, k: int) -> tuple[list, z3.BoolRef, z3.BoolRef]:
        """The step's constraints, its excluded faults and its detected faults (the same off large blocks).

        A time limit met while the step is built (the encoder's own ticks among them) names the stage that
        asked for it (:func:`_stage`), not the encoder."""
        cached = self._steps.get(k)
        if cached is not None:
            return cached
        try:
            return self._build_step(k)
        except budget.LimitReached as exc:
            if exc.where is None or exc.where.startswith(("encoding the step relation for ", "running ")):
                raise
            where = _stage(True)
            raise budget.LimitReached(exc.reason.replace(exc.where, where), where) from None

    def _build_step(self, k: int) -> tuple[list, z3.BoolRef, z3.BoolRef]:
        if self.build == "substitute":
            tpl = self._template_unrolling()
            cons0, fault0, detect0 = tpl._step(0)
            rename = self._renaming(tpl, k)
            cons = rename.each(cons0)
            fault = fault0 if z3.is_false(fault0) else rename(fault0)
            detect = fault if detect0 is fault0 else rename(detect0)
            if self.stutter and k > 0:
                cons.append(z3.Implies(self.takes(k - 1, STUTTER), self.takes(k, STUTTER)))
            self._steps[k] = (cons, fault, detect)
            return cons, fault, detect
        pre, post = self.state(k), self.state(k + 1)
        sys = self.system
        nxt = self.loc(k + 1)
        if self.choice == "int":
            choose = self.edge(k)
            cons: list[z3.BoolRef] = [
                choose >= (STUTTER if self.stutter else 0),
                choose < len(sys.edges),
            ]
        else:
            bits = self._bits(k)
            # exactly one: at least one, and Z3's cardinality constraint for at most one
            cons = [z3.Or(bits)] + ([z3.AtMost(*bits, 1)] if len(bits) > 1 else [])
        faults: list[z3.BoolRef] = []
        if isinstance(sys, BlockSystem):
            cons += self._block_steps(k, pre, post, faults)
            _on_time()
            detect = _mk(z3.Z3_mk_or, faults) if faults else z3.BoolVal(False)
            excl = self._block_exclusions
            exclude = _mk(z3.Z3_mk_or, excl) if excl else z3.BoolVal(False)
            self._block_exclusions = []
            self._steps[k] = (self._stutter_cons(k, cons, pre, post), exclude, detect)
            return self._steps[k]
        moves: list = []
        effects: list = []
        self._effects[k] = effects
        # one term per distinct guard and one state per distinct update (all read the step's own state)
        reads: dict[object, tuple[z3.BoolRef, z3.BoolRef | None]] = {}
        runs: dict[object, SymState] = {}
        states = _States(self.written)
        ends: dict[tuple, tuple[list, SymState, int]] = {}
        shared = self.frame != "ite" and self._shares_frames(len(sys.edges), pre)
        for i, e in enumerate(sys.edges):
            hit = reads.get(_node_key(e.guard))
            if hit is None:
                g_state = pre.copy()
                hit = reads[_node_key(e.guard)] = (as_bool(self.enc.expr(e.guard, g_state)),
                                        g_state.fault() if g_state.faults else None)
            guard, gfault = hit
            after = runs.get(_node_key(e.update))
            if after is None:
                after = runs[_node_key(e.update)] = self.enc.block(e.update, pre)
            effects.append(after.vals)
            fire = self.takes(k, i)
            if self.frame == "ite":
                cons.append(z3.Implies(fire, z3.And(self.loc(k) == e.src, guard)))
                moves.append((fire, e.dst, after))
            elif shared:
                cons.append(_mk(z3.Z3_mk_implies, [fire, _mk(z3.Z3_mk_and, [self.loc(k) == e.src, guard])]))
                ends.setdefault((e.dst, states.key(after)), ([], after, e.dst))[0].append(fire)
            else:
                frame = [
                    post.vals[n][j] == t for n in self.written for j, t in enumerate(after.vals[n])
                ]
                cons.append(z3.Implies(fire, z3.And(self.loc(k) == e.src, guard, nxt == e.dst, *frame)))
            if gfault is not None:
                # every guard of the current location is evaluated, as the explicit engine does
                # when it expands the state, whichever edge is then taken
                faults.append(z3.And(self.loc(k) == e.src, gfault))
            if after.faults:
                faults.append(z3.And(fire, guard, after.fault()))
        cons += self._shared_frames(k, post, ends)
        if moves:
            cons += self._ite_frame(k, pre, post, moves)
        cons = self._stutter_cons(k, cons, pre, post)
        fault = z3.Or(faults) if faults else z3.BoolVal(False)
        self._steps[k] = (cons, fault, fault)
        return cons, fault, fault

    def _stutter_cons(self, k: int, cons: list, pre: SymState, post: SymState) -> list:
        if self.stutter:
            same = [post.vals[n][j] == t for n in self.written for j, t in enumerate(pre.vals[n])]
            cons.append(z3.Implies(self.takes(k, STUTTER), z3.And(self.loc(k + 1) == self.loc(k), *same)))
            if k > 0:
                cons.append(z3.Implies(self.takes(k - 1, STUTTER), self.takes(k, STUTTER)))
        return cons

    def _block_steps(self, k: int, pre: SymState, post: SymState, detect: list) -> list:
        """The block edges of step ``k`` (see :mod:`gravitas_smt.ts.blocks`), their faults into ``detect``.

        A prefix of original edges from one location is run once and shared by
        every block that starts with it. ``detect`` gets the fault of every
        prefix (the state where the original meets it is reachable whenever the
        prefix's guards hold); ``self._block_exclusions`` the faults of
        evaluating the guards at ``loc@k`` and those of each block's chain under
        its choice, as the original excludes each step it would take.

        The terms are built once each: a compiled CSP# process repeats the same
        guards and updates at many locations, and Z3 shares equal terms, so a
        state is known by the terms of its written variables (:class:`_States`)
        and a guard is encoded once per state, an update run once per state, the
        guards of a location evaluated once per state (their faults as one
        disjunction). On a system of many blocks (:data:`SHARED_FRAMES`) the
        blocks that end at the same location in the same state share one frame:
        ``fire_i -> cond_i`` per block and ``(fire_a | fire_b | ...) -> frame``
        per shared end, the same relation.
        """
        sys: BlockSystem = self.system  # type: ignore[assignment]
        base = sys.original
        enc = self.enc
        loc, nxt = self.loc(k), self.loc(k + 1)
        states = _States(self.written)
        reads: dict[tuple, tuple[z3.BoolRef, list]] = {}  # (guard, state) -> its term, its fault conditions
        guard_sets: dict[tuple, tuple[dict[int, z3.BoolRef], z3.BoolRef | None]] = {}  # (location, state) -> ...
        steps: dict[tuple, tuple[SymState, z3.BoolRef | None]] = {}  # (update, state) -> after, its fault
        # prefix (original edge indices) -> (state after it, its guards, the faults on the way)
        runs: dict[tuple[int, ...], tuple[SymState, list, list]] = {}
        prefixes: dict[tuple, dict[int, z3.BoolRef]] = {}  # (src, prefix) -> the guard terms at its end
        fault_of: dict[tuple, z3.BoolRef] = {}  # (src, prefix) -> the fault of its end's guards, when they have one
        state_level: list = []  # faults of evaluating the guards of the step's own location
        at: dict[int, z3.BoolRef] = {}

        def guards_of(loc_i: int, st: SymState) -> tuple[dict[int, z3.BoolRef], z3.BoolRef | None]:
            """Every guard of ``loc_i`` in ``st`` (the explicit engine evaluates them all) and their faults."""
            skey = states.key(st)
            hit = guard_sets.get((loc_i, skey))
            if hit is None:
                terms: dict[int, z3.BoolRef] = {}
                fs: list = []
                for j in base.out[loc_i]:
                    g = base.edges[j].guard
                    one = reads.get((_node_key(g), skey))
                    if one is None:
                        g_state = SymState(st.vals)
                        one = (as_bool(enc.expr(g, g_state)), [c for c, _ in g_state.faults])
                        reads[(_node_key(g), skey)] = one
                    terms[j] = one[0]
                    fs.extend(one[1])
                hit = guard_sets[(loc_i, skey)] = (terms, _mk(z3.Z3_mk_or, fs) if fs else None)
            return hit

        def step(update: Stmt, st: SymState) -> tuple[SymState, z3.BoolRef | None]:
            key = (_node_key(update), states.key(st))
            hit = steps.get(key)
            if hit is None:
                after = enc.block(update, SymState(st.vals))
                hit = steps[key] = (SymState(after.vals), after.fault() if after.faults else None)
            return hit

        def run(parts: tuple[int, ...], src: int) -> tuple[SymState, list, list]:
            # the prefixes not run yet, shortest first: a loop, as a recursive closure refers to itself, a cycle
            # that keeps the step's Z3 terms until the collector runs (and Z3 reuses a freed term's id)
            m = len(parts)
            while m and parts[:m] not in runs:
                m -= 1
            for j in range(m + 1, len(parts) + 1):
                runs[parts[:j]] = one_more(parts[:j], src)
            return runs[parts]

        def one_more(parts: tuple[int, ...], src: int) -> tuple[SymState, list, list]:
            """The run of ``parts``, its prefix's already run."""
            if len(parts) == 1:
                here = at.get(src)
                if here is None:
                    here = at[src] = loc == src
                st0, cond0, own0 = pre, [here], []
            else:
                st0, cond0, own0 = runs[parts[:-1]]
            e = base.edges[parts[-1]]
            key = (src, parts[:-1])
            terms = prefixes.get(key)
            own = own0
            if terms is None:
                terms, gf = guards_of(e.src, st0)
                prefixes[key] = terms
                if gf is not None:
                    f = _mk(z3.Z3_mk_and, [*cond0, gf])
                    detect.append(f)
                    if not key[1]:
                        state_level.append(f)
                    own = own + [f]
                    fault_of[key] = f
            elif key in fault_of:
                own = own + [fault_of[key]]
            after, uf = step(e.update, st0)
            cond = cond0 + [terms[parts[-1]]]
            if uf is not None:
                f = _mk(z3.Z3_mk_and, [*cond, uf])
                detect.append(f)
                own = own + [f]
            return after, cond, own

        cons: list = []
        self._block_exclusions = state_level
        moves: list = []
        shared = self.frame != "ite" and self._shares_frames(len(sys.edges), pre)
        ends: dict[tuple, tuple[list, SymState, int]] = {}
        effects: list = []
        self._effects[k] = effects
        for i, b in enumerate(sys.edges):
            st, cond, own = run(b.parts, b.src)
            effects.append(st.vals)
            fire = self.takes(k, i)
            if self.frame == "ite":
                cons.append(z3.Implies(fire, z3.And(*cond)))
                moves.append((fire, b.dst, st))
            elif shared:
                cons.append(_mk(z3.Z3_mk_implies, [fire, _mk(z3.Z3_mk_and, cond)]))
                end = ends.setdefault((b.dst, states.key(st)), ([], st, b.dst))
                end[0].append(fire)
            else:
                frame = [post.vals[n][j] == t for n in self.written for j, t in enumerate(st.vals[n])]
                cons.append(_mk(z3.Z3_mk_implies, [fire, _mk(z3.Z3_mk_and, [*cond, nxt == b.dst, *frame])]))
            if own:
                self._block_exclusions.append(_mk(z3.Z3_mk_and, [fire, _mk(z3.Z3_mk_or, own)]))
        cons += self._shared_frames(k, post, ends)
        if moves:
            cons += self._ite_frame(k, pre, post, moves)
        return cons

    def _shares_frames(self, edges: int, pre: SymState) -> bool:
        """Whether a step of ``edges`` edges shares one frame among the edges that end alike (:data:`SHARED_FRAMES`)."""
        return edges * (1 + sum(len(pre.vals[n]) for n in self.written)) >= SHARED_FRAMES

    def _shared_frames(self, k: int, post: SymState, ends: dict) -> list:
        """``(fire_a | fire_b | ...) -> loc@k+1 == dst & frame`` for each end ``(dst, state)`` of ``ends``
        (its value: the edges' choices, the state, ``dst``); each equation of a cell built once."""
        nxt = self.loc(k + 1)
        posts = [t for n in self.written for t in post.vals[n]]
        equal: dict[tuple, z3.BoolRef] = {}  # (cell, term) -> post's cell equals it
        out = []
        for fires, st, dst in ends.values():
            _on_time()
            frame = [nxt == dst]
            for c, t in enumerate(v for n in self.written for v in st.vals[n]):
                key = (c, _ptr(t))
                eq = equal.get(key)
                if eq is None:
                    eq = equal[key] = posts[c] == t
                frame.append(eq)
            who = fires[0] if len(fires) == 1 else _mk(z3.Z3_mk_or, fires)
            out.append(_mk(z3.Z3_mk_implies, [who, _mk(z3.Z3_mk_and, frame)]))
        return out

    def _ite_frame(self, k: int, pre: SymState, post: SymState, moves: list) -> list:
        """``frame="ite"``: each next-step term as one ``If`` chain over the edges that change it.

        ``moves`` holds ``(fire, dst, state after the edge)`` per edge; a term no
        firing edge changes (the stutter step among them) keeps its value.
        """
        nxt_loc: z3.ExprRef = self.loc(k)
        for fire, dst, _ in reversed(moves):
            nxt_loc = z3.If(fire, dst, nxt_loc)
        out = [self.loc(k + 1) == nxt_loc]
        for n in self.written:
            for j, old in enumerate(pre.vals[n]):
                term = old
                for fire, _, st in reversed(moves):
                    new = st.vals[n][j]
                    if not new.eq(old):
                        term = z3.If(fire, new, term)
                out.append(post.vals[n][j] == term)
        return out

    def trans(self, k: int, *, exclude_faults: bool = True) -> list[z3.BoolRef]:
        """Constraints of the step ``k -> k+1``.

        With ``exclude_faults`` (the default) a faulty step is excluded and the
        declared ranges of step ``k+1`` are added (they then hold anyway and
        help the solver); without it, neither, so that a fault stays visible.
        Raises :class:`~gravitas_smt.budget.LimitReached` when the run's time is up (:func:`_on_time`).
        """
        _on_time()
        cons, fault, _ = self._step(k)
        if not exclude_faults:
            return list(cons)
        out = list(cons) + self.ranges(k + 1)
        if not z3.is_false(fault):
            out.append(z3.Not(fault))
        return out

    def effects(self, k: int) -> list[dict[str, list]]:
        """Per edge ``i``, the cells after it fires at step ``k``: terms over the state at ``k`` (``state(k).vals``'s
        shape), the ones ``trans(k)`` ties step ``k + 1`` to when edge ``i`` is taken.

        Edges that leave the state alike share one dict (a compiled CSP# process repeats the same updates at
        many locations), so a caller can group them by ``id``. Built with the step (:meth:`trans`).
        """
        self._step(k)
        hit = self._effects.get(k)
        if hit is None:  # build="substitute": the template's, renamed once per distinct dict
            tpl = self._template_unrolling()
            rename = self._renaming(tpl, k)
            done: dict[int, dict[str, list]] = {}
            hit = []
            for vals in tpl.effects(0):
                mine = done.get(id(vals))
                if mine is None:
                    mine = done[id(vals)] = {n: [rename(t) for t in ts] for n, ts in vals.items()}
                hit.append(mine)
            self._effects[k] = hit
        return hit

    def fault(self, k: int) -> z3.BoolRef:
        """The step ``k -> k+1`` takes an edge whose guard or update goes wrong.

        On a large-block system: some prefix of a block from the state at ``k``
        goes wrong (the original would meet that fault whichever block is taken).
        """
        return self._step(k)[2]

    def prop(self, expr: Expr, k: int) -> z3.ExprRef:
        """``expr`` at step ``k``, as a Z3 Bool or Int term."""
        if self.build == "substitute":
            tpl = self._template_unrolling()
            t0 = tpl._props.get(expr)
            if t0 is None:
                t0 = tpl._props[expr] = tpl.enc.expr(expr, tpl.state(0).copy())
            return self._renaming(tpl, k)(t0)
        return self.enc.expr(expr, self.state(k).copy())

    # ------------------------------------------------------------ build="substitute"
    def _template_unrolling(self) -> Unrolling:
        """The unrolling whose step 0 -> 1 every step of this one renames (shared per system and options)."""
        if self._template is None:
            key = (id(self.system), self.stutter, self.choice, self.tables, self.frame)
            hit = _TEMPLATES.get(key)
            if hit is None or hit[0] is not self.system:
                tpl = Unrolling(
                    self.system, stutter=self.stutter, prefix="@tpl:", choice=self.choice,
                    tables=self.tables, build="encode", frame=self.frame,
                )
                hit = (self.system, tpl)
                _TEMPLATES[key] = hit
                while len(_TEMPLATES) > _TEMPLATE_CACHE:
                    _TEMPLATES.pop(next(iter(_TEMPLATES)))
            self._template = hit[1]
        return self._template

    def _renaming(self, tpl: Unrolling, k: int) -> _Renaming:
        """The template's constants of steps 0 and 1 renamed to this unrolling's of ``k`` and ``k + 1``."""
        r = self._renamings.get(k)
        if r is None or r.n != len(tpl.pool):  # the template's pool grows only while its step 0 is built
            pairs = [(t, self.term(name, k + j, z3.is_bool(t))) for (name, j), t in tpl.pool.items()]
            r = self._renamings[k] = _Renaming(pairs)
        return r

    def at(self, location: int, k: int) -> z3.BoolRef:
        """The control location at step ``k`` is ``location``."""
        return self.loc(k) == location

    # ------------------------------------------------------------ back
    def decode(self, model: z3.ModelRef, k: int) -> Decoded:
        """The path of ``model`` over steps ``0..k``, stopping at the first stutter."""
        edges: list[int] = []
        trace: list[str] = []
        states = [self._read_state(model, 0)]
        for j in range(k):
            e = model.eval(self._edge(j), model_completion=True).as_long()
            if e == STUTTER:
                break
            edges.append(e)
            trace.extend(self.system.edges[e].trace)
            states.append(self._read_state(model, j + 1))
        return Decoded(tuple(edges), tuple(trace), tuple(states))

    def _read_state(self, model: z3.ModelRef, k: int) -> State:
        values: list[LangValue] = list(self._init_values)
        st = self.state(k)
        for name in self.written:
            off = self.layout[name].offset
            for i, t in enumerate(st.vals[name]):
                v = model.eval(t, model_completion=True)
                values[off + i] = z3.is_true(v) if z3.is_bool(v) else v.as_long()
        return (model.eval(self.loc(k), model_completion=True).as_long(), tuple(values))


def _on_time() -> None:
    """Raise :class:`~gravitas_smt.budget.LimitReached` when the open budget's time is up.

    The step relation of a large system makes every query over it slow, and the stages that ask one per
    edge or per measure (the bounds, the potential) loop over :meth:`Unrolling.edge` and
    :meth:`Unrolling.trans`: checked there, such a loop stops at the run's limit, naming the function
    outside this module that was running (a witness is decoded without the check).
    """
    left = budget.remaining()
    if left is None or left > 0:
        return
    budget.tick(_stage(False), every=1)


def _stage(building: bool) -> str:
    """What the run is doing, for a time limit met in this module: "running F over the unrolled step
    relation", or "encoding the step relation for F" while a step is built (``building``, or a ``_step`` on
    the stack), F the public function outside this module that asked."""
    frame = inspect.currentframe()
    while frame is not None and frame.f_globals.get("__name__") == __name__:
        building |= frame.f_code.co_name == "_step"
        frame = frame.f_back
    while frame is not None and frame.f_back is not None and frame.f_code.co_name.startswith("_"):
        frame = frame.f_back  # the public function of the stage: ranking_bound, not its helper
    where = "the caller" if frame is None else (
        f"{frame.f_globals.get('__name__', '?').removeprefix('gravitas_smt.')}.{frame.f_code.co_name}")
    return (("encoding the step relation for " if building else "running ") + where
            + ("" if building else " over the unrolled step relation"))


#: blocks times written cells (a step's frame equations, one per block and cell) from which the blocks that end
#: in the same state share one frame (:meth:`Unrolling._block_steps`)
SHARED_FRAMES = 200_000


class _States:
    """A key per symbolic state: the Z3 terms of its written cells (equal keys, equal states: Z3 shares equal terms).

    Computed once per ``vals`` dict (kept alive here, so that its id is not reused).
    """

    def __init__(self, written: tuple[str, ...]) -> None:
        self.written = written
        self._keys: dict[int, tuple] = {}
        self._alive: list = []

    def key(self, st: SymState) -> tuple:
        hit = self._keys.get(id(st.vals))
        if hit is None:
            hit = self._keys[id(st.vals)] = tuple(_ptr(t) for n in self.written for t in st.vals[n])
            self._alive.append(st.vals)
        return hit


def _node_key(node) -> object:
    """``node`` (a guard or an update) as a key: itself, equal to an equal one, or its id if it cannot be hashed."""
    try:
        hash(node)
    except TypeError:
        return ("id", id(node))
    return node


def _ptr(t: z3.ExprRef) -> int:
    """The address of ``t``'s AST: the same for equal terms while one of them lives (Z3 shares equal terms)."""
    return t.as_ast().value


def _mk(make, args: list) -> z3.BoolRef:
    """``make`` (``z3.Z3_mk_and``, ``Z3_mk_or`` or, of two, ``Z3_mk_implies``) over Bool terms: the term
    ``z3.And(*args)`` etc. builds, without the Python wrapper's checks of every argument (the step of a large
    system builds hundreds of thousands)."""
    ctx = args[0].ctx
    if make is z3.Z3_mk_implies:
        return z3.BoolRef(make(ctx.ref(), args[0].as_ast(), args[1].as_ast()), ctx)
    arr = (z3.Ast * len(args))(*(a.as_ast() for a in args))
    return z3.BoolRef(make(ctx.ref(), len(args), arr), ctx)


class _Renaming:
    """``z3.substitute`` with its pairs converted once (the Python wrapper checks every pair per call)."""

    __slots__ = ("n", "frm", "to", "keep")

    def __init__(self, pairs: list[tuple[z3.ExprRef, z3.ExprRef]]) -> None:
        self.n = len(pairs)
        self.frm = (z3.Ast * self.n)(*(a.as_ast() for a, _ in pairs))
        self.to = (z3.Ast * self.n)(*(b.as_ast() for _, b in pairs))
        self.keep = pairs  # the Python objects own the references the arrays point to

    def __call__(self, e: z3.ExprRef) -> z3.ExprRef:
        ctx = e.ctx
        return z3.z3._to_expr_ref(z3.Z3_substitute(ctx.ref(), e.as_ast(), self.n, self.frm, self.to), ctx)

    def each(self, terms: list[z3.BoolRef]) -> list[z3.BoolRef]:
        """Every one of ``terms`` renamed, in one substitution of their conjunction: Z3 then renames a
        subterm they share once, not once per term (a step of 60,000 blocks shares its states' terms)."""
        if len(terms) < 2:
            return [self(t) for t in terms]
        both = self(_mk(z3.Z3_mk_and, terms))
        if not z3.is_and(both) or both.num_args() != len(terms):  # not kept apart: one at a time
            return [self(t) for t in terms]
        out = []
        for i in range(len(terms)):
            if not i % 4096:
                _on_time()
            out.append(both.arg(i))
        return out
