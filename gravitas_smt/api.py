"""The Python API: load a CSP# model and check its assertions with any registered engine.

>>> from gravitas_smt.api import ENGINES
>>> sorted(ENGINES)[:1]
['explicit']

A typical session (``examples/csp/dining.csp`` is one of the bundled models)::

    model = load_model("examples/csp/dining.csp")
    for a in model.assertions:
        print(check(model, a).verdict)
"""

from __future__ import annotations

from collections.abc import Callable

from .csp import load_model, parse_model  # noqa: F401  (re-exported: the API's front door)
from .csp.ast import Assertion, Model
from .errors import OptionError, UnknownOptionError
from .options import check_options, declared_options, state_limit, time_limit
from .result import CheckResult

_DEFAULT = object()  # "not given": the explicit engine's state limit stays at its default


def _explicit(
    model: Model,
    assertion: Assertion,
    *,
    max_states: int | None | object = _DEFAULT,
    timeout: float | None = None,
    **options,
) -> CheckResult:
    """The explicit engine: ``max_states`` and ``timeout`` make its limits, the rest are
    :func:`~gravitas_smt.explicit.check.check_assertion`'s own keyword options."""
    from .explicit.check import check_assertion
    from .explicit.store import DEFAULT_MAX_STATES, Limits

    own = tuple(k for k in declared_options(check_assertion) or () if k != "limits")
    unknown = [k for k in options if k not in own]
    if unknown:
        raise UnknownOptionError("engine 'explicit'", unknown, ("max_states", "timeout", *own))
    limits = Limits(DEFAULT_MAX_STATES if max_states is _DEFAULT else state_limit("max_states", max_states), timeout)
    return check_assertion(model, assertion, limits=limits, **options)


def _smt(
    model: Model, assertion: Assertion, *, timeout: float | None = None, max_horizon: int | None = None,
    dominance: bool = True, certificate: bool = True,
) -> CheckResult:
    import time

    from . import budget
    from .encode.blocks import grace, timed_out
    from .encode.bmc import check_model

    started = time.process_time()
    horizon = {} if max_horizon is None else {"max_horizon": max_horizon}
    try:  # the process' compilation too (a corpus model took 78 s of it under --timeout 5), as maxsat's is
        with budget.limited(grace(timeout)):
            return check_model(model, assertion, timeout=timeout, dominance=dominance, certificate=certificate,
                               **horizon)
    except budget.LimitReached as exc:
        if exc.where is None:  # the process' compilation, whose limit names no stage of its own
            exc = budget.LimitReached(exc.reason, "compiling the process to a transition system")
        return timed_out(assertion.text, "smt", exc, time.process_time() - started, timeout)


def _maxsat(
    model: Model, assertion: Assertion, *, timeout: float | None = None, max_horizon: int | None = None,
    dominance: bool | None = None, method: str | None = None, certificate: bool = True,
) -> CheckResult:
    from .encode.block_maxsat import DOMINANCE, check_model
    from .encode.task_maxsat import METHOD

    return check_model(model, assertion, timeout=timeout, max_horizon=max_horizon,
                       dominance=DOMINANCE if dominance is None else dominance, method=method or METHOD,
                       search=certificate)


#: the check engines, one literal (the CLI's ``--engine`` choices):
#: name -> ``f(model, assertion, **options) -> CheckResult``
ENGINES: dict[str, Callable[..., CheckResult]] = {"explicit": _explicit, "smt": _smt, "maxsat": _maxsat}


def check(model: Model, assertion: Assertion | int, engine: str = "explicit", **options) -> CheckResult:
    """Answer one assertion of ``model`` (an :class:`Assertion` or its index in ``model.assertions``).

    ``assertion`` as an index counts from 0 (``--assert N`` of the CLI is index ``N - 1``); an index out of
    range or anything else is an :class:`~gravitas_smt.errors.OptionError`.
    ``options`` go to the engine; the explicit engine takes ``max_states``
    (a positive integer, default 5,000,000; None for no limit), ``timeout`` (seconds; default none),
    ``search`` (``"bfs"`` or ``"dfs"``), ``compiled``, ``dominance`` (default
    True: resource-dominance pruning where it is proven sound), ``resources`` (names that must be
    proven resources) and ``branch_and_bound`` (default None: on where the bound's analysis allows it,
    ``reaches ... with max/min`` searched best first; False: breadth first); the smt engine
    ``timeout``, ``max_horizon``, ``dominance`` (default True: window
    dominance, :mod:`~gravitas_smt.encode.block_dominance`, where proven sound) and ``certificate``
    (default True: the inductive invariant of :mod:`~gravitas_smt.encode.certificate` first, for
    ``reaches ... with max/min``); the maxsat engine (``reaches`` only, over the large-block system as weighted
    MaxSAT: :mod:`~gravitas_smt.encode.block_maxsat`; a model outside its fragment is a
    :class:`~gravitas_smt.encode.task_maxsat.NotApplicable`, an OptionError saying why) ``timeout``,
    ``max_horizon``, ``dominance`` (window dominance over the blocks' leaves, default off: measured slower
    there), ``certificate`` (default True: the SAT certificate over one block step first) and ``method``
    (``"lsu"``, the default, or ``"rc2"``). ``timeout`` is a positive number (``inf``: none), else an
    :class:`~gravitas_smt.errors.OptionError`. Any other option is an
    :class:`~gravitas_smt.errors.UnknownOptionError` (also a ``ValueError``).
    """
    if isinstance(assertion, int) and not isinstance(assertion, bool):
        if not 0 <= assertion < len(model.assertions):  # "no assertion 0" had been said of index -1
            raise OptionError(f"no assertion of index {assertion}: the model has {len(model.assertions)} "
                              f"(indices 0 to {len(model.assertions) - 1})" if model.assertions else
                              f"no assertion of index {assertion}: the model has none")
        assertion = model.assertions[assertion]
    elif not isinstance(assertion, Assertion):  # a float or a string reached the engines (AttributeError)
        raise OptionError(f"assertion must be one of model.assertions or its index (an int), got {assertion!r}")
    try:
        run = ENGINES[engine]
    except KeyError:
        raise OptionError(f"unknown engine {engine!r}: choose one of {', '.join(sorted(ENGINES))}") from None
    check_options(f"engine {engine!r}", run, options)
    if "timeout" in options:  # as the CLI's --timeout: positive, inf meaning none (NaN reached int() in the engines)
        options["timeout"] = time_limit("timeout", options["timeout"])
    return run(model, assertion, **options)
