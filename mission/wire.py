"""The MAVLink wire for both sides: pymavlink in MAVLink 2 with the ardupilotmega dialect.

Everything in the project imports pymavlink through here, so ``MAVLINK20`` is set before
pymavlink picks its protocol version and every message class comes from one module. It also
holds the one conversion between :class:`~mission.items.MissionItem` and the mission item
messages, used by the ground station's transfers and the simulated vehicle's mission server.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mission.items import MissionItem
from mission.validation import POSITIONAL_COMMANDS

__all__ = ["Message", "item_from_message", "item_message", "mavlink", "mavutil"]

#: Any decoded MAVLink message (``msg.get_type()`` names it).
Message = mavlink.MAVLink_message


def item_message(
    item: MissionItem, target_system: int, target_component: int, *, as_int: bool = True
) -> Message:
    """``MISSION_ITEM_INT`` (or the legacy float ``MISSION_ITEM``) carrying ``item``."""
    common = (
        item.seq,
        int(item.frame),
        int(item.command),
        item.current,
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
    )
    if as_int:
        return mavlink.MAVLink_mission_item_int_message(
            target_system,
            target_component,
            *common,
            item.x,
            item.y,
            item.z,
            int(item.mission_type),
        )
    positional = item.command in POSITIONAL_COMMANDS
    x, y = (item.lat_deg, item.lon_deg) if positional else (item.x, item.y)
    return mavlink.MAVLink_mission_item_message(
        target_system, target_component, *common, x, y, item.z, int(item.mission_type)
    )


def item_from_message(msg: Message) -> MissionItem:
    """The :class:`MissionItem` of a ``MISSION_ITEM_INT`` or legacy ``MISSION_ITEM``."""
    x, y = msg.x, msg.y
    if msg.get_type() == "MISSION_ITEM":
        positional = msg.command in POSITIONAL_COMMANDS
        x, y = (round(x * 1e7), round(y * 1e7)) if positional else (int(x), int(y))
    return MissionItem(
        seq=msg.seq,
        command=msg.command,
        frame=msg.frame,
        current=msg.current,
        autocontinue=msg.autocontinue,
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        x=int(x),
        y=int(y),
        z=float(msg.z),
        mission_type=msg.mission_type,
    )
