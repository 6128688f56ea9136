"""Resource analysis: the variables of a transition system of which more is never worse.

A variable ``r`` is a *resource* with polarity ``p`` (+1: more is better, e.g.
energy; -1: less is better, e.g. a cost) when, writing ``t ⪰ s`` for two
states at one location with equal non-resource values and ``p·t[r] >= p·s[r]``
for every resource, every run of ``s`` can be mimicked by ``t``, step for step,
with ``t``'s successor again ``⪰`` ``s``'s. The analysis proves this
syntactically on every edge, the query's goal and its objective, and when in
doubt drops the variable:

- ``r`` is a scalar integer, not an ``hvar``;
- every guard, and the goal, is monotone (larger in the ⪰ order never turns it
  false); for ``with max(e)`` ``e`` is monotone, for ``with min(e)`` antitone;
- ``r`` is written only as ``r += e``, ``r -= e``, ``r = r ± e`` with ``e``
  free of resources, and read nowhere else (no index, no test, no assignment
  to another variable, no call): the non-resource part of ``t`` and ``s``
  therefore evolves identically, and ``p·(t[r] - s[r])`` never shrinks;
- range faults. A write past the *better* bound (``hi`` for ``p = +1``) faults
  in ``t`` no later than in ``s``, and ``t`` is reachable in both searches, so
  an exhaustive search reports a model error with and without pruning; a search
  that stops early (plain reachability) could meet the two in another order, so
  there such a resource is refused (``exhaustive`` says which queries are
  asked). A write past the *worse* bound could fault in the pruned ``s`` and
  not in ``t``, hiding a model error, so it must be proven impossible: the
  write never moves ``r`` the worse way (the interval of ``e`` over the
  declared ranges), or the edge's guard has a conjunct ``r >= g`` for a write
  ``r -= e`` with ``g - e >= lo`` (``g`` the same expression as ``e`` and
  ``lo <= 0``, or constants), or a potential argument: for an already proven
  resource ``w`` and every edge ``p·Δr - q·Δw >= 0`` (enumerated over the few
  variables the deltas read), so ``p·r >= p·r0 + q·(w_worse - w0)``, which
  must clear ``r``'s worse bound (the survey's Λ against its energy).

A user may also declare resources (``// @resource energy`` in a CSP# file,
``--resource NAME``, ``resources=`` in the API); a declared one that the
analysis cannot prove is refused with the reason (:class:`ResourceError`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..budget import tick
from ..errors import OptionError
from ..lang.ast import Const, Expr, Name, Op
from ..lang.subst import index_chain, written_names
from ..lang.subst import names as _names
from ..lang.walk import EXPR_NODES, STMT_NODES, Walker
from .resource_faults import WHERE, _increment, _show, unsafe_bounds
from .system import TransitionSystem

_PRAGMA = re.compile(r"//\s*@resource\s+([A-Za-z_][\w ,]*)")


class ResourceError(OptionError):
    """A declared resource that the analysis cannot prove to be one.

    ``name`` and ``problem`` (where the error is about one declared name) let a caller word it for the
    declaration the name came from (:func:`as_pragma`); the message words it as the ``--resource`` flag.
    """

    def __init__(self, message: str, name: str | None = None, problem: str | None = None) -> None:
        self.name, self.problem = name, problem
        super().__init__(message)

    @classmethod
    def about(cls, name: str, problem: str) -> ResourceError:
        return cls(f"--resource {name}: {problem}", name, problem)


@dataclass(frozen=True, slots=True)
class Resource:
    name: str
    offset: int
    polarity: int  # +1: more is better, -1: less is better


@dataclass(frozen=True)
class Analysis:
    """The proven resources, and for every other scalar candidate why it is not one."""

    resources: tuple[Resource, ...]
    rejected: dict[str, str] = field(default_factory=dict)
    #: variables nothing reads (no guard, update, goal or objective): they never change what happens
    unread: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.resources)


def declared_in(text: str) -> tuple[str, ...]:
    """Names declared by ``// @resource a, b`` pragmas in CSP# text.

    >>> declared_in("var e = 3; // @resource e\\n// @resource a, b")
    ('e', 'a', 'b')
    """
    return tuple(n for n, _ in _pragmas(text))


def _pragmas(text: str):
    """``(name, line)`` of every name a ``// @resource`` pragma declares, in order."""
    for m in _PRAGMA.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        yield from ((n, line) for n in re.split(r"[\s,]+", m.group(1)) if n)


