"""Mission files: every class of malformed file is rejected with the field named, exit 2 from the CLI."""

from __future__ import annotations

import copy
import json

import pytest
from conftest import EXAMPLES

from gravitas_smt.cli import main
from gravitas_smt.errors import MissionError
from gravitas_smt.mission import Mission, load_mission, mission_from_dict

GOOD = {
    "format": "gravitas-survey/1",
    "name": "t",
    "start": [0, 0],
    "final": [100, 0],
    "energy": 1000,
    "areas": [
        {"name": "A", "origin": [10, 10], "width": 20, "height": 20, "reward": 50},
        {"name": "B", "origin": [60, 10], "width": 20, "height": 20, "reward": 50, "critical": True},
    ],
}


def mutate(path, value):
    d = copy.deepcopy(GOOD)
    obj = d
    for k in path[:-1]:
        obj = obj[k]
    if value is DELETE:
        del obj[path[-1]]
    else:
        obj[path[-1]] = value
    return d


DELETE = object()

BAD = [
    # (what, where, new value, field named, words in the problem)
    ("bad format string", ("format",), "gravitas-survey/2", "format", "expected 'gravitas-survey/1'"),
    ("format not a string", ("format",), 1, "format", "expected a string"),
    ("missing format", ("format",), DELETE, "format", "missing"),
    ("missing start", ("start",), DELETE, "start", "missing"),
    ("missing energy", ("energy",), DELETE, "energy", "missing"),
    ("missing areas", ("areas",), DELETE, "areas", "missing"),
    ("no areas", ("areas",), [], "areas", "at least one"),
    ("energy wrong type", ("energy",), "lots", "energy", "expected an integer"),
    ("energy a fraction", ("energy",), 10.5, "energy", "expected an integer"),
    ("energy a boolean", ("energy",), True, "energy", "expected an integer"),
    ("negative energy", ("energy",), -1, "energy", ">= 0"),
    ("point of 3", ("final",), [1, 2, 3], "final", "point"),
    ("point not integers", ("start",), [0.5, 1], "start", "integers"),
    ("width < 1", ("areas", 0, "width"), 0, "areas[0].width", ">= 1"),
    ("height < 1", ("areas", 1, "height"), -3, "areas[1].height", ">= 1"),
    ("missing reward", ("areas", 0, "reward"), DELETE, "areas[0].reward", "missing"),
    ("duplicate names", ("areas", 1, "name"), "A", "areas[1].name", "duplicate"),
    ("reserved name", ("areas", 1, "name"), "rendezvous", "areas[1].name", "reserved"),
    ("empty name", ("areas", 0, "name"), "", "areas[0].name", "empty"),
    ("critical not a boolean", ("areas", 0, "critical"), "yes", "areas[0].critical", "boolean"),
    ("area not an object", ("areas", 0), [1, 2], "areas[0]", "object"),
    ("unknown rendezvous mode", ("rendezvous",), "sometimes", "rendezvous", "unknown mode"),
    ("unknown report mode", ("report",), "loud", "report", "unknown mode"),
    ("lane spacing < 1", ("lane_spacing",), 0, "lane_spacing", ">= 1"),
    ("r_energy not a number", ("r_energy",), "1.0", "r_energy", "number"),
    ("negative e_energy", ("e_energy",), -1.0, "e_energy", ">= 0"),
    ("scale negative", ("consumption_scale_percent",), -5, "consumption_scale_percent", ">= 0"),
    ("obstacles not a list", ("obstacles",), {"x": 1}, "obstacles", "list of points"),
    ("bad obstacle point", ("obstacles",), [[1, 2], [3]], "obstacles[1]", "point"),
    ("bad hostile point", ("hostiles",), [["a", 2]], "hostiles[0]", "integers"),
    ("negative clearance", ("obstacle_clearance",), -1, "obstacle_clearance", ">= 0"),
]


