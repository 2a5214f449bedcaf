"""Telemetry validation, tlog format/replay, and the scheduler (pure timing with an injected clock)."""

import logging
import math
import threading
import time

import pytest
from pymavlink import mavutil

from companion.geo import GeoOrigin
from companion.link.actuators import DirectMapping, PwmMapping
from companion.link.settings import LinkConfig
from companion.link.telemetry import Telemetry
from companion.link.tlog import TlogWriter
from companion.loop import Scheduler
from tests.link.wire import from_source, identity, mavlink

ORIGIN = GeoOrigin(63.4389, 10.3944)


def _feed_good(t: Telemetry, now: float, n=30.0, e=-40.0, vn=3.0, ve=4.0, yaw=0.9, r=0.05):
    lat, lon, _ = ORIGIN.to_geodetic(n, e, 0.0)
    msgs = [
        mavlink.MAVLink_heartbeat_message(11, 3, 1 | 128, 0, 4, 3),
        mavlink.MAVLink_global_position_int_message(1000, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0,
                                                    int(vn * 100), int(ve * 100), 0, 0),
        mavlink.MAVLink_attitude_message(1000, 0.0, 0.0, yaw, 0.0, 0.0, r),
        mavlink.MAVLink_gps_raw_int_message(0, 3, 0, 0, 0, 80, 120, 500, 0, 14),
        mavlink.MAVLink_servo_output_raw_message(0, 0, 1750, 0, 1600, 0, 0, 0, 0, 0),
        mavlink.MAVLink_local_position_ned_message(1000, n, e, 0.0, vn, ve, 0.0),
    ]
    for m in msgs:
        assert t.handle(from_source(m), now) is None


def _telemetry():
    t = Telemetry(LinkConfig(), DirectMapping(PwmMapping(1, dz_us=0), PwmMapping(3, dz_us=0)))
    t.origin = ORIGIN
    return t


def test_state_from_messages():
    t = _telemetry()
    _feed_good(t, 10.0)
    s = t.sample(10.2)
    assert s.ok, s.reason
    st = s.state
    assert st.north_m == pytest.approx(30.0, abs=0.02) and st.east_m == pytest.approx(-40.0, abs=0.02)
    assert st.sog_mps == pytest.approx(5.0) and st.cog_rad == pytest.approx(math.atan2(4.0, 3.0))
    assert st.heading_rad == pytest.approx(0.9) and st.yaw_rate_rps == pytest.approx(0.05)
    assert st.throttle_feedback == pytest.approx(0.2) and st.rudder_feedback == pytest.approx(0.5)
    assert st.mode == "MANUAL" and st.armed and st.time_s == 10.0
    assert s.position_age_s == pytest.approx(0.2)


def test_cog_at_rest_is_the_heading():
    t = _telemetry()
    _feed_good(t, 1.0, vn=0.0, ve=0.1, yaw=-2.0)
    assert t.sample(1.0).state.cog_rad == pytest.approx(-2.0)


def test_stale_and_missing_inputs_give_reasons():
    t = _telemetry()
    assert "no GLOBAL_POSITION_INT" in t.sample(0.0).reason
    _feed_good(t, 10.0)
    assert "attitude stale" in t.sample(10.6).reason
    assert "position stale" in t.sample(11.1).reason
    t2 = Telemetry(LinkConfig())
    _feed_good(t2, 0.0)
    assert "no mission origin" in t2.sample(0.0).reason


