"""QGC WPL 110 waypoint files (the text format of QGroundControl, MAVProxy and Mission Planner).

One header line ``QGC WPL 110``, then one tab-separated line per item:
``INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE``; for ArduPilot line 0
is home. Items are the mission's wire items, read and written losslessly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from mission.errors import PlanError
from mission.items import MissionItem, MissionResult
from mission.validation import check_item

__all__ = ["read_wpl", "wpl_from_text", "wpl_to_text", "write_wpl"]

HEADER = "QGC WPL 110"


def wpl_from_text(text: str, *, source: str = "<wpl>") -> list[MissionItem]:
    """Parse and validate the text of a WPL file; errors name the line (as item index)."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or lines[0].strip() != HEADER:
        raise PlanError(f"the first line is not '{HEADER}'", source=source)
    items: list[MissionItem] = []
    for index, line in enumerate(lines[1:]):
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 12:
            raise PlanError(
                f"{len(fields)} fields where 12 were expected", source=source, index=index
            )
        try:
            seq, current, frame, command = (int(f) for f in fields[:4])
            p1, p2, p3, p4, lat, lon, alt = (float(f) for f in fields[4:11])
            auto = int(fields[11])
        except ValueError as exc:
            raise PlanError(f"malformed number: {exc}", source=source, index=index) from None
        if seq != index:
            raise PlanError(
                f"index {seq} where {index} was expected",
                source=source,
                index=index,
                result=MissionResult.INVALID_SEQUENCE,
            )
        for name, v in (("latitude", lat), ("longitude", lon), ("altitude", alt)):
            if not math.isfinite(v):
                raise PlanError(f"{name} is not a finite number", source=source, index=index)
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise PlanError(
                f"coordinates ({lat}, {lon}) out of range",
                source=source,
                index=index,
                result=MissionResult.INVALID_PARAM5_X,
            )
        item = MissionItem(
            seq=seq,
            command=command,
            frame=frame,
            current=current,
            autocontinue=auto,
            param1=p1,
            param2=p2,
            param3=p3,
            param4=p4,
            x=round(lat * 1e7),
            y=round(lon * 1e7),
            z=alt,
        )
        check_item(item, source=source, index=index)
        items.append(item)
    return items


def wpl_to_text(items: Sequence[MissionItem]) -> str:
    """The WPL text of mission items (lossless: 7 decimals for lat/lon, ``repr`` for the rest)."""
    out = [HEADER]
    for i in items:
        values = [i.seq, i.current, int(i.frame), int(i.command)]
        out.append(
            "\t".join(
                [
                    *map(str, values),
                    *(repr(float(p)) for p in (i.param1, i.param2, i.param3, i.param4)),
                    f"{i.x / 1e7:.7f}",
                    f"{i.y / 1e7:.7f}",
                    repr(float(i.z)),
                    str(i.autocontinue),
                ]
            )
        )
    return "\n".join(out) + "\n"


def read_wpl(path: str | Path) -> list[MissionItem]:
    """Read and validate a WPL file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PlanError(f"cannot read: {exc}", source=str(path)) from None
    return wpl_from_text(text, source=str(path))


def write_wpl(path: str | Path, items: Sequence[MissionItem]) -> None:
    """Write a WPL file."""
    Path(path).write_text(wpl_to_text(items), encoding="utf-8")
