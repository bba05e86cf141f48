"""Routing around fences (``OA_TYPE`` 2, like ArduPilot's Dijkstra): a visibility graph.

The graph's nodes are the start, the goal and the vertices of every exclusion polygon
grown by 1.25 ``margin`` (and of every inclusion polygon shrunk by as much); an edge joins two
nodes when the segment between them keeps ``0.75 margin`` from every exclusion and inside every
inclusion. Dijkstra's algorithm finds the shortest path.

Every candidate edge is tested against every fence edge in one numpy pass (the vehicle
routes when a plan or a fence arrives, and answers nothing while it does: a pair at a time,
two keep-outs took 0.1-0.2 s). The graph has a few dozen nodes: a heap does for Dijkstra
(scipy's was 0.4 s of a vehicle's 0.9 s of imports at start-up).
"""

from __future__ import annotations

import heapq

import numpy as np
from numpy.typing import NDArray

from mission import point_in_polygon
from mission.geometry import offset_polygon, segments_intersect

__all__ = ["route"]

Vec = NDArray[np.float64]


def _segments_ok(a: Vec, b: Vec, walls: list[Vec], rooms: list[Vec]) -> NDArray[np.bool_]:
    """Per segment ``a[k] -> b[k]`` (``(P, 2)`` each): whether it stays out of every wall (no
    edge crossed or touched, not starting inside) and inside every room (no edge crossed,
    both ends inside)."""
    ok = np.ones(len(a), dtype=bool)
    for poly, inside in [(w, False) for w in walls] + [(r, True) for r in rooms]:
        crosses = segments_intersect(
            a[:, None, :], b[:, None, :], poly[None, :, :], np.roll(poly, -1, axis=0)[None, :, :]
        ).any(axis=1)
        if inside:
            ok &= ~crosses & point_in_polygon(a, poly) & point_in_polygon(b, poly)
        else:
            ok &= ~crosses & ~point_in_polygon(a, poly)
    return ok


def route(
    start: Vec, goal: Vec, exclusions: list[Vec], inclusions: list[Vec], margin: float
) -> list[Vec] | None:
    """Horizontal waypoints from ``start`` to ``goal`` (ending with it); None if there is none.

    A direct path is returned as ``[goal]``.
    """
    start, goal = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    walls = [offset_polygon(p, 0.75 * margin) for p in exclusions]
    rooms = [offset_polygon(p, -0.75 * margin) for p in inclusions]
    if _segments_ok(start[None], goal[None], walls, rooms)[0]:
        return [goal]
    nodes = [start, goal]
    for p in exclusions:
        nodes.extend(offset_polygon(p, 1.25 * margin))
    for p in inclusions:
        nodes.extend(offset_polygon(p, -1.25 * margin))
    pts = np.array(nodes)
    n = len(pts)
    i, j = np.triu_indices(n, k=1)  # (0, 1), (0, 2), ... (1, 2), ...: row by row
    first = i == 0
    ok = np.empty(len(i), dtype=bool)
    # the start may sit in the braking band: its edges are judged against the bare fence
    bare = [offset_polygon(p, 0.05) for p in exclusions]
    ok[first] = _segments_ok(pts[i[first]], pts[j[first]], bare, rooms)
    ok[~first] = _segments_ok(pts[i[~first]], pts[j[~first]], walls, rooms)
    edges: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for a, b in zip(i[ok].tolist(), j[ok].tolist(), strict=True):
        d = float(np.linalg.norm(pts[a] - pts[b]))
        edges[a].append((b, d))
        edges[b].append((a, d))
    pred = _shortest_paths(edges)
    if pred[1] is None:
        return None
    path = []
    k = 1
    while k != 0:
        path.append(pts[k])
        k = pred[k]  # type: ignore[assignment]
    return path[::-1]


def _shortest_paths(edges: list[list[tuple[int, float]]]) -> list[int | None]:
    """Dijkstra from node 0 over ``edges`` (per node: (neighbour, length)): each node's
    predecessor on its shortest path (None: unreachable; node 0 is its own)."""
    dist = [float("inf")] * len(edges)
    pred: list[int | None] = [None] * len(edges)
    dist[0], pred[0] = 0.0, 0
    heap = [(0.0, 0)]
    while heap:
        d, k = heapq.heappop(heap)
        if d > dist[k]:
            continue
        for m, w in edges[k]:
            if d + w < dist[m]:
                dist[m], pred[m] = d + w, k
                heapq.heappush(heap, (d + w, m))
    return pred
