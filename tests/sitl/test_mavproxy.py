"""A real ground station against the SITL: MAVProxy uploads a QGC-WPL 110 mission with ``wp load``, reads it
back with ``wp list`` / ``wp save`` unchanged, and the boat then sails it in AUTO."""

from __future__ import annotations

import math
import shutil
import threading
import time
from pathlib import Path

import pytest
from mavlink_client import Client, make_sim
from pymavlink import mavutil, mavwp

from companion.geo import GeoOrigin
from tests.link.mavproxy_driver import MAVPROXY, MavProxy

HOME = GeoOrigin(63.4389, 10.3944)
LEGS_NE = [(250.0, 0.0), (250.0, 250.0), (0.0, 250.0)]

pytestmark = pytest.mark.skipif(not MAVPROXY.exists() and shutil.which("mavproxy.py") is None,
                                reason="MAVProxy is not installed (test extra)")


def _line(seq: int, frame: int, p2: float, lat: float, lon: float) -> str:
    # QGC WPL 110: seq current frame command p1 p2 p3 p4 lat lon alt autocontinue (MAVProxy's %f format)
    return f"{seq}\t0\t{frame}\t16\t{0:f}\t{p2:f}\t{0:f}\t{0:f}\t{lat:f}\t{lon:f}\t{0:f}\t1"


def _write_mission(path: Path) -> None:
    lines = ["QGC WPL 110", _line(0, 0, 0.0, HOME.lat_deg, HOME.lon_deg)]
    for i, (n, e) in enumerate(LEGS_NE, start=1):
        lat, lon, _ = HOME.to_geodetic(n, e, 0.0)
        lines.append(_line(i, 3, 5.0, float(lat), float(lon)))
    path.write_text("\n".join(lines) + "\n")


def _loader(path: Path) -> list:
    wp = mavwp.MAVWPLoader()
    wp.load(str(path))
    return [wp.wp(i) for i in range(wp.count())]


def test_mavproxy_wp_load_list_save_roundtrip_then_auto(free_tcp_port, tmp_path):
    mission = tmp_path / "mission.txt"
    _write_mission(mission)
    sim = make_sim(free_tcp_port)
    sim.start(speedup=1.0)  # MAVProxy's own timers run on the wall clock
    mp = MavProxy(sim.ports["gcs"], tmp_path)
    try:
        mp.expect(r"Detected vehicle 1:1", 60)
        mp.send(f"wp load {mission.name}")
        mp.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 30)
        assert sim.mission.count == 4
        mp.send("wp list")
        mp.expect(r"Requesting 4 waypoints", 30)
        mp.send("wp save saved.txt")
        mp.expect(r"Saved 4 waypoints to saved.txt", 30)
    finally:
        mp.close()
        sim.pause()
    # unchanged: the very same text, and the same items when parsed
    assert (tmp_path / "saved.txt").read_text().split() == mission.read_text().split()
    original, saved = _loader(mission), _loader(tmp_path / "saved.txt")
    assert len(saved) == len(original) == 4
    for a, b in zip(original, saved, strict=True):
        assert (a.seq, a.frame, a.command, a.current, a.autocontinue) == (b.seq, b.frame, b.command, b.current,
                                                                          b.autocontinue)
        assert (a.param1, a.param2, a.param3, a.param4, a.z) == (b.param1, b.param2, b.param3, b.param4, b.z)
        assert (a.x, a.y) == (b.x, b.y)
    # ... and the boat sails what MAVProxy uploaded (lock-step from here)
    try:
        gcs = Client(sim.ports["gcs"])
        gcs.arm(sim)
        gcs.set_mode(sim, 10)
        reached = []
        for _ in range(300):
            reached += [m.seq for m in gcs.pump(sim, 1.0) if m.get_type() == "MISSION_ITEM_REACHED"]
            if len(reached) == 3:
                break
        assert reached == [1, 2, 3]
        track = [(m.x, m.y) for m in gcs.received if m.get_type() == "LOCAL_POSITION_NED"]
        for n, e in LEGS_NE:
            assert min(math.hypot(x - n, y - e) for x, y in track) < sim.params["WP_RADIUS"] + 1.0
        assert gcs.last("HEARTBEAT").custom_mode == 10
        assert mavutil.mode_string_v10(gcs.last("HEARTBEAT")) == "AUTO"
    finally:
        sim.stop()


