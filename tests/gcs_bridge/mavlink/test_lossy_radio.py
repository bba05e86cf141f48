"""Uploads through a lossy radio: a relay process of the tests' own between two real UDP ends.

The radio (``python -m sim.vehicle.radio``) drops each datagram with probability ``loss`` in
each direction, seeded; neither end's own loss model is involved. Every upload runs with the
ground station's defaults and is verified by downloading it back; the vehicle is the
simulated ArduPilot or PX4 (in a thread, event-driven) or MAVSDK's MissionRawServer.
"""

from __future__ import annotations

import os
import socket
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import pytest

from gcs_bridge.mavlink import GroundStation, open_link, upload_and_verify
from mission.items import MissionType
from mission.waypoints import waypoint_mission
from sim.vehicle import LinkConfig, VehicleConfig, create_vehicle
from sim.vehicle.radio import radio_process
from tests.gcs_bridge.mavlink.helpers import waypoints

pytestmark = [pytest.mark.timeout(120), pytest.mark.slow]

HOME = (-35.3632621, 149.1652374, 584.0)


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def _simulated_vehicle(flavour: str) -> Iterator[tuple[int, object]]:
    port = _free_udp_port()
    vehicle = create_vehicle(
        f"udpin:127.0.0.1:{port}", VehicleConfig(home=HOME, flavour=flavour), LinkConfig()
    )
    stop = threading.Event()
    thread = threading.Thread(target=vehicle.run, args=(stop,), daemon=True)
    thread.start()
    try:
        yield port, vehicle
    finally:
        stop.set()
        thread.join(timeout=5)


def _mission(n: int, flavour: str) -> list:
    points = [(HOME[0] + 1e-5 * i, HOME[1] - 2e-5 * i, 20.0 + i % 7) for i in range(n - 1)]
    return waypoint_mission(points, home=HOME, flavour=flavour)


def _station(port: int) -> GroundStation:
    station = GroundStation(open_link(f"udpout:127.0.0.1:{port}"))
    station.wait_vehicle(1, timeout=30)
    return station


def _upload_through_radio(flavour: str, loss: float, seed: int, items: list, kind: MissionType):
    """Upload and verify ``items`` through a radio to a simulated vehicle; what it holds."""
    with (
        _simulated_vehicle(flavour) as (port, vehicle),
        radio_process(port, loss, seed=seed) as radio,
    ):
        station = _station(radio)
        try:
            verified = upload_and_verify(station, 1, items, kind)
        finally:
            station.close()
    assert verified.ok, verified.describe()
    return list(vehicle.server.plans[kind])


#: a test over the radio takes 3-20 s (more under load; MAVSDK's server at 50 % loss minutes):
#: the whole matrix runs with WILDFIRE_LONG_TESTS=1 (about 20 minutes), a cross-section of it
#: by default
_LONG = pytest.mark.skipif(
    not os.environ.get("WILDFIRE_LONG_TESTS"), reason="long: set WILDFIRE_LONG_TESTS=1"
)
_BY_DEFAULT = {
    ("ardupilot", 50, 0.1), ("ardupilot", 100, 0.3), ("ardupilot", 50, 0.5),
    ("px4", 100, 0.1), ("px4", 50, 0.3), ("px4", 50, 0.5),
}  # fmt: skip

#: (flavour, items, loss, seed): every size at every loss on both flavours, two seeds at 30 %
CASES = [
    pytest.param(flavour, n, loss, seed, marks=() if (flavour, n, loss) in _BY_DEFAULT else _LONG)
    for flavour, base in (("ardupilot", 1), ("px4", 20))
    for n in (50, 100)
    for loss, seeds in ((0.1, 1), (0.3, 2), (0.5, 1))
    for seed in range(base + n + int(loss * 10), base + n + int(loss * 10) + seeds)
]


@pytest.mark.parametrize(("flavour", "n", "loss", "seed"), CASES)
def test_mission_upload_through_a_lossy_radio_with_defaults_is_verified(flavour, n, loss, seed):
    items = _mission(n, flavour)
    held = _upload_through_radio(flavour, loss, seed, items, MissionType.MISSION)
    skip = 1 if flavour == "ardupilot" else 0  # ArduPilot's item 0 is its own home
    assert held[skip:] == items[skip:]