def as_pragma(exc: ResourceError, given: tuple[str, ...], text: str) -> ResourceError:
    """``exc`` worded for the ``// @resource`` comment that declared its name (with the comment's line), when no
    ``--resource`` flag named it: the analysis words every declared name as the flag.

    >>> str(as_pragma(ResourceError.about("e", "no"), (), "var e = 3;\\n// @resource e"))
    'line 2: // @resource e: no'
    """
    if exc.name is None or exc.name in given:
        return exc
    line = next((k for n, k in _pragmas(text) if n == exc.name), None)
    return exc if line is None else ResourceError(f"line {line}: // @resource {exc.name}: {exc.problem}",
                                                  exc.name, exc.problem)


def analyse(
    ts: TransitionSystem,
    goal: Expr | None = None,
    objective: Expr | None = None,
    sense: str | None = None,
    *,
    exhaustive: bool = True,
    declared: tuple[str, ...] = (),
) -> Analysis:
    """The resources of ``ts`` for the query (goal, objective, sense); see the module docstring.

    >>> from gravitas_smt.csp import parse_model
    >>> from gravitas_smt.csp.compile import build_system
    >>> m = parse_model("var e:{0..9} = 9; var x:{0..3} = 0;"
    ...     "P() = [e >= 2 && x < 3] go{e -= 2; x++;} -> P();")
    >>> a = analyse(build_system(m, m.processes["P"].body))
    >>> [(r.name, r.polarity) for r in a.resources]  # with no goal, fewer steps taken is no worse
    [('e', 1), ('x', -1)]

    The analysis of one system for one query is computed once and kept on the system (the
    explicit engine's dominance and its bound's fault check both ask for it; 0.6 s at a survey's
    Level 2 with 14 areas).
    """
    key = (goal, objective, sense, exhaustive, tuple(declared))
    kept = ts.__dict__.setdefault(_ANALYSES, {})
    hit = kept.get(key)
    if hit is None:
        hit = kept[key] = _analyse(ts, goal, objective, sense, exhaustive, declared)
    return hit


#: the attribute a system keeps its analyses in, per query (not a field: equality leaves it out)
_ANALYSES = "_resource_analyses"


def _analyse(ts: TransitionSystem, goal, objective, sense, exhaustive: bool, declared: tuple[str, ...]) -> Analysis:
    lay = ts.layout
    written = {n for e in ts.edges for n in written_names(e.update)}
    read = _read(ts, goal, objective)
    candidates = {
        d.name: lay[d.name].offset
        for d in lay.decls
        if not d.shape and not d.is_bool and not d.hidden and not isinstance(d.init[0], bool)
        and d.name in written and d.name in read
    }
    for n in declared:
        if n not in lay:
            raise ResourceError.about(n, f"the model has no variable {n}")
        if n not in candidates:
            raise ResourceError.about(
                n, "only a scalar integer variable (not an hvar) that some step writes and some guard, update, "
                "goal or objective reads can be a resource"
            )
    rejected: dict[str, str] = {}
    pol = {n: _polarity(n, ts, objective, sense) for n in candidates}
    while True:
        why = _syntactic(ts, goal, objective, sense, pol)
        if not why:
            why = unsafe_bounds(ts, pol, written, exhaustive)
        if not why:
            break
        for n, reason in why.items():
            rejected.setdefault(n, reason)
            pol.pop(n, None)
    for n in declared:
        if n in rejected:
            raise ResourceError.about(n, f"{n} is not provably a resource: {rejected[n]}")
    res = tuple(Resource(n, candidates[n], p) for n, p in pol.items())
    unread = tuple(d.name for d in lay.decls if d.name not in read and d.name not in pol)
    return Analysis(res, {n: r for n, r in rejected.items() if n in candidates}, unread)