@pytest.mark.parametrize("bad, kind, reason", [
    (mavlink.MAVLink_attitude_message(0, 0.0, 0.0, math.nan, 0.0, 0.0, 0.0), "ATTITUDE", "non-finite yaw"),
    (mavlink.MAVLink_global_position_int_message(0, 2**31 - 1, 2**31 - 1, 0, 0, 0, 0, 0, 0), "GLOBAL_POSITION_INT",
     "INT32_MAX"),
    (mavlink.MAVLink_global_position_int_message(0, 950000000, 100000000, 0, 0, 0, 0, 0, 0), "GLOBAL_POSITION_INT",
     "out of range lat=95"),
    (mavlink.MAVLink_local_position_ned_message(0, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0), "LOCAL_POSITION_NED",
     "non-finite local position"),
])
def test_bad_values_are_rejected_and_block_the_state_until_good_again(bad, kind, reason, caplog):
    t = _telemetry()
    _feed_good(t, 1.0)
    with caplog.at_level(logging.WARNING, logger="companion.link.telemetry"):
        got = t.handle(from_source(bad), 1.05)
    assert got is not None and reason in got
    assert f"rejected {kind}: " in caplog.text and reason in caplog.text
    s = t.sample(1.1)
    assert not s.ok and f"last {kind} invalid" in s.reason
    _feed_good(t, 1.2)
    assert t.sample(1.2).ok


def _position(n, e, vn=3.0, ve=4.0):
    lat, lon, _ = ORIGIN.to_geodetic(n, e, 0.0)
    return mavlink.MAVLink_global_position_int_message(0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0,
                                                       int(vn * 100), int(ve * 100), 0, 0)


@pytest.mark.parametrize("bad, kind, reason", [
    (mavlink.MAVLink_attitude_message(0, 0.0, 0.0, 0.1, 0.0, 0.0, 9.0), "ATTITUDE", "yaw rate 9.00"),
    (mavlink.MAVLink_global_position_int_message(0, 634389000, 103944000, 0, 0, 9000, 0, 0, 0),
     "GLOBAL_POSITION_INT", "ground speed 90.0"),
    (_position(30.0 + 1_000_000.0, -40.0), "GLOBAL_POSITION_INT", "position jump of 98"),  # issue 17 item 1
    (_position(30.0 + 60.0, -40.0), "GLOBAL_POSITION_INT", "position jump of 60 m in 0.05 s"),
])
def test_one_implausible_sample_is_dropped_more_make_the_state_unusable(bad, kind, reason, caplog):
    t = _telemetry()
    _feed_good(t, 1.0)
    with caplog.at_level(logging.WARNING, logger="companion.link.telemetry"):
        got = t.handle(from_source(bad), 1.05)
    assert got is not None and reason in got and f"dropped implausible {kind}: " in caplog.text
    s = t.sample(1.1)
    assert s.ok and s.state.north_m == pytest.approx(30.0, abs=0.02)  # the last good sample, not the bad one
    t.handle(from_source(bad), 1.15)
    assert t.sample(1.2).ok  # two in 5 s: still a short, harmless outage
    _feed_good(t, 1.25)
    t.handle(from_source(bad), 1.3)  # a third within the window: someone forges, or the sensor is broken
    s = t.sample(1.3)
    assert not s.ok and f"3 implausible {kind} in 5 s" in s.reason and reason in s.reason
    _feed_good(t, 5.0)
    assert not t.sample(5.0).ok  # the window still holds three
    _feed_good(t, 6.4)
    assert t.sample(6.4).ok  # the window has passed


def test_a_jump_the_boat_could_sail_is_accepted():
    t = _telemetry()
    _feed_good(t, 1.0)
    # 1 s later, 25 m further: SOG bound (30 m/s without a model) x 1 s + 20 m margin allows 50 m
    _feed_good(t, 2.0, n=55.0)  # every message accepted (asserted there)
    assert t.sample(2.0).state.north_m == pytest.approx(55.0, abs=0.05)


def test_plausibility_bounds_from_the_vessel_model():
    from companion.config import read_yaml
    from companion.link.session import _bounds_from_vessel
    from companion.link.telemetry import plausibility_bounds
    cfg = LinkConfig()
    dom = read_yaml(cfg.vessel_path())["vessel"]["domain"]  # second oracle: the file itself
    b = _bounds_from_vessel(cfg)
    assert b.max_sog_mps == pytest.approx(1.5 * dom["u_max_mps"] + 3.0)
    assert b.max_yaw_rate_rps == pytest.approx(3.0 * dom["r_max_rps"] + 0.3)
    assert 25.0 < b.max_sog_mps < 35.0 and 0.5 < b.max_yaw_rate_rps < 1.5  # sitl_boat: 29.3 m/s, 1.0 rad/s
    fixed = plausibility_bounds(LinkConfig(max_sog_mps=12.0, max_yaw_rate_rps=0.8), 17.0, 0.2)
    assert (fixed.max_sog_mps, fixed.max_yaw_rate_rps) == (12.0, 0.8)


