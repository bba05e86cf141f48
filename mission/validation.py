"""Checks of single mission items, shared by the plan-file readers and the vehicle.

:func:`check_item` raises :class:`~mission.errors.PlanError` with the ``MAV_MISSION_RESULT``
code a vehicle sends back for that item, so files and uploads are judged by one rule.
"""

from __future__ import annotations

import math

from mission.errors import PlanError
from mission.items import NAV_LOITER_TIME, Command, Frame, MissionItem, MissionResult, MissionType

__all__ = ["POSITIONAL_COMMANDS", "SUPPORTED_COMMANDS", "check_item", "check_items"]

#: Commands each plan store accepts.
SUPPORTED_COMMANDS: dict[MissionType, frozenset[int]] = {
    MissionType.MISSION: frozenset(
        {
            Command.NAV_WAYPOINT,
            Command.NAV_LOITER_UNLIM,
            NAV_LOITER_TIME,
            Command.NAV_RETURN_TO_LAUNCH,
            Command.NAV_LAND,
            Command.NAV_TAKEOFF,
            Command.DO_CHANGE_SPEED,
            Command.DO_FENCE_ENABLE,
        }
    ),
    MissionType.FENCE: frozenset(
        {
            Command.NAV_FENCE_RETURN_POINT,
            Command.NAV_FENCE_POLYGON_VERTEX_INCLUSION,
            Command.NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
            Command.NAV_FENCE_CIRCLE_INCLUSION,
            Command.NAV_FENCE_CIRCLE_EXCLUSION,
        }
    ),
    MissionType.RALLY: frozenset({Command.NAV_RALLY_POINT}),
}

#: Commands whose x, y, z are a position (the others ignore them).
POSITIONAL_COMMANDS = frozenset(
    {
        Command.NAV_WAYPOINT,
        Command.NAV_LOITER_UNLIM,
        NAV_LOITER_TIME,
        Command.NAV_LAND,
        Command.NAV_TAKEOFF,
        *SUPPORTED_COMMANDS[MissionType.FENCE],
        Command.NAV_RALLY_POINT,
    }
)

_GLOBAL_FRAMES = frozenset(
    {Frame.GLOBAL, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT_INT}
)


def check_item(item: MissionItem, *, source: str = "<items>", index: int | None = None) -> None:
    """Raise :class:`PlanError` if ``item`` is not one this project can fly or fence with."""
    idx = item.seq if index is None else index

    def fail(reason: str, result: MissionResult) -> None:
        raise PlanError(reason, source=source, index=idx, result=result)

    try:
        mission_type = MissionType(item.mission_type)
    except ValueError:
        fail(f"unknown mission_type {item.mission_type}", MissionResult.UNSUPPORTED)
    if item.command not in SUPPORTED_COMMANDS[mission_type]:
        fail(
            f"command {item.command} is not supported in a {mission_type.name.lower()} plan",
            MissionResult.UNSUPPORTED,
        )
    positional = item.command in POSITIONAL_COMMANDS
    if positional and item.frame not in _GLOBAL_FRAMES:
        fail(f"frame {item.frame} is not a global frame", MissionResult.UNSUPPORTED_FRAME)
    if not positional and item.frame not in _GLOBAL_FRAMES | {Frame.MISSION}:
        fail(f"frame {item.frame} is not supported", MissionResult.UNSUPPORTED_FRAME)
    for k, value in enumerate((item.param1, item.param2, item.param3, item.param4), start=1):
        if math.isinf(value):
            fail(f"param{k} is infinite", MissionResult(MissionResult.INVALID_PARAM1 + k - 1))
    if item.command in SUPPORTED_COMMANDS[MissionType.FENCE] and math.isnan(item.param1):
        fail("param1 (vertex count or radius) is NaN", MissionResult.INVALID_PARAM1)
    if not positional:
        return
    lat, lon = item.x * 1e-7, item.y * 1e-7
    if not -90.0 <= lat <= 90.0:
        fail(f"latitude {lat:.7f} is outside [-90, 90]", MissionResult.INVALID_PARAM5_X)
    if not -180.0 <= lon <= 180.0:
        fail(f"longitude {lon:.7f} is outside [-180, 180]", MissionResult.INVALID_PARAM6_Y)
    if not math.isfinite(item.z):
        fail(f"altitude {item.z} is not a finite number", MissionResult.INVALID_PARAM7)


def check_items(
    items: list[MissionItem] | tuple[MissionItem, ...], *, source: str = "<items>"
) -> None:
    """Check every item and that ``seq`` runs 0, 1, 2, ... in order."""
    for index, item in enumerate(items):
        if item.seq != index:
            raise PlanError(
                f"seq {item.seq} where {index} was expected",
                source=source,
                index=index,
                result=MissionResult.INVALID_SEQUENCE,
            )
        check_item(item, source=source, index=index)
