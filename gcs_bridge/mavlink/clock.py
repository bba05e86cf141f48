"""Clocks for the ground station: the shared :mod:`mission.clock`."""

from mission.clock import Clock, FakeClock, MonotonicClock

__all__ = ["Clock", "FakeClock", "MonotonicClock"]
