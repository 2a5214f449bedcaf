"""GUIDED over real sockets: SET_POSITION_TARGET_LOCAL_NED (speed + yaw rate 1511, speed + heading 2535),
SET_ATTITUDE_TARGET (thrust = fraction of WP_SPEED), and the 3 s timeout to Loiter."""

from __future__ import annotations

import math

import pytest
from mavlink_client import Client, make_sim
from pymavlink import mavutil

M = mavutil.mavlink
VEL_YAWRATE, VEL_YAW = 1511, 2535


@pytest.fixture
def sim(free_tcp_port):
    s = make_sim(free_tcp_port, params={"WP_SPEED": 10.0})
    yield s
    s.stop()


def _guided(sim):
    c = Client(sim.ports["gcs"], sysid=1, compid=191)  # the companion identity: GUIDED has no sysid gate
    c.arm(sim)
    c.set_mode(sim, 15)
    return c


def _velocity(c, frame, mask, vx, yaw=0.0, yaw_rate=0.0):
    c.mav.set_position_target_local_ned_send(0, 1, 1, frame, mask, 0, 0, 0, vx, 0, 0, 0, 0, 0, yaw, yaw_rate)


def _mean(msgs, kind, field, since_s):
    vals = [getattr(m, field) for m in msgs if m.get_type() == kind and m.time_boot_ms / 1e3 >= since_s]
    return sum(vals) / len(vals)


def test_velocity_and_yaw_rate_are_followed_then_timeout_to_loiter(sim):
    c = _guided(sim)
    got = []
    for _ in range(400):  # 40 s at 10 Hz: 7 m/s, 0.06 rad/s to starboard
        _velocity(c, M.MAV_FRAME_BODY_NED, VEL_YAWRATE, 7.0, yaw_rate=0.06)
        got += c.pump(sim, 0.1)
    t_check = sim.time_s - 10.0
    sog = [math.hypot(m.vx, m.vy) / 100 for m in got
           if m.get_type() == "GLOBAL_POSITION_INT" and m.time_boot_ms / 1e3 >= t_check]
    assert sum(sog) / len(sog) == pytest.approx(7.0, abs=0.5)
    assert _mean(got, "ATTITUDE", "yawspeed", t_check) == pytest.approx(0.06, abs=0.01)
    # stop sending: "target not received last 3secs, stopping" and Loiter (mode number stays GUIDED)
    t_stop = sim.time_s
    st, t_st = c.wait(sim, lambda m: m.get_type() == "STATUSTEXT" and "target not received" in m.text, 5.0)
    assert st is not None and 2.9 <= t_st - t_stop <= 3.3
    assert sim.autopilot.guided_sub == "loiter"
    loiter_point = sim.autopilot.loiter_point
    after = c.pump(sim, 60.0)
    assert all(m.custom_mode == 15 for m in after if m.get_type() == "HEARTBEAT")
    # the boat stays near the point where the target stopped (a planing hull circles: turning radius ~50 m)
    late = [m for m in after if m.get_type() == "LOCAL_POSITION_NED" and m.time_boot_ms / 1e3 > sim.time_s - 40]
    dists = [math.hypot(m.x - loiter_point[0], m.y - loiter_point[1]) for m in late]
    assert max(dists) < 4 * sim.params["LOIT_RADIUS"]
    assert max(math.hypot(m.vx, m.vy) for m in late) < sim.params["CRUISE_SPEED"] + 1.0


def test_velocity_and_heading(sim):
    c = _guided(sim)
    got = []
    for _ in range(400):  # absolute heading 90 deg in LOCAL_NED, 6 m/s
        c.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, VEL_YAW, 0, 0, 0, 0.0, 6.0, 0,
                                                 0, 0, 0, math.pi / 2, 0)
        got += c.pump(sim, 0.1)
    att = c.last("ATTITUDE")
    assert math.degrees(att.yaw) == pytest.approx(90.0, abs=5.0)
    assert c.last("VFR_HUD").groundspeed == pytest.approx(6.0, abs=0.5)


def test_set_attitude_target_thrust_is_a_fraction_of_wp_speed(sim):
    c = _guided(sim)
    for _ in range(400):
        c.mav.set_attitude_target_send(0, 1, 1, 0xA3, [1, 0, 0, 0], 0, 0, -0.04, 0.6)  # 163: yaw rate + thrust
        c.pump(sim, 0.1)
    assert c.last("VFR_HUD").groundspeed == pytest.approx(0.6 * 10.0, abs=0.6)
    assert c.last("ATTITUDE").yawspeed == pytest.approx(-0.04, abs=0.01)


def test_setpoints_outside_guided_are_ignored(sim):
    c = Client(sim.ports["gcs"], sysid=1, compid=191)
    c.arm(sim)
    c.set_mode(sim, 4)
    for _ in range(50):
        _velocity(c, M.MAV_FRAME_BODY_NED, VEL_YAWRATE, 7.0)
        c.pump(sim, 0.1)
    assert c.last("SERVO_OUTPUT_RAW").servo3_raw == 1500
