"""The indexed fronts (explicit/fronts.py) prune exactly what the pairwise scan of the whole front prunes.

- on random sequences of resource vectors, fed as the search feeds them (a vector is asked about,
  kept when not dominated), :class:`Antichains` with every front indexed from its second vector and
  a reference written from the relation alone (keep every vector, drop one some kept vector is no
  smaller than in every coordinate, retire the kept ones a new one is no smaller than) agree on
  every answer, every count and every retired state;
- whole searches (random resource models, the bundled CSP# examples, the corpus models with PAT
  output, the survey and the pipeline family) with every front indexed and with none give the same
  verdict, value, witness and figures: the explored states are the very same ones;
- the chain of pairwise incomparable states that made the scan quadratic is linear now.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.api import check
from gravitas_smt.csp import load_model, parse_model
from gravitas_smt.csp.compile import build_system
from gravitas_smt.errors import ModelError
from gravitas_smt.explicit import dominance, fronts
from gravitas_smt.explicit.dominance import Antichains
from gravitas_smt.mission import generate_mission
from gravitas_smt.planning import plan
from gravitas_smt.ts.resources import analyse
from tests._twins import slow_twin
from tests.explicit.test_explicit_dominance import resource_models

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "csp"
#: the corpus folders with PAT's saved output, and their models the explicit engine answers within seconds
PAT_MODELS = (
    "thiago-amaral+3806ict-assignment/pat/return_home.csp",
    "thiago-amaral+3806ict-assignment/pat/collect_survivors.csp",
    "jfernando02+3806ict_assignment_3/pat/explore.csp",
    "jfernando02+3806ict_assignment_3/pat/collect_survivors.csp",
    "jfernando02+3806ict_assignment_3/pat/return_home.csp",  # a model error, the same with both
    "omar-thompson+3806ICT_Final_Assignment/pat/collect_survivors.csp",
    "omar-thompson+3806ICT_Final_Assignment/pat/validator.csp",
)


def _antichains(d: int, supersede: bool) -> Antichains:
    """An :class:`Antichains` over ``d`` resources whose states are ``(place, vector)`` pairs."""
    names = [f"r{k}" for k in range(d)]
    decls = "".join(f"var {n} = 0;" for n in names)
    body = " ".join(f"{n} = {n} + 1;" for n in names)
    model = parse_model(f"{decls}\nP() = a{{{body}}} -> P();\n#assert P() reaches (r0 >= 0) with max(r0);\n")
    ts = build_system(model, model.assertions[0].process)
    an = analyse(ts, None, None, None)
    assert len(an.resources) == d
    out = Antichains(ts, an, supersede=supersede)
    out.place = lambda s: s[0]
    out.vector = lambda s: s[1]
    return out


class Reference:
    """The relation itself, as the plain lists applied it: every kept vector scanned."""

    def __init__(self, supersede: bool) -> None:
        self.supersede = supersede
        self.fronts: dict = {}
        self.dropped = 0
        self.retired = 0

    def dominated(self, place, x) -> bool:
        for y, _ in self.fronts.get(place, []):
            if all(a >= b for a, b in zip(y, x, strict=True)):
                self.dropped += y != x
                return True
        return False

    def keep(self, place, x, i) -> set[int]:
        front = self.fronts.setdefault(place, [])
        gone = {j for y, j in front if all(a >= b for a, b in zip(x, y, strict=True))} if self.supersede else set()
        front[:] = [(y, j) for y, j in front if j not in gone] + [(x, i)]
        self.retired += len(gone)
        return gone


@st.composite
def vector_runs(draw):
    d = draw(st.sampled_from([1, 2, 2, 3, 4]))
    spread = draw(st.sampled_from([1, 2, 4, 30]))  # narrow: many ties and equal coordinates
    coord = st.integers(-spread, spread)
    run = draw(st.lists(st.tuples(st.integers(0, 2), st.tuples(*[coord] * d)), min_size=1, max_size=300))
    walk = draw(st.lists(st.tuples(*[st.integers(-1, 1)] * d), max_size=150))
    if walk:  # a walk: each vector one step from the one before, often incomparable, often a little better
        at = [0] * d
        for step in walk:
            at = [a + b for a, b in zip(at, step, strict=True)]
            run.append((draw(st.sampled_from([0, 0, 0, 1])), tuple(at)))
    if draw(st.booleans()):  # a chain of pairwise incomparable vectors, as in the quadratic model
        run += [(0, tuple((-k if c == 0 else (c + 1) * k) for c in range(d))) for k in range(draw(st.integers(1, 60)))]
    return d, run


@settings(max_examples=40, deadline=None)
@given(vector_runs(), st.booleans(), st.sampled_from([1, 2, 3]), st.sampled_from([1, 2, 512]))
def test_an_indexed_front_prunes_and_retires_exactly_what_the_scan_does(vectors, supersede, index_at, load):
    _agree(vectors, supersede, index_at, load, (min(load, 8), min(load + 1, 32)))


def _agree(vectors, supersede: bool, index_at: int, load: int, boxes: tuple[int, int]) -> None:
    """:class:`Antichains` with fronts indexed from ``index_at`` vectors, blocks of ``load`` and k-d trees of
    ``boxes`` (leaf, buffer), fed ``vectors``: every answer, count and retired state the reference's."""
    d, run = vectors
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(dominance, "INDEX_AT", index_at)
        mp.setattr(fronts, "LOAD", load)  # blocks of 2 to 3 entries: every split, every tie across blocks
        mp.setattr(fronts, "LEAF", boxes[0])  # leaves of one vector up, buffers of one up: every merge
        mp.setattr(fronts, "BUFFER", boxes[1])
        ours = _antichains(d, supersede)
        retired: list[int] = []
        ours.retire = retired.append
        ref = Reference(supersede)
        for i, (place, x) in enumerate(run):
            drop, at, vec = ours.dominated((place, x))
            assert (at, vec) == (place, x)
            assert drop == ref.dominated(place, x), (i, place, x)
            assert ours.dropped == ref.dropped
            if not drop:
                retired.clear()
                ours.keep(place, x, i)
                assert set(retired) == ref.keep(place, x, i) and len(retired) == len(set(retired))
        assert ours.retired == ref.retired
        for place, front in ref.fronts.items():
            maximal = {y for y, _ in front
                       if not any(z != y and all(a >= b for a, b in zip(z, y, strict=True)) for z, _ in front)}
            got = ours.fronts[place]
            kept = {y for y, _ in got} if type(got) is list else set(got.vectors())
            if supersede or type(got) is not list:
                assert kept == maximal
            else:
                assert kept == {y for y, _ in front}


