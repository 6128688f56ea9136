"""``[] p`` for a state proposition p: a breadth-first invariant check with the shortest counterexample."""

from __future__ import annotations

from collections.abc import Callable

from ..result import CheckResult, Verdict
from ..ts.system import System
from .reach import find_state
from .store import Limits


def invariant(
    system: System,
    prop: Callable[[tuple], object],
    text: str = "[] p",
    limits: Limits | None = None,
    order: str = "bfs",
) -> CheckResult:
    """VALID when every reachable state's values satisfy ``prop``; else the trace to a violation.

    >>> from gravitas_smt.ts.system import Edge, Location, TransitionSystem
    >>> from gravitas_smt.lang.decl import Layout, VarDecl
    >>> from gravitas_smt.lang.interp import Env
    >>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
    >>> lay = Layout([VarDecl("x", (0,))])
    >>> inc = Block((Assign(Name("x"), "+=", Const(1)),))
    >>> ts = TransitionSystem(lay, Env(lay), (Location("P"),), (Edge(0, 0, "inc", update=inc),))
    >>> invariant(ts, lambda v: v[0] < 2).witness
    ('inc', 'inc')
    """
    return find_state(system, lambda v: not prop(v), text, limits, order, found=Verdict.NOT_VALID)