def _read(ts: TransitionSystem, goal: Expr | None, objective: Expr | None) -> set[str]:
    """Every name some guard, statement, goal or objective reads (``x = e`` does not read ``x``; ``x += e`` does)."""
    out: set[str] = set()
    reads = _Reads(out, ts.layout.slots)
    for e in ts.edges:
        tick(WHERE, every=16)
        out.update(_names(e.guard))
        reads.run(e.update)
    for x in (goal, objective):
        if x is not None:
            out.update(_names(x))
    return out


class _Reads(Walker):
    """Adds to ``out`` the names a statement reads; an unknown statement reads everything (``slots``)."""

    nodes = STMT_NODES

    def __init__(self, out: set[str], slots) -> None:
        self.out, self.slots = out, slots

    def unknown(self, node, ctx) -> None:
        self.out.update(self.slots)

    def Block(self, s, ctx):
        for x in s.stmts:  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield x

    def Assign(self, s, ctx) -> None:
        t, idx = index_chain(s.target)
        for i in idx:
            self.out.update(_names(i))
        if s.op != "=":
            self.out.update(_names(t))
        self.out.update(_names(s.value))

    def Local(self, s, ctx) -> None:
        for x in (s.init, *s.size):
            if x is not None:
                self.out.update(_names(x))

    def If(self, s, ctx):
        self.out.update(_names(s.test))
        yield s.then
        if s.orelse is not None:
            yield s.orelse

    def While(self, s, ctx):
        self.out.update(_names(s.test))
        yield s.body

    def ExprStmt(self, s, ctx) -> None:
        self.out.update(_names(s.expr))


# ------------------------------------------------------------------ polarity


def _polarity(n: str, ts: TransitionSystem, objective: Expr | None, sense: str | None) -> int:
    """The polarity to try: -1 when the objective minimises ``n`` or the guards read ``n <= ...``."""
    if objective is not None and _sign(objective, {n: 1}) is not None and n in _names(objective):
        s = _sign(objective, {n: 1})
        return s if sense == "max" else -s  # type: ignore[operator]
    for e in ts.edges:
        if n in _names(e.guard):
            s = _sign(e.guard, {n: 1})
            if s in (1, -1):
                return s
    return 1


# ---------------------------------------------------------------- monotonicity


def _join(a: int | None, b: int | None) -> int | None:
    """The sign of a function increasing where both arguments are (0: independent)."""
    if a is None or b is None:
        return None
    if a == 0:
        return b
    if b == 0 or a == b:
        return a
    return None


def _flip(a: int | None) -> int | None:
    return None if a is None else -a


def _sign(e: Expr, pol: dict[str, int]) -> int | None:
    """+1 when ``e`` grows (or stays) as the state grows in the ⪰ order, -1 shrinks, 0 independent, None unknown."""
    return _Sign(pol).run(e)


def _numeral(e: Expr) -> bool:
    return type(e) is Const and not isinstance(e.value, bool)  # type: ignore[attr-defined]


class _Sign(Walker):
    """The walker behind :func:`_sign`; an unknown node has an unknown sign (None)."""

    nodes = EXPR_NODES

    def __init__(self, pol: dict[str, int]) -> None:
        self.pol = pol

    def unknown(self, node, ctx) -> None:
        return None

    def Const(self, e, ctx) -> int:
        return 0

    def Name(self, e, ctx) -> int:
        return self.pol.get(e.name, 0)

    def Index(self, e, ctx):
        return 0 if (yield e.base) == 0 and (yield e.index) == 0 else None

    def Unary(self, e, ctx):
        return _flip((yield e.operand))  # -x and !x both reverse the order

    def Binary(self, e, ctx):
        a = yield e.left
        b = yield e.right
        op = e.op
        if op in (Op.ADD, Op.AND, Op.OR):
            return _join(a, b)
        if op is Op.SUB:
            return _join(a, _flip(b))
        if op in (Op.GE, Op.GT):
            return _join(a, _flip(b))
        if op in (Op.LE, Op.LT):
            return _join(_flip(a), b)
        if op is Op.IMPLIES:
            return _join(_flip(a), b)
        if op is Op.MUL and _numeral(e.right):
            return a if e.right.value >= 0 else _flip(a)
        if op is Op.MUL and _numeral(e.left):
            return b if e.left.value >= 0 else _flip(b)
        return 0 if a == 0 and b == 0 else None

    def Cond(self, e, ctx):
        if (yield e.test) != 0:
            return None
        return _join((yield e.then), (yield e.orelse))

    def _independent(self, parts):
        for x in parts:
            if (yield x) != 0:
                return None
        return 0

    def Call(self, e, ctx):
        return (yield from self._independent(e.args))

    def Fold(self, e, ctx):
        return (yield from self._independent((e.lo, e.hi, e.body)))


