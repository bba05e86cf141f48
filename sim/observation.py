"""The ranging and observation model of a drone's camera.

From altitude h the footprint on the fire grid is a square of half-width h tan(fov / 2)
around the point below the drone: it grows with altitude. The share of its cells actually
captured falls as (full_capture_alt_m / h) ** capture_exponent above full_capture_alt_m
(pixels per cell fall with the square of the distance), each cell sampled independently,
so a high drone sees widely but sparsely, a low one narrowly but completely. A moving drone
also observes en route: at ``en_route_samples`` evenly spaced points between its cells.
"""

from __future__ import annotations

import math

import numpy as np

from sim.airspace import centre_on_fire_grid
from sim.scenario import Scenario

Bounds = tuple[int, int, int, int]  # r0, r1, c0, c1 (exclusive ends)


def half_width_cells(level: float, scenario: Scenario) -> float:
    alt = scenario.airspace.altitude_m(level)
    return alt * math.tan(math.radians(scenario.sensor.fov_deg) / 2) / scenario.cell_m


def capture_fraction(level: float, scenario: Scenario) -> float:
    alt = scenario.airspace.altitude_m(level)
    s = scenario.sensor
    return min(1.0, (s.full_capture_alt_m / alt) ** s.capture_exponent)


def footprint(pos: tuple[float, float, float], scenario: Scenario) -> Bounds:
    """Fire-grid window (r0, r1, c0, c1), exclusive ends, seen from airspace ``pos``."""
    cr, cc = centre_on_fire_grid(pos, scenario)
    h = half_width_cells(pos[2], scenario)
    r0 = max(0, math.ceil(cr - h))
    r1 = min(scenario.rows, math.floor(cr + h) + 1)
    c0 = max(0, math.ceil(cc - h))
    c1 = min(scenario.cols, math.floor(cc + h) + 1)
    return r0, max(r0, r1), c0, max(c0, c1)


def sample_points(
    start: tuple[int, int, int], end: tuple[int, int, int], scenario: Scenario
) -> list[tuple[float, float, float]]:
    """Where a drone moving from ``start`` to ``end`` takes pictures: en route and at the end."""
    n = scenario.sensor.en_route_samples
    if start == end:
        return [tuple(float(v) for v in end)]  # type: ignore[list-item]
    a, b = np.asarray(start, float), np.asarray(end, float)
    fractions = [(i + 1) / (n + 1) for i in range(n)] + [1.0]
    return [tuple(a + f * (b - a)) for f in fractions]  # type: ignore[misc]


def observe(
    points: list[tuple[float, float, float]], scenario: Scenario, rng: np.random.Generator
) -> np.ndarray:
    """Boolean (rows, cols) mask of the cells captured from ``points``."""
    mask = np.zeros(scenario.shape, dtype=bool)
    for p in points:
        r0, r1, c0, c1 = footprint(p, scenario)
        if r1 > r0 and c1 > c0:
            frac = capture_fraction(p[2], scenario)
            mask[r0:r1, c0:c1] |= rng.random((r1 - r0, c1 - c0)) < frac
    return mask
