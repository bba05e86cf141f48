"""Polygon helpers and the buffered axis of advance."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mission import (
    buffer_segment,
    point_in_polygon,
    polygon_self_intersects,
    segment_intersects_polygon,
    signed_distance,
)
from mission.geometry import polygon_area, segments_intersect

SQUARE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])


def test_point_in_polygon_inside_and_outside():
    inside = point_in_polygon(np.array([[5.0, 5.0], [15.0, 5.0], [-1.0, -1.0]]), SQUARE)
    assert inside.tolist() == [True, False, False]


def test_signed_distance_is_negative_inside():
    assert signed_distance([5.0, 5.0], SQUARE) == pytest.approx(-5.0)
    assert signed_distance([13.0, 14.0], SQUARE) == pytest.approx(5.0)


def test_segments_intersect_crossing_touching_and_apart():
    assert segments_intersect([0, 0], [2, 2], [0, 2], [2, 0])
    assert segments_intersect([0, 0], [1, 1], [1, 1], [2, 0])
    assert not segments_intersect([0, 0], [1, 0], [0, 1], [1, 1])


def test_segment_through_polygon_is_detected_even_with_both_ends_outside():
    assert segment_intersects_polygon([-5, 5], [15, 5], SQUARE)
    assert not segment_intersects_polygon([-5, 15], [15, 15], SQUARE)
    assert segment_intersects_polygon([2, 2], [3, 3], SQUARE)


def test_self_intersecting_bow_tie_is_detected():
    assert polygon_self_intersects([[0, 0], [10, 10], [10, 0], [0, 10]])
    assert not polygon_self_intersects(SQUARE)
    assert polygon_self_intersects([[0, 0], [10, 0], [10, 0], [0, 10]])


def test_buffer_with_two_arc_vertices_is_a_rectangle_extended_at_both_ends():
    poly = buffer_segment([0, 0], [100, 0], 20.0, arc_vertices=2)
    assert poly == pytest.approx(np.array([[120, -20], [120, 20], [-20, 20], [-20, -20]]))


def test_buffer_is_counter_clockwise_and_simple():
    poly = buffer_segment([0, 0], [30, 40], 10.0, arc_vertices=8)
    assert len(poly) == 16
    assert polygon_area(poly) > 0
    assert not polygon_self_intersects(poly)
    # the stadium's area is a lower bound, the circumscribed polygon is only slightly larger
    stadium = 2 * 10 * 50 + math.pi * 100
    assert stadium < polygon_area(poly) < stadium * 1.03


def test_buffer_rejects_non_positive_distance():
    with pytest.raises(ValueError, match="positive"):
        buffer_segment([0, 0], [1, 0], 0.0)


@settings(max_examples=100, deadline=None)
@given(
    ax=st.floats(-500, 500),
    ay=st.floats(-500, 500),
    bx=st.floats(-500, 500),
    by=st.floats(-500, 500),
    d=st.floats(1.0, 100.0),
    n=st.integers(2, 12),
    t=st.floats(0, 1),
    ang=st.floats(0, 2 * math.pi),
    frac=st.floats(0, 0.999),
)
def test_buffered_polygon_contains_every_point_within_the_distance(
    ax, ay, bx, by, d, n, t, ang, frac
):
    a, b = np.array([ax, ay]), np.array([bx, by])
    poly = buffer_segment(a, b, d, arc_vertices=n)
    p = a + t * (b - a) + frac * d * np.array([math.cos(ang), math.sin(ang)])
    assert point_in_polygon(p, poly)
    assert not polygon_self_intersects(poly)
