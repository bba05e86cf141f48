"""Verified plan uploads: upload, download it back, compare.

The comparison is what a vehicle may legitimately change: floats are compared at the wire
precision (float32, NaN equal to NaN); ``*_INT`` frames equal their float twins (ArduPilot
returns ``GLOBAL_RELATIVE_ALT`` for ``GLOBAL_RELATIVE_ALT_INT``); ``current`` is the
vehicle's business after upload. ArduPilot's mission item 0 is home and the vehicle
rewrites it, so it is skipped when ``ignore_home``.

An upload whose final ACK was lost (a timeout after every item was sent) is settled by the
download: if the vehicle holds exactly the plan, the upload succeeded.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

from gcs_bridge.mavlink.flows import Flow, run_flows
from gcs_bridge.mavlink.station import GroundStation
from gcs_bridge.mavlink.transfer import Result, TransferOutcome
from mission.items import Frame, MissionItem, MissionType

__all__ = ["VerifiedUpload", "compare_items", "upload_and_verify", "verify_flow", "verify_flows"]

_F32 = struct.Struct("<f")
_FLOAT_TWIN = {
    Frame.GLOBAL_INT: Frame.GLOBAL,
    Frame.GLOBAL_RELATIVE_ALT_INT: Frame.GLOBAL_RELATIVE_ALT,
    11: 10,
}
_FLOATS = ("param1", "param2", "param3", "param4", "z")
_EXACT = ("seq", "command", "autocontinue", "x", "y", "mission_type")


def _same_f32(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return _F32.pack(a) == _F32.pack(b)


def compare_items(
    sent: Sequence[MissionItem], received: Sequence[MissionItem], ignore_home: bool = False
) -> list[str]:
    """How ``received`` differs from ``sent`` (empty when they are the same plan)."""
    if len(sent) != len(received):
        return [f"{len(received)} items on the vehicle, {len(sent)} sent"]
    problems = []
    for a, b in zip(sent, received, strict=True):
        if ignore_home and a.seq == 0 and a.mission_type == MissionType.MISSION:
            continue
        fields = [f for f in _EXACT if getattr(a, f) != getattr(b, f)]
        if _FLOAT_TWIN.get(a.frame, a.frame) != _FLOAT_TWIN.get(b.frame, b.frame):
            fields.append("frame")
        fields += [f for f in _FLOATS if not _same_f32(getattr(a, f), getattr(b, f))]
        if fields:
            diff = ", ".join(f"{f} {getattr(a, f)!r} -> {getattr(b, f)!r}" for f in fields)
            problems.append(f"item {a.seq}: {diff}")
    return problems


@dataclass(frozen=True)
class VerifiedUpload:
    """``result`` (``MISMATCH`` when the download differs), both transfers, differences."""

    result: Result
    mission_type: MissionType
    upload: TransferOutcome
    download: TransferOutcome | None
    differences: tuple[str, ...] = ()
    elapsed_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.result is Result.SUCCESS

    def describe(self) -> str:
        if self.ok:
            count = len(self.download.items) if self.download is not None else 0
            return f"{count} items verified"
        if self.result is Result.MISMATCH:
            return f"{self.result.value}: " + "; ".join(self.differences[:3])
        if self.download is not None:
            return f"download back: {self.download.describe()}"
        return self.upload.describe()


def upload_and_verify(
    station: GroundStation,
    sysid: int,
    items: Sequence[MissionItem],
    mission_type: MissionType,
    ignore_home: bool | None = None,
) -> VerifiedUpload:
    """Upload ``items`` (or clear, when empty) to vehicle ``sysid`` and download them back.

    ``ignore_home`` defaults to whether the vehicle is an ArduPilot (known from its heartbeat).
    """
    return run_flows(station, [verify_flow(station, sysid, items, mission_type, ignore_home)])[0]


def verify_flow(
    station: GroundStation,
    sysid: int,
    items: Sequence[MissionItem],
    mission_type: MissionType,
    ignore_home: bool | None = None,
) -> Flow[VerifiedUpload]:
    """:func:`upload_and_verify` as a :mod:`~gcs_bridge.mavlink.flows` flow, to run beside
    the flows of other vehicles (:func:`~gcs_bridge.mavlink.flows.run_flows`)."""
    return (yield from verify_flows(station, sysid, [(items, mission_type)], ignore_home))[0]


def verify_flows(
    station: GroundStation,
    sysid: int,
    plans: Sequence[tuple[Sequence[MissionItem], MissionType]],
    ignore_home: bool | None = None,
) -> Flow[list[VerifiedUpload]]:
    """:func:`verify_flow` of several plans on one vehicle: every upload in order, then every
    download back in order. A plan uploaded after another is in force without waiting for
    the other's download (a mission after its fence flies that much sooner; the fence is
    still in force before it). Each result is :func:`verify_flow`'s (``elapsed_s`` counted
    from the first upload)."""
    start = station.clock.now()
    if ignore_home is None:
        info = station.telemetry.vehicle(sysid)
        ignore_home = info is not None and info.is_ardupilot
    sent: list[TransferOutcome] = []
    for items, mission_type in plans:
        sent.append(
            (
                yield (
                    station.upload_op(sysid, items, MissionType(mission_type))
                    if items
                    else station.clear_op(sysid, MissionType(mission_type))
                )
            )
        )
    results = []
    for (items, mission_type), up in zip(plans, sent, strict=True):
        kind = MissionType(mission_type)
        ack_lost = up.result is Result.TIMEOUT and up.all_items_sent
        if not up.ok and not ack_lost:
            results.append(
                VerifiedUpload(up.result, kind, up, None, (), station.clock.now() - start)
            )
            continue
        back: TransferOutcome = yield station.download_op(sysid, kind)
        if not back.ok:
            results.append(
                VerifiedUpload(back.result, kind, up, back, (), station.clock.now() - start)
            )
            continue
        differences = tuple(compare_items(items, back.items, ignore_home))
        result = Result.MISMATCH if differences else Result.SUCCESS
        results.append(
            VerifiedUpload(result, kind, up, back, differences, station.clock.now() - start)
        )
    return results
