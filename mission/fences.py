"""Geofences: keep-out polygons around the helicopter's axis of advance, the operating area.

A :class:`FencePlan` is what a vehicle's fence store holds (polygons and circles, each an
inclusion or an exclusion, and an optional breach return point), converted to and from the
``MISSION_TYPE_FENCE`` items of the mission protocol. The maximum altitude is not an item:
it is the ``FENCE_ALT_MAX`` parameter, see :func:`fence_params`.

The keep-out around an axis of advance (AOA) is the AOA segment buffered by ``D_m`` metres,
a stadium approximated by its circumscribed polygon (:func:`mission.geometry.buffer_segment`),
so the exclusion polygon always contains every point within ``D_m`` of the segment.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from mission.errors import PlanError
from mission.geodesy import IncidentFrame, LocalFrame
from mission.geometry import buffer_segment, polygon_self_intersects
from mission.items import Command, Frame, MissionItem, MissionResult, MissionType
from mission.validation import SUPPORTED_COMMANDS, check_item

__all__ = [
    "CircleFence",
    "FencePlan",
    "PolygonFence",
    "aoa_exclusion",
    "fence_params",
    "operating_area",
    "polygon_to_local",
]

LatLon = tuple[float, float]

_INCLUSION = Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION
_EXCLUSION = Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION


def _check_latlon(lat: float, lon: float) -> None:
    if not (math.isfinite(lat) and math.isfinite(lon)):
        raise PlanError(
            f"vertex ({lat}, {lon}) is not a number", result=MissionResult.INVALID_PARAM5_X
        )
    if not -90.0 <= lat <= 90.0:
        raise PlanError(
            f"latitude {lat} is outside [-90, 90]", result=MissionResult.INVALID_PARAM5_X
        )
    if not -180.0 <= lon <= 180.0:
        raise PlanError(
            f"longitude {lon} is outside [-180, 180]", result=MissionResult.INVALID_PARAM6_Y
        )


def _q(degrees: float) -> float:
    """Degrees quantised to the 1e-7 of ``MISSION_ITEM_INT``, so item round trips are exact."""
    d = float(degrees)
    return round(d * 1e7) / 1e7 if math.isfinite(d) else d


def polygon_to_local(frame: LocalFrame, vertices: Sequence[LatLon]) -> np.ndarray:
    """The ``(N, 2)`` east/north metres of lat/lon vertices in ``frame``."""
    lat, lon = np.asarray(vertices, dtype=float).T
    east, north, _ = frame.to_local(lat, lon, frame.alt)
    return np.stack([east, north], axis=1)


@dataclass(frozen=True)
class PolygonFence:
    """A fence polygon: ``vertices`` as (lat, lon) degrees; at least 3, not self-intersecting."""

    vertices: tuple[LatLon, ...]
    inclusion: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", tuple((_q(a), _q(o)) for a, o in self.vertices))
        if len(self.vertices) < 3:
            raise PlanError(
                f"a fence polygon needs at least 3 vertices, got {len(self.vertices)}",
                result=MissionResult.INVALID_PARAM1,
            )
        for lat, lon in self.vertices:
            _check_latlon(lat, lon)
        local = polygon_to_local(LocalFrame(*self.vertices[0]), self.vertices)
        if polygon_self_intersects(local):
            raise PlanError("the fence polygon intersects itself", result=MissionResult.INVALID)


@dataclass(frozen=True)
class CircleFence:
    """A fence circle: ``center`` (lat, lon) and ``radius_m`` > 0."""

    center: LatLon
    radius_m: float
    inclusion: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", (_q(self.center[0]), _q(self.center[1])))
        object.__setattr__(self, "radius_m", float(self.radius_m))
        _check_latlon(*self.center)
        if not (math.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise PlanError(
                f"a fence circle needs a positive radius, got {self.radius_m}",
                result=MissionResult.INVALID_PARAM1,
            )


@dataclass(frozen=True)
class FencePlan:
    """A vehicle's fence: polygons, circles and an optional return point (lat, lon, alt AGL)."""

    polygons: tuple[PolygonFence, ...] = ()
    circles: tuple[CircleFence, ...] = ()
    return_point: tuple[float, float, float] | None = None

    def to_items(self) -> list[MissionItem]:
        """The fence as ``MISSION_TYPE_FENCE`` items (the first is marked current)."""
        fields: list[dict[str, float | int]] = []
        for group, poly in enumerate(self.polygons, start=1):
            command = _INCLUSION if poly.inclusion else _EXCLUSION
            for lat, lon in poly.vertices:
                fields.append(
                    {
                        "command": command,
                        "param1": float(len(poly.vertices)),
                        "param2": float(group if poly.inclusion else 0),
                        "x": round(lat * 1e7),
                        "y": round(lon * 1e7),
                    }
                )
        for circle in self.circles:
            command = (
                Command.NAV_FENCE_CIRCLE_INCLUSION
                if circle.inclusion
                else Command.NAV_FENCE_CIRCLE_EXCLUSION
            )
            fields.append(
                {
                    "command": command,
                    "param1": float(circle.radius_m),
                    "x": round(circle.center[0] * 1e7),
                    "y": round(circle.center[1] * 1e7),
                }
            )
        if self.return_point is not None:
            lat, lon, alt = self.return_point
            fields.append(
                {
                    "command": Command.NAV_FENCE_RETURN_POINT,
                    "x": round(lat * 1e7),
                    "y": round(lon * 1e7),
                    "z": alt,
                }
            )
        return [
            MissionItem(
                seq=seq,
                frame=Frame.GLOBAL,
                current=int(seq == 0),
                mission_type=MissionType.FENCE,
                **f,  # type: ignore[arg-type]
            )
            for seq, f in enumerate(fields)
        ]

    @classmethod
    def from_items(cls, items: Iterable[MissionItem], *, source: str = "<fence>") -> FencePlan:
        """Parse fence items back into a plan; :class:`PlanError` names the offending item."""
        items = list(items)
        polygons: list[PolygonFence] = []
        circles: list[CircleFence] = []
        return_point: tuple[float, float, float] | None = None
        i = 0
        while i < len(items):
            item = items[i]
            check_item(item, source=source, index=i, commands=SUPPORTED_COMMANDS)
            if item.mission_type != MissionType.FENCE:
                raise PlanError(
                    "not a fence item", source=source, index=i, result=MissionResult.UNSUPPORTED
                )
            try:
                if item.command in (_INCLUSION, _EXCLUSION):
                    count = int(item.param1) if item.param1 == int(item.param1) else -1
                    group = items[i : i + count] if count >= 1 else []
                    if (
                        count < 3
                        or len(group) < count
                        or any(g.command != item.command or g.param1 != item.param1 for g in group)
                    ):
                        raise PlanError(
                            f"polygon vertex count {item.param1:g} does not match the items",
                            result=MissionResult.INVALID_PARAM1,
                        )
                    for k, g in enumerate(group):
                        check_item(g, source=source, index=i + k, commands=SUPPORTED_COMMANDS)
                    polygons.append(
                        PolygonFence(
                            tuple((g.lat_deg, g.lon_deg) for g in group),
                            inclusion=item.command == _INCLUSION,
                        )
                    )
                    i += count
                    continue
                if item.command == Command.NAV_FENCE_RETURN_POINT:
                    return_point = (item.lat_deg, item.lon_deg, float(item.z))
                else:
                    circles.append(
                        CircleFence(
                            (item.lat_deg, item.lon_deg),
                            float(item.param1),
                            inclusion=item.command == Command.NAV_FENCE_CIRCLE_INCLUSION,
                        )
                    )
            except PlanError as exc:
                if exc.index is not None:
                    raise
                raise PlanError(exc.reason, source=source, index=i, result=exc.result) from None
            i += 1
        return cls(tuple(polygons), tuple(circles), return_point)


