"""PDDL input: the framework's ``PDDLReader``, then real fluents retyped as integers where that is exact.

PDDL's numeric fluents are real-valued, and the framework reads them so;
the ``gravitas`` engine answers integer fluents only. When every number of
the problem (initial values, effects, conditions, costs, metric) is an
integer and nothing divides, real arithmetic on it never leaves the
integers, so the problem is rebuilt with those fluents as (unbounded)
integers: the same problem, exactly. Anything else is rejected with a
message that names it, never approximated. Plans of the rebuilt problem map
back to the original's actions by name (the actions and their parameters
are the same), so a plan is validated against the problem as read.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

from unified_planning.model import (
    Fluent,
    FNode,
    InstantaneousAction,
    Problem,
)
from unified_planning.model.metrics import (
    MaximizeExpressionOnFinalState,
    MinimizeActionCosts,
    MinimizeExpressionOnFinalState,
    Oversubscription,
)
from unified_planning.model.walkers.identitydag import IdentityDagWalker
from unified_planning.plans import ActionInstance, SequentialPlan
from unified_planning.shortcuts import IntType

from ..errors import InputError, UnsupportedError


class PDDLError(InputError):
    """A PDDL file the framework's reader rejects (or that cannot be read)."""


def read_pddl(domain: str | Path, problem: str | Path) -> Problem:
    """The problem as the framework's ``PDDLReader`` reads it; reader errors become :class:`PDDLError`."""
    from unified_planning.io import PDDLReader

    for path in (domain, problem):
        p = Path(path)
        if not p.is_file():  # a folder had been "no such file"
            what = "a folder" if p.is_dir() else "not a regular file" if p.exists() else "no such file"
            raise PDDLError(f"{path}: {what}")
    try:
        return PDDLReader().parse_problem(str(domain), str(problem))
    except Exception as exc:  # the reader raises pyparsing, UP and plain Python errors alike
        text = str(exc).strip() or type(exc).__name__
        raise PDDLError(f"{domain} / {problem}: the PDDL reader rejects it: {text}") from None


class _Retype(IdentityDagWalker):
    def __init__(self, env, fluents: dict[Fluent, Fluent]) -> None:
        super().__init__(env)
        self.fluents = fluents
        self.where = ""

    def walk_fluent_exp(self, expression: FNode, args, **kwargs) -> FNode:
        f = expression.fluent()
        return self.manager.FluentExp(self.fluents.get(f, f), tuple(args))

    def walk_real_constant(self, expression: FNode, args, **kwargs) -> FNode:
        v = Fraction(expression.real_constant_value())
        if v.denominator != 1:
            raise UnsupportedError(f"the non-integer number {v} in {self.where}")
        return self.manager.Int(int(v))

    def walk_div(self, expression: FNode, args, **kwargs) -> FNode:
        raise UnsupportedError(f"division in {self.where}")


