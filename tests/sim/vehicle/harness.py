"""A vehicle on an in-memory link with a manual clock, and a pymavlink 'ground station' for it."""

from __future__ import annotations

import time

from sim.vehicle import (
    Autopilot,
    FakeClock,
    LinkConfig,
    MemoryTransport,
    VehicleConfig,
    VehicleLink,
)
from sim.vehicle.link import mavlink

GCS_SYSID, GCS_COMPID = 255, 190


class Harness:
    def __init__(
        self,
        config: VehicleConfig | None = None,
        link: LinkConfig | None = None,
        *,
        gcs_key: bytes | None = None,
    ) -> None:
        config = config or VehicleConfig()
        self.clock = FakeClock(1000.0)
        self.transport = MemoryTransport()
        self.link = VehicleLink(self.transport, self.clock, link or LinkConfig(sysid=config.sysid))
        self.ap = Autopilot(config, self.link, self.clock)
        self.gcs = mavlink.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
        self.parser = mavlink.MAVLink(None, srcSystem=GCS_SYSID, srcComponent=GCS_COMPID)
        self.parser.robust_parsing = True
        if gcs_key is not None:
            for m in (self.gcs, self.parser):
                m.signing.secret_key = gcs_key
                m.signing.sign_outgoing = True
                m.signing.timestamp = int((time.time() - 1420070400) * 100_000)
        self.inbox: list[mavlink.MAVLink_message] = []

    def send(self, msg: mavlink.MAVLink_message) -> None:
        """Queue a message from the ground station to the vehicle."""
        self.transport.inbox += msg.pack(self.gcs)

    def send_raw(self, data: bytes) -> None:
        self.transport.inbox += data

    def tick(self, seconds: float = 0.02, n: int = 1) -> None:
        for _ in range(n):
            self.clock.advance(seconds)
            self.ap.step()
        for frame in self.transport.outbox:
            self.inbox.extend(
                m for m in self.parser.parse_buffer(frame) or [] if m.get_type() != "BAD_DATA"
            )
        self.transport.outbox.clear()

    def take(self, kind: str | None = None) -> list[mavlink.MAVLink_message]:
        """Messages from the vehicle since the last take (of ``kind`` only, the rest kept)."""
        if kind is None:
            out, self.inbox = self.inbox, []
            return out
        out = [m for m in self.inbox if m.get_type() == kind]
        self.inbox = [m for m in self.inbox if m.get_type() != kind]
        return out

    def heartbeat(self) -> None:
        self.send(
            mavlink.MAVLink_heartbeat_message(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
            )
        )

    def command(self, command: int, *params: float) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.send(mavlink.MAVLink_command_long_message(1, 1, command, 0, *p))
        self.tick()
        acks = [a for a in self.take("COMMAND_ACK") if a.command == command]
        assert acks, f"no COMMAND_ACK for {command}"
        return acks[-1].result

    def upload(self, items, mission_type: int = 0) -> int:
        """Upload items over a clean link; the final MISSION_ACK type."""
        self.send(mavlink.MAVLink_mission_count_message(1, 1, len(items), mission_type))
        for _ in range(len(items) + 5):
            self.tick()
            for m in self.take():
                if m.get_type() == "MISSION_REQUEST_INT":
                    it = items[m.seq]
                    self.send(
                        mavlink.MAVLink_mission_item_int_message(
                            1,
                            1,
                            it.seq,
                            it.frame,
                            it.command,
                            it.current,
                            it.autocontinue,
                            it.param1,
                            it.param2,
                            it.param3,
                            it.param4,
                            it.x,
                            it.y,
                            it.z,
                            mission_type,
                        )
                    )
                elif m.get_type() == "MISSION_ACK":
                    return m.type
        raise AssertionError("upload did not finish")