@pytest.mark.parametrize("what,path,value,field,words", BAD, ids=[b[0] for b in BAD])
def test_malformed_mission_names_the_field(what, path, value, field, words, tmp_path, capsys):
    data = mutate(path, value)
    with pytest.raises(MissionError) as exc:
        mission_from_dict(data, "m.json")
    assert exc.value.field == field
    assert words in exc.value.problem
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    assert main(["plan", str(f), "--level", "1"]) == 2
    err = capsys.readouterr().err
    assert f"field {field!r}" in err and "Traceback" not in err


def test_not_json_and_not_an_object(tmp_path, capsys):
    f = tmp_path / "x.json"
    f.write_text("{not json")
    with pytest.raises(MissionError, match="not JSON"):
        load_mission(f)
    f.write_text("[1, 2]")
    with pytest.raises(MissionError, match="JSON object"):
        load_mission(f)
    assert main(["plan", str(tmp_path / "missing.json"), "--level", "1"]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_good_file_defaults_and_round_trip():
    m = mission_from_dict(GOOD, "g")
    assert (m.energy_per_meter, m.consumption_scale_percent, m.r_energy, m.e_energy) == (1, 100, 1.0, 1.0)
    assert (m.reward_rendezvous, m.rendezvous, m.lane_spacing, m.obstacles, m.hostiles) == (0, "optional", 30, (), ())
    assert (m.obstacle_clearance, m.hostile_radius, m.report) == (0, 3, "none")
    assert m.critical == (1,)
    assert mission_from_dict(m.to_dict(), "g") == m
    assert mission_from_dict(dict(GOOD, extra_field={"anything": 1}), "g") == m  # extensions are ignored


def test_mission_built_in_python_is_checked_too():
    with pytest.raises(MissionError, match="unique"):
        Mission((0, 0), (0, 0), 1, (mission_from_dict(GOOD).areas[0],) * 2)
    with pytest.raises(MissionError, match="rendezvous"):
        mission_from_dict(GOOD).replace(rendezvous="maybe")


def test_bundled_missions_load():
    names = sorted(p.stem for p in (EXAMPLES / "missions").glob("*.json"))
    assert "case-study" in names
    for p in (EXAMPLES / "missions").glob("*.json"):
        load_mission(p)
    cs = load_mission(EXAMPLES / "missions" / "case-study.json")
    assert [(a.name, a.reward) for a in cs.areas] == [("LL", 22807), ("UR", 51918), ("LR", 31313)]
    assert cs.energy == 60000
    ll, ur, lr = cs.areas
    assert ll.origin[0] < lr.origin[0] and ll.origin[1] < ur.origin[1] and lr.origin[1] < ur.origin[1]
    assert cs.start[1] == cs.final[1] == 0


# ---- FieldReader.pair (second user audit, docs/decisions/2026-12-17-user-audit-2.md)


def test_a_real_pair_names_what_is_wrong_with_it():
    from gravitas_smt.mission.spec import FieldReader
    from gravitas_smt.sim.world import world_from_dict

    r = FieldReader("w.json")
    assert r.pair({"p": [1, 2.5]}, "p", "o") == (1.0, 2.5)
    for value, problem in (([1, 2e12], "must be at most 10^12 in absolute value, got 2e+12"),
                           ([-10**13, 0], "must be at most 10^12 in absolute value, got -1e+13"),
                           ([1, 2, 3], "expected a pair of numbers [x, y], got a list of 3"),
                           ("ab", "expected a pair of numbers [x, y], got a string"),
                           ([1, "2"], "coordinates must be numbers, got a string"),
                           ([True, 2], "coordinates must be numbers, got a boolean")):
        with pytest.raises(MissionError) as exc:
            r.pair({"p": value}, "p", "o")
        assert exc.value.field == "o.p" and exc.value.problem == problem
    world = json.loads((EXAMPLES / "worlds" / "tiny.json").read_text())
    world["objects"][0]["position"] = [140, 1e13]
    with pytest.raises(MissionError, match=r"field 'objects\[0\].position': must be at most 10\^12"):
        world_from_dict(world, "w.json")
