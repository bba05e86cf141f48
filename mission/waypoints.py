"""Waypoint missions from planned positions or airspace cells.

The items are ``MAV_CMD_NAV_WAYPOINT`` in ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`` (altitude
above home) with the acceptance radius in param2 and exactly one item marked current (seq
0). For ArduPilot-style vehicles (``flavour="ardupilot"``) seq 0 is the home position
(``MAV_FRAME_GLOBAL``, altitude AMSL), which ArduPilot reserves; PX4 missions start with the
first real item. An optional ``NAV_TAKEOFF`` precedes the waypoints.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

from mission.geodesy import IncidentFrame
from mission.items import Command, Frame, MissionItem
from mission.validation import POSITIONAL_COMMANDS, check_items

__all__ = ["Flavour", "airspace_mission", "mission_positions", "waypoint_mission"]

Flavour = Literal["ardupilot", "px4"]


def waypoint_mission(
    points: Sequence[tuple[float, float, float]],
    *,
    flavour: Flavour = "ardupilot",
    home: tuple[float, float, float] | None = None,
    acceptance_radius_m: float = 2.0,
    takeoff_alt_m: float | None = None,
    hold_s: float = 0.0,
) -> list[MissionItem]:
    """Mission items flying through ``points`` (lat, lon, altitude above home in metres).

    ``home`` (lat, lon, alt AMSL) is required for ``flavour="ardupilot"`` (it becomes seq 0).
    ``takeoff_alt_m`` adds a take-off to that altitude above home before the first waypoint;
    ``hold_s`` is each waypoint's hold time (param1).
    """
    if flavour not in ("ardupilot", "px4"):
        raise ValueError(f"flavour must be 'ardupilot' or 'px4', got {flavour!r}")
    if flavour == "ardupilot" and home is None:
        raise ValueError("an ArduPilot mission needs the home position for item 0")
    if not (math.isfinite(acceptance_radius_m) and acceptance_radius_m >= 0.0):
        raise ValueError(f"acceptance radius must be >= 0 m, got {acceptance_radius_m}")
    fields: list[dict[str, float | int]] = []
    if flavour == "ardupilot" and home is not None:
        fields.append(
            {
                "command": Command.NAV_WAYPOINT,
                "frame": Frame.GLOBAL,
                "x": _e7(home[0]),
                "y": _e7(home[1]),
                "z": float(home[2]),
            }
        )
    if takeoff_alt_m is not None:
        lat, lon = (home[0], home[1]) if home is not None else (points[0][0], points[0][1])
        fields.append(
            {
                "command": Command.NAV_TAKEOFF,
                "x": _e7(lat),
                "y": _e7(lon),
                "z": float(takeoff_alt_m),
            }
        )
    for lat, lon, alt in points:
        fields.append(
            {
                "command": Command.NAV_WAYPOINT,
                "param1": float(hold_s),
                "param2": float(acceptance_radius_m),
                "x": _e7(lat),
                "y": _e7(lon),
                "z": float(alt),
            }
        )
    items = [MissionItem(seq=seq, current=int(seq == 0), **f) for seq, f in enumerate(fields)]  # type: ignore[arg-type]
    check_items(items, source="<waypoint mission>")
    return items


def airspace_mission(
    incident: IncidentFrame,
    cells: Sequence[tuple[int, int, int]],
    *,
    flavour: Flavour = "ardupilot",
    home: tuple[float, float, float] | None = None,
    acceptance_radius_m: float = 2.0,
    takeoff_alt_m: float | None = None,
    hold_s: float = 0.0,
) -> list[MissionItem]:
    """A mission through the centres of airspace ``cells`` (row, col, level).

    ``home`` defaults to the incident origin (lat, lon, alt AMSL); altitudes are the levels'
    heights above ground, i.e. above home when home is at the origin's altitude.
    """
    for row, col, level in cells:
        a = incident.airspace
        if not (0 <= row < a.rows and 0 <= col < a.cols and 0 <= level < a.levels):
            raise ValueError(
                f"airspace cell {(row, col, level)} is outside the "
                f"{a.rows}x{a.cols}x{a.levels} grid"
            )
    if home is None:
        home = (incident.lat, incident.lon, incident.alt)
    points = []
    for row, col, level in cells:
        lat, lon, agl = incident.airspace_to_geodetic(row, col, level)
        points.append((float(lat), float(lon), float(agl)))
    return waypoint_mission(
        points,
        flavour=flavour,
        home=home,
        acceptance_radius_m=acceptance_radius_m,
        takeoff_alt_m=takeoff_alt_m,
        hold_s=hold_s,
    )


def mission_positions(
    items: Sequence[MissionItem], *, flavour: Flavour = "ardupilot"
) -> list[tuple[float, float, float]]:
    """(lat, lon, z) of the positional items, skipping ArduPilot's home at seq 0."""
    start = 1 if flavour == "ardupilot" else 0
    return [
        (i.lat_deg, i.lon_deg, float(i.z))
        for i in items[start:]
        if i.command in POSITIONAL_COMMANDS
    ]


def _e7(degrees: float) -> int:
    return round(degrees * 1e7)
