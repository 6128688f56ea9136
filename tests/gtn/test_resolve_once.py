"""The GTN stages of a build: ``resolve`` once per GTN, validated once, and ticking an open budget.

A model's build asks for the resolved form of its GTN in three stages (the CSP# text, the model's
functions, the goal); it is computed once and kept on the GTN, equal to a fresh computation on an
equal GTN. The lowered form in between is not validated (:func:`~gravitas_smt.gtn.model.derived`),
the result is. The stages tick :mod:`gravitas_smt.budget`, so a limit stops them.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from gravitas_smt import budget
from gravitas_smt.errors import SemanticError
from gravitas_smt.gtn import Task, make_gtn
from gravitas_smt.gtn.model import derived
from gravitas_smt.gtn.resources import lower
from gravitas_smt.gtn.semantics import resolve
from gravitas_smt.gtn.to_csp import emit
from gravitas_smt.mission import generate_mission
from gravitas_smt.mission.build import mission_model

G = mission_model(generate_mission(6, 3), 2).gtn


def test_resolve_once_per_gtn_and_equal_to_a_fresh_one():
    r = resolve(G)
    assert resolve(G) is r
    fresh = replace(G)  # an equal GTN, another object: computed anew
    assert fresh == G and resolve(fresh) is not r and resolve(fresh) == r
    assert r.goals and all(not t.consumes and t.reward == 0 for t in r.tasks.values())
    r.check()  # the returned form is a valid GTN


def test_resolve_is_what_lower_then_inlining_gives():
    # the reference: the validated lowering, then the goals inlined by replace (each step checked)
    from gravitas_smt.gtn.scope import substitute, substitute_stmt

    low = lower(G)
    tasks = {n: replace(t, guard=substitute(t.guard, low.goals), effect=substitute_stmt(t.effect, low.goals))
             for n, t in low.tasks.items()}
    ref = replace(low, tasks=tasks, goal=substitute(low.goal, low.goals),
                  goals={n: substitute(e, low.goals) for n, e in low.goals.items()})
    assert resolve(replace(G)) == ref


def test_derived_checks_only_when_asked():
    g = make_gtn([Task("a"), Task("main", subtasks=("a",))], "main")
    bad = {"tasks": {"main": Task("main", subtasks=("a",))}}  # sub-task a is gone
    with pytest.raises(SemanticError, match="unknown sub-task"):
        derived(g, **bad)
    assert derived(g, check=False, **bad).root == "main"
    with pytest.raises(TypeError, match="no fields"):
        derived(g, nonsense=1)


@pytest.mark.parametrize("stage", [resolve, emit, lambda g: lower(g), lambda g: g.check()])
def test_the_gtn_stages_tick(stage):
    with budget.limited(timeout=0.0), pytest.raises(budget.LimitReached, match="GTN"):
        stage(replace(G))


def test_the_mission_model_ticks():
    with budget.limited(timeout=0.0), pytest.raises(budget.LimitReached, match="mission"):
        mission_model(generate_mission(6, 3).replace(name="other"), 2)