def _syntactic(ts: TransitionSystem, goal, objective, sense, pol: dict[str, int]) -> dict[str, str]:
    """Resources (of ``pol``) read or written in a way that breaks the simulation, with the reason."""
    check = _Syntactic(pol)
    for e in ts.edges:
        tick(WHERE, every=16)
        check.want(e.guard, (0, 1), "the guard")
        check.run(e.update)
    if goal is not None:
        check.want(goal, (0, 1), "the goal")
    if objective is not None:
        check.want(objective, (0, 1) if sense == "max" else (0, -1), f"the objective ({sense})")
    return check.why


class _Syntactic(Walker):
    """Collects in ``why`` the resources a statement reads or writes against the rules (module docstring)."""

    nodes = STMT_NODES

    def __init__(self, pol: dict[str, int]) -> None:
        self.pol = pol
        self.why: dict[str, str] = {}

    def blame(self, e: Expr, ok: tuple[int, ...], reason) -> None:
        """The candidates that break ``e`` on their own, all of them when only their combination does, get
        ``reason()`` unless they have a reason already (only the first is kept: where every candidate ``e``
        reads has one, nothing is computed, the text least of all; on return_home's 30,381 edges the texts of
        the guards had cost most of the analysis)."""
        pol, why = self.pol, self.why
        names = [n for n in _names(e) if n in pol]
        if all(n in why for n in names):
            return
        alone = [n for n in names if _sign(e, {n: pol[n]}) not in ok]
        text = reason()
        for n in alone or names:
            why.setdefault(n, text)

    def want(self, e: Expr, ok: tuple[int, ...], where: str) -> None:
        if _sign(e, self.pol) not in ok:
            self.blame(e, ok, lambda: f"read in {where} ({_show(e)}) in the wrong direction")

    def free(self, e: Expr, where: str) -> None:
        if _sign(e, self.pol) != 0:
            self.blame(e, (0,), lambda: f"read in {where} ({_show(e)})")

    def unknown(self, node, ctx) -> None:
        for n in self.pol:
            self.why.setdefault(n, f"an update statement of kind {type(node).__name__}")

    def Block(self, s, ctx):
        for x in s.stmts:  # noqa: UP028 - the driver sends values, which a tuple iterator cannot take
            yield x

    def Assign(self, s, ctx) -> None:
        t = s.target
        if type(t) is Name and t.name in self.pol:
            inc = _increment(s)
            if inc is None:
                self.why.setdefault(t.name, f"written by {t.name} {s.op} {_show(s.value)}, not r += e, r -= e, r = e")
            else:
                self.free(inc[1], f"the update of {t.name}")
            return
        for i in index_chain(t)[1]:  # every index of ``a[i][j]``, not only the last: each picks the cell written
            self.free(i, "an index")
        self.free(s.value, f"an assignment to {_show(t)}")

    def Local(self, s, ctx) -> None:
        if s.name in self.pol:
            self.why.setdefault(s.name, "shadowed by a local variable")
        if s.init is not None:
            self.free(s.init, f"the initialiser of local {s.name}")
        for x in s.size:
            self.free(x, "an array size")

    def If(self, s, ctx):
        self.free(s.test, "an if test")
        yield s.then
        if s.orelse is not None:
            yield s.orelse

    def While(self, s, ctx):
        self.free(s.test, "a while test")
        yield s.body

    def ExprStmt(self, s, ctx) -> None:
        self.free(s.expr, "a statement")
