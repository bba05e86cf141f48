"""10,000 random or malformed frames neither crash the vehicle nor corrupt its plans."""

from __future__ import annotations

import numpy as np
from pymavlink.generator.mavcrc import x25crc

from mission import FencePlan, IncidentFrame, MissionResult, airspace_mission, operating_area
from sim.vehicle import VehicleConfig
from sim.vehicle.link import mavlink as M

from .harness import Harness

INCIDENT = IncidentFrame(39.5, -121.6, 300.0)
# Messages that legitimately replace or clear a plan when well-formed: the random valid frames
# below leave them out, so any change to the stores would be corruption.
PLAN_CHANGING = {M.MAVLINK_MSG_ID_MISSION_COUNT, M.MAVLINK_MSG_ID_MISSION_CLEAR_ALL}


def random_frames(rng: np.random.Generator, n: int, gcs: M.MAVLink) -> list[bytes]:
    ids = [i for i in M.mavlink_map if i not in PLAN_CHANGING]
    frames = []
    for k in range(n):
        kind = k % 4
        if kind == 0:  # noise
            frames.append(rng.bytes(int(rng.integers(1, 300))))
        elif kind == 1:  # a valid frame of a random message with random payload bytes
            msg_id = int(rng.choice(ids))
            cls = M.mavlink_map[msg_id]
            crc_extra = cls.crc_extra
            payload = rng.bytes(int(rng.integers(1, 255)))
            header = bytes([0xFD, len(payload), 0, 0, k & 0xFF, 255, 190]) + msg_id.to_bytes(
                3, "little"
            )
            crc = x25crc(header[1:] + payload)
            crc.accumulate(bytes([crc_extra]))
            frames.append(header + payload + crc.crc.to_bytes(2, "little"))
        elif kind == 2:  # a real frame with flipped bits
            seq = int(rng.integers(0, 5))
            fields = (6, 16, 0, 1, 0, 2, 0, 0, 395000000, -1216000000, 20.0, 0)
            msg = M.MAVLink_mission_item_int_message(1, 1, seq, *fields)
            buf = bytearray(msg.pack(gcs))
            for _ in range(int(rng.integers(1, 4))):
                buf[int(rng.integers(0, len(buf)))] ^= 1 << int(rng.integers(0, 8))
            frames.append(bytes(buf))
        else:  # a truncated real frame
            msg = M.MAVLink_command_long_message(
                1, 1, int(rng.integers(0, 600)), 0, *rng.normal(size=7)
            )
            buf = msg.pack(gcs)
            frames.append(buf[: int(rng.integers(1, len(buf)))])
    return frames


def test_random_and_malformed_frames_do_not_crash_the_vehicle_or_corrupt_plans():
    h = Harness(VehicleConfig(home=(INCIDENT.lat, INCIDENT.lon, INCIDENT.alt)))
    mission = airspace_mission(INCIDENT, [(1, 1, 1), (2, 2, 2)])
    fence = FencePlan((operating_area(INCIDENT),)).to_items()
    assert h.upload(mission) == MissionResult.ACCEPTED
    assert h.upload(fence, 1) == MissionResult.ACCEPTED
    before = dict(h.ap.server.plans)
    rng = np.random.default_rng(2024)
    frames = random_frames(rng, 10_000, h.gcs)
    for k in range(0, len(frames), 50):
        for f in frames[k : k + 50]:
            h.send_raw(f)
        h.tick(0.01)
        h.take()
    assert dict(h.ap.server.plans) == before
    # still alive and answering
    counts = []
    for _ in range(20):  # the parser may first have to skip the rest of a truncated frame
        h.send(M.MAVLink_mission_request_list_message(1, 1, 0))
        h.tick(0.01)
        counts += [m for m in h.take("MISSION_COUNT") if m.mission_type == 0]
    assert counts and counts[-1].count == len(mission)
    assert h.link.stats.bad_frames > 1000
