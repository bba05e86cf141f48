"""Cursor-on-Target (CoT) events for ATAK and WinTAK: aircraft, drop points, keep-outs.

One ``<event version="2.0">`` per object, all in one ``<events>`` document: each drone
(``a-f-A-M-H-Q``, friendly rotary-wing UAS), each helicopter (``a-f-A-C-H``, friendly
civil rotary wing), each advised drop point (``b-m-p-w``, a waypoint) and each keep-out
polygon (``u-d-f``, a drawn shape with one ``<link point="lat,lon"/>`` per vertex, closed by
repeating the first). Uids are stable (``wildfire.<incident>.<kind>.<id>``), so a TAK client
replaces a marker instead of adding one; ``stale`` lets markers expire when the feed stops.
Colours are ARGB as signed 32-bit integers, as ATAK writes them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from datetime import UTC, datetime, timedelta

from gcs_bridge.advisory.exports import advised_drops
from gcs_bridge.advisory.store import StateStore

__all__ = ["AIRCRAFT_STALE_S", "SHAPE_STALE_S", "cot_xml"]

AIRCRAFT_STALE_S = 30.0  # a position older than this should fade on the crew's map
SHAPE_STALE_S = 600.0  # drop points and keep-outs last until the next advisory replaces them
TYPES = {"uas": "a-f-A-M-H-Q", "helicopter": "a-f-A-C-H"}
RED = -65536  # 0xFFFF0000
TRANSLUCENT_RED = 0x40FF0000  # a quarter-opaque red (positive as a signed int32)


def _iso(t: datetime) -> str:
    return t.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"


def _event(
    uid: str, kind: str, lat: float, lon: float, hae: float, now: datetime, stale_s: float
) -> ET.Element:
    ev = ET.Element(
        "event",
        version="2.0",
        uid=uid,
        type=kind,
        how="m-g" if kind.startswith("a-") else "h-e",
        time=_iso(now),
        start=_iso(now),
        stale=_iso(now + timedelta(seconds=stale_s)),
    )
    ET.SubElement(
        ev,
        "point",
        lat=f"{lat:.7f}",
        lon=f"{lon:.7f}",
        hae=f"{hae:.1f}",
        ce="9999999.0",
        le="9999999.0",
    )
    return ev


def cot_xml(store: StateStore, now: datetime | None = None) -> bytes:
    """The document of every current object's CoT event."""
    now = now or datetime.now(UTC)
    incident = store.keys.incident
    root = ET.Element("events")
    for entry in store.latest("aircraft"):
        a = entry.payload
        ev = _event(
            f"wildfire.{incident}.aircraft.{a['id']}",
            TYPES[a["kind"]],
            a["lat"],
            a["lon"],
            a["alt_m"],
            now,
            AIRCRAFT_STALE_S,
        )
        detail = ET.SubElement(ev, "detail")
        ET.SubElement(detail, "contact", callsign=a["id"])
        if "heading_deg" in a and isinstance(a["heading_deg"], int | float):
            ET.SubElement(detail, "track", course=f"{a['heading_deg']:.1f}", speed="0.0")
        root.append(ev)
    for i, d in enumerate(advised_drops(store)):
        ev = _event(
            f"wildfire.{incident}.drop.{i}", "b-m-p-w", d["lat"], d["lon"], 0.0, now, SHAPE_STALE_S
        )
        detail = ET.SubElement(ev, "detail")
        ET.SubElement(detail, "contact", callsign=f"DROP {d['type']} t={d.get('t_min')}")
        ET.SubElement(
            detail, "remarks"
        ).text = f"{d.get('shape', 'point')} drop, type {d['type']}, minute {d.get('t_min')}"
        root.append(ev)
        ring = list(d["keepout"])
        clat = sum(v[0] for v in ring) / len(ring)
        clon = sum(v[1] for v in ring) / len(ring)
        ev = _event(
            f"wildfire.{incident}.keepout.{i}", "u-d-f", clat, clon, 0.0, now, SHAPE_STALE_S
        )
        detail = ET.SubElement(ev, "detail")
        for lat, lon in [*ring, ring[0]]:
            ET.SubElement(detail, "link", point=f"{lat:.7f},{lon:.7f}")
        ET.SubElement(detail, "strokeColor", value=str(RED))
        ET.SubElement(detail, "strokeWeight", value="3.0")
        ET.SubElement(detail, "fillColor", value=str(TRANSLUCENT_RED))
        ET.SubElement(detail, "contact", callsign=f"KEEP OUT drop {i}")
        ET.SubElement(detail, "labels_on", value="true")
        root.append(ev)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)
