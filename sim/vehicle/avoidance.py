"""Routing around fences (``OA_TYPE`` 2, like ArduPilot's Dijkstra): a visibility graph.

The graph's nodes are the start, the goal and the vertices of every exclusion polygon
grown by 1.25 ``margin`` (and of every inclusion polygon shrunk by as much); an edge joins two
nodes when the segment between them keeps ``0.75 margin`` from every exclusion and inside every
inclusion. scipy's Dijkstra finds the shortest path.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from mission import point_in_polygon, segment_intersects_polygon
from mission.geometry import offset_polygon, segments_intersect

__all__ = ["route"]

Vec = NDArray[np.float64]


def _segment_ok(a: Vec, b: Vec, walls: list[Vec], rooms: list[Vec]) -> bool:
    if any(segment_intersects_polygon(a, b, w) for w in walls):
        return False
    for room in rooms:
        edges_b = np.roll(room, -1, axis=0)
        if bool(np.any(segments_intersect(a, b, room, edges_b))):
            return False
        if not (point_in_polygon(a, room) and point_in_polygon(b, room)):
            return False
    return True


def route(
    start: Vec, goal: Vec, exclusions: list[Vec], inclusions: list[Vec], margin: float
) -> list[Vec] | None:
    """Horizontal waypoints from ``start`` to ``goal`` (ending with it); None if there is none.

    A direct path is returned as ``[goal]``.
    """
    start, goal = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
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
            # the start may sit in the braking band: its edges are judged against the bare fence
            w = [offset_polygon(p, 0.05) for p in exclusions] if i == 0 else walls
            if _segment_ok(pts[i], pts[j], w, rooms):
                d = float(np.linalg.norm(pts[i] - pts[j]))
                rows += [i, j]
                cols += [j, i]
                weights += [d, d]
    graph = csr_matrix((weights, (rows, cols)), shape=(n, n))
    dist, pred = dijkstra(graph, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return None
    path = []
    k = 1
    while k != 0:
        path.append(pts[k])
        k = int(pred[k])
    return path[::-1]
