"""What the companion writes down: log lines, and the rotation of its two recordings (docs/operations.md).

- Log lines for the journal: under systemd (``$JOURNAL_STREAM`` set) no timestamp of our own (journald
  stamps each line) and a ``<N>`` syslog priority prefix, so ``journalctl -p warning -u companion`` filters
  by level; ``layer=`` is the emitting module (link, autonomy, planning, ...). Elsewhere: the usual
  timestamped lines.
- :class:`LogsConfig` (config section ``logs``): when the tlog (``companion/link/tlog.py``) and the decision
  log start a new file and how many old ones are kept, sized for a boat's SD card.
- :class:`JsonLinesLog`: the decision log (``autonomy.log_path``), one JSON record a line, rotated by size
  (``x.jsonl`` -> ``x.jsonl.1`` ...) without splitting a line; :func:`read_json_lines` reads the files back
  for ``companion replay`` and reports."""

from __future__ import annotations

import json
import logging
import logging.handlers
import os
import threading
from dataclasses import dataclass
from pathlib import Path

from companion.config import CONFIG_DIR, load, param

_PRIORITY = {logging.CRITICAL: 2, logging.ERROR: 3, logging.WARNING: 4, logging.INFO: 6, logging.DEBUG: 7}


class JournalFormatter(logging.Formatter):
    """``<4>WARNING layer=link.session: autopilot link lost: ...`` (one line: newlines are escaped)."""

    def format(self, record: logging.LogRecord) -> str:
        prio = _PRIORITY.get(record.levelno, 6 if record.levelno < logging.WARNING else 4)
        layer = record.name.removeprefix("companion.")
        text = super().format(record).replace("\n", "\\n")
        return f"<{prio}>{record.levelname} layer={layer}: {text}"


def stderr_is_journal() -> bool:
    """``$JOURNAL_STREAM`` names stderr's device:inode (systemd.exec(5)); a child whose stderr was
    redirected elsewhere keeps the variable but not the stream."""
    value = os.environ.get("JOURNAL_STREAM", "")
    try:
        st = os.fstat(2)
    except OSError:
        return False
    return value == f"{st.st_dev}:{st.st_ino}"


def configure(level: int) -> None:
    """Root logging at ``level``, journald-friendly when stderr goes to the journal."""
    if stderr_is_journal():
        handler = logging.StreamHandler()
        handler.setFormatter(JournalFormatter("%(message)s"))
        logging.basicConfig(level=level, handlers=[handler])
    else:
        logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(name)s: %(message)s")


# -- rotation of the recordings (tlog and decision log) ---------------------------------------------------

MIB = 1024 * 1024


@dataclass(frozen=True)
class LogsConfig:
    """Section ``logs`` of config/companion.yaml: rotation and retention of what ``companion run`` records.

    Defaults for an SD card of a few GB: a tlog of a boat link grows by ~15 MB/h, the decision log by ~6 MB/h."""

    tlog_max_bytes: int = param(64 * MIB, min=0, doc="start a new tlog at this size (0: no size limit)")
    tlog_max_age_s: float = param(3600.0, min=0.0, doc="start a new tlog after this long (0: no time limit)")
    tlog_backup_count: int = param(48, min=0, max=100000, doc="rotated tlogs kept (0: no count limit)")
    tlog_max_total_bytes: int = param(2048 * MIB, min=0,
                                      doc="rotated tlogs kept in total at most (the oldest deleted; 0: no limit)")
    decision_log_max_bytes: int = param(32 * MIB, min=0,
                                        doc="start a new decision log at this size (0: never rotate)")
    decision_log_backup_count: int = param(20, min=0, max=100000,
                                           doc="rotated decision logs kept (with a size limit: at least 1)")

    def tlog_rotation(self):
        from companion.link.tlog import Rotation

        return Rotation(self.tlog_max_bytes, self.tlog_max_age_s, self.tlog_backup_count, self.tlog_max_total_bytes)


def load_logs_config(path=CONFIG_DIR / "companion.yaml") -> LogsConfig:
    return load(path, LogsConfig, section="logs")


class _LineFormatter(logging.Formatter):
    def format(self, record: logging.LogRecord) -> str:
        return record.getMessage()


class JsonLinesLog:
    """The decision log: one JSON object a line, rotated by size with ``RotatingFileHandler`` (``x.jsonl``,
    ``x.jsonl.1``, ...); a line is written whole before a rollover, so no record is split or lost. A previous
    session's file found at start is rolled over, not overwritten (a restart keeps the incident). Thread-safe."""

    def __init__(self, path: str | Path, max_bytes: int = 0, backup_count: int = 0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if max_bytes and not backup_count:
            backup_count = 1  # RotatingFileHandler never rotates with backupCount 0
        self._handler = logging.handlers.RotatingFileHandler(self.path, mode="a", maxBytes=max_bytes,
                                                             backupCount=backup_count, encoding="utf-8")
        if backup_count and self.path.stat().st_size > 0:
            self._handler.doRollover()
        elif not backup_count:
            self._handler.stream.truncate(0)  # no backups wanted: a new session starts a new file
        self._handler.setFormatter(_LineFormatter())
        self._lock = threading.Lock()

    def write(self, obj: dict) -> None:
        line = json.dumps(obj, separators=(",", ":"))
        record = logging.LogRecord("decisions", logging.INFO, __file__, 0, line, None, None)
        with self._lock:
            self._handler.emit(record)

    def flush(self) -> None:
        with self._lock:
            self._handler.flush()

    def close(self) -> None:
        with self._lock:
            self._handler.close()


def read_json_lines(paths) -> list[dict]:
    """Records of one or more decision-log files in order; a line cut by a kill (or not JSON) is skipped."""
    out = []
    for p in paths:
        for line in Path(p).read_text(encoding="utf-8").splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict):
                out.append(rec)
    return out
