"""The compact state store: packing round-trips, identity as a dict of states would give it, retiring, widening.

The reference is the store this one replaced: a dict from ``(location, visible
values)`` to ids and a list of the states as first added (Python's ``True == 1``
included), so every id, every "new", every decoded state and every trace must
agree with it.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.csp import parse_model
from gravitas_smt.explicit.check import check_assertion
from gravitas_smt.explicit.store import Search, Store
from gravitas_smt.lang.ast import Assign, Block, Const, Name
from gravitas_smt.lang.decl import Layout, VarDecl
from gravitas_smt.lang.interp import Env
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import Edge, Location, TransitionSystem
from tests._twins import slow_twin


def system_of(decls, fixed: frozenset = frozenset()) -> TransitionSystem:
    """A system over ``decls`` whose one edge writes every variable but those named in ``fixed`` (the store keeps
    no cell nothing writes: a state added must have their initial values)."""
    lay = Layout(decls)
    put = Block(tuple(Assign(Name(d.name), "=", Const(0)) for d in decls if d.name not in fixed))
    return TransitionSystem(lay, Env(lay), (Location("A"),), (Edge(0, 0, "w", update=put),))


@st.composite
def layouts(draw):
    """A few variables: ranged (narrow or wide), unbounded, bool, arrays, some of them hvars."""
    out = []
    for k in range(draw(st.integers(0, 3))):
        kind = draw(st.sampled_from(["small", "wide", "free", "bool"]))
        size = draw(st.integers(1, 3))
        shape = (size,) if size > 1 else ()
        hidden = draw(st.booleans()) and draw(st.booleans())
        if kind == "bool":
            out.append(VarDecl(f"v{k}", (False,) * size, shape, is_bool=True, hidden=hidden))
        elif kind == "small":
            out.append(VarDecl(f"v{k}", (0,) * size, shape, lo=-3, hi=5, hidden=hidden))
        elif kind == "wide":
            out.append(VarDecl(f"v{k}", (0,) * size, shape, lo=-40000, hi=40000, hidden=hidden))
        else:
            out.append(VarDecl(f"v{k}", (0,) * size, shape, hidden=hidden))
    return out


def value_for(decl: VarDecl):
    if decl.is_bool:
        return st.booleans()
    if decl.lo is not None:
        return st.integers(decl.lo, decl.hi)
    # unbounded: mostly small, sometimes past 8, 16, 32 and 64 bits (the store widens, then marshals)
    return st.one_of(st.integers(-5, 5), st.sampled_from([200, -70000, 3_000_000_000, 2**40, -(2**70)]))


locations = st.one_of(
    st.integers(0, 5),
    st.sampled_from([300, 70_000, 2**33]),
    st.tuples(st.integers(0, 3), st.integers(0, 300)),  # a frame tuple (bytes, or four bytes an entry past 255)
    st.tuples(st.integers(0, 2), st.tuples(st.integers(0, 2))),  # a term id with channel buffers
)


@st.composite
def runs(draw):
    """Variables, which of them no edge writes (their cells keep the initial values), and states to add."""
    decls = draw(layouts())
    lay = Layout(decls)
    fixed = frozenset(draw(st.sets(st.sampled_from([d.name for d in decls])))) if decls else frozenset()
    init = lay.initial()
    values = st.tuples(*(st.just(init[i]) if lay.decl_at(i).name in fixed else value_for(lay.decl_at(i))
                         for i in range(lay.width)))
    states = draw(st.lists(st.tuples(locations, values), min_size=1, max_size=12))
    return decls, fixed, states


def identity(lay: Layout, state):
    loc, values = state
    return (loc, tuple(values[i] for i in lay.visible))


@settings(max_examples=30, deadline=None)
@given(runs(), st.data())
def test_store_agrees_with_a_dict_of_states(run, data):
    decls, fixed, states = run
    system = system_of(decls, fixed)
    lay = system.layout
    store = Store(system)
    ids: dict = {}
    first: list = []
    parents: list = []
    for n, s in enumerate(states):
        parent = data.draw(st.integers(-1, len(first) - 1)) if first else -1
        got = store.add(s, parent, f"e{n}")
        k = identity(lay, s)
        want = (ids[k], False) if k in ids else (len(first), True)
        if want[1]:
            ids[k] = len(first)
            first.append(s)
            parents.append((parent, f"e{n}"))
        assert got == want
    assert len(store) == len(first)
    for i, s in enumerate(first):
        back = store.states[i]
        assert back == s  # values equal (True == 1), location as given
        for p, v in enumerate(back[1]):  # bool variables come back as bools
            if lay.decl_at(p).is_bool:
                assert type(v) is bool
        assert (store.parent[i], store.event[i]) == parents[i]
    # every state re-added is found again, after all the widening the later ones caused
    for s in states:
        assert store.add(s, -1, None) == (ids[identity(lay, s)], False)


test_store_agrees_with_a_dict_of_states_many = slow_twin(test_store_agrees_with_a_dict_of_states, max_examples=60)


def test_hvar_values_are_kept_from_the_first_visit_and_left_out_of_identity():
    store = Store(system_of([VarDecl("x", (0,), lo=0, hi=3), VarDecl("h", (0,), hidden=True)]))
    assert store.add((0, (1, 7)), -1, None) == (0, True)
    assert store.add((0, (1, 9)), 0, "a") == (0, False)
    assert store.add((0, (2, 9)), 0, "b") == (1, True)
    assert list(store.states) == [(0, (1, 7)), (0, (2, 9))]


def test_a_value_past_the_declared_width_widens_every_row():
    store = Store(system_of([VarDecl("x", (0,)), VarDecl("b", (True,), is_bool=True)]))
    assert store.mode == "b"
    for v in (1, 2, 3):
        store.add((v, (v, True)), -1, None)
    store.add((0, (1000, False)), 0, "big")
    assert store.mode == "h"
    store.add((0, (2**80, False)), 0, "huge")
    assert store.mode == "o"
    assert list(store.states) == [(1, (1, True)), (2, (2, True)), (3, (3, True)), (0, (1000, False)),
                                  (0, (2**80, False))]
    assert [store.add(s, -1, None)[1] for s in list(store.states)] == [False] * 5
    assert store.trace(4) == ("huge",)


def test_a_retired_state_reads_as_none_and_comes_back_as_a_new_one():
    store = Store(system_of([VarDecl("x", (0,), lo=0, hi=9)]))
    for v in range(5):
        store.add((0, (v,)), v - 1, f"to{v}")
    store.retire(2)
    assert store.states[2] is None and store.states[3] == (0, (3,))
    assert store.add((0, (2,)), 4, "again") == (5, True)
    assert store.add((0, (3,)), 4, "x") == (3, False)
    assert store.trace(3) == ("to1", "to2", "to3")  # the retired state's parent and event stay


def test_the_index_grows_past_many_states():
    store = Store(system_of([VarDecl("x", (0,), lo=0, hi=10**6)]))
    for v in range(5000):
        assert store.add((v % 7, (v,)), -1, None) == (v, True)
    assert all(store.add((v % 7, (v,)), -1, None) == (v, False) for v in range(0, 5000, 37))
    assert store.nbytes() / len(store) < 60


DINING = (
    "#define N {n};\n"
    "Phil(i) = get.i.i -> get.i.(i+1)%N -> eat.i -> put.i.(i+1)%N -> put.i.i -> Phil(i);\n"
    "Fork(x) = get.x.x -> put.x.x -> Fork(x) [] get.(x-1+N)%N.x -> put.(x-1+N)%N.x -> Fork(x);\n"
    "{college}\n#assert College() deadlockfree;\n"
)
CLASSIC = "College() = || x:{0..N-1}@(Phil(x) || Fork(x));"
FREE = (
    "LastPhil(i) = get.i.(i+1)%N -> get.i.i -> eat.i -> put.i.i -> put.i.(i+1)%N -> LastPhil(i);\n"
    "College() = (|| x:{0..N-2}@(Phil(x) || Fork(x))) || LastPhil(N-1) || Fork(N-1);"
)


@pytest.mark.parametrize("n,college,verdict,states,transitions", [
    (4, CLASSIC, "NOT VALID", 60, 108),
    (4, FREE, "VALID", 189, 531),
    pytest.param(5, FREE, "VALID", 792, 2832, marks=pytest.mark.slow),  # five philosophers: the slow tier
])
def test_dining_on_terms_and_compiled_agree_state_for_state(n, college, verdict, states, transitions):
    """The counts are the previous store's; process terms (frames of flattened compositions) and the
    compiled transition system explore the same space; a deadlock's trace replays on both."""
    model = parse_model(DINING.format(n=n, college=college))
    for compiled in (False, None):
        r = check_assertion(model, model.assertions[0], compiled=compiled)
        assert (r.verdict.value, r.stats.states, r.stats.transitions) == (verdict, states, transitions)
        assert r.stats.extra["system"] == ("terms" if compiled is False else "compiled")
        if r.witness:
            assert r.witness == tuple(f"get.{i}.{i}" for i in range(n))


