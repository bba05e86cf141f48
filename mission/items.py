"""Plain MAVLink mission items, independent of any link or vehicle.

A :class:`MissionItem` mirrors the fields of ``MISSION_ITEM_INT`` one to one, so the
mission, fence and rally plans of a transfer are lists of these, whichever side sends them.
Latitude and longitude are stored as integers in 1e-7 degrees (``x``, ``y``) exactly as on
the wire; ``z`` is metres in the item's frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class MissionType(IntEnum):
    """``MAV_MISSION_TYPE``: the three separate plan stores of a vehicle."""

    MISSION = 0
    FENCE = 1
    RALLY = 2


class Frame(IntEnum):
    """The ``MAV_FRAME`` values this project writes."""

    GLOBAL = 0
    MISSION = 2
    GLOBAL_RELATIVE_ALT = 3
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6


class Command(IntEnum):
    """The ``MAV_CMD`` values this project writes or interprets."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_FENCE_ENABLE = 207
    NAV_FENCE_RETURN_POINT = 5000
    NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
    NAV_FENCE_CIRCLE_INCLUSION = 5003
    NAV_FENCE_CIRCLE_EXCLUSION = 5004
    NAV_RALLY_POINT = 5100


@dataclass(frozen=True, slots=True)
class MissionItem:
    """One item of a mission, fence or rally plan, as ``MISSION_ITEM_INT`` carries it."""

    seq: int
    command: int
    frame: int = Frame.GLOBAL_RELATIVE_ALT_INT
    current: int = 0
    autocontinue: int = 1
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MissionType.MISSION

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7


class MissionResult(IntEnum):
    """``MAV_MISSION_RESULT``: the outcome a ``MISSION_ACK`` carries."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


#: ``MAV_CMD_NAV_LOITER_TIME``: hold at a position for param1 seconds.
NAV_LOITER_TIME = 19
