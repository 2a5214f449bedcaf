"""A standard MAVLink telemetry log (.tlog) written at the link's send/receive boundary, rotated.

Format (MAVProxy, Mission Planner, ``mavutil.mavlink_connection(path)``): for each
frame an 8-byte big-endian UNIX time in microseconds, then the raw frame bytes.
pymavlink's own ``setup_logfile`` misses UDP receptions and all sends
(reference sec. 6.5), so the link calls :meth:`TlogWriter.write` for both.

Rotation (a boat's SD card is finite): when the file reaches ``max_bytes`` or is
older than ``max_age_s``, it is closed *between* two frames and renamed as
``logging.handlers.RotatingFileHandler`` does (``x.tlog`` -> ``x.tlog.1`` -> ``x.tlog.2`` ...),
so every file is a valid tlog on its own and the frame being written is never
split or lost. Retention: at most ``backup_count`` rotated files and at most
``max_total_bytes`` for all of them together (the oldest are deleted first).
"""

from __future__ import annotations

import logging
import os
import struct
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

_STAMP = struct.Struct(">Q")
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Rotation:
    """When to start a new file and how many old ones to keep (0 / None: no limit of that kind)."""

    max_bytes: int = 0
    max_age_s: float = 0.0
    backup_count: int = 0
    max_total_bytes: int = 0

    def __post_init__(self):
        for name in ("max_bytes", "max_age_s", "backup_count", "max_total_bytes"):
            if getattr(self, name) < 0:
                raise ValueError(f"rotation {name} must be >= 0, got {getattr(self, name)!r}")

    @property
    def rotates(self) -> bool:
        return bool(self.max_bytes or self.max_age_s)


def backup_paths(path: str | Path) -> list[Path]:
    """The rotated files of ``path`` that exist, newest first (``x.1``, ``x.2``, ...)."""
    path = Path(path)
    out = []
    for p in path.parent.glob(path.name + ".*"):
        suffix = p.name[len(path.name) + 1:]
        if suffix.isdigit():
            out.append((int(suffix), p))
    return [p for _, p in sorted(out)]


def session_paths(path: str | Path) -> list[Path]:
    """``path`` and its rotated files in recording order (oldest first): what a replay reads."""
    path = Path(path)
    return list(reversed(backup_paths(path))) + ([path] if path.exists() else [])


class TlogWriter:
    """Append MAVLink frames with wall-clock timestamps; thread-safe; rotates per ``rotation``."""

    def __init__(self, path: str | Path, wall_clock: Callable[[], float] = time.time, flush_every: int = 50,
                 rotation: Rotation = Rotation()):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.wall_clock = wall_clock
        self.rotation = rotation
        self._lock = threading.Lock()
        self._flush_every = flush_every
        self._unflushed = 0
        self.frames_written = 0
        self.rotations = 0
        self._file = self.path.open("ab")
        self._size = self._file.tell()
        self._opened_s = self.wall_clock()

    def write(self, frame: bytes | bytearray) -> None:
        """Record one raw MAVLink frame (either direction)."""
        if not frame:
            return
        now = self.wall_clock()
        record = _STAMP.pack(int(now * 1e6)) + bytes(frame)
        with self._lock:
            if self._file.closed:
                return
            if self._due(now, len(record)):
                self._rotate(now)
            self._file.write(record)
            self._size += len(record)
            self.frames_written += 1
            self._unflushed += 1
            if self._unflushed >= self._flush_every:
                self._file.flush()
                self._unflushed = 0

    def _due(self, now: float, incoming: int) -> bool:
        r = self.rotation
        if self._size == 0:
            return False  # never an empty file; an oversized frame goes into a file of its own
        return bool((r.max_bytes and self._size + incoming > r.max_bytes)
                    or (r.max_age_s and now - self._opened_s >= r.max_age_s))

    def _rotate(self, now: float) -> None:
        """Close the current file at a frame boundary, shift the names, enforce the retention, reopen."""
        self._file.close()
        old = backup_paths(self.path)
        for p in reversed(old):
            n = int(p.name.rsplit(".", 1)[1])
            os.replace(p, p.with_name(f"{self.path.name}.{n + 1}"))
        os.replace(self.path, self.path.with_name(self.path.name + ".1"))
        self._retain()
        self._file = self.path.open("ab")
        self._size = 0
        self._opened_s = now
        self._unflushed = 0
        self.rotations += 1

    def _retain(self) -> None:
        r = self.rotation
        kept = backup_paths(self.path)
        total = 0
        for i, p in enumerate(kept):
            size = p.stat().st_size
            over_count = r.backup_count and i >= r.backup_count
            over_bytes = r.max_total_bytes and total + size > r.max_total_bytes
            if over_count or (over_bytes and i > 0):  # the newest backup is kept whatever its size
                p.unlink(missing_ok=True)
                log.info("tlog retention: deleted %s", p)
            else:
                total += size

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


def read_frames(path: str | Path) -> Iterator[tuple[float, object]]:
    """(UNIX time s, pymavlink message) of every frame of one tlog, in file order (pymavlink parses)."""
    from companion.link.connection import mavutil

    conn = mavutil.mavlink_connection(str(path), robust_parsing=True)
    try:
        while (m := conn.recv_msg()) is not None:
            if m.get_type() == "BAD_DATA":
                continue
            yield m._timestamp, m
    finally:
        conn.close()
