"""How statements may change variables, from the statements alone: "up", "down", constants or "any".

:func:`effects` summarises the writes of a statement to each of some names:
only ``+= c`` / ``x = x + c`` with ``c >= 0`` ("up": it never decreases),
only ``-= c`` ("down"), only constants (``("set", values)``), else "any";
a name it never writes is absent. :func:`gains_nothing` reads that summary
for an objective: writes that only move it the other way (or none) gain
nothing on any step, whatever the guards and the state.

Conservative by construction (anything not recognised is "any"), and about
syntax only, so that the stages that trust it need no solver:
:mod:`gravitas_smt.encode.relaxed` (its relaxed suffix),
:mod:`gravitas_smt.encode.potential` (an edge answered without a query) and
:mod:`gravitas_smt.ts.gains` (an edge whose ``if`` adds to a cost, which its
``v += e`` form does not follow). It lives in ``ts/`` because ``ts/`` must
not import ``encode/``.

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> e = effects(Block((Assign(Name("x"), "+=", Const(2)), Assign(Name("y"), "=", Const(0)))), {"x", "y"})
>>> sorted(e.items())
[('x', 'up'), ('y', ('set', frozenset({0})))]
>>> gains_nothing([Block((Assign(Name("x"), "+=", Const(2)),))], "x", -1)  # min(x): x only rises
True
"""

from __future__ import annotations

from collections.abc import Iterable

from ..lang.ast import Assign, Binary, Const, Expr, Name, Op, Stmt
from ..lang.subst import assignments, target_name

#: a variable's summary: "up", "down", ("set", values) or "any"; absent means unchanged
Effect = object
#: more constants than this in a "set" summary and it becomes "any"
MAX_SET = 16


def join(a: Effect | None, b: Effect | None) -> Effect | None:
    """The least summary covering both (``None``: unchanged)."""
    if a is None or a == b:
        return b
    if b is None:
        return a
    if isinstance(a, tuple) and isinstance(b, tuple):
        values = a[1] | b[1]
        return ("set", values) if len(values) <= MAX_SET else "any"
    return "any"


def _assign_effect(s: Assign, name: str) -> Effect | None:
    """One assignment's effect on ``name`` (``None``: it cannot change it)."""
    v = s.value
    step = None
    if s.op in ("+=", "-=") and _int(v):
        step = v.value if s.op == "+=" else -v.value
    elif (
        s.op == "="
        and isinstance(v, Binary)
        and v.op in (Op.ADD, Op.SUB)
        and isinstance(s.target, Name)
        and isinstance(v.left, Name)
        and v.left.name == name
        and _int(v.right)
    ):
        step = v.right.value if v.op is Op.ADD else -v.right.value
    if step is not None:
        return None if step == 0 else ("up" if step > 0 else "down")
    if s.op == "=" and isinstance(v, Const):
        return ("set", frozenset({v.value}))  # an element of an array: it or the others keep theirs
    return "any"


def _int(e: Expr) -> bool:
    return isinstance(e, Const) and isinstance(e.value, int) and not isinstance(e.value, bool)


def effects(stmt: Stmt, names: set[str], out: dict[str, Effect] | None = None) -> dict[str, Effect]:
    """How ``stmt`` may change each of ``names`` (a name it never changes is absent), joined into ``out``.

    Conservative by construction: anything not recognised is "any", a local
    that shadows a variable counts as the variable, and a loop body counts as
    its statements (repeating "up" is still "up").
    """
    out = {} if out is None else out
    for a in assignments(stmt):
        name = target_name(a.target)
        if name in names:
            eff = _assign_effect(a, name)
            if eff is not None:
                out[name] = join(out.get(name), eff)
    return out


def gains_nothing(updates: Iterable[Stmt], name: str, sign: int) -> bool:
    """Whether the statements ``updates`` (run in any order, any number of times) can only leave ``sign * name``
    where it was or lower (``sign`` 1: max, so only "down"; -1: min, so only "up"): a step through them gains at
    most 0."""
    out: dict[str, Effect] = {}
    for s in updates:
        effects(s, {name}, out)
    return out.get(name) in (None, "up" if sign < 0 else "down")