def integer_problem(problem: Problem) -> Problem:
    """``problem`` with its real fluents as integer fluents, when that is exact (see the module docstring)."""
    reals = [f for f in problem.fluents if f.type.is_real_type()]
    undefined = _undefined(problem) if problem.kind.has_undefined_initial_numeric() else {}
    if not reals and not undefined:
        return problem
    env = problem.environment
    mapping: dict[Fluent, Fluent] = {}
    for f in reals:
        lo, hi = f.type.lower_bound, f.type.upper_bound
        for b in (lo, hi):
            if b is not None and Fraction(b).denominator != 1:
                raise UnsupportedError(f"the non-integer bound {b} of fluent {f.name}")
        t = IntType(None if lo is None else int(lo), None if hi is None else int(hi))
        mapping[f] = Fluent(f.name, t, f.signature, env)
    w = _Retype(env, mapping)

    def walk(node: FNode, where: str) -> FNode:
        w.where = where
        return w.walk(node)

    new = Problem(problem.name, env)
    for t in problem.user_types:
        new._add_user_type(t)
    new.add_objects(problem.all_objects)
    defaults = problem.fluents_defaults
    for f in problem.fluents:
        d = defaults.get(f)
        nf = mapping.get(f, f)
        if f in undefined:  # a static function defined for some arguments only: 0 elsewhere, guarded
            new.add_fluent(nf, default_initial_value=0)
            new.add_fluent(undefined[f][0], default_initial_value=False)
            for args in undefined[f][1]:
                new.set_initial_value(undefined[f][0](*args), True)
            continue
        new.add_fluent(nf, default_initial_value=None if d is None else walk(d, f"the default of {f.name}"))
    fve = env.free_vars_extractor
    actions: dict[str, InstantaneousAction] = {}
    for a in problem.actions:
        if not isinstance(a, InstantaneousAction):
            raise UnsupportedError(f"the action {a.name} is not instantaneous")
        na = InstantaneousAction(a.name, {p.name: p.type for p in a.parameters}, env)
        where = f"action {a.name}"
        for c in a.preconditions:
            na.add_precondition(walk(c, where))
        for e in a.effects:
            if e.is_forall():
                raise UnsupportedError(f"a forall effect in {where}")
            fl, val = walk(e.fluent, where), walk(e.value, where)
            cond = walk(e.condition, where)
            if e.is_increase():
                na.add_increase_effect(fl, val, cond)
            elif e.is_decrease():
                na.add_decrease_effect(fl, val, cond)
            else:
                na.add_effect(fl, val, cond)
        # PDDL: an action that reads an undefined value is not applicable
        read = set()
        for x in (*a.preconditions, *(y for e in a.effects for y in (e.value, e.condition, e.fluent.args))):
            for item in x if isinstance(x, tuple) else (x,):
                read |= {v for v in fve.get(item) if v.is_fluent_exp() and v.fluent() in undefined}
        for v in sorted(read, key=str):
            na.add_precondition(undefined[v.fluent()][0](*v.args))
        new.add_action(na)
        actions[a.name] = na
    for k, v in problem.explicit_initial_values.items():
        new.set_initial_value(walk(k, "the initial state"), walk(v, "the initial state"))
    for g in problem.goals:
        new.add_goal(walk(g, "the goals"))
    for m in problem.quality_metrics:
        where = "the metric"
        if isinstance(m, MinimizeActionCosts):
            costs = {actions[a.name]: walk(c, where) for a, c in m.costs.items() if c is not None}
            default = None if m.default is None else walk(m.default, where)
            new.add_quality_metric(MinimizeActionCosts(costs, default, env))
        elif isinstance(m, MinimizeExpressionOnFinalState):
            new.add_quality_metric(MinimizeExpressionOnFinalState(walk(m.expression, where), env))
        elif isinstance(m, MaximizeExpressionOnFinalState):
            new.add_quality_metric(MaximizeExpressionOnFinalState(walk(m.expression, where), env))
        elif isinstance(m, Oversubscription):
            new.add_quality_metric(Oversubscription({walk(g, where): v for g, v in m.goals.items()}, env))
        else:
            new.add_quality_metric(m)
    return new


def _undefined(problem: Problem) -> dict[Fluent, tuple[Fluent, list]]:
    """Static numeric fluents without a value for some arguments: fluent -> (its 'defined' fluent, defined args)."""
    from itertools import product

    from unified_planning.shortcuts import BoolType

    explicit = problem.explicit_initial_values
    defaults = problem.fluents_defaults
    static = problem.get_static_fluents()
    out = {}
    for f in problem.fluents:
        if not (f.type.is_real_type() or f.type.is_int_type()) or f in defaults:
            continue
        domains = [list(problem.objects(p.type)) for p in f.signature]
        defined, missing = [], False
        for args in product(*domains):
            if problem.environment.expression_manager.FluentExp(f, args) in explicit:
                defined.append(args)
            else:
                missing = True
        if not missing:
            continue
        if f not in static:
            raise UnsupportedError(f"the numeric fluent {f.name} has no initial value for some arguments "
                                   "and actions change it")
        name = f"defined-{f.name}"
        while problem.has_name(name):
            name += "-"
        out[f] = (Fluent(name, BoolType(), f.signature, problem.environment), defined)
    for g in problem.goals:
        if any(v.is_fluent_exp() and v.fluent() in out for v in problem.environment.free_vars_extractor.get(g)):
            raise UnsupportedError("a goal reads a numeric fluent that has no value for some arguments")
    return out


def plan_for(problem: Problem, plan: SequentialPlan) -> SequentialPlan:
    """``plan`` (of the retyped problem) over ``problem``'s own actions, matched by name."""
    return SequentialPlan([ActionInstance(problem.action(ai.action.name), ai.actual_parameters)
                           for ai in plan.actions])


def pddl_action(ai: ActionInstance) -> str:
    """An action instance as PDDL prints it: ``(move a b)``."""
    return "(" + " ".join([ai.action.name, *(str(p) for p in ai.actual_parameters)]) + ")"