def test_a_frame_location_is_a_tuple_of_small_ints_and_decodes_to_its_term():
    from gravitas_smt.csp.compile import TermSystem
    from gravitas_smt.csp.semantics import Semantics

    model = parse_model(DINING.format(n=4, college=FREE))
    ts = TermSystem(Semantics(model), model.assertions[0].process)
    search = Search(ts)
    search.run(lambda i, s, nxt: False)
    locs = [s[0] for s in search.store.states]
    frames = [loc for loc in locs if type(loc) is tuple]
    assert len(frames) == len(locs) - 1  # all but the start term College()
    # the widest frame: 3 pairs (Phil(x) || Fork(x)) spliced in, LastPhil and its fork (a pair stays one component)
    assert max(len(f) for f in frames) == 1 + 5
    assert all(0 <= k < 16 for f in frames for k in f)
    assert "Phil(" in ts.describe(search.store.states[1]) and "LastPhil(" in ts.describe(search.store.states[1])
    assert search.stats().extra["store_bytes_per_state"] > 0


def test_a_witness_through_frames_replays():
    model = parse_model(DINING.format(n=3, college=CLASSIC))
    r = check_assertion(model, model.assertions[0], compiled=False)
    from gravitas_smt.csp.compile import build_system

    system = build_system(model, model.assertions[0].process, compiled=False)
    rep = replay(system, r.witness)
    assert rep.ok and not system.successors(rep.states[-1])


