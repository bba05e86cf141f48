"""Invariants over generated plans and links (Hypothesis)."""

from __future__ import annotations

import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from gcs_bridge.mavlink import compare_items, decode_item, encode_item, upload_and_verify
from gcs_bridge.mavlink.memlink import Faults
from mission.items import MissionItem, MissionType
from tests.gcs_bridge.mavlink.helpers import GCS, from_vehicle, simulated

floats = st.floats(width=32, allow_infinity=False)
int32 = st.integers(-(2**31), 2**31 - 1)


@st.composite
def plans(draw, mission_type=MissionType.MISSION, max_size=30):
    n = draw(st.integers(1, max_size))
    current = draw(st.integers(0, n - 1))
    return [
        MissionItem(
            seq=i,
            command=draw(st.integers(0, 0xFFFF)),
            frame=draw(st.sampled_from([0, 3, 5, 6, 10, 11])),
            current=int(i == current),
            autocontinue=draw(st.integers(0, 1)),
            param1=draw(floats),
            param2=draw(floats),
            param3=draw(floats),
            param4=draw(floats),
            x=draw(int32),
            y=draw(int32),
            z=draw(floats),
            mission_type=mission_type,
        )
        for i in range(n)
    ]


def _bits(item: MissionItem) -> tuple:
    """Every field, floats as their float32 bit patterns (NaN payloads included)."""
    floats = (item.param1, item.param2, item.param3, item.param4, item.z)
    return (
        item.seq, item.command, item.frame, item.current, item.autocontinue,
        item.x, item.y, item.mission_type,
        *(struct.pack("<f", f) for f in floats),
    )  # fmt: skip


@given(plans())
def test_items_survive_the_wire_exactly(items):
    """Strict: every field, ``current`` and the frame included, bit for bit."""
    back = [decode_item(from_vehicle(encode_item(item, GCS))) for item in items]
    assert [_bits(b) for b in back] == [_bits(i) for i in items]


@settings(max_examples=15, deadline=None)
@given(
    plans(max_size=15),
    st.floats(0.0, 0.35),
    st.floats(0.0, 0.3),
    st.floats(0.0, 0.3),
    st.integers(0, 2**16),
)
def test_a_verified_upload_always_holds_the_plan_whatever_the_link(
    items, loss, duplicate, reorder, seed
):
    faults = Faults(loss=loss, duplicate=duplicate, reorder=reorder)
    station, mock, _ = simulated(up=faults, down=faults, seed=seed)
    old = list(mock.plans[MissionType.MISSION])
    verified = upload_and_verify(station, 1, items, MissionType.MISSION, ignore_home=False)
    held = mock.plans[MissionType.MISSION]
    if verified.ok:
        assert compare_items(items, held) == []
    else:  # atomic on the vehicle: the old plan or the whole new one, never a mix
        assert compare_items(old, held) == [] or compare_items(items, held) == []
