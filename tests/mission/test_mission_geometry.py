"""The spec's geometry and Λ arithmetic, each rule with a hand-worked case."""

from __future__ import annotations

import json

import pytest
from conftest import EXAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.cli import main
from gravitas_smt.errors import MissionError
from gravitas_smt.mission import geometry as g
from gravitas_smt.mission.spec import Area, Mission, mission_from_dict
from gravitas_smt.mission.tables import FINAL, START, mission_tables
from gravitas_smt.planning import plan

A = Area("A", (100, 200), 90, 61, 0)  # EW: ceil(61/30)+1 = 4 lanes; NS: ceil(90/30)+1 = 4 lanes
B = Area("B", (0, 0), 100, 60, 0)  # EW: ceil(60/30)+1 = 3 lanes; NS: ceil(100/30)+1 = 5 lanes


def mission(**kw) -> Mission:
    return Mission((0, 0), (10, 0), 1000, (A,), **kw)


def test_dist_rounds_half_up_from_hypot():
    assert g.dist((0, 0), (3, 4)) == 5
    assert g.dist((0, 0), (1, 1)) == 1  # 1.414 -> 1
    assert g.dist((0, 0), (1, 2)) == 2  # 2.236 -> 2
    assert g.dist((0, 0), (2, 3)) == 4  # 3.606 -> 4
    assert g.dist((5, 5), (5, 5)) == 0


def test_corners_in_spec_order():
    assert g.corners(A) == ((100, 200), (190, 200), (190, 261), (100, 261))


def test_lane_counts_and_internal_distances():
    assert g.lanes(A, g.EW, 30) == 4 and g.lanes(A, g.NS, 30) == 4
    assert g.lanes(B, g.EW, 30) == 3 and g.lanes(B, g.NS, 30) == 5
    assert g.internal_distance(A, g.EW, 30) == 4 * 90 + 61  # L*w + h
    assert g.internal_distance(A, g.NS, 30) == 4 * 61 + 90  # L*h + w
    assert g.internal_distance(B, g.EW, 30) == 3 * 100 + 60
    assert g.internal_distance(B, g.NS, 30) == 5 * 60 + 100
    # height an exact multiple of the spacing: ceil(60/30) = 2, + 1
    assert g.lanes(Area("C", (0, 0), 10, 60, 0), g.EW, 30) == 3


@pytest.mark.parametrize(
    "entry,odd_ew,even_ew,odd_ns,even_ns",
    [
        # EW: opposite y side; opposite x side if L odd, same x side if even.
        # NS: opposite x side; opposite y side if L odd, same y side if even.
        (0, 2, 3, 2, 1),  # SW -> NE / NW ; NE / SE
        (1, 3, 2, 3, 0),  # SE -> NW / NE ; NW / SW
        (2, 0, 1, 0, 3),  # NE -> SW / SE ; SW / NW
        (3, 1, 0, 1, 2),  # NW -> SE / SW ; SE / NE
    ],
)
def test_exit_corners_odd_and_even_lanes_both_orientations(entry, odd_ew, even_ew, odd_ns, even_ns):
    assert g.pattern_exit(g.EW, entry, 3) == odd_ew
    assert g.pattern_exit(g.EW, entry, 4) == even_ew
    assert g.pattern_exit(g.NS, entry, 5) == odd_ns
    assert g.pattern_exit(g.NS, entry, 2) == even_ns


def test_patterns_of_an_area_walk_the_lanes():
    pats = g.patterns(B, 30)
    assert len(pats) == 8 and [p.index for p in pats] == list(range(8))
    # B from SW with EW lanes: 3 lanes (odd) end at NE; NS lanes: 5 (odd) end at NE too
    assert (pats[0].entry, pats[0].label, pats[0].lanes, pats[0].exit, pats[0].internal) == (0, "EW", 3, 2, 360)
    assert (pats[1].entry, pats[1].label, pats[1].lanes, pats[1].exit, pats[1].internal) == (0, "NS", 5, 2, 400)
    # A (4 lanes both ways) from SE: EW ends at NE (same x), NS ends at SW (same y)
    pa = g.patterns(A, 30)
    assert pa[2].exit == 2 and pa[3].exit == 0


