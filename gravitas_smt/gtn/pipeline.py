"""One pipeline from a GTN to what the engines explore: CSP# text -> Model -> System.

A GTN reaches the engines only as its CSP# text reads: :func:`gtn_model` is the model the
project's own front end makes of :func:`~gravitas_smt.gtn.to_csp.to_csp`'s output, and
:func:`gtn_system` compiles that model like any other CSP# model. So a mission planned from
Python and the same mission written out with ``gravitas mission to-csp`` and checked with
``gravitas check`` are one model.

The text is not printed and re-read on the way: :func:`~.to_csp.emit` keeps, beside each line,
how to build the declaration the parser reads from it (``emit(..., read=True)``), and those are
resolved as a parsed file's are (:func:`~gravitas_smt.csp.model_of_items`), which saves the parse
(about half of a survey model's build). The text route stays the reference: :func:`model_from_text`
parses the lean text, and ``tests/gtn/test_read_items.py`` checks that both give equal models and
transition systems on the bundled missions and GTNs and on random GTNs.

Two things the text cannot carry are put back here: the constant tables,
emitted as never-written ``var`` arrays, become ``Model.consts`` again (out of
the state, visible to the encoders as constants), and the GTN's user functions
(including the ``lambda_<r>`` fallback conversions) are registered in
``Model.funcs``. The model is that of :attr:`Emitted.lean`, the same text with the
tables declared by size only (their values come from the GTN, so thousands of
distance-table numbers never go through the front end; the lines, and so every
span, are those of the full text, which becomes ``Model.text``). The model is kept
on the GTN (immutable), so ``gtn_model`` and ``gtn_system`` of one GTN build it once,
and shared by text between equal GTNs; so is the compiled transition system (a frozen
:class:`~gravitas_smt.ts.system.TransitionSystem`: a plan's replay in an engine and on the
mission model compile it once).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import lru_cache

from ..csp.ast import Model, ProcCall
from ..errors import InternalError
from .model import GTN
from .semantics import resolve
from .to_csp import CspNames, emit


def gtn_model(gtn: GTN) -> Model:
    """The parsed CSP# model of ``gtn`` (constant tables as constants, user functions registered).

    >>> from gravitas_smt.gtn.build import make_gtn
    >>> from gravitas_smt.gtn.model import Task
    >>> m = gtn_model(make_gtn([Task("main")], "main", consts={"T": (4, 5)}))
    >>> [d.name for d in m.variables], m.consts["T"], m.assertions[0].text
    (['Lambda'], (4, 5), 'main() reaches goal with max(Lambda)')
    """
    return _model(gtn)[0]


def gtn_model_and_names(gtn: GTN) -> tuple[Model, CspNames]:
    """:func:`gtn_model` and the :class:`CspNames` mapping its processes and events to tasks."""
    return _model(gtn)


@lru_cache(maxsize=16)
def _parse(lean: str, funcs: tuple[tuple[str, Callable], ...]) -> Model:
    from ..csp import parse_model

    return parse_model(lean, funcs=dict(funcs))


def _model(gtn: GTN) -> tuple[Model, CspNames]:
    kept = gtn.__dict__.get(_MODEL)
    if kept is None:
        from ..csp import model_of_items

        out = emit(gtn, read=True)
        g = resolve(gtn)
        key = (out.lean, tuple(sorted(g.funcs.items(), key=lambda kv: kv[0])))
        try:
            model = _BY_TEXT.get(key)
        except TypeError:  # an unhashable user function: no sharing
            key, model = None, None
        if model is None:
            model = model_of_items(out.declarations(), out.lean, funcs=g.funcs)
            if key is not None:
                _BY_TEXT[key] = model
                while len(_BY_TEXT) > 16:
                    _BY_TEXT.pop(next(iter(_BY_TEXT)))
        kept = _finish(model, out, g)
        object.__setattr__(gtn, _MODEL, kept)
    return kept


#: the attribute a GTN keeps its model in (not a field: equality, ``replace`` and ``repr`` leave it out)
_MODEL = "_csp_model"
#: resolved models by (lean text, user functions): equal GTNs built twice (a mission's, by two stages) share one
_BY_TEXT: dict = {}


def model_from_text(gtn: GTN) -> tuple[Model, CspNames]:
    """:func:`gtn_model_and_names` by the reference route: the lean text printed and parsed (cached by text)."""
    out = emit(gtn)
    g = resolve(gtn)
    funcs = tuple(sorted(g.funcs.items(), key=lambda kv: kv[0]))
    try:
        model = _parse(out.lean, funcs)
    except TypeError:  # an unhashable user function: no caching
        model = _parse.__wrapped__(out.lean, funcs)
    return _finish(model, out, g)


def _finish(model: Model, out, g: GTN) -> tuple[Model, CspNames]:
    """The parsed model with the constant tables as constants and the user functions registered."""
    tables = {n: g.consts[n] for n in out.names.tables}
    declared = {d.name: d for d in model.variables}
    for n, v in tables.items():
        d = declared.get(n)
        if d is None or d.size != len(_flat(v)):
            raise InternalError(
                f"constant table {n} is not declared with its size in the parsed model"
            )
    model = replace(
        model,
        variables=tuple(d for d in model.variables if d.name not in tables),
        consts={**model.consts, **tables},
        funcs={**model.funcs, **g.funcs},
        text=out.text,
    )
    return model, out.names


def _flat(v: tuple) -> list:
    return [y for x in v for y in (_flat(x) if isinstance(x, tuple) else [x])]


def gtn_system(gtn: GTN):
    """The transition system of ``gtn``'s root process (the System every engine explores).

    >>> from gravitas_smt.gtn.build import make_gtn
    >>> from gravitas_smt.gtn.model import Task
    >>> s = gtn_system(make_gtn([Task("main", reward=1)], "main"))
    >>> [e.label for e in s.edges]
    ['main', 'terminate']
    """
    from ..csp.compile import build_system
    from ..ts.system import TransitionSystem

    kept = gtn.__dict__.get(_SYSTEM)
    if kept is not None:
        return kept
    model, names = _model(gtn)
    system = build_system(model, ProcCall(names.root), name=gtn.name or names.root)
    if isinstance(system, TransitionSystem):  # immutable: kept (a TermSystem interns terms as it is explored)
        object.__setattr__(gtn, _SYSTEM, system)
    return system


#: the attribute a GTN keeps its compiled transition system in (as :data:`_MODEL`)
_SYSTEM = "_transition_system"
