"""Window dominance: consecutive steps that another order of the same steps does at least as well.

Generic over a list of :class:`Step` (``src --guard / effect--> dst`` between the states of a
finite control automaton, over the data cells of a layout): the task automaton's edges
(:func:`task_steps`), later the large-block system's block edges. The answer is a set of
:class:`Forbidden` windows, each "steps ``W = (w_1..w_n)`` at ``j..j+n-1`` while the discrete
cells at ``j`` take the values of ``cube``"; any bounded unrolling may exclude them
(:func:`forbidden_literals` gives them encoder-neutrally as step/cell literals).

**Cells.** The written cells are split into *resources* ``R`` (the caller's resource names and
the objective Λ; more is better) and *discrete* cells ``D`` (the rest). ``u ⪰ u'`` means: equal
on ``D``, ``>=`` on ``R``, and ``Λ(u) - Λ(u') >= 0``.

**Soundness.** The analysis first proves, with one Z3 query per distinct step, that every step
is *monotone*: from ``u ⪰ u'`` with the step enabled (and not faulting, in range) at ``u'``,
it is enabled, fault-free and in range at ``u``, its successors satisfy ``after(u) ⪰
after(u')``, and the Λ gap does not shrink; and that the goal holds at ``u`` where it holds at
``u'``. Any failure (or an undecided query) means no pruning at all. Then an alternative
``A`` (another chain of steps with the same actions, from ``W``'s first control state to its
last) *dominates* ``W`` at a discrete valuation ``σ`` of the window's start when, for every
resource start value where ``W`` is enabled, ``A`` is enabled (its prefix needs are no
larger, checked on exact per-valuation affine summaries), fault-free and in range, and ends in
a state ``⪰`` ``W``'s end; and strictly better in the order "higher Λ, then the step-index
sequence lexicographically smaller": ``Λ_A > Λ_W`` (the gap is then carried to the plan's
end by monotonicity), or ``A <lex W``. Take, among the best plans of an unrolling, the first
in that order (plans are finitely many: it exists). If it contained a forbidden window,
replacing ``W`` by ``A`` keeps the same control states after the window, so the rest runs
from a ``⪰`` state: by monotonicity it stays enabled and reaches the goal with no less Λ; the
result is a plan of the same length that comes strictly earlier in the order: contradiction.
So the first best plan survives every forbidden window together, and the optimum is unchanged.
Everything the analysis cannot read exactly (a term not of the affine shapes below, an
unbounded discrete cell, more than ``cap`` valuations) forbids nothing.

**Cost.** A step's effect on resources, given the discrete cells it reads, is read off its Z3
translation (:mod:`.z3expr`, the same terms the encodings use) with the discrete cells
concrete: guards become ``r >= c`` atoms (prefix needs), resources ``r + c`` or a reset ``c``.
Windows are enumerated depth first over the automaton, branching only on the discrete cells a
step reads, so a chain whose discrete guards fail is pruned at its first infeasible step.

>>> from gravitas_smt.lang.build import ge
>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> from gravitas_smt.lang.decl import VarDecl
>>> def go(c):  # each step costs c and sets "last"
...     eff = Block((Assign(Name("e"), "-=", Const(c)), Assign(Name("Lambda"), "-=", Const(c)),
...                  Assign(Name("last"), "=", Const(9))))
...     return eff
>>> steps = [Step(0, 0, ge(Name("e"), Const(1)), go(1), "a"), Step(0, 0, ge(Name("e"), Const(2)), go(2), "b")]
>>> vs = [VarDecl("e", (5,)), VarDecl("Lambda", (0,)), VarDecl("last", (0,), lo=0, hi=9)]
>>> d = window_dominance(steps, vs, {}, {}, Const(True), "Lambda", ["e"], sizes=(2,))
>>> d.sound, sorted(f.steps for f in d.forbidden)
(True, [(1, 0)])
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

import z3

from .. import budget
from ..deadline import NEVER, Deadline
from ..errors import GravitasError
from ..lang.ast import Expr, Stmt
from ..lang.decl import Layout, VarDecl
from ..lang.interp import Env
from .z3expr import SymState, Z3Encoder, as_bool, as_int, concrete, free_constants

#: most discrete valuations examined per window (more: the window is skipped)
CUBE_LIMIT = 4096
#: most windows examined (any subset of the forbidden windows is sound: the rest are kept)
WINDOW_LIMIT = 2000
#: Z3 time per monotonicity query (ms); undecided means no pruning
MONOTONE_MS = 5000
NEG = float("-inf")

Cell = tuple[str, int]


@dataclass(frozen=True, slots=True)
class Step:
    """One step of a control automaton: ``src --guard / effect--> dst``; ``action`` names what it does."""

    src: int
    dst: int
    guard: Expr
    effect: Stmt
    action: str


@dataclass(frozen=True, slots=True)
class Forbidden:
    """Steps ``steps`` in a row may be excluded where the discrete cells at the first take ``cube``.

    ``by`` is the alternative chain that dominates them there (for explanations and tests).
    """

    steps: tuple[int, ...]
    cube: tuple[tuple[Cell, object], ...]
    by: tuple[int, ...]


@dataclass(frozen=True)
class Dominance:
    """The analysis: ``sound`` (monotonicity proven) with its ``reason``, the forbidden windows, counts."""

    sound: bool
    reason: str
    forbidden: tuple[Forbidden, ...] = ()
    stats: dict = field(default_factory=dict)


class _Unknown(Exception):
    """A term the affine reading does not cover: nothing is concluded from it."""


@dataclass(slots=True)
class _Transfer:
    needs: dict[Cell, int]  # resource -> least value at the step's start
    d_after: dict[Cell, object]  # every discrete cell the step may write -> its value after
    r_after: dict[Cell, tuple[int, int]]  # resource -> (slope, offset): slope * before + offset


class _Sim:
    """A chain run from a discrete start: current discrete values, resources affine in their start."""

    __slots__ = ("d", "aff", "need", "trail")

    def __init__(self, d: dict, aff: dict, need: dict, trail: list) -> None:
        self.d, self.aff, self.need, self.trail = d, aff, need, trail

    def copy(self) -> _Sim:
        return _Sim(dict(self.d), dict(self.aff), dict(self.need), list(self.trail))


#: what an open budget's :class:`~gravitas_smt.budget.LimitReached` says the run was doing
ANALYSING = "analysing the steps for window dominance and step ranges"


class _Analysis:
    def __init__(self, steps: Sequence[Step], variables: Sequence[VarDecl], consts, funcs,
                 goal: Expr, objective: str | None, resources: Iterable[str]) -> None:
        self.steps = list(steps)
        self.decls = {d.name: d for d in variables}
        self.enc = Z3Encoder(Env(Layout(list(variables)), consts, funcs))
        self.goal = goal
        self.objective = objective
        self.var: dict[Cell, z3.ExprRef] = {}
        self.cell_of: dict[str, Cell] = {}
        for d in variables:
            for k in range(d.size):
                name = f"{d.name}[{k}]"
                v = z3.Bool(name) if d.is_bool else z3.Int(name)
                self.var[(d.name, k)] = v
                self.cell_of[name] = (d.name, k)
        # which cells the steps write, symbolically (a term that is not the cell itself)
        self.kinds: dict[tuple, int] = {}
        self.info: list[tuple] = []  # per kind: (guard term, after state, read cells, written cells)
        self.kind_of: list[int] = []
        written: set[Cell] = set()  # membership only: what is iterated (and so built in Z3) is in layout order
        full = self._state(self.var)
        for s in self.steps:
            key = (s.guard, s.effect)
            if key not in self.kinds:
                budget.tick(ANALYSING, every=8)  # each kind's terms: 0.3 s apiece on 30 pipeline segments
                g = as_bool(self.enc.expr(s.guard, full.copy()))
                after = self.enc.block(s.effect, full.copy())
                wr = tuple(c for c, v in self.var.items() if not self._term(after, c).eq(v))
                terms = [g, *(f for f, _ in after.faults), *(self._term(after, c) for c in wr)]
                rd = {self.cell_of[str(v)] for t in terms for v in free_constants(t)}
                self.kinds[key] = len(self.info)
                self.info.append((s.guard, s.effect, rd, wr))
                written.update(wr)
            self.kind_of.append(self.kinds[key])
        self.written = {c: None for c in self.var if c in written}  # ordered: the monotonicity query's terms
        rnames = set(resources) | ({objective} if objective else set())
        self.R = sorted(c for c in written if c[0] in rnames)
        self.D = sorted(c for c in written if c[0] not in rnames)
        self.lam = (objective, 0) if objective and (objective, 0) in written else None
        self.memo: dict[tuple, _Transfer | None | str] = {}

    # ---------------------------------------------------------------- helpers
    def _state(self, terms: dict[Cell, z3.ExprRef]) -> SymState:
        vals: dict[str, list] = {}
        for n, d in self.decls.items():
            vals[n] = [terms[(n, k)] for k in range(d.size)]
        return SymState(vals)

    @staticmethod
    def _term(st: SymState, c: Cell) -> z3.ExprRef:
        return st.vals[c[0]][c[1]]

    def _range(self, c: Cell, t) -> list:
        d = self.decls[c[0]]
        if d.is_bool:
            return []
        out = []
        if d.lo is not None:
            out.append(as_int(t) >= d.lo)
        if d.hi is not None:
            out.append(as_int(t) <= d.hi)
        return out

    def values(self, c: Cell) -> list | None:
        d = self.decls[c[0]]
        if d.is_bool:
            return [False, True]
        if d.lo is None or d.hi is None:
            return None
        return list(range(d.lo, d.hi + 1))

    # ---------------------------------------------------------------- monotonicity
    def monotone(self) -> str | None:
        """None when every step and the goal are monotone in the resources; else why not."""
        if not self.R:
            return "no resource cells"
        unwritten = {c: _value(self.decls[c[0]].init[c[1]]) for c in self.var if c not in self.written}
        better = dict(self.var)
        worse = dict(self.var)
        for c in self.R:
            worse[c] = z3.Int(f"{c[0]}[{c[1]}]'")
        for c, v in unwritten.items():
            better[c] = worse[c] = v
        ub, uw = self._state(better), self._state(worse)
        pre = [as_int(better[c]) >= as_int(worse[c]) for c in self.R]
        for c in self.written:
            pre += self._range(c, better[c]) + self._range(c, worse[c])
        if self.lam is not None:
            gap = as_int(better[self.lam]) - as_int(worse[self.lam])
        for k, (guard, effect, _, _) in enumerate(self.info):
            sb, sw = ub.copy(), uw.copy()  # the guard's own faults go into the effect's
            gb, gw = as_bool(self.enc.expr(guard, sb)), as_bool(self.enc.expr(guard, sw))
            ab, aw = self.enc.block(effect, sb), self.enc.block(effect, sw)
            hyp = [*pre, gw, z3.Not(aw.fault())]
            concl = [gb, z3.Not(ab.fault())]
            for c in self.written:
                tb, tw = self._term(ab, c), self._term(aw, c)
                hyp += self._range(c, tw)
                concl += self._range(c, tb)
                if c in self.R:
                    concl.append(as_int(tb) >= as_int(tw))
                else:
                    concl.append(tb == tw)
            if self.lam is not None:
                concl.append(as_int(self._term(ab, self.lam)) - as_int(self._term(aw, self.lam)) >= gap)
            if not _valid(hyp, concl):
                return f"step {self.steps[self.kind_of.index(k)].action} is not monotone in the resources"
        gb, gw = as_bool(self.enc.expr(self.goal, ub.copy())), as_bool(self.enc.expr(self.goal, uw.copy()))
        if not _valid([*pre, gw], [gb]):
            return "the goal is not monotone in the resources"
        return None

    # ---------------------------------------------------------------- per-valuation summaries
    def transfer(self, kind: int, d: dict) -> _Transfer | None | str:
        """The step's summary at the discrete values ``d`` (its reads): None disabled, "?" unknown."""
        guard, effect, rd, wr = self.info[kind]
        reads = tuple(sorted(c for c in rd if c not in self.R))
        key = (kind, tuple(d[c] for c in reads))
        hit = self.memo.get(key, False)
        if hit is not False:
            return hit
        budget.tick(ANALYSING, every=16)
        terms = dict(self.var)
        for c in reads:
            terms[c] = _value(d[c])
        for c in self.var:
            if c not in self.written:
                terms[c] = _value(self.decls[c[0]].init[c[1]])
        st = self._state(terms)
        out: _Transfer | None | str
        try:
            g = z3.simplify(as_bool(self.enc.expr(guard, st)))  # its faults flow into the block
            if z3.is_false(g):
                out = None
            else:
                needs = self._needs(g)
                after = self.enc.block(effect, st)
                for f, _ in after.faults:
                    if not z3.is_false(z3.simplify(z3.And(g, f))):
                        raise _Unknown
                d_after, r_after = {}, {}
                for c in wr:
                    t = self._term(after, c)
                    if c in self.R:
                        r_after[c] = self._affine(z3.simplify(as_int(t)), c)
                    else:
                        v = concrete(t)
                        if v is None or not self.decls[c[0]].in_range(v):
                            raise _Unknown
                        d_after[c] = bool(v) if self.decls[c[0]].is_bool else int(v)
                out = _Transfer(needs, d_after, r_after)
        except _Unknown:
            out = "?"
        self.memo[key] = out
        return out

    def _needs(self, g) -> dict[Cell, int]:
        out: dict[Cell, int] = {}
        atoms = g.children() if z3.is_and(g) else [g]
        for a in atoms:
            if z3.is_true(a):
                continue
            neg = z3.is_not(a)
            b = a.arg(0) if neg else a
            if b.num_args() != 2:
                raise _Unknown
            x, y = b.arg(0), b.arg(1)
            # normalise to  r >= c  (r a resource variable, c a number)
            if z3.is_int_value(x) and not z3.is_int_value(y):
                x, y = y, x
                flip = {z3.Z3_OP_GE: z3.Z3_OP_LE, z3.Z3_OP_LE: z3.Z3_OP_GE,
                        z3.Z3_OP_GT: z3.Z3_OP_LT, z3.Z3_OP_LT: z3.Z3_OP_GT}
                op = flip.get(b.decl().kind())
            else:
                op = b.decl().kind()
            c = self.cell_of.get(str(x)) if z3.is_const(x) and not z3.is_int_value(x) else None
            if c is None or c not in self.R or not z3.is_int_value(y):
                raise _Unknown
            n = y.as_long()
            # not (r <= n) is r >= n + 1, not (r < n) is r >= n
            lo = ({z3.Z3_OP_LE: n + 1, z3.Z3_OP_LT: n} if neg else {z3.Z3_OP_GE: n, z3.Z3_OP_GT: n + 1}).get(op)
            if lo is None:
                raise _Unknown
            out[c] = max(out.get(c, lo), lo)
        return out

    def _affine(self, t, c: Cell) -> tuple[int, int]:
        v = self.var[c]
        if z3.is_int_value(t):
            return (0, t.as_long())
        if t.eq(v):
            return (1, 0)
        if z3.is_add(t) and t.num_args() == 2:
            a, b = t.arg(0), t.arg(1)
            if z3.is_int_value(a) and b.eq(v):
                return (1, a.as_long())
            if z3.is_int_value(b) and a.eq(v):
                return (1, b.as_long())
        raise _Unknown

    # ---------------------------------------------------------------- chains
    def run(self, sim: _Sim, kind: int) -> _Sim | None | str:
        """``sim`` after one step of ``kind`` (all its discrete reads assigned); None: disabled."""
        tr = self.transfer(kind, sim.d)
        if tr is None or tr == "?":
            return tr
        out = sim.copy()
        for r, th in tr.needs.items():
            s, o = out.aff.get(r, (1, 0))
            if s == 1:
                out.need[r] = max(out.need.get(r, NEG), th - o)
            elif o < th:
                return None
        out.d.update(tr.d_after)
        for r, (s2, o2) in tr.r_after.items():
            s, o = out.aff.get(r, (1, 0))
            out.aff[r] = (s2 * s, s2 * o + o2)
        out.trail.append(dict(out.aff))
        return out

    def reads(self, kind: int) -> set[Cell]:
        return {c for c in self.info[kind][2] if c not in self.R}

    def dominates(self, a: _Sim, w: _Sim, start: dict, strict_lex: bool) -> bool:
        """``a`` enabled wherever ``w`` is, in range, ending ``⪰`` it, strictly better in the order.

        Both ran from the discrete values ``start``; a cell neither reads keeps its unknown
        start value, so it must be written by both or by neither.
        """
        for c in a.d.keys() | w.d.keys():
            if c not in start and (c not in a.d or c not in w.d):
                return False
            if a.d.get(c, start.get(c)) != w.d.get(c, start.get(c)):
                return False
        for r in self.R:
            if a.need.get(r, NEG) > w.need.get(r, NEG):
                return False
        dom = {}
        for r in self.R:
            d = self.decls[r[0]]
            m = w.need.get(r, NEG)
            if d.lo is not None:
                m = max(m, d.lo)
            dom[r] = (m, d.hi)
            for s, o in ((x.get(r, (1, 0))) for x in a.trail):
                if s == 1 and ((d.lo is not None and m + o < d.lo) or (d.hi is not None and o > 0)):
                    return False
                if s == 0 and ((d.lo is not None and o < d.lo) or (d.hi is not None and o > d.hi)):
                    return False
        for r in self.R:
            (sa, oa), (sw, ow) = a.aff.get(r, (1, 0)), w.aff.get(r, (1, 0))
            m, hi = dom[r]
            if sa == sw:
                ok = oa >= ow
            elif sa == 1:
                ok = m != NEG and m + oa >= ow
            else:
                ok = hi is not None and oa >= hi + ow
            if not ok:
                return False
        if self.lam is not None:
            (sa, oa), (sw, ow) = a.aff.get(self.lam, (1, 0)), w.aff.get(self.lam, (1, 0))
            if sa == sw == 1 and oa > ow:
                return True
        return strict_lex


