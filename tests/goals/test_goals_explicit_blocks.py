"""The explicit checker on the large-block system answers as on the model itself, bundled and random models.

Without a horizon the two searches reach the same kept states (a block system's states are the model's at
its kept locations, and every goal, Λ and the condition are read there: ``ts/blocks.py``), so every
achievability answer, conflict and optimum must be the same; a witness may differ (fewest blocks, not
fewest events) but replays on the model and meets its goals first at its end.
"""

from __future__ import annotations

import re

import pytest
from conftest import EXAMPLES
from goals_testlib import brute_force
from hypothesis import assume, given, settings
from test_goals_horizon import _meets_first_at_its_end, goal_conditions, models

from gravitas_smt.csp import load_model, parse_model
from gravitas_smt.csp.compile import compile_system
from gravitas_smt.csp.semantics import Semantics
from gravitas_smt.goals.explicit_checker import ExplicitChecker
from gravitas_smt.goals.manager import problem_of
from gravitas_smt.goals.minimise import minimal_conflict
from gravitas_smt.goals.problem import model_problem
from gravitas_smt.goals.select import select
from gravitas_smt.gtn.load import load_gtn
from gravitas_smt.gtn.pipeline import gtn_model_and_names
from gravitas_smt.mission import load_mission
from gravitas_smt.ts.blocks import BlockSystem
from gravitas_smt.ts.replay import replay
from gravitas_smt.ts.system import TransitionSystem
from tests._twins import slow_twin


def _both(problem):
    blocks = problem.blocks()  # the model itself where no chain merges
    return ExplicitChecker(problem.system, problem.goals), ExplicitChecker(blocks, problem.goals)


def _same_answers(problem, every_subset: bool) -> None:
    plain, block = _both(problem)
    names = problem.goals.names
    if every_subset:
        assert brute_force(plain, names) == brute_force(block, names)
    for asked in [names, *((n,) for n in names)]:
        assert plain.achievable(asked) == block.achievable(asked)
        if block.last.achievable:
            assert _meets_first_at_its_end(problem.system, block.last.witness, problem.goals.condition(asked))
    assert minimal_conflict(plain, names) == minimal_conflict(block, names)
    a, b = select(plain, problem.objective, problem.condition), select(block, problem.objective, problem.condition)
    assert (a.status, a.value, a.chosen) == (b.status, b.value, b.chosen)
    assert replay(problem.system, b.plan).ok


def _gtn(target: str, goals=None):
    gtn = load_gtn(str(EXAMPLES / "gtn") + "/" + target)
    model, _ = gtn_model_and_names(gtn)
    return problem_of(model, goals or list(gtn.goals), critical=list(gtn.critical))


PIPELINE_GOALS = [f"inspected[{k}] == 1" for k in (1, 2, 3, 4)] + ["sent == 1"]
BUNDLED = {
    "pipeline(4, 2)": lambda: _gtn("pipeline.py:pipeline(4, 2)", PIPELINE_GOALS),
    "harbour": lambda: _gtn("harbour.toml"),
    "two_tasks": lambda: _gtn("two_tasks.toml"),
    "report": lambda: problem_of(load_model(EXAMPLES / "goals" / "report.csp"),
                                 ["goalCompleteSurvey", "hvContact == 0"]),
    "report avoiding": lambda: problem_of(load_model(EXAMPLES / "goals" / "report.csp"),
                                          ["goalCompleteSurvey", "hvContact == 0"], process="auvReportAvoiding"),
    "auv_survey.csp": lambda: problem_of(load_model(EXAMPLES / "gtn" / "auv_survey.csp"), ["goal"]),
    "tiny L1": lambda: problem_of(load_mission(EXAMPLES / "missions" / "tiny.json"), level=1),
    "two-areas-tight L2": lambda: problem_of(load_mission(EXAMPLES / "missions" / "two-areas-tight.json"), level=2),
}


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_models_answer_alike_on_both_systems(name):
    problem = BUNDLED[name]()
    assert isinstance(problem.system, TransitionSystem) and isinstance(problem.blocks(), BlockSystem)
    _same_answers(problem, every_subset=len(problem.goals.names) <= 5)


#: the random models' compiled systems have a few dozen locations, rarely a few hundred; a draw whose process
#: term grows (an internal choice under a recursive external choice) is refused here at this many terms, where
#: ``compile_system``'s own cap (MAX_LOCATIONS, 20,000, or the term COMPILE_GROWTH nodes larger) takes 5-10 s
#: of CPU per draw to refuse it (``docs/decisions/2026-12-18-fast-tier-4.md``)
TERM_CAP = 2_000


def _compiles_small(model) -> bool:
    """The first assertion's process compiles to a transition system of at most TERM_CAP locations."""
    return compile_system(Semantics(model), model.assertions[0].process, max_locations=TERM_CAP) is not None


@settings(max_examples=3, deadline=None)  # the fast tier; 60 in the slow twin below
@given(models(), goal_conditions.flatmap(lambda g: goal_conditions.map(lambda h: [g, h])))
def test_random_models_answer_alike_on_both_systems(text, goals):
    """The horizon tests' random models without their ``cost`` updates (unbounded, so no exhaustive search
    would end), with Λ = ``x + y``."""
    assume(goals[0] != goals[1])
    text = re.sub(r"(?<!var) cost = [^;]*;", "", text)
    model = parse_model(text)
    assume(_compiles_small(model))
    problem = model_problem(model, goals, objective="x + y")
    assume(isinstance(problem.system, TransitionSystem))
    assert problem.objective is not None
    _same_answers(problem, every_subset=True)


test_random_models_answer_alike_on_both_systems_many = slow_twin(
    test_random_models_answer_alike_on_both_systems, max_examples=60
)
