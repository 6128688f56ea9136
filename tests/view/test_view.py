"""``gravitas view``: the pages parse, hold what the run logged, fetch nothing; bad targets are exit 2."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from gravitas_smt.bench.campaign import run_campaign, write_campaign
from gravitas_smt.cli import main
from gravitas_smt.mission.spec import load_mission
from gravitas_smt.planning import plan
from gravitas_smt.sim.log import read_log
from gravitas_smt.view import default_out, load_scene, render, write_view
from gravitas_smt.view.scene import trigger_of
from tests.conftest import EXAMPLES

from .conftest import RICH, parse


def _no_fetch(html: str, page) -> None:
    assert not re.search(r"https?://", html), "the page names a network address"
    for tag, attrs in page.tags:
        assert not (tag in ("script", "img", "iframe", "audio", "video", "source") and attrs.get("src")), tag
        assert not (tag == "link" and attrs.get("href")), "a linked resource"
    assert "fetch(" not in html and "XMLHttpRequest" not in html and "@import" not in html


def test_run_page_holds_the_logged_areas_track_and_decisions(rich_run, tmp_path):
    out = tmp_path / "page.html"
    assert main(["view", str(rich_run), "--out", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    page = parse(html)
    records = read_log(rich_run / "log.jsonl")
    calls = [r for r in records if r.get("decision") in ("plan", "replan")]
    enacted = [r for r in calls if r.get("plan") is not None]
    assert len(calls) >= 3 and any(r["reason"].startswith("new goal") for r in calls)
    areas = {a.get("data-name") for a in page.kind("area")}
    assert areas == {"A", "B", "N"}
    assert len(page.kind("replan")) == len(calls)  # a numbered marker per planner call on the map
    assert len(page.kind("replan-t")) == len(calls)  # and on the energy chart
    assert len(page.kind("plan")) == len(page.kind("planned")) == len(enacted)
    (track,) = page.kind("track")
    points = track["points"].split()
    assert len(points) == int(track["data-count"]) > 50
    # the track is the logged navigation, one point every 5 m or more: its length is about the odometry
    odometry = max(r["val"] for r in records if r.get("var") == "ODOMETRY_DIST")
    xy = [tuple(map(float, p.split(","))) for p in points]
    assert len(points) <= odometry / 5 + 2
    assert len(page.kind("object")) == len(RICH["objects"])
    assert len(page.kind("vessel")) == len(RICH["vessels"])
    assert len(page.kind("obstacle")) == 1 and len(page.kind("hostile")) == 1
    assert page.kind("final") and page.kind("start") and page.kind("scale")
    assert len(page.kind("current")) == 0  # the small world has no strong currents
    rows = [a for t, a in page.tags if t == "tr" and "data-t" in a]
    assert [float(a["data-t"]) for a in rows] == [round(r["time"]) for r in calls]
    data = json.loads(page.scripts[-2])
    assert data["run"] and len(data["track"]) == len(points) and len(data["plans"]) == len(enacted)
    assert {tuple(p[1:]) for p in data["track"]} == set(xy)
    _no_fetch(html, page)
    for words in ("x, east (m)", "y, north (m)", "time since the start (s)", "energy left (energy units)",
                  "consumption scale learned (%)", "planner call: new goal", "planner call: end of an area"):
        assert words in html


def test_every_map_symbol_has_a_legend_entry(rich_run):
    from gravitas_smt.view.page import LEGEND_TEXT

    html = render(load_scene(rich_run))
    page = parse(html)
    drawn = {a["data-kind"] for _, a in page.tags if a.get("data-kind")}
    described = set(LEGEND_TEXT) | {"replan", "replan-t", "plan", "planned", "measured", "cursor", "scale",
                                    "current", "track-all", "scalebar", "bar", "vessel"}
    assert drawn <= described, drawn - described
    for kind in drawn & set(LEGEND_TEXT):
        assert LEGEND_TEXT[kind] in html, kind


def test_the_planned_curves_start_where_their_plans_did(rich_run):
    scene = load_scene(rich_run)
    run = scene.run
    assert run is not None and run.plans
    for p in run.plans:
        assert p.planned[0][0] == pytest.approx(p.time)
        energies = [e for _, e in p.planned]
        assert energies == sorted(energies, reverse=True)
    # the initial plan expects what the planner said it would use
    first = next(r for r in read_log(rich_run / "log.jsonl") if r.get("decision") == "plan")
    assert run.plans[0].planned[0][1] == first["model"]["energy"]


def test_a_mission_with_its_plan_is_replayed_and_drawn(tmp_path):
    mission = EXAMPLES / "missions" / "tiny.json"
    result = plan(load_mission(mission), 2, engine="explicit")
    report = tmp_path / "plan.json"
    report.write_text(json.dumps({"level": 2, "plan": [s.as_dict() for s in result.plan]}))
    out = tmp_path / "m.html"
    assert main(["view", str(mission), "--plan", str(report), "--out", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    page = parse(html)
    assert f"valid, Λ {result.lambda_}" in html
    assert len(page.kind("area")) == len(load_mission(mission).areas)
    assert len(page.kind("plan")) == 1 and len(page.kind("planned")) == 1
    _no_fetch(html, page)
    # without a plan: the map alone
    assert main(["view", str(mission), "--out", str(tmp_path / "bare.html")]) == 0
    assert not parse((tmp_path / "bare.html").read_text()).kind("plan")


def test_a_plan_that_does_not_validate_is_said_so(tmp_path):
    data = json.loads((EXAMPLES / "missions" / "tiny.json").read_text())
    data["energy"] = 10
    m = tmp_path / "poor.json"
    m.write_text(json.dumps(data))
    name = data["areas"][0]["name"]
    (tmp_path / "p.json").write_text(json.dumps([{"area": name, "entry": 0, "orientation": "EW"}]))
    out = tmp_path / "o.html"
    assert main(["view", str(m), "--plan", str(tmp_path / "p.json"), "--level", "2", "--out", str(out)]) == 0
    html = out.read_text(encoding="utf-8")
    assert "NOT VALID" in html and not parse(html).kind("planned")


def test_a_campaign_page_charts_the_distributions(tmp_path):
    report = run_campaign(str(EXAMPLES / "worlds" / "tiny.json"), 2, 5, scheduler="serial", engine="explicit")
    write_campaign(report, tmp_path / "camp")
    path = write_view(tmp_path / "camp")
    assert path == tmp_path / "camp" / "view.html" == default_out(tmp_path / "camp")
    html = path.read_text(encoding="utf-8")
    page = parse(html)
    ids = {a.get("id") for t, a in page.tags if t == "svg"}
    assert {"c-lambda", "c-rendezvous", "c-replans", "c-seconds", "c-areas", "map"} <= ids
    bars = page.kind("bar")
    runs = report["runs"]
    replans = max(len(r["replans"]) for r in runs)
    lam_bins = min(12, max(3, len(runs) // 4))
    sec_bins = min(12, max(3, sum(len(r["planner_seconds"]) for r in runs) // 4))
    assert len(bars) == lam_bins + 2 + (replans + 1) + sec_bins + len(report["statistics"]["areas_surveyed"])
    assert f"Rendezvous rate {report['statistics']['rendezvous_rate']:.1%}" in html
    _no_fetch(html, page)


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda d: d / "nothing-here", "no such file or folder"),
        (lambda d: Path("/dev/null"), "/dev/null: not a regular file"),  # audit 2: it said "no such file"
        (lambda d: d, "not a simulation folder"),
        (lambda d: (d / "x.json").write_text("[1, 2]") and d / "x.json", "not a mission or world file"),
        (lambda d: (d / "y.json").write_text("{oops") and d / "y.json", "not JSON"),
    ],
)
def test_bad_targets_are_exit_2_with_a_message_and_no_file(tmp_path, capsys, make, words):
    d = tmp_path / "t"
    d.mkdir()
    target = make(d)
    out = tmp_path / "out.html"
    assert main(["view", str(target), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err
    assert not out.exists() and not list(tmp_path.glob(".out.html*"))


def test_a_damaged_run_folder_is_exit_2(rich_run, tmp_path, capsys):
    import shutil

    broken = tmp_path / "run"
    shutil.copytree(rich_run, broken)
    lines = (broken / "log.jsonl").read_text().splitlines()
    lines[3] = json.dumps({"decision": "plan", "plan": [], "model": {}})  # no time, no model
    (broken / "log.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["view", str(broken), "--out", str(tmp_path / "o.html")]) == 2
    assert "line 4 is not what gravitas simulate writes" in capsys.readouterr().err
    (broken / "world.json").unlink()
    assert main(["view", str(broken), "--out", str(tmp_path / "o.html")]) == 2
    assert "--world FILE" in capsys.readouterr().err
    assert not (tmp_path / "o.html").exists()


def test_a_bad_plan_for_the_mission_is_exit_2(tmp_path, capsys):
    (tmp_path / "p.json").write_text(json.dumps([{"area": "nowhere"}]))
    rc = main(["view", str(EXAMPLES / "missions" / "tiny.json"), "--plan", str(tmp_path / "p.json"),
               "--out", str(tmp_path / "o.html")])
    assert rc == 2 and "no area named 'nowhere'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "reason, trigger",
    [
        ("initial plan", "initial"),
        ("end of survey area UR", "area"),
        ("LL fully covered before its last lane (18 of 21)", "area"),
        ("plan no longer validates (transit): survey of LR needs 9000 energy, 8000 left", "energy"),
        ("plan no longer validates (LL lane 3): a hostile is within 300 of (1, 2)", "hostile"),
        ("plan no longer validates (after moving away from a hostile): the rendezvous is required", "hostile"),
        ("new goal: N1, N2", "goal"),
        ("plan no longer validates (transit): critical area A is not surveyed", "invalid"),
    ],
)
def test_triggers_are_read_from_the_reasons_the_loop_writes(reason, trigger):
    assert trigger_of(reason) == trigger


def test_the_goals_manager_and_a_call_without_a_plan_are_marked(tmp_path):
    from gravitas_smt.sim.run import simulate
    from tests.sim.worlds import world

    areas = [
        {"name": "A", "origin": [60, 80], "width": 120, "height": 60, "reward": 900},
        {"name": "B", "origin": [260, 80], "width": 90, "height": 60, "reward": 700, "critical": True},
    ]
    simulate(world(areas=areas, energy=700), 0, tmp_path / "run", pictures=False)
    records = read_log(tmp_path / "run" / "log.jsonl")
    calls = [r for r in records if r.get("decision") in ("plan", "replan", "goals")]
    page = parse(render(load_scene(tmp_path / "run")))
    markers = page.kind("replan")
    assert len(markers) == len(calls)
    assert [m["data-trigger"] for m in markers if m["data-trigger"] == "goals"] == ["goals"]
    hollow = [r for r in calls if r["decision"] != "goals" and r.get("plan") is None]
    assert hollow and len(page.kind("plan")) == len(calls) - len(hollow) - 1
    assert "planner call that gave no plan (hollow)" in render(load_scene(tmp_path / "run"))


def test_options_that_do_not_fit_the_target_are_exit_2(rich_run, tmp_path, capsys):
    mission = str(EXAMPLES / "missions" / "tiny.json")
    for argv, words in (
        ([str(rich_run), "--plan", mission], "--plan and --level go with a mission file"),
        ([mission, "--world", mission], "--world goes with a run or campaign folder"),
        ([mission, "--level", "1"], "--level goes with --plan"),
    ):
        assert main(["view", *argv, "--out", str(tmp_path / "o.html")]) == 2
        assert words in capsys.readouterr().err
    assert not (tmp_path / "o.html").exists()


def test_a_long_track_is_thinned_evenly_and_keeps_its_end(rich_run, monkeypatch):
    from gravitas_smt.view import scene

    full = load_scene(rich_run).run.track
    monkeypatch.setattr(scene, "TRACK_MAX", 40)
    thin = load_scene(rich_run).run.track
    assert len(thin) <= 41 < len(full)
    assert thin[0] == full[0] and thin[-1] == full[-1] and set(thin) <= set(full)
    assert len(parse(render(load_scene(rich_run))).kind("track")[0]["points"].split()) == len(thin)
