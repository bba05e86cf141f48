"""The vehicle's MAVLink link: bytes in and out through a transport, with fault injection.

The link parses with pymavlink's MAVLink 2 ``ardupilotmega`` dialect (``MAVLINK20=1`` is set
before pymavlink is imported), signs and checks signatures when given a key, drops frames
in both directions with probability ``loss`` (seeded), delays them by ``latency_s`` and can
record everything to a tlog. The transport is any pymavlink connection string
(:class:`MavfileTransport`) or an in-memory pair for tests (:class:`MemoryTransport`).
"""

from __future__ import annotations

import heapq
import itertools
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import BinaryIO, Protocol

import numpy as np

from mission.clock import Clock
from mission.wire import mavlink, mavutil

__all__ = [
    "LinkConfig",
    "LinkStats",
    "MavfileTransport",
    "MemoryTransport",
    "Sender",
    "Transport",
    "VehicleLink",
    "connect",
    "mavlink",
]

_SIGNING_EPOCH = 1420070400  # 2015-01-01, the MAVLink 2 signing epoch


class Transport(Protocol):
    def read(self) -> bytes:
        """Whatever bytes have arrived (``b""`` if none); never blocks."""
        ...

    def write(self, data: bytes) -> None: ...

    def wait(self, timeout: float) -> None:
        """Return when bytes may have arrived, or after ``timeout`` seconds."""
        ...

    def close(self) -> None: ...


class MavfileTransport:
    """A pymavlink connection (``udpin:``, ``udpout:``, ``tcp:``, serial...) used for bytes."""

    def __init__(self, url: str, *, source_system: int = 1, source_component: int = 1) -> None:
        self.conn = mavutil.mavlink_connection(
            url, source_system=source_system, source_component=source_component
        )

    def read(self) -> bytes:
        chunks = []
        for _ in range(256):
            data = self.conn.recv()
            if not data:
                break
            chunks.append(bytes(data) if not isinstance(data, str) else data.encode("latin-1"))
        return b"".join(chunks)

    def write(self, data: bytes) -> None:
        self.conn.write(data)

    def wait(self, timeout: float) -> None:
        if timeout > 0:
            self.conn.select(timeout)

    def close(self) -> None:
        self.conn.close()


class MemoryTransport:
    """Two byte queues: ``inbox`` (to the vehicle) and ``outbox`` (from it)."""

    def __init__(self) -> None:
        self.inbox = bytearray()
        self.outbox: list[bytes] = []

    def read(self) -> bytes:
        data = bytes(self.inbox)
        self.inbox.clear()
        return data

    def write(self, data: bytes) -> None:
        self.outbox.append(bytes(data))

    def wait(self, timeout: float) -> None:
        """Tests drive the clock themselves: nothing to wait for."""

    def close(self) -> None:
        self.inbox.clear()


@dataclass(frozen=True)
class LinkConfig:
    """Link options; the defaults are a clean link without signing."""

    sysid: int = 1
    """Our system id."""
    compid: int = 1
    """Our component id (``MAV_COMP_ID_AUTOPILOT1``)."""
    loss: float = 0.0
    """Probability of dropping each frame, independently in each direction."""
    latency_s: float = 0.0
    """Delay added to every frame in each direction (clock seconds)."""
    seed: int = 0
    """Seed of the loss generator."""
    signing_key: bytes | None = None
    """32-byte MAVLink 2 signing secret: outgoing frames are signed, unsigned ones rejected."""


@dataclass
class LinkStats:
    sent: int = 0
    received: int = 0
    dropped_out: int = 0
    dropped_in: int = 0
    bad_frames: int = 0
    unsigned_rejected: int = 0


class _Out:
    """The file pymavlink's encoder writes to: applies loss and latency, then the transport."""

    def __init__(self, link: VehicleLink) -> None:
        self.link = link

    def write(self, data: bytes) -> None:
        self.link._outgoing(bytes(data))