def aoa_exclusion(
    frame: LocalFrame,
    start: Sequence[float],
    end: Sequence[float],
    buffer_m: float,
    *,
    arc_vertices: int = 6,
    metres: bool = False,
) -> PolygonFence:
    """The keep-out polygon around the axis of advance from ``start`` to ``end``.

    ``start``/``end`` are (lat, lon) degrees, or (east, north) metres in ``frame`` with
    ``metres=True``. The polygon contains every point within ``buffer_m`` of the segment:
    a stadium with ``arc_vertices`` vertices per end (2 gives square ends).
    """
    if metres:
        a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    else:
        a, b = polygon_to_local(frame, [tuple(start), tuple(end)])  # type: ignore[misc]
    poly = buffer_segment(a, b, buffer_m, arc_vertices=arc_vertices)
    lat, lon, _ = frame.to_geodetic(poly[:, 0], poly[:, 1], 0.0)
    return PolygonFence(tuple(zip(lat.tolist(), lon.tolist(), strict=True)), inclusion=False)


def operating_area(incident: IncidentFrame, margin_m: float = 100.0) -> PolygonFence:
    """The inclusion polygon: the fire grid's rectangle grown by ``margin_m`` on every side.

    It must contain the drones' home positions, or RTL would stop at its edge.
    """
    if not (math.isfinite(margin_m) and margin_m >= 0.0):
        raise ValueError(f"margin must be a non-negative number of metres, got {margin_m}")
    w, h, m = incident.width_m, incident.height_m, margin_m
    east = np.array([-m, w + m, w + m, -m])
    north = np.array([m, m, -h - m, -h - m])
    lat, lon, _ = incident.local.to_geodetic(east, north, 0.0)
    return PolygonFence(tuple(zip(lat.tolist(), lon.tolist(), strict=True)), inclusion=True)


def fence_params(max_alt_m: float, *, margin_m: float = 2.0, action: int = 4) -> dict[str, float]:
    """The ArduPilot fence parameters to set beside a fence plan.

    ``FENCE_TYPE`` 7 = max altitude + circle + polygon; ``FENCE_ACTION`` 4 = brake (ArduPilot
    Copter's numbering).
    """
    if not (math.isfinite(max_alt_m) and max_alt_m > 0.0):
        raise ValueError(f"maximum altitude must be positive, got {max_alt_m}")
    return {
        "FENCE_ENABLE": 1.0,
        "FENCE_TYPE": 7.0,
        "FENCE_ACTION": float(action),
        "FENCE_ALT_MAX": float(max_alt_m),
        "FENCE_MARGIN": float(margin_m),
    }
