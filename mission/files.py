"""Any mission file a user has, by content: a QGroundControl ``.plan`` or a WPL 110 file."""

from __future__ import annotations

from pathlib import Path

from mission.errors import PlanError
from mission.planfile import Plan, plan_from_json
from mission.wpl import is_wpl, wpl_plan

__all__ = ["read_mission_file"]


def read_mission_file(path: str | Path) -> Plan:
    """The plan in ``path``: WPL if its first line says ``QGC WPL``, else ``.plan`` JSON."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanError(f"cannot read: {exc}", source=str(path)) from None
    if is_wpl(text):
        return wpl_plan(text, source=str(path))
    return plan_from_json(text, source=str(path))
