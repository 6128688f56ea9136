"""The mission GTN: its structure, its CSP# text answered on its own, and the GTN's direct semantics."""

from __future__ import annotations

import pytest
from conftest import EXAMPLES

from gravitas_smt.errors import OptionError
from gravitas_smt.gtn import optimum, to_csp
from gravitas_smt.lang.show import show
from gravitas_smt.mission import load_mission, mission_gtn, mission_model, plan_from_trace
from gravitas_smt.planning import plan

from .random_missions import random_mission


def mission(name):
    return load_mission(EXAMPLES / "missions" / f"{name}.json")


def test_level2_structure():
    m = mission("case-study")
    g = mission_gtn(m, 2)
    n = len(m.areas)
    surveys = [t for t in g.tasks if t.startswith("survey_")]
    gotos = [t for t in g.tasks if t.startswith("goto_") and t != "goto_final"]
    assert len(surveys) == 8 * n and len(gotos) == 4 * n
    assert g.task("main").ordered and g.task("main").subtasks == ("mission", "report", "rendezvous")
    assert set(g.task("mission").subtasks) == set(surveys)
    s = g.task("survey_1_3_0")
    assert s.ordered and s.subtasks == ("goto_1_3",) and s.label == "survey.1.3.0"
    assert {d.name for d in g.variables} == {"pos", "prev", "energy", "Lambda", "done", "busy", "rdv",
                                             "surfaced", "reported"}
    assert show(g.goal) == "((busy == 0) && rendezvoused)"  # rendezvous required, no critical area
    assert g.critical == ("rendezvoused",)
    assert len(g.consts["leg_cons"]) == 2 + 4 * n


def test_level1_structure_and_report_task():
    m = mission("hazards")
    g = mission_gtn(m, 1)
    assert g.task("main").subtasks == ("mission", "report", "rendezvous")
    assert set(g.task("report").subtasks) == {"surface", "dive"}
    assert "near[pos] == 0" in show(g.task("surface").guard)
    assert "reported_goal" in g.critical and {"surfaced", "reported"} <= {d.name for d in g.variables}
    assert len([t for t in g.tasks if t.startswith("survey_")]) == len(m.areas)


def test_drop_guards_one_at_a_time():
    m = mission("hazards")
    full = mission_model(m, 2)
    for guard in ("energy", "clearance", "visited", "hostile"):
        cut = mission_model(m, 2, drop_guards={guard})
        for ev, parts in full.guards.items():
            names = [n for n, _ in parts]
            assert [n for n, _ in cut.guards[ev]] == [n for n in names if n != guard]
    assert "energy" not in show(mission_gtn(m, 1, drop_guards={"energy"}).task("goto_0").guard)
    lo = mission_gtn(m, 1, drop_guards={"energy"}).decl("energy").lo
    assert lo < 0  # so the mutation shows as energy < 0, not as a range error
    with pytest.raises(OptionError, match="unknown guard"):
        mission_gtn(m, 1, drop_guards={"speed"})


@pytest.mark.parametrize("name,level", [("tiny", 1), ("tiny", 2), ("case-study", 1),
                                        pytest.param("case-study", 2, marks=pytest.mark.slow),
                                        ("hazards", 1), ("two-areas-tight", 2)])
def test_csp_text_answers_alone_with_the_planner_optimum(name, level):
    from gravitas_smt.api import check
    from gravitas_smt.csp import parse_model

    m = mission(name)
    text = to_csp(mission_gtn(m, level))
    assert "#assert main() reaches goal with max(Lambda);" in text
    model = parse_model(text)  # the text alone: tables are never-written arrays there
    r = check(model, model.assertions[-1])
    want = plan(m, level)
    assert r.value == want.lambda_
    witness = [e for e in r.witness if e not in ("tau", "terminate")]
    assert plan_from_trace(m, level, witness) is not None


@pytest.mark.parametrize("seed,level", [(1, 1), (2, 1), (5, 2), (7, 1)])
def test_gtn_direct_semantics_agrees(seed, level):
    m = random_mission(seed, 2 if level == 2 else 3)
    g = mission_gtn(m, level)
    best = optimum(g, max_states=200_000)
    r = plan(m, level)
    if best is None:
        assert r.status.value == "infeasible"
    else:
        assert r.lambda_ == best.value


def test_the_mission_model_is_built_once_and_an_unknown_guard_is_refused_every_time():
    from gravitas_smt.gtn import gtn_system
    from gravitas_smt.mission import generate_mission
    from gravitas_smt.mission.validate import model_system

    m = generate_mission(5, 41)
    model, system, _ = model_system(m, 1)
    assert mission_model(m, 1) is model and mission_gtn(m, 1) is model.gtn  # the GTN an engine plans
    assert gtn_system(model.gtn) is system  # its compiled system, kept on it
    assert mission_model(m, 1, drop_guards={"energy"}) is not model
    fresh = mission_model(m.replace(name="other"), 1)  # another mission: its own model
    assert fresh is not model and fresh.gtn.tasks == model.gtn.tasks
    for _ in range(2):
        with pytest.raises(OptionError, match="unknown guard"):
            mission_model(m, 1, drop_guards={"speed"})