@st.composite
def wide_runs(draw):
    """Three or four resources, fronts of many vectors incomparable in every way: random points of a plane
    (an antichain), the breadth-first levels of moves that trade one resource for another (every pair
    incomparable), points of a cube (most dominated), and a walk that often rises (kept vectors retired in
    numbers: the trees' dead outnumber the live), in any mix and order."""
    d = draw(st.sampled_from([3, 4]))
    spread = draw(st.sampled_from([3, 50, 10**6]))
    run: list = []
    for kind in draw(st.lists(st.sampled_from(["plane", "levels", "cube", "rise"]), min_size=1, max_size=3)):
        n = draw(st.integers(1, 150))
        if kind == "plane":
            for _ in range(n):
                v = draw(st.tuples(*[st.integers(0, spread)] * (d - 1)))
                run.append((0, (*v, spread * d - sum(v))))
        elif kind == "levels":  # (-level, the trades): d - 1 moves, each +2 of one resource and -1 of the next
            lev = 0
            while n > 0:
                for moves in _compositions(lev, d - 1):
                    run.append((0, (-lev, *(2 * moves[c] - moves[c - 1] for c in range(d - 1)))))
                    n -= 1
                lev += 1
        elif kind == "cube":
            run += [(draw(st.integers(0, 1)), draw(st.tuples(*[st.integers(-spread, spread)] * d))) for _ in range(n)]
        else:
            at = [0] * d
            for step in draw(st.lists(st.tuples(*[st.integers(-1, 2)] * d), min_size=n, max_size=n)):
                at = [a + b for a, b in zip(at, step, strict=True)]
                run.append((0, tuple(at)))
    return d, run


def _compositions(total: int, parts: int):
    """Every tuple of ``parts`` naturals summing to ``total``."""
    if parts == 1:
        yield (total,)
        return
    for k in range(total + 1):
        for rest in _compositions(total - k, parts - 1):
            yield (k, *rest)


@settings(max_examples=15, deadline=None)  # the fast tier; 600 in the slow twin below
@given(wide_runs(), st.booleans(), st.sampled_from([1, 8]), st.sampled_from([(1, 1), (1, 2), (2, 3), (8, 32)]))
def test_a_wide_front_in_three_and_four_dimensions_prunes_exactly_what_the_scan_does(vectors, supersede, index_at,
                                                                                     boxes):
    _agree(vectors, supersede, index_at, 512, boxes)


