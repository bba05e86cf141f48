"""Time as an injected dependency, shared by the vehicle and the ground station.

Protocol state machines on both sides read time only through a :class:`Clock`, so their
tests move a :class:`FakeClock` instead of sleeping.
"""

from __future__ import annotations

import time
from typing import Protocol

__all__ = ["Clock", "FakeClock", "MonotonicClock"]


class Clock(Protocol):
    """A source of monotonic seconds (from an arbitrary epoch, never decreasing)."""

    def now(self) -> float: ...


class MonotonicClock:
    """Wall time: ``time.monotonic()``."""

    def now(self) -> float:
        return time.monotonic()


class FakeClock:
    """A clock that moves only when told to."""

    def __init__(self, start: float = 0.0) -> None:
        self._t = start

    def now(self) -> float:
        return self._t

    def advance(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError("a clock does not go back")
        self._t += seconds
