"""The vehicles of a loopback run: ``wildfire-gcs vehicle`` processes we spawn, or vehicles
already running that we are given the connection strings of.

A spawned vehicle gets a UDP port on loopback that is free when we ask (the ground station
listens there, the vehicle sends to it), is homed on the ground below its start cell and
is stopped when the run ends; on Linux it also dies with the run (``PR_SET_PDEATHSIG``), so
a run killed outright leaves no orphans. Every link records a tlog ``vehicle-<sysid>.tlog``.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from gcs_bridge.mavlink import LinkConfig, MavlinkLink, open_link

__all__ = ["VehicleError", "VehicleLinks", "free_udp_port", "spawn_vehicle"]


class VehicleError(Exception):
    """A vehicle that cannot take part: not there, of the wrong type, too far, refusing."""


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that nothing is bound to now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _die_with_parent() -> None:  # runs in the child between fork and exec
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def spawn_vehicle(
    sysid: int, home: tuple[float, float, float], speedup: float, port: int, log: Path
) -> subprocess.Popen[bytes]:
    """``wildfire-gcs vehicle`` sending to ``udp 127.0.0.1:port``, its output in ``log``.

    Its pymavlink loads the ardupilotmega dialect it speaks rather than every dialect
    (``MAVLINK_DIALECT``, unless set already): the vehicle starts 60-90 ms sooner."""
    cmd = [
        sys.executable, "-m", "gcs_bridge", "vehicle",
        "--sysid", str(sysid),
        "--mavlink", f"udpout:127.0.0.1:{port}",
        "--home", f"{home[0]:.9f},{home[1]:.9f},{home[2]:.3f}",
        "--speedup", f"{speedup:g}",
    ]  # fmt: skip
    with log.open("ab") as out:
        return subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={"MAVLINK_DIALECT": "ardupilotmega", **os.environ},
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )


@dataclass
class VehicleLinks:
    """The links to the vehicles (in drone order), the URLs they came from, what we spawned."""

    out: Path
    links: list[MavlinkLink] = field(default_factory=list)
    urls: list[str] = field(default_factory=list)
    processes: list[subprocess.Popen[bytes]] = field(default_factory=list)

    @classmethod
    def spawn(
        cls, homes: list[tuple[float, float, float]], speedup: float, out: Path
    ) -> VehicleLinks:
        """One vehicle per home, system ids 1, 2, ...; each on its own loopback port."""
        made = cls(out)
        try:
            for sysid, home in enumerate(homes, start=1):
                port = free_udp_port()
                url = f"udpin:127.0.0.1:{port}"
                made.links.append(open_link(url, LinkConfig(tlog=out / f"vehicle-{sysid}.tlog")))
                made.urls.append(f"spawned vehicle {sysid} ({url})")
                made.processes.append(
                    spawn_vehicle(sysid, home, speedup, port, out / f"vehicle-{sysid}.log")
                )
        except BaseException:
            made.close()
            raise
        return made

    @classmethod
    def connect(cls, urls: list[str], out: Path) -> VehicleLinks:
        """Links to running vehicles; their tlogs are named once the vehicles are heard."""
        made = cls(out, urls=list(urls))
        try:
            for i, url in enumerate(urls, start=1):
                try:
                    link = open_link(url, LinkConfig(tlog=out / f"vehicle-link{i}.tlog"))
                except (ValueError, OSError) as exc:
                    raise VehicleError(f"--vehicle {url}: cannot open it ({exc})") from None
                made.links.append(link)
        except BaseException:
            made.close()
            raise
        return made

    def name_tlog(self, index: int, sysid: int) -> None:
        """Rename a connected vehicle's tlog after the system id it answered with (the open
        file goes on being written under its new name)."""
        if not self.processes:
            (self.out / f"vehicle-link{index + 1}.tlog").rename(self.out / f"vehicle-{sysid}.tlog")

    def exited(self) -> list[int]:
        """Indices of spawned vehicles whose process has ended."""
        return [i for i, p in enumerate(self.processes) if p.poll() is not None]

    def terminate(self) -> None:
        """Ask what we spawned to stop (SIGTERM), without waiting: they wind down meanwhile."""
        for p in self.processes:
            if p.poll() is None:
                p.terminate()

    def close(self, timeout: float = 3.0) -> None:
        """Stop what we spawned (SIGTERM, then SIGKILL) and close the links."""
        self.terminate()
        for p in self.processes:
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout)
        for link in self.links:
            with contextlib.suppress(OSError):
                link.close()
