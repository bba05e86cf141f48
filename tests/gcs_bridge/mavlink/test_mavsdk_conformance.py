"""Our ground station against MAVSDK's MissionRawServer playing the vehicle.

MAVSDK (native C++ core, mavsdk 4.x) is an independent implementation of the mission
protocol: what it receives must be exactly what we sent, for missions and fences, and
what we download back from it must verify.
"""

from __future__ import annotations

import queue
import socket

import pytest

from gcs_bridge.mavlink import GroundStation, open_link, upload_and_verify
from mission.items import MissionItem, MissionType
from tests.gcs_bridge.mavlink.helpers import waypoints

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.mission_raw_server import mission_raw_server as mrs  # noqa: E402

pytestmark = pytest.mark.timeout(60)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class MavsdkVehicle:
    """MAVSDK as an autopilot with a MissionRawServer, listening on UDP loopback."""

    def __init__(self) -> None:
        self.port = _free_udp_port()
        config = mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.AUTOPILOT)
        self.sdk = mavsdk.Mavsdk(config)
        self.sdk.add_any_connection(f"udpin://127.0.0.1:{self.port}")
        self.server = mrs.MissionRawServer(self.sdk.server_component())
        self.incoming: queue.Queue[tuple[object, list[MissionItem]]] = queue.Queue()
        self.server.subscribe_incoming_mission(self._on_mission)

    def _on_mission(self, result, plan, _user_data) -> None:
        items = [
            MissionItem(
                seq=i.seq, command=i.command, frame=i.frame, current=i.current,
                autocontinue=i.autocontinue, param1=i.param1, param2=i.param2,
                param3=i.param3, param4=i.param4, x=i.x, y=i.y, z=i.z,
                mission_type=i.mission_type,
            )
            for i in plan.mission_items
        ]  # fmt: skip
        self.incoming.put((result, items))

    def received(self, timeout: float = 5.0) -> tuple[object, list[MissionItem]]:
        return self.incoming.get(timeout=timeout)

    def close(self) -> None:
        self.server.destroy()
        self.sdk.destroy()


@pytest.fixture(scope="module")
def vehicle_and_station():
    vehicle = MavsdkVehicle()
    station = GroundStation(open_link(f"udpout:127.0.0.1:{vehicle.port}"))
    try:
        station.wait_vehicle(timeout=10)
        yield vehicle, station
    finally:
        station.close()
        vehicle.close()


def _sysid(station: GroundStation) -> int:
    return station.telemetry.vehicles()[0].system_id


def test_mavsdk_discovered_as_a_vehicle_by_heartbeat(vehicle_and_station):
    _, station = vehicle_and_station
    info = station.telemetry.vehicles()[0]
    assert (info.system_id, info.component_id) == (1, 1)


@pytest.mark.parametrize("mission_type", [MissionType.MISSION, MissionType.FENCE])
def test_mavsdk_receives_exactly_the_plan_we_uploaded(vehicle_and_station, mission_type):
    vehicle, station = vehicle_and_station
    items = waypoints(12, mission_type)
    outcome = station.upload(_sysid(station), items, mission_type)
    assert outcome.ok, outcome.describe()
    result, received = vehicle.received()
    assert result == mrs.MissionRawServerResult.SUCCESS
    assert received == items


def test_mavsdk_mission_and_fence_upload_and_verify_by_download(vehicle_and_station):
    vehicle, station = vehicle_and_station
    for mission_type in (MissionType.MISSION, MissionType.FENCE):
        items = waypoints(20, mission_type)
        verified = upload_and_verify(station, _sysid(station), items, mission_type)
        assert verified.ok, verified.describe()
        assert vehicle.received()[1] == items
