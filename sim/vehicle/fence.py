"""Geofence enforcement: the hard limit that stops the vehicle before any fence.

A :class:`FenceGuard` holds the fence as local polygons (circles become circumscribed or
inscribed polygons, whichever is conservative) and the altitude limit. :meth:`FenceGuard.limit`
cuts a step of motion short where it would come within ``stop_m`` of an exclusion polygon,
of the inside edge of an inclusion polygon, or of the maximum altitude, and says which limit
stopped it; the vehicle then brakes and holds there. Inside the stopping band a step is
allowed only if it does not get closer. The vehicle must stay inside every inclusion polygon.

Every limit's clearance is 1-Lipschitz (a distance to a boundary, or a height), so a point
with clearance ``c`` has a ball of radius ``c`` around it that no limit reaches; the guard
keeps the last such ball and passes a step that starts and ends inside it without sampling
it (the answer sampling would give), so a vehicle far from its fences pays one clearance
computation every ``c`` metres instead of one per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mission import FencePlan, LocalFrame, polygon_to_local, signed_distance
from sim.vehicle.kinematics import norm

__all__ = [
    "BREACH_BOUNDARY",
    "BREACH_MAXALT",
    "BREACH_NONE",
    "FenceGuard",
    "FenceStatus",
    "fence_polygons",
]

BREACH_NONE, BREACH_MAXALT, BREACH_BOUNDARY = 0, 2, 3

Vec = NDArray[np.float64]


def _circle_polygon(center: Vec, radius: float, *, circumscribed: bool, n: int = 16) -> Vec:
    r = radius / math.cos(math.pi / n) if circumscribed else radius
    ang = 2 * math.pi * np.arange(n) / n
    return center + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)


def fence_polygons(plan: FencePlan, frame: LocalFrame) -> tuple[list[Vec], list[Vec]]:
    """(exclusions, inclusions) of a fence plan as local ``(N, 2)`` polygons."""
    excl: list[Vec] = []
    incl: list[Vec] = []
    for poly in plan.polygons:
        (incl if poly.inclusion else excl).append(polygon_to_local(frame, poly.vertices))
    for c in plan.circles:
        center = polygon_to_local(frame, [c.center])[0]
        shape = _circle_polygon(center, c.radius_m, circumscribed=not c.inclusion)
        (incl if c.inclusion else excl).append(shape)
    return excl, incl


@dataclass
class FenceGuard:
    """The enforced limits; ``max_alt`` is metres above home (None: no altitude limit)."""

    exclusions: list[Vec] = field(default_factory=list)
    inclusions: list[Vec] = field(default_factory=list)
    max_alt: float | None = None
    stop_m: float = 1.0
    _free: tuple[Vec, float] | None = field(default=None, repr=False, compare=False)
    """A point and its clearance: the ball around it is free of every limit."""

    def clearance(self, points: Vec) -> tuple[Vec, NDArray[np.int_]]:
        """Per point (``(M, 3)``): distance to the nearest limit minus ``stop_m``, and its type."""
        pts = np.atleast_2d(points)
        best = np.full(len(pts), np.inf)
        kind = np.full(len(pts), BREACH_NONE)
        xy = pts[:, :2]
        for poly in self.exclusions:
            c = np.asarray(signed_distance(xy, poly)) - self.stop_m
            kind = np.where(c < best, BREACH_BOUNDARY, kind)
            best = np.minimum(best, c)
        for poly in self.inclusions:
            c = -np.asarray(signed_distance(xy, poly)) - self.stop_m
            kind = np.where(c < best, BREACH_BOUNDARY, kind)
            best = np.minimum(best, c)
        if self.max_alt is not None:
            c = self.max_alt - pts[:, 2] - min(self.stop_m, 0.5)
            kind = np.where(c < best, BREACH_MAXALT, kind)
            best = np.minimum(best, c)
        return best, kind

    def limit(self, p0: Vec, p1: Vec) -> tuple[Vec, int]:
        """How far along ``p0 -> p1`` the vehicle may go, and the breach type that stopped it."""
        if not (self.exclusions or self.inclusions or self.max_alt is not None):
            return p1, BREACH_NONE
        if self._in_free_ball(p0, p1):
            return p1, BREACH_NONE
        length = norm(p1 - p0)
        n = max(2, math.ceil(length / max(0.25, self.stop_m / 2.0)) + 1)
        t = np.linspace(0.0, 1.0, n)
        pts = p0 + t[:, None] * (p1 - p0)
        c, kind = self.clearance(pts)
        if c[-1] > 0.0:
            self._free = p1.copy(), float(c[-1])
        if c[0] < 0.0:
            # already inside the stopping band: any step that does not get closer is allowed
            return (p1, BREACH_NONE) if c[-1] >= c[0] - 1e-9 else (p0, int(kind[-1]))
        bad = np.flatnonzero(c < 0.0)
        if len(bad) == 0:
            return p1, BREACH_NONE
        k = int(bad[0])
        lo, hi = t[k - 1], t[k]
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self.clearance(p0 + mid * (p1 - p0))[0][0] >= 0.0:
                lo = mid
            else:
                hi = mid
        return p0 + lo * (p1 - p0), int(kind[k])

    def _in_free_ball(self, p0: Vec, p1: Vec) -> bool:
        """Whether the segment ``p0 -> p1`` lies inside the last free ball, or else the ball
        around ``p1`` (both ends inside, with a margin for rounding): every point of it then
        has a positive clearance."""
        if self._free is None:
            return False
        centre, radius = self._free
        reach = max(norm(p0 - centre), norm(p1 - centre))
        if reach < radius - 1e-6:
            return True
        c = float(self.clearance(p1)[0][0])
        if c <= 0.0:
            return False
        self._free = p1.copy(), c
        return norm(p0 - p1) < c - 1e-6


@dataclass
class FenceStatus:
    """``FENCE_STATUS``: a breach is counted each time the guard newly has to stop the vehicle."""

    breach_status: int = 0
    breach_count: int = 0
    breach_type: int = BREACH_NONE
    breach_time_ms: int = 0

    def key(self) -> tuple[int, int, int, int]:
        """Every field: whether a step changed the status."""
        return self.breach_status, self.breach_count, self.breach_type, self.breach_time_ms

    def update(self, breach: int, time_ms: int) -> bool:
        """Record the guard's verdict for one step; True when a new breach began."""
        if breach == BREACH_NONE:
            self.breach_status = 0
            return False
        new = self.breach_status == 0
        if new:
            self.breach_count = min(self.breach_count + 1, 65535)
            self.breach_time_ms = time_ms
        self.breach_status = 1
        self.breach_type = breach
        return new
