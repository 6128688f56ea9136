"""A GTN's model built from its declarations directly equals the parse of its CSP# text (the reference).

:func:`gravitas_smt.gtn.pipeline.gtn_model` no longer prints the lean CSP# text and parses it back:
:func:`~gravitas_smt.gtn.to_csp.emit` builds, beside each line, the declaration the parser reads from
it (expressions through :func:`~gravitas_smt.gtn.to_csp.as_read`), and those are resolved as a parsed
file's are. The text route (:func:`~gravitas_smt.gtn.pipeline.model_from_text`) is the reference: on
the bundled missions and GTNs and on random GTNs both routes give equal models (every field) and
equal transition systems; ``as_read`` is what the parser reads back from ``show``'s text on random
expressions and statements; a wrong ``as_read`` is caught.
"""

from __future__ import annotations

import importlib
from dataclasses import fields, replace
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gravitas_smt.csp.ast import ProcCall
from gravitas_smt.csp.compile import build_system
from gravitas_smt.csp.parser import parse_block_raw, parse_expr_raw
from gravitas_smt.gtn import pipeline
from gravitas_smt.gtn.load import load_gtn
from gravitas_smt.gtn.to_csp import as_read
from gravitas_smt.lang.ast import (
    Assign,
    Binary,
    Block,
    Const,
    Local,
    Name,
    Op,
)
from gravitas_smt.lang.show import show, show_stmt
from gravitas_smt.mission import generate_mission, load_mission
from gravitas_smt.mission.build import mission_model
from tests._twins import slow_twin
from tests.csp.test_parser_roundtrip import NAMES, _extend, _stmts

from .test_roundtrip import gtns

ROOT = Path(__file__).parents[2]
to_csp = importlib.import_module("gravitas_smt.gtn.to_csp")  # the package exports a function of that name
BINARY = [op for op in Op if op not in (Op.NEG, Op.NOT)]


def _same_model(g) -> None:
    """Both routes on ``g`` (computed anew: another object for the direct one) give equal models and systems."""
    pipeline._BY_TEXT.clear()  # built here, not shared from an earlier build of an equal GTN
    a, na = pipeline._model(replace(g))
    b, nb = pipeline.model_from_text(g)
    assert na == nb
    for f in fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "funcs":
            assert x == y  # the same functions (a conversion's bound method: equal, not identical)
        else:
            assert x == y, f.name
    sa, sb = build_system(a, ProcCall(na.root)), build_system(b, ProcCall(nb.root))
    assert type(sa) is type(sb)
    if hasattr(sa, "edges"):
        assert sa.locations == sb.locations and sa.edges == sb.edges and sa.initial() == sb.initial()
        assert sa.layout.decls == sb.layout.decls


def _bundled():
    for f in sorted((ROOT / "examples" / "missions").glob("*.json")):
        for level in (1, 2):
            yield f"{f.stem}-L{level}", lambda f=f, level=level: mission_model(load_mission(f), level).gtn
    for areas, seed in ((5, 1), (8, 2), (14, 1)):
        yield f"generated-{areas}-{seed}", lambda a=areas, s=seed: mission_model(generate_mission(a, s), 2).gtn
    for f in ("two_tasks.toml", "harbour.toml"):
        yield f, lambda f=f: load_gtn(str(ROOT / "examples" / "gtn" / f))
    yield "pipeline.py", lambda: load_gtn(str(ROOT / "examples" / "gtn" / "pipeline.py") + ":mission")


@pytest.mark.parametrize("make", [m for _, m in _bundled()], ids=[n for n, _ in _bundled()])
def test_bundled_gtns_give_the_parsed_model(make):
    _same_model(make())


# the fast tier; 60 in the slow twin below
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gtns())
def test_random_gtns_give_the_parsed_model(g):
    _same_model(g)


test_random_gtns_give_the_parsed_model_many = slow_twin(test_random_gtns_give_the_parsed_model, max_examples=60)


def _grow(children):
    # the round trip's trees, and what show prints otherwise than the parser builds it: implications
    return st.one_of(_extend(children), st.builds(Binary, st.just(Op.IMPLIES), children, children))


#: the round trip's expressions with negative literals (printed (-3): read back as a negation) and implications
EXPRS = st.recursive(st.one_of(st.integers(-10**6, 10**6).map(Const), st.booleans().map(Const), NAMES.map(Name)),
                     _grow, max_leaves=20)
#: the round trip's statements, blocks inside blocks (printed without braces) and locals of two dimensions
STMTS = st.lists(st.one_of(
    _stmts(2),
    st.lists(_stmts(1), max_size=3).map(lambda ss: Block(tuple(ss))),
    st.builds(lambda n, a, b: Local(n, None, (a, b)), NAMES, EXPRS, EXPRS),
    st.builds(lambda t, v: Assign(t, "=", v), NAMES.map(Name), EXPRS),
), min_size=1, max_size=4).map(lambda ss: Block(tuple(ss)))


@settings(max_examples=100, deadline=None)  # the fast tier; 300 in the slow twin below
@given(EXPRS)
def test_as_read_is_the_parse_of_the_printed_expression(e):
    assert as_read(e) == parse_expr_raw(show(e))


test_as_read_is_the_parse_of_the_printed_expression_many = slow_twin(
    test_as_read_is_the_parse_of_the_printed_expression, max_examples=300
)


@settings(max_examples=60, deadline=None)  # the fast tier; 200 in the slow twin below
@given(STMTS)
def test_as_read_is_the_parse_of_the_printed_statements(b):
    assert as_read(b) == parse_block_raw(show_stmt(b))


test_as_read_is_the_parse_of_the_printed_statements_many = slow_twin(
    test_as_read_is_the_parse_of_the_printed_statements, max_examples=200
)


def test_a_wrong_as_read_is_caught(monkeypatch):
    # a negative reward (Lambda += -3) is read back as a negation: without it the models differ
    from gravitas_smt.gtn.build import make_gtn
    from gravitas_smt.gtn.model import Task

    g = make_gtn([Task("a", reward=-3), Task("main", subtasks=("a",))], "main")
    _same_model(g)
    monkeypatch.setattr(to_csp, "as_read", lambda x, span=None: x)  # the GTN's expressions as they are
    with pytest.raises(AssertionError):
        _same_model(g)
