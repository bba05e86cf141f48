"""Mission upload time on UDP loopback: our ground station against our simulated vehicle.

``mission_upload_10`` and ``mission_upload_100``: seconds from ``MISSION_COUNT`` to the
vehicle's ``MISSION_ACK`` for an ArduPilot-style mission of 10 and 100 items (home
included) on a clean link. ``mission_upload_100_loss30``: the same 100 items with 30 % of
frames dropped in each direction by the vehicle's link (the ground station then runs with
20 retries, as for a lossy radio). Each figure is the median of several uploads; the time
of one verified upload (upload, then download and compare) is an extra field. At 30 %
loss the time is set by the spec's 250 ms item timeout: about one timeout per item.

The reference is MAVSDK's ``mission_raw`` (C++ core, the same protocol) uploading the same
missions to the same vehicle afterwards: its median time, and how many of its uploads
succeeded (``reference_successes``: at 30 % loss they time out).
"""

from __future__ import annotations

import socket
import statistics
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from benchmarks._common import Result
from gcs_bridge.mavlink import (
    GroundStation,
    StationConfig,
    TransferConfig,
    open_link,
    upload_and_verify,
)
from mission.items import MissionType
from mission.waypoints import waypoint_mission
from sim.vehicle import LinkConfig, VehicleConfig, create_vehicle

HOME = (39.5, -121.6, 300.0)


def _mission(n: int, salt: int) -> list:
    points = [
        (HOME[0] + 1e-5 * (i + salt), HOME[1] - 1e-5 * i, 20.0 + i % 50) for i in range(n - 1)
    ]
    return waypoint_mission(points, home=HOME)


@contextmanager
def _vehicle(loss: float, seed: int) -> Iterator[int]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    vehicle = create_vehicle(
        f"udpin:127.0.0.1:{port}",
        VehicleConfig(home=HOME, loop_hz=200.0),
        LinkConfig(loss=loss, seed=seed),
    )
    stop = threading.Event()
    thread = threading.Thread(target=vehicle.run, args=(stop,), daemon=True)
    thread.start()
    try:
        yield port
    finally:
        stop.set()
        thread.join(timeout=5)


def _measure(name: str, n: int, loss: float, runs: int, goal: float) -> Result:
    retries = 20 if loss else TransferConfig().max_retries
    upload_s, total_retries = [], 0
    with _vehicle(loss, seed=n) as port:
        station = GroundStation(
            open_link(f"udpout:127.0.0.1:{port}"),
            config=StationConfig(transfer=TransferConfig(max_retries=retries)),
        )
        station.wait_vehicle(1, timeout=20)
        for run in range(runs):
            start = time.perf_counter()
            sent = station.upload(1, _mission(n, salt=run), MissionType.MISSION)
            upload_s.append(time.perf_counter() - start)
            if not sent.ok:
                raise RuntimeError(f"{name}: upload failed: {sent.describe()}")
            total_retries += sent.retries
        start = time.perf_counter()
        verified = upload_and_verify(station, 1, _mission(n, salt=runs), MissionType.MISSION)
        verified_s = time.perf_counter() - start
        station.close()
        if not verified.ok:
            raise RuntimeError(f"{name}: verification failed: {verified.describe()}")
        reference = _mavsdk_uploads(port, n, runs if not loss else min(runs, 2))
    successes = [t for t, ok in reference if ok]
    return Result(
        name=name,
        unit="s",
        samples=upload_s,
        goal=goal,
        reference=statistics.median(successes) if successes else None,
        extra={
            "items": n,
            "loss": loss,
            "verified_s": verified_s,
            "mean_retries": total_retries / runs,
            "vehicle": "sim.vehicle (ArduPilot flavour, 200 Hz loop) over UDP loopback",
            "reference_impl": "MAVSDK mission_raw (mavsdk 4.x)",
            "reference_successes": f"{len(successes)}/{len(reference)}",
            "reference_s": [t for t, _ in reference],
        },
    )


def _mavsdk_uploads(port: int, n: int, runs: int) -> list[tuple[float, bool]]:
    """(seconds, succeeded) of ``runs`` MAVSDK mission_raw uploads to the vehicle at ``port``."""
    try:
        from mavsdk import ComponentType, Configuration, Mavsdk
        from mavsdk.plugins.mission_raw import mission_raw
    except ImportError:
        return []
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = sdk.first_autopilot(20.0)
    if system is None:
        sdk.destroy()
        return []
    raw = mission_raw.MissionRaw(system)
    times = []
    for run in range(runs):
        items = [
            mission_raw.MissionItem(
                i.seq, int(i.frame), int(i.command), i.current, i.autocontinue,
                i.param1, i.param2, i.param3, i.param4, i.x, i.y, float(i.z), int(i.mission_type),
            )
            for i in _mission(n, salt=100 + run)
        ]  # fmt: skip
        start = time.perf_counter()
        try:
            raw.upload_mission(items)
            ok = True
        except Exception:  # MAVSDK reports a failed upload as an exception
            ok = False
        times.append((time.perf_counter() - start, ok))
    raw.destroy()
    sdk.destroy()
    return times


def run(quick: bool = False) -> list[Result]:
    runs = 3 if quick else 7
    return [
        _measure("mission_upload_10", 10, 0.0, runs, goal=0.25),
        _measure("mission_upload_100", 100, 0.0, runs, goal=1.0),
        _measure("mission_upload_100_loss30", 100, 0.3, 3 if quick else 5, goal=30.0),
    ]
