"""Resources and Λ lowered into plain guards and effects.

:func:`lower` rewrites every task's ``consumes``, ``produces`` and ``reward``
into its guard and effect, so that the CSP# template and the direct semantics
see only guards and statements:

- consuming ``amount`` of ``r``: the guard gains ``r >= amount``; the effect
  gains ``Lambda -= λ_r(amount); r -= amount``;
- producing ``amount`` of ``r``: the effect gains ``r += amount``;
- a reward: the effect gains ``Lambda += reward``.

The bookkeeping runs first, then the task's own transition ``τ_e``; amounts
are evaluated in the state before the step (when an amount reads a variable
the bookkeeping writes, it is first copied into a block-local ``var``).

λ_r is a Python float formula with a floor; the symbolic engines must see
integer arithmetic only, so the cost is computed here whenever the amount's
possible values are known at build time:

- a constant amount (or a scalar constant) becomes a constant cost;
- a lookup ``T[i]...[j]`` in a constant table ``T`` becomes the same lookup in
  a new constant table ``lambda_<r>_<T>`` of the costs of ``T``'s entries;
- ``c ? a : b`` with both branches known becomes ``c ? λ(a) : λ(b)``.

Where the amount is not known but λ_r is integer linear (``linear`` with
integral ``a`` and ``b``, or ``power`` with exponent 1 and integral ``r``, as
the spec's default ``r_energy = e_energy = 1.0``), the cost is written as the
integer expression ``a*amount + b``: it equals the float formula's floor
whenever ``|a*amount| + |b| < 2**53``, where float arithmetic on integers is exact.

Otherwise the cost is the user-function call ``call(lambda_<r>, amount)``,
registered in ``GTN.funcs``; the explicit engine evaluates it directly, and a
symbolic encoder can only handle it by tabulating it over a finite range of
arguments (or reject it with an EncodingError naming it).

>>> from gravitas_smt.gtn.build import make_gtn
>>> from gravitas_smt.gtn.model import Task, Resource
>>> from gravitas_smt.gtn.currency import Conversion
>>> from gravitas_smt.lang.show import show, show_stmt
>>> g = make_gtn([Task("go", consumes=(("energy", 9),), reward=5)], "go",
...              resources=[Resource("energy", 100, Conversion("power", (2.0, 0.5)))])
>>> t = lower(g).task("go")
>>> show(t.guard), show_stmt(t.effect)
('(energy >= 9)', 'Lambda -= 6; energy -= 9; Lambda += 5;')
"""

from __future__ import annotations

from dataclasses import replace

from ..budget import tick
from ..errors import ModelError
from ..lang.ast import (
    Assign,
    Binary,
    Block,
    Call,
    Cond,
    Const,
    Expr,
    Index,
    Local,
    Name,
    Op,
    Stmt,
)
from ..lang.build import conj, ge
from ..lang.subst import index_chain
from .currency import Conversion
from .model import GTN, Task, derived
from .scope import fresh_name, names_read


def lower(gtn: GTN, check: bool = True) -> GTN:
    """The same GTN with consumption, production and rewards written into guards and effects.

    ``check=False`` leaves out the validation of the result (:func:`~.model.derived`): for a caller
    that validates the form it derives from it (:func:`~.semantics.resolve`).
    """
    consts = dict(gtn.consts)
    funcs = dict(gtn.funcs)
    taken = {d.name for d in gtn.variables} | set(consts) | set(funcs) | set(gtn.goals)
    tables: dict[tuple[str, str], str] = {}
    tasks = {}
    for t in gtn.tasks.values():
        tick("lowering the GTN's resources", every=16)
        if not (t.consumes or t.produces or t.reward != 0):
            tasks[t.name] = t
            continue
        tasks[t.name] = _lower_task(gtn, t, consts, funcs, taken, tables)
    return derived(gtn, check=check, tasks=tasks, consts=consts, funcs=funcs)


