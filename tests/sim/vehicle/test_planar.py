"""The vehicle's float geometry is ``mission.geometry``'s, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mission import point_in_polygon, signed_distance
from mission.geometry import segments_intersect
from sim.vehicle import planar

# millimetres (no subnormal edges, whose squared length numpy warns about) and a coarse grid:
# collinear points and shared vertices come up often
coordinate = st.one_of(
    st.floats(-200.0, 200.0, allow_nan=False).map(lambda v: round(v, 3)),
    st.integers(-4, 4).map(lambda k: 10.0 * k),
)
point = st.tuples(coordinate, coordinate)
polygon = st.lists(point, min_size=3, max_size=20)


@settings(max_examples=500, deadline=None)
@given(polygon, st.lists(point, min_size=1, max_size=8))
def test_signed_distance_and_inside_are_mission_geometrys(vertices, points):
    poly = np.array(vertices, dtype=float)
    points = [*points, *vertices[:2]]  # vertices themselves: on the boundary
    edges = planar.edges(poly)
    want = signed_distance(np.array(points), poly)
    assert [planar.signed_distance(x, y, edges) for x, y in points] == [float(w) for w in want]
    want_in = point_in_polygon(np.array(points), poly)
    assert [planar.inside(x, y, edges) for x, y in points] == [bool(w) for w in want_in]


@settings(max_examples=500, deadline=None)
@given(polygon, point, point)
def test_segment_crosses_is_segments_intersect_against_any_edge(vertices, a, b):
    poly = np.array(vertices, dtype=float)
    want = bool(np.any(segments_intersect(a, b, poly, np.roll(poly, -1, axis=0))))
    assert planar.segment_crosses(*a, *b, planar.edges(poly)) == want
