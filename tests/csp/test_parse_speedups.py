"""The parser's speed-ups change no parse: the AST, spans included, is the one lark's own callbacks give.

:func:`gravitas_smt.csp.parser._pass_single_children` replaces lark's callback of every one-symbol ``?rule``
alternative by ``children[0]``, and :class:`ToAst` dispatches through its own table. Both are compared here
with a Lark built the plain way (same options, no post-lexer, no replaced callbacks) and lark's own
transformer dispatch, on every file of the PAT corpus and on generated mission models, node by node and
span by span (the AST's ``==`` leaves spans out, so the comparison is of a full dump).
"""

from __future__ import annotations

import dataclasses
import enum
from functools import cache

import pytest
from conftest import CORPUS
from lark import Lark, Transformer_NonRecursive

from gravitas_smt.csp import parser
from gravitas_smt.csp.transform import ToAst
from gravitas_smt.errors import GravitasError
from gravitas_smt.gtn.to_csp import emit
from gravitas_smt.mission import generate_mission
from gravitas_smt.mission.build import mission_model


@cache
def _plain_lark() -> Lark:
    return Lark(parser.GRAMMAR.read_text(encoding="utf-8"), parser="lalr",
                start=["start", "expr_entry", "block_entry", "ltl_entry"],
                propagate_positions=True, maybe_placeholders=True, cache=True)


class _LarkDispatch(ToAst):
    """ToAst with lark's own per-node dispatch (its ``v_args`` wrappers) and token visits."""

    def __init__(self, filename, text):
        super().__init__(filename, text)
        self.__visit_tokens__ = True

    _call_userfunc = Transformer_NonRecursive._call_userfunc


def _dump(o):
    """Every field, spans included (the cached ``_hash`` of a process left out: it is derived)."""
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return (type(o).__name__, *((f.name, _dump(getattr(o, f.name))) for f in dataclasses.fields(o)
                                    if f.name != "_hash"))
    if isinstance(o, (list, tuple)):
        return tuple(_dump(x) for x in o)
    if isinstance(o, dict):
        return tuple(sorted((repr(k), _dump(v)) for k, v in o.items()))
    if isinstance(o, enum.Enum):
        return repr(o)
    return repr(o)


def _both(text: str, filename: str | None):
    try:
        ready = parser.prepare(text, filename)
    except GravitasError:
        return None, None  # refused by the pre-scan: lark never runs
    out = []
    for lark, transformer in ((parser._lark(), ToAst(filename, ready)),
                              (_plain_lark(), _LarkDispatch(filename, ready))):
        try:
            out.append(_dump(transformer.transform(lark.parse(ready, start="start"))))
        except Exception as exc:  # noqa: BLE001 - both must fail alike
            out.append(f"{type(exc).__name__}: {exc}")
    return tuple(out)


def test_the_single_child_pass_applies_here():
    """A lark whose internals differ would leave the pass a no-op: slower, never wrong; here it applies."""
    fresh = Lark(parser.GRAMMAR.read_text(encoding="utf-8"), parser="lalr",
                 start=["start", "expr_entry", "block_entry", "ltl_entry"],
                 propagate_positions=True, maybe_placeholders=True, cache=True)
    assert parser._pass_single_children(fresh) > 20


def _corpus_cases():
    """Every corpus file; of the 60 generated mazes (10 per size and folder) the ``_0`` of each in the fast tier,
    the rest, the dearest half of this sweep, in the slow tier."""
    for path in sorted(CORPUS.rglob("*.csp")):
        maze = path.parent.name in ("mazes", "mazesoriginal") and not path.stem.endswith("_0")
        yield pytest.param(path, marks=pytest.mark.slow) if maze else path


@pytest.mark.parametrize("path", _corpus_cases(), ids=lambda p: str(p.relative_to(CORPUS)))
def test_corpus_parses_to_the_same_ast_and_spans(path):
    fast, plain = _both(path.read_text(encoding="utf-8", errors="replace"), str(path))
    assert fast == plain


@pytest.mark.parametrize(("n", "seed", "level"), [
    (5, 1, 1), (8, 2, 2), pytest.param(14, 1, 2, marks=pytest.mark.slow)  # 14 areas: the slow tier
])
def test_mission_models_parse_to_the_same_ast_and_spans(n, seed, level):
    out = emit(mission_model(generate_mission(n, seed), level, frozenset()).gtn)
    for text in (out.lean, out.text):
        fast, plain = _both(text, None)
        assert fast == plain and fast is not None