def test_tlog_replays_with_mavutil_both_directions(tmp_path):
    path = tmp_path / "x.tlog"
    clock = iter([1000.0, 1000.0, 1000.5, 1001.0]).__next__  # the opening (for age rotation), then one per frame
    with TlogWriter(path, wall_clock=clock) as w:
        out = identity(1, 191, w)  # outgoing frames written straight to the tlog, as the link does
        out.heartbeat_send(18, 8, 0, 0, 4)
        w.write(mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 4, 3).pack(identity(1, 1)))
        out.statustext_send(6, b"hello")
    raw = path.read_bytes()
    assert int.from_bytes(raw[:8], "big") == 1000_000_000
    r = mavutil.mavlink_connection(str(path))
    got = []
    while (m := r.recv_match()) is not None:
        got.append((m.get_type(), m.get_srcSystem(), m.get_srcComponent(), m._timestamp))
    assert [g[:3] for g in got] == [("HEARTBEAT", 1, 191), ("HEARTBEAT", 1, 1), ("STATUSTEXT", 1, 191)]
    assert [g[3] for g in got] == pytest.approx([1000.0, 1000.5, 1001.0])


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_scheduler_runs_tasks_at_their_periods_on_one_clock():
    clock = FakeClock()
    s = Scheduler(clock=clock, threaded=False)
    runs = {"ctl": [], "slow": []}
    s.add("ctl", 0.1, lambda now: runs["ctl"].append(now))
    s.add("slow", 5.0, lambda now: runs["slow"].append(now) or now, slow=True)
    while clock.t < 10.0 - 1e-9:
        s.step()
        clock.t = round(clock.t + 0.02, 6)
    assert len(runs["ctl"]) == 100 and runs["ctl"][1] == pytest.approx(0.1)
    assert runs["slow"] == pytest.approx([0.0, 5.0]) and s.latest("slow") == pytest.approx(5.0)
    st = s.stats()
    assert st["ctl"].count == 100 and st["ctl"].misses == 0 and st["ctl"].max_ms >= st["ctl"].mean_ms


def test_scheduler_drops_late_slow_results_and_keeps_the_controller_going():
    s = Scheduler(clock=time.monotonic, threaded=True)
    ticks, results = [], []
    release = threading.Event()
    calls = {"n": 0}

    def planner(now):
        calls["n"] += 1
        if calls["n"] == 1:
            release.wait(2.0)  # first run overruns its 0.2 s deadline
        return calls["n"]

    s.add("ctl", 0.02, lambda now: ticks.append(now))
    s.add("plan", 0.3, planner, slow=True, deadline_s=0.2, on_result=results.append)
    t0 = time.monotonic()
    threading.Timer(0.5, release.set).start()
    s.run(until=lambda: time.monotonic() - t0 > 1.5, max_sleep_s=0.005)
    s.shutdown()
    st = s.stats()
    assert results and 1 not in results, results  # the late result was dropped, later ones delivered
    assert st["plan"].misses >= 2  # the late result + at least one release skipped while it was busy
    assert len(ticks) > 30  # the controller kept running while the planner was stuck


def test_scheduler_reports_task_errors():
    clock = FakeClock()
    errors = []
    s = Scheduler(clock=clock, threaded=False, on_error=lambda name, exc: errors.append((name, str(exc))))
    s.add("bad", 0.1, lambda now: 1 / 0)
    s.step()
    assert errors == [("bad", "division by zero")] and s.stats()["bad"].errors == 1
