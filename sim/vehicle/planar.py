"""``mission.geometry``'s tests for one point or one segment, edge by edge on floats.

Each function does the same float operations in the same order as its numpy original, so
it gives the same answer bit for bit (tests/sim/vehicle/test_planar.py); for one point
against a keep-out's dozen edges numpy's calls cost about ten times more than the loop.
The vehicle asks these once or a few times per step of flight near a fence, and once per
plan or fence that arrives.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["Edge", "edges", "inside", "segment_crosses", "signed_distance"]

#: a polygon edge: its start ``x0, y0``, its vector ``abx, aby``, its squared length (at
#: least 1e-300, as ``mission.signed_distance`` takes it) and its end ``x1, y1``
Edge = tuple[float, float, float, float, float, float, float]


def edges(poly: NDArray[np.float64]) -> list[Edge]:
    """A polygon's edges (vertex k to vertex k + 1, the last back to the first)."""
    out = []
    for (x0, y0), (x1, y1) in zip(poly.tolist(), np.roll(poly, -1, axis=0).tolist(), strict=True):
        abx, aby = x1 - x0, y1 - y0
        out.append((x0, y0, abx, aby, max(abx * abx + aby * aby, 1e-300), x1, y1))
    return out


def inside(px: float, py: float, poly: list[Edge]) -> bool:
    """``mission.point_in_polygon`` of one point: the even-odd rule by ray casting."""
    crossings = 0
    for x0, y0, _, _, _, x1, y1 in poly:
        if (y0 > py) != (y1 > py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0):
            crossings += 1
    return crossings % 2 == 1


def signed_distance(px: float, py: float, poly: list[Edge]) -> float:
    """``mission.signed_distance`` of one point: negative inside, positive outside."""
    d = math.inf
    for x0, y0, abx, aby, ab2, _, _ in poly:
        t = min(max(((px - x0) * abx + (py - y0) * aby) / ab2, 0.0), 1.0)
        dx, dy = px - (x0 + t * abx), py - (y0 + t * aby)
        d = min(d, math.sqrt(dx * dx + dy * dy))
    return -d if inside(px, py, poly) else d


def _sign(v: float) -> float:
    return float(v > 0.0) - float(v < 0.0)


def _on_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float, d: float) -> bool:
    return (
        abs(d) <= 1e-12
        and min(ax, bx) - 1e-12 <= cx <= max(ax, bx) + 1e-12
        and min(ay, by) - 1e-12 <= cy <= max(ay, by) + 1e-12
    )


def segment_crosses(ax: float, ay: float, bx: float, by: float, poly: list[Edge]) -> bool:
    """Whether segment ``ab`` shares a point with an edge of ``poly`` (touching counts):
    ``mission.geometry.segments_intersect`` against each edge, any."""
    for qx, qy, _, _, _, rx, ry in poly:
        d1 = (rx - qx) * (ay - qy) - (ry - qy) * (ax - qx)
        d2 = (rx - qx) * (by - qy) - (ry - qy) * (bx - qx)
        d3 = (bx - ax) * (qy - ay) - (by - ay) * (qx - ax)
        d4 = (bx - ax) * (ry - ay) - (by - ay) * (rx - ax)
        if _sign(d1) * _sign(d2) < 0 and _sign(d3) * _sign(d4) < 0:
            return True
        if (
            _on_segment(qx, qy, rx, ry, ax, ay, d1)
            or _on_segment(qx, qy, rx, ry, bx, by, d2)
            or _on_segment(ax, ay, bx, by, qx, qy, d3)
            or _on_segment(ax, ay, bx, by, rx, ry, d4)
        ):
            return True
    return False
