"""Real payloads for the endpoint's tests: a seeded Case 1 episode through sim.episode.

A small controller flies the two drones around the fire and advises one drop per drop
minute at the believed fire's east (downwind) edge, alternating a point drop and a
north-south line drop; each minute's record becomes the ground station's payloads
(belief, advisory with the keep-out of :func:`mission.fences.aoa_exclusion`, aircraft,
status) built with :mod:`gcs_bridge.bus.schemas`, as the publisher of issue 8 sends them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs_bridge.bus import schemas
from gcs_bridge.bus.schemas import Keys
from mission.fences import aoa_exclusion
from mission.geodesy import AirspaceGrid, FireGrid, IncidentFrame
from sim.airspace import DELTAS, joint_index
from sim.drops import Drop, axis_of_advance
from sim.episode import Decision, MinuteRecord, View, run_episode
from sim.scenario import Scenario, load_case

PATROL = ((3, 3, 2), (3, 6, 2), (6, 6, 2), (6, 3, 2))


def _toward(pos: tuple[int, int, int], goal: tuple[int, int, int]) -> int:
    for m, d in enumerate(DELTAS[:6]):
        axis = int(np.flatnonzero(d)[0])
        if (goal[axis] - pos[axis]) * d[axis] > 0:
            return m
    return 6  # hover


class Patrol:
    """Drones circle the fire; one drop per drop minute on the believed east edge."""

    def __init__(self) -> None:
        self.leg = [0, 2]

    def decide(self, view: View) -> Decision:
        moves = None
        if view.drones is not None:
            ms = []
            for i, pos in enumerate(view.drones):
                goal = PATROL[self.leg[i] % 4]
                if pos == goal:
                    self.leg[i] += 1
                    goal = PATROL[self.leg[i] % 4]
                ms.append(_toward(pos, goal))
            nxt = [
                tuple(int(v) for v in np.add(p, DELTAS[m]))
                for p, m in zip(view.drones, ms, strict=True)
            ]
            if nxt[0] == nxt[1]:
                ms[1] = 6
            moves = joint_index(*ms)
        drops = None
        if view.suppression_due and view.belief.burning.any():
            rows, cols = np.nonzero(view.belief.burning)
            i = int(np.argmax(cols))
            kind = (view.t // view.scenario.timeline.drop_every_min) % 2
            drops = (Drop(int(rows[i]), int(min(cols[i] + 1, view.scenario.cols - 1)), kind),)
        return Decision(moves=moves, drops=drops)


@dataclass(frozen=True)
class Minute:
    """One minute's payloads, key -> payload dict."""

    t: int
    payloads: dict[str, dict[str, Any]]


def incident_frame(sc: Scenario) -> IncidentFrame:
    a = sc.airspace
    return IncidentFrame(
        *sc.origin,
        fire=FireGrid(sc.rows, sc.cols, sc.cell_m),
        airspace=AirspaceGrid(a.rows, a.cols, a.cell_m, a.levels, a.cell_m),
    )


def incident_payload(sc: Scenario, keys: Keys) -> dict[str, Any]:
    areas = [{"name": a.name, "value": a.value, "rows": a.rows, "cols": a.cols} for a in sc.areas]
    return schemas.incident_payload(
        f"{sc.name} ({keys.incident})",
        origin=sc.origin,
        rows=sc.rows,
        cols=sc.cols,
        cell_m=sc.cell_m,
        areas=areas,
    )


def minute_payloads(
    rec: MinuteRecord, sc: Scenario, keys: Keys, pending: tuple[Drop, ...], next_drop: int | None
) -> dict[str, dict[str, Any]]:
    frame = incident_frame(sc)
    b = rec.belief
    out: dict[str, dict[str, Any]] = {
        keys.belief: schemas.belief_payload(
            rec.t, b.burning, b.uncertainty, b.fuel, origin=sc.origin, cell_m=sc.cell_m
        ),
        keys.status: schemas.status_payload(
            rec.t, "running", {k: v for k, v in rec.metrics.items() if not isinstance(v, dict)}
        ),
    }
    if rec.drones is not None:
        for i, (r, c, lvl) in enumerate(rec.drones, start=1):
            lat, lon, agl = frame.airspace_to_geodetic(r, c, lvl)
            out[keys.aircraft(f"uas{i}")] = schemas.aircraft_payload(
                rec.t, f"uas{i}", "uas", float(lat), float(lon), float(agl) + sc.origin[2]
            )
    # the helicopter: on station over the fire's south-west, toward the water source
    hlat, hlon = frame.fire_to_geodetic(sc.rows * 0.85, sc.cols * 0.1)
    out[keys.aircraft("heli1")] = schemas.aircraft_payload(
        rec.t, "heli1", "helicopter", float(hlat), float(hlon), sc.origin[2] + 150.0
    )
    drops = []
    for d in pending:
        (r0, c0), (r1, c1) = axis_of_advance(d, sc)
        a_from = tuple(float(v) for v in frame.fire_to_geodetic(r0, c0))
        a_to = tuple(float(v) for v in frame.fire_to_geodetic(r1, c1))
        fence = aoa_exclusion(frame.local, a_from, a_to, sc.airspace.keepout_m)
        lat, lon = frame.fire_to_geodetic(d.row, d.col)
        spec = sc.suppression.drops[d.kind]
        drops.append(
            schemas.drop_entry(
                row=d.row,
                col=d.col,
                lat=float(lat),
                lon=float(lon),
                kind=spec.name,
                shape=spec.kind,
                aoa_from=a_from,
                aoa_to=a_to,
                keepout=fence.vertices,
                t_min=next_drop if next_drop is not None else rec.t,
                helicopter="heli1",
            )
        )
    out[keys.advisory] = schemas.advisory_payload(
        rec.t,
        drops,
        next_drop_t_min=next_drop,
        early_dispatch=rec.t >= 30,
        predicted_ring_m=62.5 if rec.t >= 30 else None,
        helicopters=1,
    )
    return out


@functools.cache
def episode_minutes(minutes: int = 45, seed: int = 3) -> tuple[Minute, ...]:
    """The payloads of each minute of a seeded Case 1 moderate episode (incident ``demo``):
    a drop is advised from its planning minute until it falls."""
    sc = load_case(1)
    keys = Keys("demo")
    tl = sc.timeline
    out: list[Minute] = []
    advised: list[tuple[Drop, ...]] = [()]

    def on_minute(rec: MinuteRecord) -> None:
        if rec.decision.drops is not None:
            advised[0] = tuple(rec.decision.drops)
        nxt = next((u for u in range(rec.t, tl.minutes) if tl.is_drop_minute(u)), None)
        payloads = {keys.info: incident_payload(sc, keys)}
        payloads.update(minute_payloads(rec, sc, keys, advised[0], nxt))
        out.append(Minute(rec.t, payloads))
        if rec.drops:
            advised[0] = ()

    run_episode(sc, seed, Patrol(), minutes=minutes, on_minute=on_minute)
    return tuple(out)
