"""Patterns against an explicit lawn-mowing walk: the lanes really end at the exit corner, at the spec's length."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from gravitas_smt.mission import geometry as g
from gravitas_smt.mission.spec import Area
from tests._twins import slow_twin


def walk(area: Area, entry: int, orientation: int, s: int):
    """Waypoints of the boustrophedon from corner ``entry``: lanes ``s`` apart, the last on the far edge."""
    (x0, y0), w, h = area.origin, area.width, area.height
    cx, cy = g.corners(area)[entry]
    if orientation == g.EW:
        ys = [y0 + k * s for k in range(-(-h // s))] + [y0 + h]
        if cy != y0:
            ys = [y0 + h - (y - y0) for y in ys]
        xs = (x0, x0 + w) if cx == x0 else (x0 + w, x0)
        pts = []
        for k, y in enumerate(ys):
            a, b = xs if k % 2 == 0 else xs[::-1]
            pts += [(a, y), (b, y)]
    else:
        xs_ = [x0 + k * s for k in range(-(-w // s))] + [x0 + w]
        if cx != x0:
            xs_ = [x0 + w - (x - x0) for x in xs_]
        ys2 = (y0, y0 + h) if cy == y0 else (y0 + h, y0)
        pts = []
        for k, x in enumerate(xs_):
            a, b = ys2 if k % 2 == 0 else ys2[::-1]
            pts += [(x, a), (x, b)]
    return pts


@settings(max_examples=150, deadline=None)
@given(
    st.integers(1, 400), st.integers(1, 400), st.integers(1, 120),
    st.integers(0, 3), st.sampled_from((g.EW, g.NS)),
)
def test_pattern_matches_the_walk(w, h, s, entry, orientation):
    area = Area("A", (1000, 2000), w, h, 0)
    pts = walk(area, entry, orientation, s)
    assert pts[0] == g.corners(area)[entry]
    length = sum(abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in zip(pts, pts[1:]))  # axis-parallel legs
    pat = g.patterns(area, s)[2 * entry + orientation]
    assert len(pts) // 2 == pat.lanes
    assert length == pat.internal
    assert pts[-1] == g.corners(area)[pat.exit]


test_pattern_matches_the_walk_many = slow_twin(test_pattern_matches_the_walk, max_examples=300)
