"""A transition system given by pure functions over per-step Z3 variables.

The house style's recipe for bounded model checking (Z3's own BMC example):
``init(v0)``, one relation ``step(v_k, v_k+1)`` per event, ``prop(v_k)``, over
per-step variables drawn from one pool keyed by ``(name, step)`` and decodable
back. :class:`PureUnrolling` implements :class:`~.induction.Unrolling` that
way; it is used for hand-built systems (tests, examples) where no CSP# model
stands behind the relation. A property is a callable from the step's
variables (a ``dict`` name -> Z3 term) to a Z3 boolean.

>>> from z3 import If
>>> u = PureUnrolling(("x",), lambda v: v["x"] == 0,
...                   {"inc": lambda v, w: w["x"] == v["x"] + 1})
>>> u.state(2)
(x@2,)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import z3

Vars = dict[str, z3.ArithRef]


@dataclass
class PureUnrolling:
    """An :class:`~.induction.Unrolling` from pure functions (integer variables).

    ``steps`` maps an event label to its relation between the variables of two
    consecutive steps; the transition relation is their disjunction.
    """

    variables: tuple[str, ...]
    init_fn: Callable[[Vars], z3.BoolRef]
    steps: Mapping[str, Callable[[Vars, Vars], z3.BoolRef]]
    _pool: dict[tuple[str, int], z3.ArithRef] = field(default_factory=dict, repr=False)

    def vars(self, k: int) -> Vars:
        out = {}
        for n in self.variables:
            if (n, k) not in self._pool:
                self._pool[(n, k)] = z3.Int(f"{n}@{k}")
            out[n] = self._pool[(n, k)]
        return out

    def state(self, k: int) -> tuple[z3.ArithRef, ...]:
        v = self.vars(k)
        return tuple(v[n] for n in self.variables)

    def init(self) -> z3.BoolRef:
        return self.init_fn(self.vars(0))

    def trans(self, k: int) -> z3.BoolRef:
        v, w = self.vars(k), self.vars(k + 1)
        return z3.Or([rel(v, w) for rel in self.steps.values()])

    def prop(self, p: Callable[[Vars], z3.BoolRef], k: int) -> z3.BoolRef:
        return p(self.vars(k))

    def bounds(self, k: int) -> z3.BoolRef:
        return z3.BoolVal(True)  # unbounded integers: nothing is known of an arbitrary state

    def decode(
        self, model: z3.ModelRef, k: int
    ) -> tuple[tuple[tuple[int, ...], ...], tuple[str, ...]]:
        states = tuple(
            tuple(model.eval(x, model_completion=True).as_long() for x in self.state(i))
            for i in range(k + 1)
        )
        labels = []
        for i in range(k):
            v, w = self.vars(i), self.vars(i + 1)
            labels.append(
                next(
                    lab
                    for lab, rel in self.steps.items()
                    if z3.is_true(model.eval(rel(v, w), True))
                )
            )
        return states, tuple(labels)


def counter(limit: int) -> PureUnrolling:
    """``x`` counts from 0 up to ``limit`` (event ``inc``) and is then reset to 0 (``reset``).

    >>> from gravitas_smt.verify.induction import k_induction
    >>> k_induction(counter(5), lambda v: v["x"] <= 5).verdict.value
    'VALID'
    >>> r = k_induction(counter(5), lambda v: v["x"] <= 3); r.verdict.value, r.k, r.trace
    ('NOT VALID', 4, ('inc', 'inc', 'inc', 'inc'))
    """
    return PureUnrolling(
        ("x",),
        lambda v: v["x"] == 0,
        {
            "inc": lambda v, w: z3.And(v["x"] < limit, w["x"] == v["x"] + 1),
            "reset": lambda v, w: z3.And(v["x"] == limit, w["x"] == 0),
        },
    )


class SystemUnrolling:
    """The project's Z3 unrolling of a :class:`~gravitas_smt.ts.system.TransitionSystem`, seen as an
    :class:`~.induction.Unrolling`.

    Built on :class:`gravitas_smt.encode.unroll.Unrolling` without stuttering
    (every step fires an edge, so simple paths are loop-free paths of the
    model). Properties are :mod:`gravitas_smt.lang` expressions; a state is
    the control location and every variable some edge writes (the others are
    constants of the encoding).

    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> from gravitas_smt.lang.build import le
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.verify.induction import k_induction
    >>> lay = Layout([VarDecl("x", (0,), lo=0, hi=9)])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> edge = Edge(0, 0, "inc", guard=le("x", 2), update=inc)
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (edge,))
    >>> r = k_induction(SystemUnrolling(ts), le("x", 2)); r.verdict.value, r.trace
    ('NOT VALID', ('inc', 'inc', 'inc'))
    """

    def __init__(self, system) -> None:
        from ..encode.unroll import Unrolling as Z3Unrolling

        self.system = system
        self.u = Z3Unrolling(system, stutter=False)

    def state(self, k: int) -> list[z3.ExprRef]:
        st = self.u.state(k)
        return [self.u.loc(k)] + [t for n in self.u.written for t in st.vals[n]]

    def init(self) -> z3.BoolRef:
        return self.u.init()

    def trans(self, k: int) -> z3.BoolRef:
        return z3.And(self.u.trans(k))

    def prop(self, p, k: int) -> z3.BoolRef:
        """A lang expression at step ``k``; a callable ``(self, k) -> BoolRef`` is applied as is."""
        from ..encode.z3expr import as_bool

        if callable(p):
            return p(self, k)
        return as_bool(self.u.prop(p, k))

    def bounds(self, k: int) -> z3.BoolRef:
        return z3.And(self.u.ranges(k))

    def decode(self, model: z3.ModelRef, k: int):
        d = self.u.decode(model, k)
        return d.states, d.trace