def _value(v) -> z3.ExprRef:
    return z3.BoolVal(v) if isinstance(v, bool) else z3.IntVal(int(v))


def _valid(hyp: list, concl: list) -> bool:
    s = z3.Solver()
    s.set("timeout", MONOTONE_MS)
    s.add(*hyp)
    s.add(z3.Not(z3.And(concl)))
    return s.check() == z3.unsat


def _minimise(forbid: list[dict], allow: list[dict]) -> list[dict]:
    """Drop literals from the forbidden cubes while no allowed valuation matches (don't cares: the rest)."""
    def meets(cube: dict, k: dict) -> bool:
        return all(k.get(c, v) == v for c, v in cube.items())

    out: list[dict] = []
    for p in forbid:
        if any(q.items() <= p.items() for q in out):
            continue  # already covered by a smaller cube
        cube = dict(p)
        for c in list(cube):
            trial = {x: v for x, v in cube.items() if x != c}
            if not any(meets(trial, k) for k in allow):
                cube = trial
        out.append(cube)
    uniq: dict[tuple, dict] = {}
    for c in out:
        uniq.setdefault(tuple(sorted(c.items())), c)
    cubes = list(uniq.values())
    return [c for c in cubes if not any(o is not c and set(o.items()) < set(c.items()) for o in cubes)]


