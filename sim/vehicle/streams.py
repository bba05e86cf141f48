"""Stream rates: which telemetry message is due when (``MAV_CMD_SET_MESSAGE_INTERVAL``)."""

from __future__ import annotations

from collections.abc import Collection

from sim.vehicle.link import mavlink as M

__all__ = ["DEFAULT_INTERVALS", "Streams"]

DEFAULT_INTERVALS: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    M.MAVLINK_MSG_ID_FENCE_STATUS: 1.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.1,
    M.MAVLINK_MSG_ID_ATTITUDE: 0.1,
    M.MAVLINK_MSG_ID_VFR_HUD: 0.25,
    M.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
}


class Streams:
    """Per-message intervals and when each is next due."""

    def __init__(self, now: float, known: Collection[int] = ()) -> None:
        self.known = frozenset(known) | set(DEFAULT_INTERVALS)
        self.intervals = dict(DEFAULT_INTERVALS)
        self.next_due = dict.fromkeys(self.intervals, now)

    def set_interval(self, msg_id: int, interval_us: float, now: float) -> bool:
        if msg_id not in self.known:
            return False
        if interval_us < 0:
            self.intervals.pop(msg_id, None)
            return True
        default = DEFAULT_INTERVALS.get(msg_id, 1.0)
        self.intervals[msg_id] = default if interval_us == 0 else max(interval_us * 1e-6, 0.01)
        self.next_due[msg_id] = now
        return True

    def due_now(self, msg_id: int, now: float) -> None:
        """A streamed message is due at once (its interval counts again from then)."""
        if msg_id in self.intervals:
            self.next_due[msg_id] = min(self.next_due.get(msg_id, now), now)

    def interval_us(self, msg_id: int) -> int:
        return int(self.intervals[msg_id] * 1e6) if msg_id in self.intervals else -1

    def next_time(self, now: float) -> float:
        """Clock time the next stream message is due."""
        return min((self.next_due.get(m, now) for m in self.intervals), default=now + 1.0)

    def due(self, now: float) -> list[int]:
        out = []
        for msg_id, interval in self.intervals.items():
            if now >= self.next_due.get(msg_id, now):
                out.append(msg_id)
                self.next_due[msg_id] = max(self.next_due.get(msg_id, now) + interval, now)
        return out
