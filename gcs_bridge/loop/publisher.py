"""What a run tells the crew, and the seam where the Zenoh bus plugs in.

The runner calls a :class:`Publisher` where publishing happens: ``on_minute(record,
aircraft)`` after every minute (the belief, the status, every aircraft: the drones where
telemetry says they are, the helicopters), ``on_advisory(advisory)`` when a suppression
decision advises drops, and at the end ``counters()`` and ``acks()`` for the summary, then
``close()``. :func:`open_publisher` chooses the implementation; :class:`NullPublisher`
publishes nothing (``--no-zenoh``, and until the bus's publisher is wired in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from gcs_bridge.loop.frame import AirspaceMap
from sim.drops import AOA, Drop
from sim.episode import MinuteRecord
from sim.scenario import Scenario

__all__ = [
    "AdvisedDrop",
    "Advisory",
    "NullPublisher",
    "Publisher",
    "PublisherOptions",
    "advisory_for",
    "open_publisher",
]

LatLon = tuple[float, float]


@dataclass(frozen=True)
class AdvisedDrop:
    """One advised drop: aim cell and point, drop type, its axis and keep-out polygon."""

    row: int
    col: int
    lat: float
    lon: float
    kind: str  # the drop type's name (``point``, ``line_ns`` ...)
    shape: str  # ``point`` or ``line``
    aoa_from: LatLon
    aoa_to: LatLon
    keepout: tuple[LatLon, ...]
    helicopter: str


@dataclass(frozen=True)
class Advisory:
    """A suppression decision at minute ``t_min`` for the drops at ``drop_t_min``."""

    t_min: int
    drop_t_min: int
    drops: tuple[AdvisedDrop, ...]
    early_dispatch: bool
    predicted_ring_m: float | None
    helicopters: int


class Publisher(Protocol):
    def on_minute(self, record: MinuteRecord, aircraft: list[dict[str, Any]]) -> None: ...

    def on_advisory(self, advisory: Advisory) -> None: ...

    def counters(self) -> dict[str, Any]: ...

    def acks(self) -> list[dict[str, Any]]: ...

    def close(self) -> None: ...


class NullPublisher:
    """Publishes nothing."""

    def on_minute(self, record: MinuteRecord, aircraft: list[dict[str, Any]]) -> None:
        pass

    def on_advisory(self, advisory: Advisory) -> None:
        pass

    def counters(self) -> dict[str, Any]:
        return {}

    def acks(self) -> list[dict[str, Any]]:
        return []

    def close(self) -> None:
        pass


@dataclass(frozen=True)
class PublisherOptions:
    """``--zenoh-listen``, ``--zenoh-connect``, ``--zenoh-config`` and ``--incident``."""

    enabled: bool
    incident: str = "demo"
    listen: str | None = None
    connect: str | None = None
    config: Path | None = None


#: whether :func:`open_publisher` publishes on Zenoh yet (the bus's publisher plugs in below)
PUBLISHES = False


def open_publisher(options: PublisherOptions, scenario: Scenario) -> Publisher:
    """The run's publisher. The Zenoh bus's episode publisher plugs in here (branch bus);
    until then every run gets the :class:`NullPublisher`."""
    del options, scenario
    return NullPublisher()


def advisory_for(
    record: MinuteRecord,
    drop_t: int,
    drops: tuple[Drop, ...],
    aoas: tuple[AOA, ...],
    scenario: Scenario,
    where: AirspaceMap,
) -> Advisory:
    """The advisory of a decision that planned ``drops`` (axes ``aoas``) for ``drop_t``."""
    advised = []
    for k, (d, (a, b)) in enumerate(zip(drops, aoas, strict=True)):
        spec = scenario.suppression.drops[d.kind]
        lat, lon = where.incident.fire_to_geodetic(d.row, d.col)
        ends = where.incident.fire_to_geodetic([a[0], b[0]], [a[1], b[1]])
        advised.append(
            AdvisedDrop(
                d.row,
                d.col,
                float(lat),
                float(lon),
                spec.name,
                spec.kind,
                (float(ends[0][0]), float(ends[1][0])),
                (float(ends[0][1]), float(ends[1][1])),
                where.keepout((a, b)).vertices,
                f"helo-{k + 1}",
            )
        )
    info = record.decision.info
    ring = info.get("dispatch_predicted_ring_m")
    return Advisory(
        t_min=record.t,
        drop_t_min=drop_t,
        drops=tuple(advised),
        early_dispatch=bool(info.get("dispatch_recommended", False)),
        predicted_ring_m=None if ring is None or not math.isfinite(float(ring)) else float(ring),
        helicopters=record.metrics["helicopters"],
    )