def window_dominance(steps: Sequence[Step], variables: Sequence[VarDecl], consts, funcs, goal: Expr,
                     objective: str | None, resources: Iterable[str], *, sizes: Sequence[int] = (2, 3),
                     cap: int = CUBE_LIMIT, max_windows: int = WINDOW_LIMIT,
                     deadline: Deadline = NEVER) -> Dominance:
    """The forbidden windows of ``steps`` (see the module docstring); ``sound=False``: none.

    ``resources`` are the cells where more is better besides the ``objective``; ``sizes`` the
    window lengths; ``max_windows`` and ``deadline`` stop the enumeration (what was found
    stands: each forbidden window is justified on its own).
    """
    t0 = time.process_time()
    try:
        an = _Analysis(steps, variables, consts, funcs, goal, objective, resources)
        why = an.monotone()
    except GravitasError as exc:  # a construct the Z3 translation does not take
        return Dominance(False, f"not analysed: {exc}")
    if why is not None:
        return Dominance(False, why, stats={"seconds": time.process_time() - t0})
    by_src: dict[int, list[int]] = {}
    for i, s in enumerate(steps):
        by_src.setdefault(s.src, []).append(i)
    by_src_action: dict[tuple[int, str], list[int]] = {}
    for i, s in enumerate(steps):
        by_src_action.setdefault((s.src, s.action), []).append(i)
    top = max(sizes)
    stats = {"windows": 0, "skipped": 0, "forbidden": 0, "cubes": 0}
    found: list[Forbidden] = []

    def branch(items: list, cells: list[Cell]) -> list | None:
        out = items
        for c in cells:
            vals = an.values(c)
            if vals is None:
                return None
            out = [(sg | {c: v}, _with(sim, c, v)) for sg, sim in out for v in vals]
            if len(out) > cap:
                return None
        return out

    def window(chain: tuple[int, ...], items: list, unknown: list) -> None:
        if stats["windows"] >= max_windows or deadline.expired():
            stats["stopped"] = True
            return
        stats["windows"] += 1
        actions = tuple(steps[i].action for i in chain)
        alts = []
        for perm in sorted(set(itertools.permutations(actions))):
            for alt in _chains(steps, by_src_action, steps[chain[0]].src, perm, steps[chain[-1]].dst):
                if alt != chain:
                    alts.append(alt)
        if not alts:
            return
        extra: set[Cell] = set()
        for alt in alts:
            extra |= _reads_first(an, [an.kind_of[i] for i in alt])
        allow = list(unknown)
        forbid: list[dict] = []
        for sg, simw in items:
            todo = branch([(sg, _Sim(dict(sg), {}, {}, []))], sorted(extra - set(sg)))
            if todo is None:
                stats["skipped"] += 1
                return
            for full, start in todo:
                hit = None
                for alt in alts:
                    sa = start
                    for i in alt:
                        sa = an.run(sa, an.kind_of[i]) if isinstance(sa, _Sim) else sa
                    if isinstance(sa, _Sim) and an.dominates(sa, simw, full, alt < chain):
                        hit = alt
                        break
                if hit:
                    forbid.append((full, hit))
                else:
                    allow.append(full)
        if not forbid:
            return
        cubes = _minimise([f for f, _ in forbid], allow)
        for cube in cubes:
            by = next(h for f, h in forbid if all(f.get(c) == v for c, v in cube.items()))
            found.append(Forbidden(chain, tuple(sorted(cube.items())), by))
        stats["forbidden"] += 1
        stats["cubes"] += len(cubes)

    def longer(chain: tuple[int, ...], items: list, unknown: list, nexts: Iterable[int]) -> Iterator[tuple]:
        """``chain`` one step longer by each of ``nexts`` that some of ``items`` can take, with its valuations."""
        for i in nexts:
            moved = advance(items, an.kind_of[i], unknown)
            if moved is None:
                stats["skipped"] += 1
            elif moved[0]:
                yield (*chain, i), *moved

    def visit(chain: tuple[int, ...], items: list, unknown: list) -> Iterator[tuple] | None:
        """``chain``'s window (of a length in ``sizes``), then its extensions (None: none)."""
        if stats["windows"] >= max_windows or deadline.expired():
            stats["stopped"] = True
            return None
        if len(chain) in sizes:
            window(chain, items, unknown)
        if len(chain) == top:
            return None
        return longer(chain, items, unknown, by_src.get(steps[chain[-1]].dst, []))

    def advance(items: list, kind: int, unknown: list) -> tuple[list, list] | None:
        """``items`` through one step of ``kind``, branching on the cells it reads that they do
        not fix yet: (the enabled ones after it, ``unknown`` and the valuations it cannot read
        exactly); None when branching passes ``cap``."""
        need = sorted(an.reads(kind))
        nxt, unk = [], list(unknown)
        for sg, sim in items:
            todo = branch([(sg, sim)], [c for c in need if c not in sim.d])
            if todo is None:
                return None
            for sg2, sim2 in todo:
                r = an.run(sim2, kind)
                if r == "?":
                    unk.append(sg2)
                elif r is not None:
                    nxt.append((sg2, r))
        return nxt, unk

    # depth first, each chain's window before its extensions, on a stack of generators: a recursive closure
    # refers to itself, a cycle that held ``an``'s Z3 terms until the collector ran, and when it runs depends
    # on the process (Z3 reuses a freed term's id, and its search depends on the ids:
    # docs/decisions/2026-12-18-determinism.md)
    stack = [longer((), [({}, _Sim({}, {}, {}, []))], [], range(len(steps)))]
    while stack:
        nxt = next(stack[-1], None)
        if nxt is None:
            stack.pop()
        elif (deeper := visit(*nxt)) is not None:
            stack.append(deeper)
    stats["seconds"] = time.process_time() - t0
    return Dominance(True, "every step and the goal are monotone in " + ", ".join(
        f"{n}" if k == 0 else f"{n}[{k}]" for n, k in an.R), tuple(found), stats)