class VehicleLink:
    """Messages in and out; ``recv()`` returns the messages that arrived, ``send()`` queues one."""

    def __init__(
        self,
        transport: Transport,
        clock: Clock,
        config: LinkConfig = LinkConfig(),
        *,
        tlog: BinaryIO | None = None,
    ) -> None:
        if not 0.0 <= config.loss < 1.0:
            raise ValueError(f"loss must be in [0, 1), got {config.loss}")
        self.transport = transport
        self.clock = clock
        self.config = config
        self.tlog = tlog
        self.stats = LinkStats()
        self.rng = np.random.default_rng(config.seed)
        self.mav = mavlink.MAVLink(_Out(self), srcSystem=config.sysid, srcComponent=config.compid)
        self.mav.robust_parsing = True
        self._delayed_out: list[tuple[float, int, bytes]] = []
        self._delayed_in: list[tuple[float, int, mavlink.MAVLink_message]] = []
        self._tie = itertools.count()
        if config.signing_key is not None:
            self._setup_signing(config.signing_key)

    def _setup_signing(self, key: bytes) -> None:
        if len(key) != 32:
            raise ValueError(f"a MAVLink 2 signing key is 32 bytes, got {len(key)}")
        s = self.mav.signing
        s.secret_key = key
        s.sign_outgoing = True
        s.link_id = 0
        s.timestamp = int(max(time.time() - _SIGNING_EPOCH, 0) * 100_000)
        allowed = {mavlink.MAVLINK_MSG_ID_RADIO_STATUS}
        s.allow_unsigned_callback = lambda _mav, msg_id: msg_id in allowed

    # -- sending -------------------------------------------------------------------------
    def send(self, msg: mavlink.MAVLink_message) -> None:
        """Encode (and sign) a message and queue it for the transport."""
        self.mav.send(msg)

    def _outgoing(self, data: bytes) -> None:
        if self.config.loss and self.rng.random() < self.config.loss:
            self.stats.dropped_out += 1
            return
        if self.config.latency_s > 0.0:
            due = self.clock.now() + self.config.latency_s
            heapq.heappush(self._delayed_out, (due, next(self._tie), data))
        else:
            self._write(data)

    def _write(self, data: bytes) -> None:
        self.stats.sent += 1
        self._log(data)
        self.transport.write(data)

    def flush(self) -> None:
        """Write the delayed outgoing frames whose time has come."""
        now = self.clock.now()
        while self._delayed_out and self._delayed_out[0][0] <= now:
            self._write(heapq.heappop(self._delayed_out)[2])

    # -- receiving -----------------------------------------------------------------------
    def recv(self) -> list[mavlink.MAVLink_message]:
        """The messages that arrived and are due; bad, unsigned and dropped frames are counted."""
        data = self.transport.read()
        now = self.clock.now()
        if data:
            before = self.mav.signing.reject_count if self.config.signing_key is not None else 0
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_type() == "BAD_DATA":
                    self.stats.bad_frames += 1
                    continue
                if self.config.loss and self.rng.random() < self.config.loss:
                    self.stats.dropped_in += 1
                    continue
                heapq.heappush(
                    self._delayed_in, (now + self.config.latency_s, next(self._tie), msg)
                )
            if self.config.signing_key is not None:
                self.stats.unsigned_rejected += self.mav.signing.reject_count - before
        out = []
        while self._delayed_in and self._delayed_in[0][0] <= now:
            msg = heapq.heappop(self._delayed_in)[2]
            self.stats.received += 1
            self._log(msg.get_msgbuf())
            out.append(msg)
        return out

    def next_due(self) -> float | None:
        """Clock time of the next delayed frame (either way), None when none is held."""
        due = [q[0][0] for q in (self._delayed_out, self._delayed_in) if q]
        return min(due, default=None)

    def wait(self, timeout: float) -> None:
        """Wait for input, at most ``timeout`` s and no later than the next delayed frame."""
        due = self.next_due()
        if due is not None:
            timeout = min(timeout, due - self.clock.now())
        self.transport.wait(timeout)

    def _log(self, frame: bytes | bytearray) -> None:
        if self.tlog is not None:
            self.tlog.write(struct.pack(">Q", int(time.time() * 1e6)) + bytes(frame))

    def close(self) -> None:
        self.transport.close()
        if self.tlog is not None:
            self.tlog.close()


def connect(
    url: str, clock: Clock, config: LinkConfig = LinkConfig(), *, tlog: BinaryIO | None = None
) -> VehicleLink:
    """A link over a pymavlink connection string."""
    return VehicleLink(
        MavfileTransport(url, source_system=config.sysid, source_component=config.compid),
        clock,
        config,
        tlog=tlog,
    )


Sender = Callable[[mavlink.MAVLink_message], None]