def _lower_task(
    gtn: GTN, t: Task, consts: dict, funcs: dict, taken: set[str], tables: dict
) -> Task:
    written = {r for r, _ in (*t.consumes, *t.produces)} | {gtn.objective}
    local_names = {d.name for d in gtn.variables} | set(consts) | set(funcs) | set(gtn.goals)
    pre: list[Stmt] = []  # locals holding pre-state values
    book: list[Stmt] = []
    guards: list[Expr] = [t.guard]
    lam = Name(gtn.objective)

    def pin(e: Expr, hint: str) -> Expr:
        """``e`` itself, or a local copy when it reads a variable the bookkeeping writes."""
        if isinstance(e, Const) or not (names_read(e) & written):
            return e
        n = fresh_name(f"gtn_{hint}", local_names)
        pre.append(Local(n, e))
        return Name(n)

    for r, amount in t.consumes:
        conv = gtn.resource(r).conversion
        guards.append(ge(Name(r), amount))
        cost = cost_expr(r, conv, amount, consts, funcs, taken, tables)
        cost_v, amount_v = pin(cost, f"cost_{r}"), pin(amount, f"amount_{r}")
        if cost_v != Const(0):
            book.append(Assign(lam, "-=", cost_v))
        book.append(Assign(Name(r), "-=", amount_v))
    for r, amount in t.produces:
        book.append(Assign(Name(r), "+=", pin(amount, f"amount_{r}")))
    if isinstance(t.reward, Expr) or t.reward != 0:
        reward = t.reward if isinstance(t.reward, Expr) else Const(t.reward)
        book.append(Assign(lam, "+=", pin(reward, "reward")))
    guard = conj(*guards)
    effect = Block((*pre, *book, *t.effect.stmts), t.effect.span)
    return replace(t, guard=guard, effect=effect, consumes=(), produces=(), reward=0)


def cost_expr(
    r: str, conv: Conversion, amount: Expr, consts: dict, funcs: dict, taken: set[str], tables: dict
) -> Expr:
    """The expression of ``λ_r(amount)``: a constant, a table lookup, or a user-function call.

    New cost tables are added to ``consts`` and the fallback function to
    ``funcs`` (both under fresh names recorded in ``taken``); ``tables`` caches
    ``(resource, table) -> cost table name``.
    """
    known = _tabulate(r, conv, amount, consts, taken, tables)
    if known is not None:
        return known
    linear = conv.integer_linear()
    if linear is not None:
        a, b = linear
        scaled = amount if a == 1 else Binary(Op.MUL, Const(a), amount)
        return scaled if b == 0 else Binary(Op.ADD, scaled, Const(b))
    key = (r, "")  # the fallback function of resource r
    if key not in tables:
        tables[key] = fresh_name(f"lambda_{r}", taken)
        funcs[tables[key]] = conv.cost
    return Call(tables[key], (amount,))


def _tabulate(
    r: str, conv: Conversion, e: Expr, consts: dict, taken: set[str], tables: dict
) -> Expr | None:
    try:
        if isinstance(e, Const) and not isinstance(e.value, bool):
            return Const(conv.cost(e.value))
        if (
            isinstance(e, Name)
            and isinstance(consts.get(e.name), int)
            and not isinstance(consts[e.name], bool)
        ):
            return Const(conv.cost(consts[e.name]))
    except ModelError:
        return None
    if isinstance(e, Cond):
        a = _tabulate(r, conv, e.then, consts, taken, tables)
        b = _tabulate(r, conv, e.orelse, consts, taken, tables)
        return Cond(e.test, a, b, e.span) if a is not None and b is not None else None
    if isinstance(e, Index):
        base, path = index_chain(e)
        if not isinstance(base, Name) or not isinstance(consts.get(base.name), tuple):
            return None
        key = (r, base.name)
        if key not in tables:
            try:
                mapped = _map_table(consts[base.name], conv)
            except (ModelError, TypeError):
                return None
            name = fresh_name(f"lambda_{r}_{base.name}", taken)
            consts[name] = mapped
            tables[key] = name
        out: Expr = Name(tables[key])
        for idx in path:
            out = Index(out, idx)
        return out
    return None


def _map_table(table: tuple, conv: Conversion) -> tuple:
    out = []
    for v in table:
        if isinstance(v, tuple):
            out.append(_map_table(v, conv))
        elif isinstance(v, int) and not isinstance(v, bool):
            out.append(conv.cost(v))
        else:
            raise TypeError(f"not an integer table entry: {v!r}")
    return tuple(out)
