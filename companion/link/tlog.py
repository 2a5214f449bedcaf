"""A standard MAVLink telemetry log (.tlog) written at the link's send/receive boundary.

Format (MAVProxy, Mission Planner, ``mavutil.mavlink_connection(path)``): for each
frame an 8-byte big-endian UNIX time in microseconds, then the raw frame bytes.
pymavlink's own ``setup_logfile`` misses UDP receptions and all sends
(reference sec. 6.5), so the link calls :meth:`TlogWriter.write` for both.
"""

from __future__ import annotations

import struct
import threading
import time
from collections.abc import Callable
from pathlib import Path

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append MAVLink frames with wall-clock timestamps; thread-safe."""

    def __init__(self, path: str | Path, wall_clock: Callable[[], float] = time.time, flush_every: int = 50):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("ab")
        self._wall_clock = wall_clock
        self._lock = threading.Lock()
        self._flush_every = flush_every
        self._unflushed = 0
        self.frames_written = 0

    def write(self, frame: bytes | bytearray) -> None:
        """Record one raw MAVLink frame (either direction)."""
        if not frame:
            return
        usec = int(self._wall_clock() * 1e6)
        with self._lock:
            if self._file.closed:
                return
            self._file.write(_STAMP.pack(usec) + bytes(frame))
            self.frames_written += 1
            self._unflushed += 1
            if self._unflushed >= self._flush_every:
                self._file.flush()
                self._unflushed = 0

    def flush(self) -> None:
        with self._lock:
            if not self._file.closed:
                self._file.flush()
                self._unflushed = 0

    def close(self) -> None:
        with self._lock:
            if not self._file.closed:
                self._file.close()

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
