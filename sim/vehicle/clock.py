"""Clocks: the vehicle reads time only through one of these, so tests need no sleeping.

Link and protocol timing (retries, heartbeat loss, stream rates) runs on the clock's
seconds; the flight itself runs ``speedup`` times faster (see ``VehicleConfig.speedup``).
"""

from __future__ import annotations

import time
from typing import Protocol

__all__ = ["Clock", "ManualClock", "MonotonicClock"]


class Clock(Protocol):
    def now(self) -> float:
        """Seconds from an arbitrary epoch, never decreasing."""
        ...


class MonotonicClock:
    """Wall time (``time.monotonic``)."""

    def now(self) -> float:
        return time.monotonic()


class ManualClock:
    """A clock that moves only when told to."""

    def __init__(self, start: float = 1000.0) -> None:
        self.t = start

    def now(self) -> float:
        return self.t

    def advance(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError("a clock does not run backwards")
        self.t += seconds
