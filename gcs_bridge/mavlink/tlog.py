"""tlog recording: every frame, 8-byte big-endian microseconds then the raw frame.

This is the format MAVProxy and QGroundControl write; ``mavutil.mavlink_connection("x.tlog")``
and MAVExplorer read it back.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["TlogWriter"]

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Appends timestamped frames to a tlog file (wall-clock time, as the format wants)."""

    def __init__(self, path: str | Path, wallclock: Callable[[], float] = time.time) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: BinaryIO | None = self.path.open("ab")
        self._wallclock = wallclock
        self.frames = 0

    def write(self, frame: bytes) -> None:
        if self._file is None:
            return
        usec = int(self._wallclock() * 1e6) & ~3
        self._file.write(_STAMP.pack(usec) + bytes(frame))
        self._file.flush()
        self.frames += 1

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