def _chains(steps: Sequence[Step], by_src_action: dict, q: int, actions: tuple[str, ...],
            end: int) -> Iterator[tuple[int, ...]]:
    """The chains of steps from ``q`` to ``end`` that take ``actions`` in turn."""
    if not actions:
        if q == end:
            yield ()
        return
    for i in by_src_action.get((q, actions[0]), []):
        for rest in _chains(steps, by_src_action, steps[i].dst, actions[1:], end):
            yield (i, *rest)


def _with(sim: _Sim, c: Cell, v) -> _Sim:
    out = sim.copy()
    out.d[c] = v
    return out


def _reads_first(an: _Analysis, kinds: list[int]) -> set[Cell]:
    """Discrete cells a chain of step kinds reads before writing them."""
    out: set[Cell] = set()
    wr: set[Cell] = set()
    for k in kinds:
        out |= an.reads(k) - wr
        wr |= {c for c in an.info[k][3] if c not in an.R}
    return out


Literals = tuple[list[tuple[int, int]], list[tuple[int, Cell, object]]]


def forbidden_literals(dom: Dominance, horizon: int) -> Iterator[Literals]:
    """Per forbidden window and start step ``j``: ``([(step, edge)...], [(j, cell, value)...])``.

    An encoder adds "not all of these" for each: the clause of negated literals (MaxSAT) or
    ``Not(And(...))`` (Z3).
    """
    for f in dom.forbidden:
        for j in range(horizon - len(f.steps) + 1):
            yield [(j + i, e) for i, e in enumerate(f.steps)], [(j, c, v) for c, v in f.cube]