def _figures(r):
    x = r.stats.extra
    return (r.verdict, r.value, r.witness, r.stats.states, r.stats.transitions, x.get("dominated_states"),
            x.get("retired_states"), x.get("chained_states"))


def _both(fn):
    """``fn()`` with every front indexed from its second vector, and with none indexed: their figures."""
    out = []
    for at in (1, 10**9):
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(dominance, "INDEX_AT", at)
            mp.setattr(fronts, "LOAD", 2)
            mp.setattr(fronts, "LEAF", 1)
            mp.setattr(fronts, "BUFFER", 2)
            try:
                out.append(fn())
            except ModelError as exc:
                out.append(("model error", str(exc), exc.trace))
    return out


@settings(max_examples=10, deadline=None)
@given(resource_models())
def test_indexed_and_plain_fronts_explore_the_same_states(text):
    model = parse_model(text)
    for bnb in (None, False):
        ix, plain = _both(lambda bnb=bnb: _figures(check(model, 0, max_states=200_000, branch_and_bound=bnb)))
        assert ix == plain


def _assertions():
    out = []
    for f in sorted(EXAMPLES.glob("*.csp")):
        out += [(f, k) for k, a in enumerate(load_model(f).assertions) if "reaches" in a.text]
    return out


@pytest.mark.parametrize(("path", "index"), _assertions(), ids=lambda p: p.name if isinstance(p, Path) else str(p))
def test_the_bundled_examples_answer_the_same_with_indexed_fronts(path, index):
    model = load_model(path)
    ix, plain = _both(lambda: _figures(check(model, index)))
    assert ix == plain


@pytest.mark.slow
@pytest.mark.parametrize("rel", PAT_MODELS)
def test_the_corpus_models_with_pat_output_answer_the_same_with_indexed_fronts(corpus_dir, rel):
    model = load_model(corpus_dir / rel)
    for k, a in enumerate(model.assertions):
        if "reaches" in a.text:
            ix, plain = _both(lambda k=k: _figures(check(model, k, max_states=100_000)))
            assert ix == plain


@pytest.mark.parametrize(("level", "areas", "seed", "bnb"), [(2, 5, 1, True), (2, 4, 3, False), (1, 6, 2, True)])
def test_survey_plans_are_the_same_with_indexed_fronts(level, areas, seed, bnb):
    m = generate_mission(areas, seed)
    ix, plain = _both(lambda: plan(m, level, "explicit", branch_and_bound=bnb))
    assert (ix.status, ix.lambda_, ix.plan, ix.stats.states) == (plain.status, plain.lambda_, plain.plan,
                                                                  plain.stats.states)


@pytest.mark.parametrize(("n", "seed"), [(5, 1), (6, 3)])
def test_the_pipeline_family_answers_the_same_with_indexed_fronts(n, seed):
    from gravitas_smt.gtn import to_csp
    from tests.gtn.pipeline_oracle import family

    model = parse_model(to_csp(family.pipeline(n, seed)))
    for bnb in (None, False):
        ix, plain = _both(lambda bnb=bnb: _figures(check(model, 0, branch_and_bound=bnb)))
        assert ix == plain


def _chain(n: int) -> float:
    model = parse_model(f"var n = 0; var x = 0; var L = 0;\n"
                        f"P() = [n < {n}] a{{n = n + 1; x = x + 2; L += 1;}} -> P();\n"
                        "#assert P() reaches (x >= 0) with max(L);\n")
    c = time.process_time()
    r = check(model, 0, branch_and_bound=False)
    assert r.value == n and r.stats.states == n + 1 and r.stats.extra["indexed_fronts"] == 1
    return time.process_time() - c


def test_a_chain_of_incomparable_states_is_searched_in_linear_time():
    """The quadratic case of the fourth audit: (-k, 2k, k) at one place, 18.7 s for 5,000 states by the scan."""
    small, large = _chain(2_000), _chain(8_000)
    assert large < 8 * small + 1.0  # 4x the states: about 4x the time (the scan took 16x)


test_an_indexed_front_prunes_and_retires_exactly_what_the_scan_does_many = slow_twin(
    test_an_indexed_front_prunes_and_retires_exactly_what_the_scan_does, max_examples=600
)
test_a_wide_front_in_three_and_four_dimensions_prunes_exactly_what_the_scan_does_many = slow_twin(
    test_a_wide_front_in_three_and_four_dimensions_prunes_exactly_what_the_scan_does, max_examples=600
)
test_indexed_and_plain_fronts_explore_the_same_states_many = slow_twin(
    test_indexed_and_plain_fronts_explore_the_same_states, max_examples=300
)
