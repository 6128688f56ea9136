"""One pipeline from a GTN to what the engines explore: CSP# text -> Model -> System.

A GTN reaches the engines only through its CSP# text: :func:`gtn_model` parses
:func:`~gravitas_smt.gtn.to_csp.to_csp`'s output with the project's own
front-end, and :func:`gtn_system` compiles that model like any other CSP#
model. So a mission planned from Python and the same mission written out with
``gravitas mission to-csp`` and checked with ``gravitas check`` are one model.

Two things the text cannot carry are put back here: the constant tables,
emitted as never-written ``var`` arrays, become ``Model.consts`` again (out of
the state, visible to the encoders as constants), and the GTN's user functions
(including the ``lambda_<r>`` fallback conversions) are registered in
``Model.funcs``.
"""

from __future__ import annotations

from dataclasses import replace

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


def _model(gtn: GTN) -> tuple[Model, CspNames]:
    from ..csp import parse_model

    out = emit(gtn)
    g = resolve(gtn)
    model = parse_model(out.text, funcs=dict(g.funcs))
    tables = {n: g.consts[n] for n in out.names.tables}
    missing = set(tables) - {d.name for d in model.variables}
    if missing:
        raise InternalError(f"constant tables {sorted(missing)} are not in the parsed model")
    model = replace(
        model,
        variables=tuple(d for d in model.variables if d.name not in tables),
        consts={**model.consts, **tables},
        funcs={**model.funcs, **g.funcs},
    )
    return model, out.names


def gtn_system(gtn: GTN):
    """The transition system of ``gtn``'s root process (the System every engine explores).

    >>> from gravitas_smt.gtn.build import make_gtn
    >>> from gravitas_smt.gtn.model import Task
    >>> s = gtn_system(make_gtn([Task("main", reward=1)], "main"))
    >>> [e.label for e in s.edges]
    ['main', 'terminate']
    """
    from ..csp.compile import build_system

    model, names = _model(gtn)
    return build_system(model, ProcCall(names.root), name=gtn.name or names.root)