def test_consumption_rounds_up_with_the_scale_percent():
    m = mission(consumption_scale_percent=162)
    assert g.consumed(m, 100) == 162
    assert g.consumed(m, 101) == 164  # 163.62 -> 164
    assert g.consumed(m, 0) == 0
    m2 = mission(energy_per_meter=3, consumption_scale_percent=104)
    assert g.consumed(m2, 7) == 22  # 7*3*1.04 = 21.84 -> 22
    assert g.consumed(m2, 25) == 78  # 25*3*1.04 = 78 exactly, no rounding up
    # the paper's number: 14400 expected at 100 %, 162 % gives 23328
    assert g.consumed(mission(consumption_scale_percent=162), 14400) == 23328


def test_currency_cost_is_floored_in_floats():
    assert g.cost(mission(), 17) == 17  # r = e = 1
    assert g.cost(mission(r_energy=0.5), 17) == 8  # 8.5 -> 8
    assert g.cost(mission(r_energy=1.0, e_energy=1.5), 10) == 31  # 31.62 -> 31
    assert g.cost(mission(r_energy=2.0, e_energy=0.5), 10) == 6  # 6.32 -> 6
    assert g.cost(mission(r_energy=0.3, e_energy=1.0), 10) == 3  # 0.3*10 = 3.0000000000000004 -> 3
    assert g.cost(mission(r_energy=1.0, e_energy=0.0), 0) == 1  # 0 ** 0 is 1 in Python floats


def test_cost_overflow_names_the_field():
    with pytest.raises(MissionError, match="e_energy"):
        g.cost(mission(e_energy=1000.0), 10**6)


def test_level1_centre_and_min_internal_distance():
    assert g.centre(A) == (145, 230)  # (100 + 90 // 2, 200 + 61 // 2)
    assert g.centre(Area("odd", (0, 0), 5, 7, 0)) == (2, 3)
    assert g.level1_internal(A, 30) == min(421, 334) == 334
    assert g.level1_internal(B, 30) == 360


def test_tables_hold_the_spec_numbers():
    m = Mission((0, 0), (300, 0), 5000, (B,), consumption_scale_percent=150, r_energy=0.5)
    t1 = mission_tables(m, 1)
    assert t1.points == ((0, 0), (300, 0), (50, 30))
    assert t1.leg_cons[START][2] == 87  # dist 58 (58.3) * 1.5 = 87
    assert t1.leg_cost[START][2] == 43  # floor(0.5 * 87)
    assert t1.survey_cons[0] == (540,)  # 360 * 1.5
    t2 = mission_tables(m, 2)
    assert t2.points[2:] == g.corners(B)
    assert t2.leg_cons[t2.corner(0, 1)][FINAL] == 300  # (100, 0) -> (300, 0): 200 * 1.5
    assert t2.survey_cons[0][1] == 600 and t2.survey_exit[0][1] == t2.corner(0, 2)


def test_clearance_and_hostile_tests_are_exact():
    assert g.segment_clear((0, 0), (10, 0), ((5, 3),), 3)
    assert not g.segment_clear((0, 0), (10, 0), ((5, 3),), 4)
    assert g.segment_clear((0, 0), (10, 0), ((13, 4),), 5)  # beyond the end: distance 5 to (10, 0)
    assert not g.segment_clear((0, 0), (10, 0), ((13, 4),), 6)
    assert g.segment_clear((0, 0), (10, 0), ((5, 3),), 0)
    assert g.area_clear(B, ((103, 64),), 5) and not g.area_clear(B, ((103, 64),), 6)
    assert not g.area_clear(B, ((50, 30),), 1)  # inside
    assert g.hostile_near((0, 0), ((3, 0),), 3) and not g.hostile_near((0, 0), ((3, 1),), 3)


# ---- the currency costs the engines hold exactly (second user audit, docs/decisions/2026-12-17-user-audit-2.md)

TINY = EXAMPLES / "missions" / "tiny.json"  # one area: longest move 330 (its survey), 1 area + rendezvous


def _tiny(**changes) -> dict:
    data = json.loads(TINY.read_text())
    data.update(changes)
    return data


def test_longest_move_is_the_hull_diameter_or_a_survey():
    m = mission_from_dict(_tiny())
    pts = [m.start, m.final, *g.corners(m.areas[0])]
    assert g.longest_move(m) == max(max(g.dist(p, q) for p in pts for q in pts),
                                    max(g.internal_distance(m.areas[0], o, 30) for o in (g.EW, g.NS))) == 330
    far = Mission((0, 0), (5, 5), 10, (Area("A", (1, 1), 2, 2, 0), Area("B", (900, -40), 3, 3, 0)))
    assert g.longest_move(far) == g.dist((0, 0), (903, -40))  # a corner of B, not a survey