def grouped(dom: Dominance) -> list[tuple[tuple[int, ...], tuple[tuple[Cell, object], ...], Cell | None, tuple]]:
    """The forbidden cubes of each window merged on one cell: ``(steps, fixed, cell, values)``.

    "steps while ``fixed`` holds and ``cell`` takes one of ``values``" (``cell`` None: ``fixed``
    alone), the same exclusions in fewer constraints; the merged cell is the one most cubes of
    the window name (the position, typically).
    """
    by_chain: dict[tuple[int, ...], list[dict]] = {}
    for f in dom.forbidden:
        by_chain.setdefault(f.steps, []).append(dict(f.cube))
    out = []
    for chain, cubes in by_chain.items():
        counts: dict[Cell, int] = {}
        for c in cubes:
            for cell in c:
                counts[cell] = counts.get(cell, 0) + 1
        pick = max(sorted(counts), key=lambda x: counts[x]) if counts else None
        groups: dict[tuple, list] = {}
        for c in cubes:
            if pick is not None and pick in c:
                fixed = tuple(sorted((x, v) for x, v in c.items() if x != pick))
                groups.setdefault(fixed, []).append(c[pick])
            else:
                out.append((chain, tuple(sorted(c.items())), None, ()))
        for fixed, vals in groups.items():
            out.append((chain, fixed, pick, tuple(sorted(set(vals), key=repr))))
    return out


# ---------------------------------------------------------------- the task-level adapter
def task_steps(prob) -> list[Step]:
    """The edges of a :class:`~.task_level.TaskProblem`'s automaton as steps (index = edge index)."""
    g = prob.gtn
    return [Step(e.src, e.dst, g.tasks[e.task].guard, g.tasks[e.task].effect, e.task)
            for e in prob.automaton.edges]


def task_dominance(prob, *, sizes: Sequence[int] = (2, 3), cap: int = CUBE_LIMIT,
                   max_windows: int = WINDOW_LIMIT, deadline: Deadline = NEVER) -> Dominance:
    """:func:`window_dominance` of a task problem's edges, its resources and Λ."""
    g = prob.gtn
    return window_dominance(task_steps(prob), g.variables, g.consts, g.funcs, g.goal, g.objective,
                            [r.name for r in g.resources], sizes=sizes, cap=cap, max_windows=max_windows,
                            deadline=deadline)