def test_fence_upload_through_a_lossy_radio_is_verified():
    items = waypoints(40, MissionType.FENCE)
    assert _upload_through_radio("ardupilot", 0.3, 7, items, MissionType.FENCE) == items


def test_a_slow_radio_is_timed_not_flooded():
    """300 ms each way, longer than the first timeout: only what goes before the first clean
    round trip is resent, then the timer follows the 0.6 s round trip."""
    items = _mission(6, "ardupilot")
    with (
        _simulated_vehicle("ardupilot") as (port, _vehicle),
        radio_process(port, 0.0, latency_s=0.3) as radio,
    ):
        station = _station(radio)
        try:
            sent = station.upload(1, items, MissionType.MISSION)
            again = station.upload(1, items, MissionType.MISSION)
            rtt = station.round_trip(1)
        finally:
            station.close()
    assert sent.ok and again.ok
    assert sent.retries <= 3  # MISSION_COUNT and perhaps item 0, before any clean sample
    assert again.retries == 0
    assert rtt.srtt == pytest.approx(0.6, abs=0.05)


def test_upload_gives_up_only_when_the_vehicle_is_gone():
    with _simulated_vehicle("ardupilot") as (port, _vehicle), radio_process(port) as radio:
        station = _station(radio)
    # the vehicle and the radio are gone; the station still holds its socket
    try:
        verified = upload_and_verify(station, 1, _mission(10, "ardupilot"), MissionType.MISSION)
    finally:
        station.close()
    assert not verified.ok
    assert "link lost" in verified.describe()
    assert verified.elapsed_s >= station.config.transfer.link_timeout_s


mavsdk = pytest.importorskip("mavsdk")

#: MAVSDK's MissionRawServer re-requests 0.5 s after the last item it heard (duplicates
#: included) and abandons an upload silently after 5 requests without progress; its download
#: side sends at most 5 copies of an item. At 50 % loss each way 1 in 32 items loses all 5, and
#: a restarted transfer starts from item 0: 50 items need about 5 attempts, 100 items about 25
#: ((31/32)^100 = 4 % get through), which the station follows because every attempt moves
#: items (it gives up on a heard vehicle only when none crossed for stall_timeout_s). Each lost
#: request costs its 0.5 s: 50 items at 30 % take 12-30 s, 100 items 20-40 s; at 50 % (load
#: 4-5 on 2 cores) 50 items took 42-167 s (upload 57 s with 3 restarts, download 11 s with 3),
#: 100 items 470-720 s (upload 470-490 s with 24-30 restarts, download 31-39 s with 5-6).
MAVSDK_CASES = [
    (50, 0.1, 8), (10, 0.5, 12),
    pytest.param(100, 0.1, 9, marks=_LONG), pytest.param(50, 0.3, 10, marks=_LONG),
    pytest.param(50, 0.3, 11, marks=_LONG), pytest.param(10, 0.5, 13, marks=_LONG),
    pytest.param(100, 0.3, 14, marks=_LONG), pytest.param(20, 0.5, 15, marks=_LONG),
    pytest.param(50, 0.5, 16, marks=[_LONG, pytest.mark.timeout(1800)]),
    pytest.param(100, 0.5, 17, marks=[_LONG, pytest.mark.timeout(3600)]),
]  # fmt: skip


@pytest.mark.parametrize(("n", "loss", "seed"), MAVSDK_CASES)
def test_mavsdk_mission_raw_server_receives_uploads_through_a_lossy_radio(n, loss, seed):
    from tests.gcs_bridge.mavlink.test_mavsdk_conformance import MavsdkVehicle, mrs

    vehicle = MavsdkVehicle()
    try:
        with radio_process(vehicle.port, loss, seed=seed) as radio:
            station = GroundStation(open_link(f"udpout:127.0.0.1:{radio}"))
            try:
                station.wait_vehicle(timeout=30)
                sysid = station.telemetry.vehicles()[0].system_id
                items = waypoints(n)
                verified = upload_and_verify(station, sysid, items, MissionType.MISSION)
            finally:
                station.close()
        assert verified.ok, verified.describe()
        received = []
        while not vehicle.incoming.empty():  # abandoned and busy attempts arrive there too
            result, plan = vehicle.received(timeout=1)
            if result == mrs.MissionRawServerResult.SUCCESS:
                received = plan
        assert received == items
    finally:
        vehicle.close()
