"""Lawn-mowing lanes follow the spec's patterns and the sonar swath covers the rectangle."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.mission import geometry as g
from gravitas_smt.mission.spec import Area
from gravitas_smt.sim.lanes import survey_lanes
from gravitas_smt.sim.sonar import Coverage

areas = st.builds(
    lambda x, y, w, h: Area("A", (x, y), w, h, 1),
    st.integers(-500, 500),
    st.integers(-500, 500),
    st.integers(1, 400),
    st.integers(1, 400),
)


@settings(max_examples=80, deadline=None)
@given(areas, st.integers(0, 3), st.sampled_from(["EW", "NS"]), st.integers(5, 60))
def test_lanes_follow_the_spec_pattern(area, entry, orientation, spacing):
    lanes = survey_lanes(area, entry, orientation, spacing)
    o = g.ORIENTATIONS.index(orientation)
    n = g.lanes(area, o, spacing)
    assert lanes.lanes == n and len(lanes.waypoints) == 2 * n
    assert lanes.waypoints[0] == tuple(map(float, g.corners(area)[entry]))
    assert lanes.waypoints[-1] == tuple(map(float, g.corners(area)[g.pattern_exit(o, entry, n)]))
    assert abs(lanes.length() - g.internal_distance(area, o, spacing)) < 1e-6 * max(
        1, lanes.internal
    )
    assert lanes.gap <= spacing + 1e-9
    for k in range(n):  # each lane spans the rectangle along its orientation
        a, b = lanes.waypoints[2 * k], lanes.waypoints[2 * k + 1]
        span = abs(b[0] - a[0]) if orientation == "EW" else abs(b[1] - a[1])
        assert span == (area.width if orientation == "EW" else area.height)


@settings(max_examples=25, deadline=None)
@given(areas, st.integers(0, 3), st.sampled_from(["EW", "NS"]))
def test_the_swath_of_the_lanes_covers_the_rectangle(area, entry, orientation):
    lanes = survey_lanes(area, entry, orientation, 30)
    cov = Coverage([area], cell=5.0)
    w = lanes.waypoints
    for k in range(lanes.lanes):
        a, b = w[2 * k], w[2 * k + 1]
        heading = 90.0 if b[0] > a[0] else 270.0 if b[0] < a[0] else 0.0 if b[1] > a[1] else 180.0
        cov.sweep(a, b, heading, 15.0)
    assert cov.fraction("A") == 1.0


def test_paper_like_case_lane_counts():
    a = Area("LL", (200, 300), 600, 600, 1)
    assert survey_lanes(a, 1, "EW", 30).lanes == 21
    assert survey_lanes(a, 1, "EW", 30).exit == 3  # SE, odd lane count: NW
