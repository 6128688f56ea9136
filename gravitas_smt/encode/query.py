"""A CSP# ``reaches`` assertion as the query the smt engine answers, and its certificate.

:func:`compile_query` is the set-up of ``check --engine smt``
(:func:`.bmc.check_model`): the assertion's process compiled to a transition
system, its goal and objective resolved through the model's conditions.
:func:`certify_model` runs :func:`.certificate.certify` on that query as
``check`` does (the large-block system for the goal and objective, the gains
bound of the original), for a caller that wants the certificate alone
(:func:`gravitas_smt.gtn_plan.certify_gtn`); one set-up, so that both answer
the same question on the same objects.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError, SemanticError
from ..lang.ast import Expr
from ..ts.system import TransitionSystem
from . import certificate as _certificate
from .blocks import derive
from .certificate import Certificate
from .potential import gains_bound


@dataclass(frozen=True)
class Query:
    """``reaches goal [with sense(objective)]`` over ``ts``; ``text`` the assertion as written."""

    ts: TransitionSystem
    goal: Expr
    objective: Expr | None
    sense: str | None
    text: str


def compile_query(model, assertion) -> Query:
    """The :class:`Query` of a ``reaches`` assertion of ``model`` (an :class:`OptionError` for any other kind, or
    a process that does not compile to a finite transition system)."""
    from ..csp.ast import AssertKind
    from ..csp.compile import build_system
    from ..csp.semantics import resolve_conditions

    if assertion.kind is not AssertKind.REACHES:
        raise OptionError(f"the smt engine answers reaches assertions, not {assertion.kind.value}")
    if assertion.condition is None:
        raise SemanticError("reaches needs a condition", assertion.span)
    ts = build_system(model, assertion.process, compiled=True)
    if ts is None:
        raise OptionError("the smt engine needs a process that compiles to a finite transition system")
    goal = resolve_conditions(assertion.condition, model.conditions)
    obj = resolve_conditions(assertion.objective, model.conditions) if assertion.objective is not None else None
    sense = assertion.sense or ("max" if obj is not None else None)
    return Query(ts, goal, obj, sense, assertion.text)


@dataclass(frozen=True)
class ModelCertificate:
    """:func:`certify_model`'s answer: the query, the system searched (``ts`` or its large-block system) and the
    certificate (its run in ``query.ts``'s events, not yet replayed) or why there is none."""

    query: Query
    system: object
    certificate: Certificate | str


def certify_model(model, assertion, deadline: float | None = None) -> ModelCertificate:
    """The certificate of ``assertion`` (``reaches goal with max/min(v)``) on ``model``, as ``check --engine smt``
    tries it first; ``deadline`` a :func:`time.monotonic` instant."""
    q = compile_query(model, assertion)
    if q.objective is None:
        raise OptionError("a certificate needs an objective: reaches ... with max(e) or min(e)")
    system = derive(q.ts, [q.goal, q.objective])
    gb = gains_bound(q.ts, q.objective, q.goal, q.sense)
    if isinstance(gb, str):
        return ModelCertificate(q, system, f"no gains bound: {gb}")
    # looked up when called, so that a test's stand-in for certify is the one run
    return ModelCertificate(q, system, _certificate.certify(system, gb, q.goal, q.objective, deadline))
