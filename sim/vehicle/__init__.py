"""A simulated multirotor autopilot (ArduPilot Copter or PX4 flavour) speaking MAVLink 2.

Build one with :func:`create_vehicle` (a pymavlink connection string) or from its parts
(:class:`Autopilot` over a :class:`VehicleLink` and a clock) in tests.
"""

from mission.clock import Clock, FakeClock, MonotonicClock
from sim.vehicle.autopilot import Autopilot, VehicleConfig
from sim.vehicle.link import LinkConfig, MemoryTransport, VehicleLink, connect
from sim.vehicle.mission_server import MissionServer, MissionServerConfig, Result, Step
from sim.vehicle.modes import FlightMode

__all__ = [
    "Autopilot",
    "Clock",
    "FakeClock",
    "FlightMode",
    "LinkConfig",
    "MemoryTransport",
    "MissionServer",
    "MissionServerConfig",
    "MonotonicClock",
    "Result",
    "Step",
    "VehicleConfig",
    "VehicleLink",
    "connect",
    "create_vehicle",
]


def create_vehicle(
    url: str,
    config: VehicleConfig | None = None,
    link: LinkConfig | None = None,
    clock: Clock | None = None,
    *,
    tlog_path: str | None = None,
) -> Autopilot:
    """A vehicle on a pymavlink connection string (``udpout:127.0.0.1:14540``, ``tcpin:...``).

    ``link`` defaults to ``LinkConfig(sysid=config.sysid, compid=config.compid)``.
    """
    config = config or VehicleConfig()
    clock = clock or MonotonicClock()
    link = link or LinkConfig(sysid=config.sysid, compid=config.compid)
    tlog = open(tlog_path, "ab") if tlog_path else None  # noqa: SIM115 - the link owns and closes it
    return Autopilot(config, connect(url, clock, link, tlog=tlog), clock)
