"""Z3 on the unrolling of a GTN's system agrees with the direct GTN semantics on the optimum.

On the random GTNs of the round-trip test (those whose conversions are all
tabulated or integer-linear, so that the system has no user function), the
compiled system is unrolled (:class:`gravitas_smt.encode.unroll.Unrolling`) to
the depth of its breadth-first search, which every reachable state is within,
and ``z3.Optimize`` maximises Λ at the last step under the goal (stutter steps
cover shorter plans). The Z3 witness is decoded and replayed on the system.
"""

from __future__ import annotations

import z3
from hypothesis import HealthCheck, assume, given, settings

from gravitas_smt.encode.unroll import Unrolling
from gravitas_smt.gtn import GTN, gtn_system, optimum, resolve
from gravitas_smt.lang.ast import Name
from gravitas_smt.lang.interp import evaluate
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import System
from tests._twins import slow_twin
from tests.gtn.test_roundtrip import gtns


def bfs_depth(system: System) -> int:
    """The largest breadth-first distance of a reachable state from the initial one."""
    init = system.initial()
    seen = {system.key(init)}
    layer, depth = [init], 0
    while True:
        nxt = []
        for s in layer:
            for _, t in system.successors(s):
                k = system.key(t)
                if k not in seen:
                    seen.add(k)
                    nxt.append(t)
        if not nxt:
            return depth
        layer, depth = nxt, depth + 1


def smt_optimum(g: GTN) -> int | None:
    system = gtn_system(g)
    goal, lam = resolve(g).goal, Name(g.objective)
    k = bfs_depth(system)
    u = Unrolling(system)
    opt = z3.Optimize()
    opt.add(u.init(), *(c for j in range(k) for c in u.trans(j)), u.prop(goal, k))
    opt.maximize(u.prop(lam, k))
    answer = opt.check()
    assert answer != z3.unknown
    if answer == z3.unsat:
        return None
    decoded = u.decode(opt.model(), k)
    r = replay(system, decoded.trace)
    assert r.ok, r.reason
    value = opt.model().eval(u.prop(lam, k)).as_long()
    assert any(
        evaluate(goal, system.env, s[1]) and s[1][system.layout[g.objective].offset] == value
        for s in r.states
    )
    return value


def _check(g: GTN) -> None:
    assume(not resolve(g).funcs)
    direct = optimum(g)
    assert smt_optimum(g) == (direct.value if direct else None)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_z3_agrees_with_the_direct_semantics_quick(g):
    _check(g)


test_z3_agrees_with_the_direct_semantics = slow_twin(
    test_z3_agrees_with_the_direct_semantics_quick, max_examples=35, name="test_z3_agrees_with_the_direct_semantics"
)