#: corpus models run on process terms (parallel compositions as frames): verdict, states, transitions and
#: witness length as the previous store (a dict of (term id, values) keys, commit cdfe439) gave them
CORPUS_TERMS = [
    ("afterdusk+cs3211-contract-signing/ContractSigningWithAttacker.csp", 0, "VALID", 994, 1583, 0),
    ("lunarmoon26+CS5232-IoT/test.csp", 0, "VALID", 506, 1088, 0),
    ("lunarmoon26+CS5232-IoT/test.csp", 1, "VALID", 49, 63, 7),
    ("binhnguyennus+cs4211-nus/eventDeadlock.csp", 0, "VALID", 6, 5, 5),
]


@pytest.mark.parametrize("path,index,verdict,states,transitions,length", CORPUS_TERMS,
                         ids=[f"{c[0].split('/')[-1]}#{c[1] + 1}" for c in CORPUS_TERMS])
def test_corpus_models_on_terms_explore_as_before(corpus_dir, path, index, verdict, states, transitions, length):
    from gravitas_smt.csp import load_model

    model = load_model(corpus_dir / path)
    r = check_assertion(model, model.assertions[index], compiled=False)
    assert (r.verdict.value, r.stats.states, r.stats.transitions) == (verdict, states, transitions)
    assert len(r.witness or ()) == length  # check_assertion replayed it before answering


@pytest.mark.slow
def test_dining_8_explores_as_before_and_packs_small():
    """N = 8 deadlock-free: 58,550 states, 344,300 transitions, as the previous store gave them."""
    model = parse_model(DINING.format(n=8, college=FREE))
    r = check_assertion(model, model.assertions[0], compiled=False)
    assert (r.verdict.value, r.stats.states, r.stats.transitions) == ("VALID", 58550, 344300)
    assert r.stats.extra["store_bytes_per_state"] <= 100
