"""Laws of the explicit engine, checked on random models and on every bundled example.

- BFS witness length equals the true shortest distance (networkx) on random graphs encoded as CSP#;
- replaying any witness (ts/replay.py) reaches a state satisfying the goal;
- the compiled transition system and the term-level exploration give the same state graph.
"""

from __future__ import annotations

import networkx as nx
import pytest
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.csp import load_model, parse_model
from gravitas_smt.csp.compile import TermSystem, compile_system
from gravitas_smt.csp.semantics import Semantics, resolve_conditions
from gravitas_smt.explicit.store import Search
from gravitas_smt.lang.codegen import compile_expr
from gravitas_smt.result import Verdict
from gravitas_smt.ts.replay import replay
from tests._twins import slow_twin


@st.composite
def graphs(draw):
    n = draw(st.integers(2, 7))
    edges = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=14, unique=True))
    target = draw(st.integers(0, n - 1))
    return n, edges, target


def encode(n: int, edges, target: int, style: str) -> str:
    """The graph as CSP#: one guarded event per edge, in one of two styles."""
    if style == "data":
        branches = [f"[s == {a}] go.{a}.{b}{{s = {b};}} -> P()" for a, b in edges] or ["Stop"]
        body = " [] ".join(branches)
        return f"var s:{{0..{n - 1}}} = 0;\nP() = {body};\n#define goal (s == {target});\n#assert P() reaches goal;"
    # control style: one process per node, no variables but a visit counter
    lines = [f"N{a}() = " + (" [] ".join(f"go.{a}.{b} -> N{b}()" for x, b in edges if x == a) or "Stop") + ";" for a in range(n)]
    lines.append("var at = 0;")
    lines.append("P() = N0();\n#assert P() reaches goal;\n#define goal (at == 1);")
    return "\n".join(lines)


@settings(max_examples=30, deadline=None)
@given(graphs(), st.sampled_from(["bfs", "dfs"]))
def test_bfs_witness_is_a_shortest_path_and_replays(g, order):
    n, edges, target = g
    model = parse_model(encode(n, edges, target, "data"))
    result = check(model, 0, search=order)
    graph = nx.DiGraph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(edges)
    reachable = nx.has_path(graph, 0, target)
    assert result.verdict is (Verdict.VALID if reachable else Verdict.NOT_VALID)
    if not reachable:
        return
    if order == "bfs":
        assert len(result.witness) == nx.shortest_path_length(graph, 0, target)
    a = model.assertions[0]
    sem = Semantics(model)
    system = compile_system(sem, a.process)
    goal = compile_expr(resolve_conditions(a.condition, model.conditions), sem.env)
    r = replay(system, result.witness)
    assert r.ok and any(goal(s[1]) for s in r.states)
    # the witness is a path of the graph
    walk = [0] + [int(ev.split(".")[2]) for ev in result.witness]
    assert all(graph.has_edge(x, y) for x, y in zip(walk, walk[1:], strict=False)) and walk[-1] == target


test_bfs_witness_is_a_shortest_path_and_replays_many = slow_twin(
    test_bfs_witness_is_a_shortest_path_and_replays, max_examples=60
)


@settings(max_examples=40, deadline=None)
@given(graphs())
def test_deadlock_witness_is_a_shortest_path_to_a_sink(g):
    n, edges, _ = g
    model = parse_model(encode(n, edges, 0, "control").replace("reaches goal", "deadlockfree"))
    graph = nx.DiGraph()
    graph.add_nodes_from(range(n))
    graph.add_edges_from(edges)
    dist = nx.single_source_shortest_path_length(graph, 0)
    sinks = [v for v in dist if graph.out_degree(v) == 0]
    result = check(model, 0)
    if not sinks:
        assert result.verdict is Verdict.VALID
    else:
        assert result.verdict is Verdict.NOT_VALID
        assert len(result.witness) == min(dist[v] for v in sinks)


def _graph(system):
    search = Search(system, edges=True)
    search.run(lambda i, s, nxt: False)
    return search


EXAMPLE_PROCESSES = sorted(
    {(p.name, a.process) for p in (EXAMPLES / "csp").glob("*.csp") for a in load_model(p).assertions},
    key=repr,
)


@pytest.mark.parametrize("name,proc", EXAMPLE_PROCESSES, ids=[f"{n}:{p.name}" for n, p in EXAMPLE_PROCESSES])
def test_compiled_and_term_level_exploration_agree(name, proc):
    model = load_model(EXAMPLES / "csp" / name)
    compiled = compile_system(Semantics(model), proc)
    assert compiled is not None, "every example compiles to a finite transition system"
    a, b = _graph(compiled), _graph(TermSystem(Semantics(model), proc))
    assert a.edges == b.edges
    assert [s[1] for s in a.store.states] == [s[1] for s in b.store.states]
    assert [compiled.terminated(s) for s in a.store.states] == [
        b.system.terminated(s) for s in b.store.states
    ]