# a fence as QGC / MAVProxy save it (QGC WPL 110, mission_type FENCE): a return point, an inclusion polygon
# (param1 = 4 vertices), an exclusion polygon (3 vertices), an exclusion circle (param1 = radius 60 m)
FENCE_INCLUSION_NE = [(-500.0, -500.0), (900.0, -500.0), (900.0, 900.0), (-500.0, 900.0)]
FENCE_ISLAND_NE = [(300.0, 100.0), (400.0, 200.0), (300.0, 250.0)]
FENCE_CIRCLE_NE, FENCE_CIRCLE_R = (100.0, 500.0), 60.0


def _write_fence(path: Path) -> list[tuple]:
    rows = []  # (command, param1, north, east)
    rows.append((5000, 0.0, 0.0, 0.0))
    rows += [(5001, float(len(FENCE_INCLUSION_NE)), n, e) for n, e in FENCE_INCLUSION_NE]
    rows += [(5002, float(len(FENCE_ISLAND_NE)), n, e) for n, e in FENCE_ISLAND_NE]
    rows.append((5004, FENCE_CIRCLE_R, *FENCE_CIRCLE_NE))
    lines = ["QGC WPL 110"]
    for seq, (cmd, p1, n, e) in enumerate(rows):
        lat, lon, _ = HOME.to_geodetic(n, e, 0.0)
        lines.append(f"{seq}\t0\t0\t{cmd}\t{p1:f}\t{0:f}\t{0:f}\t{0:f}\t{float(lat):f}\t{float(lon):f}\t{0:f}\t1")
    path.write_text("\n".join(lines) + "\n")
    return rows


def test_mavproxy_fence_load_is_stored_served_and_downloaded_by_the_companion(free_tcp_port, tmp_path):
    """Issue 13: the operator uploads a fence with MAVProxy ``fence load``; the SITL stores and serves it
    (``fence list`` reads it back); the companion's link session downloads it with the same change detection
    as the mission and exposes the parsed Fence (polygons and circles in WGS-84, as uploaded)."""
    from companion.link.settings import LinkConfig, load_follower_config
    from companion.run_cli import CompanionApp, PlaceholderGuidance
    from sitl.mavlink_endpoints import free_local_port

    fence_file = tmp_path / "fence.txt"
    rows = _write_fence(fence_file)
    sim = make_sim(free_tcp_port, companion_port=free_local_port())
    sim.start(speedup=1.0)
    cfg = LinkConfig(connect=f"tcp:127.0.0.1:{sim.ports['companion']}", mission_poll_period_s=3.0)
    app = CompanionApp(cfg, PlaceholderGuidance(load_follower_config(), "direct"), clock=time.monotonic)
    got = []
    app.session.fence_listeners.append(got.append)
    runner = threading.Thread(target=app.run, daemon=True)
    runner.start()
    mp = MavProxy(sim.ports["gcs"], tmp_path, modules="wp,fence")
    try:
        assert _wait(lambda: app.session.fence is not None, 30.0)
        assert app.session.fence.empty  # nothing on the autopilot yet
        mp.expect(r"Detected vehicle 1:1", 60)
        mp.send(f"fence load {fence_file.name}")
        mp.expect(r"Got MISSION_ACK: TYPE_FENCE: ACCEPTED", 30)
        t_ack = time.monotonic()
        assert [(it.command, it.param1) for it in sim.mission.fence] == [(c, p) for c, p, _, _ in rows]
        mp.send("fence list")
        mp.expect(r"Requesting 9 fence", 30)
        # not armed, not engaged: the periodic re-download (mission_poll_period_s) finds it
        assert _wait(lambda: got and not got[-1].empty, 40.0), app.session.fence_problem
        took = time.monotonic() - t_ack
    finally:
        mp.close()
        app.stop()
        runner.join(timeout=10)
        app.shutdown()
        sim.stop()
    fence = got[-1]
    assert took < cfg.mission_poll_period_s + 3.0
    inc = [p for p in fence.polygons if p.inclusion]
    exc = [p for p in fence.polygons if not p.inclusion]
    assert len(inc) == 1 and len(exc) == 1 and len(fence.circles) == 1
    for poly, ne in ((inc[0], FENCE_INCLUSION_NE), (exc[0], FENCE_ISLAND_NE)):
        assert len(poly.vertices_deg) == len(ne)
        for (lat, lon), (n, e) in zip(poly.vertices_deg, ne, strict=True):
            n2, e2, _ = HOME.to_ned(lat, lon, 0.0)
            assert math.hypot(n2 - n, e2 - e) < 0.2  # MAVProxy's %f (1e-6 deg) and degE7 rounding
    c = fence.circles[0]
    n2, e2, _ = HOME.to_ned(*c.center_deg, 0.0)
    assert not c.inclusion and c.radius_m == FENCE_CIRCLE_R and math.hypot(n2 - 100.0, e2 - 500.0) < 0.2


def _wait(cond, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return bool(cond())
