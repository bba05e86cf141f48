"""Routing around fences: the graph tested in one pass is the graph tested pair by pair."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mission import point_in_polygon, segment_intersects_polygon
from mission.geometry import buffer_segment, offset_polygon, segments_intersect
from sim.vehicle.avoidance import route


def _segment_ok(a, b, walls, rooms) -> bool:
    """One segment, the way the module's docstring says: out of every wall, inside every room."""
    if any(segment_intersects_polygon(a, b, w) for w in walls):
        return False
    for room in rooms:
        if np.any(segments_intersect(a, b, room, np.roll(room, -1, axis=0))):
            return False
        if not (point_in_polygon(a, room) and point_in_polygon(b, room)):
            return False
    return True


def pairwise_route(start, goal, exclusions, inclusions, margin):
    """The visibility graph built one candidate edge at a time (the code before one pass)."""
    walls = [offset_polygon(p, 0.75 * margin) for p in exclusions]
    rooms = [offset_polygon(p, -0.75 * margin) for p in inclusions]
    if _segment_ok(start, goal, walls, rooms):
        return [goal]
    nodes = [start, goal]
    for p in exclusions:
        nodes.extend(offset_polygon(p, 1.25 * margin))
    for p in inclusions:
        nodes.extend(offset_polygon(p, -1.25 * margin))
    pts = np.array(nodes)
    n = len(pts)
    rows, cols, weights = [], [], []
    for i in range(n):
        for j in range(i + 1, n):
            w = [offset_polygon(p, 0.05) for p in exclusions] if i == 0 else walls
            if _segment_ok(pts[i], pts[j], w, rooms):
                d = float(np.linalg.norm(pts[i] - pts[j]))
                rows += [i, j]
                cols += [j, i]
                weights += [d, d]
    dist, pred = dijkstra(
        csr_matrix((weights, (rows, cols)), shape=(n, n)), indices=0, return_predecessors=True
    )
    if not np.isfinite(dist[1]):
        return None
    path, k = [], 1
    while k != 0:
        path.append(pts[k])
        k = int(pred[k])
    return path[::-1]


@pytest.mark.parametrize("seed", range(4))
def test_route_is_the_pairwise_visibility_graphs_shortest_path(seed):
    rng = np.random.default_rng(seed)
    routed = inside = 0
    for _ in range(60):
        area = np.array([[-300, -300], [300, -300], [300, 300], [-300, 300]], float)
        inclusions = [area + rng.normal(0.0, 5.0, (4, 2))]
        exclusions = [
            buffer_segment(rng.uniform(-250, 250, 2), rng.uniform(-250, 250, 2), 30.0)
            for _ in range(rng.integers(0, 3))
        ]
        start, goal = rng.uniform(-280, 280, 2), rng.uniform(-280, 280, 2)
        if exclusions and rng.random() < 0.3:  # in the braking band of a keep-out
            start = exclusions[0][0] + rng.normal(0.0, 0.3, 2)
        elif exclusions and rng.random() < 0.3:  # inside a keep-out: no route, no graph
            start = exclusions[-1].mean(axis=0) + rng.normal(0.0, 10.0, 2)
            inside += 1
        got = route(start, goal, exclusions, inclusions, 2.0)
        want = pairwise_route(start, goal, exclusions, inclusions, 2.0)
        if want is None:
            assert got is None
            continue
        assert got is not None and len(got) == len(want)
        assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
        routed += len(want) > 1
    assert routed >= 3  # the graph was searched, not only the direct line
    assert inside >= 3
