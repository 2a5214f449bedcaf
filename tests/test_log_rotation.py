"""Rotation of the recordings with real files: every tlog file stays readable by pymavlink, no frame is lost
or split, the retention limits hold; the decision log rotates by size through RotatingFileHandler."""

from __future__ import annotations

from companion.link.connection import mavutil
from companion.link.tlog import Rotation, TlogWriter, read_frames, session_paths
from companion.logs import JsonLinesLog, read_json_lines


def _frames(n: int) -> list[bytes]:
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    return [mav.named_value_float_encode(i, b"k", float(i)).pack(mav) for i in range(n)]


def test_tlog_rotates_by_size_at_frame_boundaries_and_keeps_every_frame(tmp_path):
    path = tmp_path / "c.tlog"
    clock = iter(range(10**6)).__next__
    w = TlogWriter(path, wall_clock=lambda: 1.7e9 + clock() * 0.01, rotation=Rotation(max_bytes=2000))
    frames = _frames(300)
    for f in frames:
        w.write(f)
    w.close()
    files = session_paths(path)
    assert w.rotations >= 4 and len(files) == w.rotations + 1
    got = []
    for p in files:
        assert p.stat().st_size <= 2000
        got.extend(int(m.time_boot_ms) for _, m in read_frames(p))  # each file parses on its own
    assert got == list(range(300))


def test_tlog_retention_by_count_and_total_bytes(tmp_path):
    path = tmp_path / "c.tlog"
    w = TlogWriter(path, rotation=Rotation(max_bytes=1000, backup_count=3))
    for f in _frames(400):
        w.write(f)
    w.close()
    assert len(session_paths(path)) == 4  # the current file and 3 backups
    path2 = tmp_path / "d.tlog"
    w = TlogWriter(path2, rotation=Rotation(max_bytes=1000, max_total_bytes=2500))
    for f in _frames(400):
        w.write(f)
    w.close()
    backups = session_paths(path2)[:-1]
    assert sum(p.stat().st_size for p in backups) <= 2500 and len(backups) == 2
    newest = [int(m.time_boot_ms) for p in session_paths(path2) for _, m in read_frames(p)]
    assert newest[-1] == 399 and newest == sorted(newest)  # the oldest files went, the newest frames stay


def test_tlog_rotates_by_age(tmp_path):
    now = [0.0]
    w = TlogWriter(tmp_path / "c.tlog", wall_clock=lambda: 1.7e9 + now[0], rotation=Rotation(max_age_s=60.0))
    for i, f in enumerate(_frames(10)):
        now[0] = i * 30.0
        w.write(f)
    w.close()
    assert w.rotations == 4


def test_decision_log_rotates_by_size_and_keeps_the_previous_session(tmp_path):
    path = tmp_path / "a.jsonl"
    log = JsonLinesLog(path, max_bytes=500, backup_count=50)
    for i in range(100):
        log.write({"kind": "ref", "i": i})
    log.close()
    files = session_paths(path)
    assert len(files) >= 4 and all(p.stat().st_size <= 500 for p in files)
    assert [r["i"] for r in read_json_lines(files)] == list(range(100))
    JsonLinesLog(path, max_bytes=500, backup_count=50).close()  # a restart: the old file is rolled over
    assert [r["i"] for r in read_json_lines(session_paths(path))] == list(range(100))
