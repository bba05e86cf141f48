"""What makes a list of items uploadable, checked before anything is sent."""

from __future__ import annotations

from collections.abc import Sequence

from mission.items import MissionItem, MissionType

__all__ = ["validate_items"]


def validate_items(items: Sequence[MissionItem], mission_type: MissionType) -> str | None:
    """Why ``items`` cannot be uploaded as a ``mission_type`` plan, or None if they can."""
    if not items:
        return "nothing to upload (clear the plan instead)"
    if len(items) > 0xFFFF:
        return f"{len(items)} items; MISSION_COUNT carries at most 65535"
    for index, item in enumerate(items):
        if item.seq != index:
            return f"item {index} has seq {item.seq}; seq must run 0..{len(items) - 1}"
        if item.mission_type != mission_type:
            return f"item {index} has mission_type {item.mission_type}, not {mission_type}"
        if not (0 <= item.frame <= 0xFF and 0 <= item.command <= 0xFFFF):
            return f"item {index}: frame or command out of range"
        if item.current not in (0, 1) or item.autocontinue not in (0, 1):
            return f"item {index}: current and autocontinue must be 0 or 1"
        if not (-(2**31) <= item.x < 2**31 and -(2**31) <= item.y < 2**31):
            return f"item {index}: x or y out of the int32 range"
    currents = sum(item.current for item in items)
    if mission_type == MissionType.MISSION and currents != 1:
        return f"a mission needs exactly one current item, this one has {currents}"
    return None
