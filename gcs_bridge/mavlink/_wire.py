"""The wire: pymavlink in MAVLink 2 with the ardupilotmega dialect, and item conversions.

Every module of this package imports pymavlink through here, so ``MAVLINK20`` is set
before pymavlink chooses its dialect and every message class comes from the same module.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from typing import NamedTuple

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mission.items import MissionItem

__all__ = ["Address", "Message", "decode_item", "encode_item", "mavlink", "mavutil"]

#: Any decoded MAVLink message (``msg.get_type()`` names it).
Message = mavlink.MAVLink_message


class Address(NamedTuple):
    """A MAVLink system and component id."""

    system: int
    component: int


def encode_item(item: MissionItem, target: Address) -> Message:
    """``MISSION_ITEM_INT`` carrying ``item`` to ``target``."""
    return mavlink.MAVLink_mission_item_int_message(
        target.system,
        target.component,
        item.seq,
        int(item.frame),
        int(item.command),
        item.current,
        item.autocontinue,
        item.param1,
        item.param2,
        item.param3,
        item.param4,
        item.x,
        item.y,
        item.z,
        int(item.mission_type),
    )


def decode_item(msg: Message) -> MissionItem:
    """The :class:`MissionItem` of a received ``MISSION_ITEM_INT``."""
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
        x=msg.x,
        y=msg.y,
        z=msg.z,
        mission_type=msg.mission_type,
    )
