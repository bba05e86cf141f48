"""Any mission file a user has, by content: a QGroundControl ``.plan`` or a WPL 110 file."""

from __future__ import annotations

from pathlib import Path

from mission.planfile import Plan, plan_from_json, read_text
from mission.wpl import is_wpl, wpl_plan

__all__ = ["read_mission_file"]


def read_mission_file(path: str | Path) -> Plan:
    """The plan in ``path``: WPL if its first line says ``QGC WPL``, else ``.plan`` JSON."""
    text = read_text(path)
    if is_wpl(text):
        return wpl_plan(text, source=str(path))
    return plan_from_json(text, source=str(path))