@pytest.mark.parametrize("engine", ["labels", "smt", "explicit", "maxsat", "heuristic"])
def test_the_audit_exponent_is_refused_at_load_by_every_engine(capsys, tmp_path, engine):
    # e_energy 50: a move costs ~1e125; labels/smt said infeasible, explicit/maxsat optimal at -7.2e123
    f = tmp_path / "m11.json"
    f.write_text(json.dumps(_tiny(e_energy=50)))
    code = main(["plan", str(f), "--level", "1", "--engine", engine])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "Traceback" not in err
    assert "field 'e_energy'" in err and "e_energy 50" in err and "2^53" in err


def test_the_bound_is_a_plans_lambda_within_2_to_53():
    # 5 cost terms (1 area: survey, 2 transits, final, report) of 1.3 * 330^6 and 1000 of rewards: just under
    under = mission_from_dict(_tiny(e_energy=6, r_energy=1.3))
    assert g.lambda_span(under)[0] == 1000 + 5 * g.cost(under, 330) <= g.MAX_LAMBDA
    with pytest.raises(MissionError, match=r"field 'e_energy'.*1\.5 \* 330 \*\* 6"):
        mission_from_dict(_tiny(e_energy=6, r_energy=1.5))
    with pytest.raises(MissionError, match="field 'r_energy'"):  # e_energy 1: the factor is what passes it
        mission_from_dict(_tiny(r_energy=10**12, energy_per_meter=10**6))
    with pytest.raises(MissionError, match="field 'r_energy'"):  # Python-built missions alike
        Mission((0, 0), (10**12, 10**12), 10, (A,), r_energy=5000.0)


@pytest.mark.parametrize("changes", [dict(e_energy=6, r_energy=1.3), dict(e_energy=4.2, r_energy=0.3,
                                     areas=[{"name": "A", "origin": [100, 100], "width": 90, "height": 60,
                                             "reward": 10**12}])])
@pytest.mark.parametrize("level", [1, 2])
def test_a_mission_just_under_the_bound_plans_identically_on_every_engine(changes, level):
    m = mission_from_dict(_tiny(**changes))
    results = {e: plan(m, level, engine=e) for e in ("labels", "smt", "explicit", "maxsat")}
    assert {r.status.value for r in results.values()} == {"optimal"}
    assert len({r.lambda_ for r in results.values()}) == 1
    assert len({tuple(map(str, r.plan)) for r in results.values()}) == 1
    lam = results["explicit"].lambda_
    assert abs(lam) > 10**11  # the size of the file's largest numbers (case 1: -9.5e14), still exact


def test_longest_move_of_a_huge_hull_is_its_box_diagonal_fast():
    import math
    import time

    k = 3000  # areas on a circle: every corner on the hull
    areas = tuple(Area(f"A{i}", (round(10**6 * math.cos(2 * math.pi * i / k)),
                                 round(10**6 * math.sin(2 * math.pi * i / k))), 1, 1, 0) for i in range(k))
    t = time.process_time()
    m = Mission((0, 0), (0, 0), 10, areas)  # checked while built
    assert time.process_time() - t < 5
    assert len(g._hull([c for a in areas for c in g.corners(a)])) > g._HULL_PAIRS
    assert g.longest_move(m) >= 2 * 10**6 and g.longest_move(m) <= g.dist((-10**6, -10**6), (10**6 + 1, 10**6 + 1))


@given(st.lists(st.tuples(st.integers(-50, 50), st.integers(-50, 50)), min_size=1, max_size=30)
       | st.lists(st.integers(-10**12, 10**12).map(lambda x: (x, 2 * x)), min_size=1, max_size=10))
@settings(max_examples=200, deadline=None)
def test_the_hull_keeps_the_farthest_pair(points):
    # the longest transit is measured between hull vertices only: the farthest pair of the points must be one
    # (duplicates, collinear points and the file's largest coordinates included)
    hull = g._hull(points)
    assert set(hull) <= set(points)
    assert max(g.dist(p, q) for p in hull for q in hull) == max(g.dist(p, q) for p in points for q in points)
