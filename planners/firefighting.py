"""The firefighting-technique baseline: wet-lines around high-value areas, then the head.

As the paper describes traditional policy: if resources are uneven (the scenario has
high-value areas), wet-lines are laid around each area, areas in order of their proximity to
the fire, on the sides of the area facing the fire, each side tiled with line drops laid
along it just outside the area (a north-south line on a west or east side, east-west on a
north or south side), nearest the fire first. Thereafter every drop is aimed at the head,
the believed-burning cell furthest from the fire origin, with the line drop whose axis is
closest to perpendicular to the head's direction from the origin (a north-south drop for a
head east or west of the origin). A second helicopter aims at the furthest burning cell the
first drop does not cover. A drop that ``feasible`` does not admit (its keep-out cannot be
cleared in time) is held, with those after it; a held wet-line drop stays first in the queue.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from planners.keepout import Feasible
from sim.drops import Drop, drop_cells
from sim.episode import View
from sim.scenario import ResourceArea, Scenario

__all__ = ["FirefightingPlanner", "head_drop", "line_kind", "wet_line"]


def line_kind(scenario: Scenario, axis_deg: float) -> int:
    """The line drop type whose axis is nearest ``axis_deg`` (lines are undirected)."""
    best, best_err = -1, math.inf
    for i, spec in enumerate(scenario.suppression.drops):
        if spec.kind != "line" or spec.axis_deg is None:
            continue
        err = abs((spec.axis_deg - axis_deg + 90.0) % 180.0 - 90.0)
        if err < best_err:
            best, best_err = i, err
    if best < 0:
        raise ValueError("the scenario has no line drop for a wet-line")
    return best


def wet_line(area: ResourceArea, fire: np.ndarray, scenario: Scenario) -> list[Drop]:
    """Line drops along the sides of ``area`` facing the fire centroid, nearest first."""
    fr, fc = np.argwhere(fire).mean(axis=0)
    (r0, r1), (c0, c1) = area.rows, area.cols
    drops: list[Drop] = []
    sides = []
    if fc < c0:
        sides.append(("col", c0, -1))
    if fc > c1:
        sides.append(("col", c1, +1))
    if fr < r0:
        sides.append(("row", r0, -1))
    if fr > r1:
        sides.append(("row", r1, +1))
    for axis, edge, sign in sides:
        kind = line_kind(scenario, 0.0 if axis == "col" else 90.0)
        spec = scenario.suppression.drops[kind]
        cells = np.vstack([spec.full, spec.partial])
        across = 1 if axis == "col" else 0  # offset component across the side
        along = 1 - across
        # aim just outside the area: no cell of the pattern inside it
        offset = edge + (1 - cells[:, across].min()) if sign > 0 else (
            edge - 1 - cells[:, across].max())
        lo, hi = (r0, r1) if axis == "col" else (c0, c1)
        lo, hi = lo - 1, hi + 1  # reach past the corners
        span = int(spec.full[:, along].max() - spec.full[:, along].min() + 1)
        first = lo - int(spec.full[:, along].min())
        for pos in range(first, hi - int(spec.full[:, along].min()) + 1, span):
            row, col = (pos, offset) if axis == "col" else (offset, pos)
            if 0 <= row < scenario.rows and 0 <= col < scenario.cols:
                drops.append(Drop(int(row), int(col), kind))
    burning = np.argwhere(fire)
    drops.sort(key=lambda d: float(np.min(np.hypot(*(burning - (d.row, d.col)).T))))
    return drops


def head_drop(burning: np.ndarray, scenario: Scenario) -> Drop | None:
    """A line across the head: the burning cell furthest from the origin."""
    cells = np.argwhere(burning)
    if len(cells) == 0:
        return None
    origin = np.asarray(scenario.fire_origin)
    rel = cells - origin
    head = cells[int(np.argmax(np.hypot(rel[:, 0], rel[:, 1])))]
    v = head - origin
    bearing = math.degrees(math.atan2(v[1], -v[0]))  # compass: north is -row
    return Drop(int(head[0]), int(head[1]), line_kind(scenario, bearing + 90.0))


class FirefightingPlanner:
    """The firefighting technique; the wet-lines are planned once, at the first drop."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.queue: list[Drop] | None = None

    def plan(
        self,
        view: View,
        n_drops: int,
        feasible: Feasible | None = None,
    ) -> tuple[tuple[Drop, ...], dict[str, Any]]:
        sc = self.scenario
        burning = view.belief.burning.copy()
        if not burning.any():
            return (), {}
        if self.queue is None:
            background = float(np.min(sc.resources))
            areas = [a for a in sc.areas if a.value > 0 and np.max(sc.resources) > background]
            fire_cells = np.argwhere(burning)
            areas.sort(key=lambda a: float(np.min(np.hypot(*(fire_cells - a.centre).T))))
            self.queue = [d for a in areas for d in wet_line(a, burning, sc)]
        drops: list[Drop] = []
        while len(drops) < n_drops:
            drop = self.queue[0] if self.queue else head_drop(burning, sc)
            if drop is None or (feasible is not None and not feasible((*drops, drop))):
                break
            drops.append(drop)
            if self.queue:
                self.queue.pop(0)
                continue
            full, partial = drop_cells(drop, sc)
            for cells in (full, partial):
                burning[cells[:, 0], cells[:, 1]] = False
        label = ";".join(d.label(sc) for d in drops)
        return tuple(drops), {"suppression_action": label}
