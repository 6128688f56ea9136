"""A relaxed suffix after step ``k``: a certificate that no longer plan exists (after OMTPlan).

OMTPlan appends a *relaxed* suffix after the last step of its unrolling and
accepts "no plan" only when even the relaxed problem has none. Here the
relaxation is of the transition system's runs from a state reachable at step
``k`` (within ``k`` steps, because of the stutter step):

- guards are dropped, so the control location may move to any location
  reachable from ``loc@k`` in the location graph (the graph of the edges,
  whatever their guards say);
- every variable that no edge reachable from there writes keeps its value;
  every other one is summarised by how those edges write it, from the
  statements alone (:func:`effects`): only ``+= c`` / ``x = x + c`` with
  ``c >= 0`` ("up": it never decreases), only ``-= c`` ("down"), only
  constants ("set": the current value or one of them), else "any" (a value
  in its declared range); :mod:`gravitas_smt.ts.effects` holds that summary,
  which :mod:`gravitas_smt.ts.gains` and :mod:`.potential` trust too.

The certificate also needs the model not to go wrong later, because the
explicit engine would report a faulty step (division by zero, a write
outside a range) that it meets while exhausting the state space: so it is
accepted only when no edge can fault from a relaxed state either (its guard
evaluated there, and its update when the guard holds: :meth:`RelaxedSuffix.fault`).
Well-guarded models (``x < 7`` before ``x++`` on ``{0..7}``) pass.

Soundness: along any real run from the step-``k`` state, the location stays
in the reachable part of the graph, and each variable changes only by the
writes of edges there, so its final value satisfies its summary; values stay
in their declared ranges because a write outside one is a fault, which runs
exclude. So the relaxed end states include every state reachable from step
``k`` on; if none of them satisfies the goal (or beats the best objective
value found), no run of any length does. Every run longer than ``k`` passes
through a state at step ``k``, and every shorter one has been searched, so
the answer is complete at horizon ``k`` (:func:`gravitas_smt.encode.bmc.bmc_reaches`
reports the reason).

>>> from gravitas_smt.lang.ast import Assign, Block, Const, Name
>>> e = effects(Block((Assign(Name("x"), "+=", Const(2)), Assign(Name("y"), "=", Const(0)))), {"x", "y"})
>>> sorted(e.items())
[('x', 'up'), ('y', ('set', frozenset({0})))]
"""

from __future__ import annotations

import networkx as nx
import z3

from ..ts.blocks import BlockSystem, base_system, chain
from ..ts.effects import Effect, effects, join
from ..ts.system import TransitionSystem
from .z3expr import SymState, as_bool


class RelaxedSuffix:
    """Per control location, the summary of every write reachable from it (see the module docstring)."""

    def __init__(self, system: TransitionSystem | BlockSystem, written: tuple[str, ...]) -> None:
        self.system = system
        names = set(written)
        g = nx.DiGraph()
        g.add_nodes_from(range(len(system.locations)))
        own: dict[int, dict[str, Effect]] = {}
        for i, e in enumerate(system.edges):
            g.add_edge(e.src, e.dst)
            for part in chain(system, i):  # a block edge writes what its parts write
                effects(part.update, names, own.setdefault(e.src, {}))
        cond = nx.condensation(g)
        summary: dict[int, dict[str, Effect]] = {}
        for c in reversed(list(nx.topological_sort(cond))):
            acc: dict[str, Effect] = {}
            for loc in cond.nodes[c]["members"]:
                for n, eff in own.get(loc, {}).items():
                    acc[n] = join(acc.get(n), eff)
            for succ in cond.successors(c):
                for n, eff in summary[succ].items():
                    acc[n] = join(acc.get(n), eff)
            summary[c] = acc
        groups: dict[tuple, list[int]] = {}
        for loc, c in cond.graph["mapping"].items():
            key = tuple(sorted(summary[c].items(), key=lambda kv: kv[0]))
            groups.setdefault(key, []).append(loc)
        #: (summary as sorted (name, effect) pairs, the locations that have it)
        self.groups = tuple((dict(key), tuple(sorted(locs))) for key, locs in groups.items())

    def state(self, u, k: int) -> tuple[list[z3.BoolRef], SymState]:
        """Constraints tying the relaxed end state to step ``k`` of ``u``, and that state."""
        pre = u.state(k)
        vals: dict[str, list] = {}
        cons: list[z3.BoolRef] = []
        for name, terms in pre.vals.items():
            if name not in u.written:
                vals[name] = list(terms)
                continue
            d = u.layout[name].decl
            rel = [u.term(f"{name}~{i}", k, d.is_bool) for i in range(len(terms))]
            vals[name] = rel
            if not d.is_bool:
                for t in rel:
                    if d.lo is not None:
                        cons.append(t >= d.lo)
                    if d.hi is not None:
                        cons.append(t <= d.hi)
        for summary, locs in self.groups:
            here = z3.Or([u.loc(k) == loc for loc in locs])
            parts = []
            for name in u.written:
                eff = summary.get(name)
                for t0, t in zip(pre.vals[name], vals[name], strict=True):
                    if eff is None:
                        parts.append(t == t0)
                    elif eff == "up":
                        parts.append(t >= t0)
                    elif eff == "down":
                        parts.append(t <= t0)
                    elif isinstance(eff, tuple):
                        parts.append(z3.Or([t == t0, *[t == _const(c, t) for c in sorted(eff[1], key=repr)]]))
            if parts:
                cons.append(z3.Implies(here, z3.And(parts)))
        return cons, SymState(vals)


    def fault(self, u, end: SymState) -> z3.BoolRef:
        """Some edge goes wrong from the relaxed state ``end`` (any edge: a sound over-approximation).

        On a large-block system, any edge of the original: the relaxed state
        also covers the states inside a block, where its later parts run.
        """
        out = []
        # the condition reads no location: each distinct (guard, update) once (return_home: 16 of 30,381 edges)
        for e in {(e.guard, e.update): e for e in base_system(self.system).edges}.values():
            g_state = end.copy()
            guard = as_bool(u.enc.expr(e.guard, g_state))
            if g_state.faults:
                out.append(g_state.fault())
            after = u.enc.block(e.update, end.copy())
            if after.faults:
                out.append(z3.And(guard, after.fault()))
        return z3.Or(out) if out else z3.BoolVal(False)


def _const(c, like: z3.ExprRef) -> z3.ExprRef:
    return z3.BoolVal(bool(c)) if z3.is_bool(like) else z3.IntVal(int(c))
