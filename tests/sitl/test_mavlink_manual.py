"""MANUAL mode over real sockets: RC overrides and MANUAL_CONTROL from the GCS sysid only, PWM mapping with
trim and dead zone, ArduPilot's ignore/release values, RC_OVERRIDE_TIME and the throttle failsafe to HOLD."""

from __future__ import annotations

import math

import numpy as np
import pytest
from mavlink_client import Client, make_sim
from pymavlink import mavutil

from sitl.autopilot import pwm_to_norm
from sitl.boat import Boat, load_boat_config

M = mavutil.mavlink
IGNORE = 65535


def _manual_armed(sim, sysid=255, compid=190):
    gcs = Client(sim.ports["gcs"], sysid=sysid, compid=compid)
    gcs.arm(sim)
    gcs.set_mode(sim, 0)
    return gcs


def _override(client, ch1, ch3, sysid_ok=True):
    client.mav.rc_channels_override_send(1, 1, ch1, IGNORE, ch3, IGNORE, IGNORE, IGNORE, IGNORE, IGNORE)


def _steady_model(throttle: float, steering: float, seconds: float) -> tuple[float, float]:
    """SOG and yaw rate of the same boat model alone after ``seconds`` at a constant command."""
    boat = Boat(load_boat_config(), rng=np.random.default_rng(7))
    boat.command(throttle, steering)
    boat.step(seconds)
    t = boat.truth
    return t.sog_mps, t.yaw_rate_rps


def test_pwm_mapping_with_trim_and_dead_zone():
    assert pwm_to_norm(1500, 1000, 1500, 2000, 30) == 0.0
    assert pwm_to_norm(1525, 1000, 1500, 2000, 30) == 0.0  # inside the dead zone
    assert pwm_to_norm(2000, 1000, 1500, 2000, 30) == 1.0
    assert pwm_to_norm(1000, 1000, 1500, 2000, 30) == -1.0
    assert pwm_to_norm(1765, 1000, 1500, 2000, 30) == pytest.approx(0.5)
    assert pwm_to_norm(1750, 1000, 1500, 2000, 0) == pytest.approx(0.5)
    assert pwm_to_norm(1750, 1000, 1500, 2000, 0, reversed_=True) == pytest.approx(-0.5)


def test_rc_override_drives_the_boat_as_the_model_says(sim):
    gcs = _manual_armed(sim)
    ch1, ch3 = 1650, 1800
    thr, steer = (ch3 - 1530) / 470, (ch1 - 1530) / 470
    for _ in range(300):  # 30 s at 10 Hz
        _override(gcs, ch1, ch3)
        gcs.pump(sim, 0.1)
    servo = gcs.last("SERVO_OUTPUT_RAW")
    assert servo.servo3_raw == round(1500 + 500 * thr) and servo.servo1_raw == round(1500 + 500 * steer)
    rc = gcs.last("RC_CHANNELS")
    assert (rc.chan1_raw, rc.chan3_raw) == (ch1, ch3)
    sog_model, r_model = _steady_model(thr, steer, 30.0)
    hud, att = gcs.last("VFR_HUD"), gcs.last("ATTITUDE")
    assert sog_model > 5.0 and r_model > 0.05  # the command really is a fast starboard turn
    assert hud.groundspeed == pytest.approx(sog_model, rel=0.05)
    assert att.yawspeed == pytest.approx(r_model, abs=0.02)
    assert hud.throttle == round(100 * thr)
    gpos = gcs.last("GLOBAL_POSITION_INT")
    assert math.hypot(gpos.vx, gpos.vy) / 100 == pytest.approx(sog_model, rel=0.05)
    gps = gcs.last("GPS_RAW_INT")
    assert gps.fix_type >= 3 and gps.cog != 65535


def test_manual_control_message(sim):
    gcs = _manual_armed(sim)
    for _ in range(100):
        gcs.mav.manual_control_send(1, 0, 500, 800, 0, 0)  # y = steering 0.5, z = throttle 0.8 of the stick
        gcs.pump(sim, 0.1)
    rc = gcs.last("RC_CHANNELS")
    assert rc.chan1_raw == 1750 and rc.chan3_raw == 1900  # MIN + (MAX-MIN)(v+1000)/2000
    servo = gcs.last("SERVO_OUTPUT_RAW")
    assert servo.servo3_raw == round(1500 + 500 * (1900 - 1530) / 470)
    assert gcs.last("VFR_HUD").groundspeed > 5.0


def test_override_from_a_non_gcs_sysid_is_ignored(sim):
    gcs = Client(sim.ports["gcs"])
    gcs.arm(sim)
    gcs.set_mode(sim, 0)
    companion = Client(sim.ports["gcs"], sysid=1, compid=191)
    for _ in range(100):
        _override(companion, 1800, 1900)
        companion.mav.manual_control_send(1, 0, 800, 900, 0, 0)
        gcs.pump(sim, 0.1)
        companion.drain()
    assert gcs.last("SERVO_OUTPUT_RAW").servo3_raw == 1500
    assert gcs.last("RC_CHANNELS").chan3_raw == 0
    assert gcs.last("VFR_HUD").groundspeed < 0.5
    # and a GCS-sysid override is taken at once (the gate is the sysid, not the link)
    _override(gcs, 1500, 1900)
    gcs.pump(sim, 0.3)
    assert gcs.last("SERVO_OUTPUT_RAW").servo3_raw > 1800


def test_ignore_and_release_values(sim):
    gcs = _manual_armed(sim)
    _override(gcs, 1600, 1800)
    gcs.pump(sim, 0.5)
    assert (gcs.last("RC_CHANNELS").chan1_raw, gcs.last("RC_CHANNELS").chan3_raw) == (1600, 1800)
    _override(gcs, 1700, IGNORE)  # UINT16_MAX: leave ch3 as it is
    gcs.pump(sim, 0.5)
    assert (gcs.last("RC_CHANNELS").chan1_raw, gcs.last("RC_CHANNELS").chan3_raw) == (1700, 1800)
    _override(gcs, IGNORE, 0)  # 0: release ch3 (no receiver here -> no throttle input)
    gcs.pump(sim, 0.5)
    assert (gcs.last("RC_CHANNELS").chan1_raw, gcs.last("RC_CHANNELS").chan3_raw) == (1700, 0)
    assert gcs.last("SERVO_OUTPUT_RAW").servo3_raw == 1500


def test_stopped_override_stream_trips_failsafe_to_hold(sim):
    gcs = _manual_armed(sim)
    for _ in range(50):
        _override(gcs, 1500, 1850)
        gcs.pump(sim, 0.1)
    assert gcs.last("SERVO_OUTPUT_RAW").servo3_raw > 1800
    t_stop = sim.time_s
    budget = sim.params["RC_OVERRIDE_TIME"] + sim.params["FS_TIMEOUT"]
    hb, t_hold = gcs.wait(sim, lambda m: m.get_type() == "HEARTBEAT" and m.custom_mode == 4, budget + 1.5)
    assert hb is not None, "no HOLD after the override stream stopped"
    assert t_hold - t_stop <= budget + 1.1  # heartbeat is 1 Hz: one period of tolerance
    texts = [m.text for m in gcs.received if m.get_type() == "STATUSTEXT"]
    assert "Radio Failsafe" in texts
    assert sim.autopilot.output.throttle == 0.0
    assert hb.system_status == M.MAV_STATE_CRITICAL  # failsafe still active: no RC
    # the throttle was cut at once when the radio failsafe bit was set (0.5 s), before the action
    servo_after = [m for m in gcs.received if m.get_type() == "SERVO_OUTPUT_RAW"
                   and m.time_usec / 1e6 > t_stop + 0.8]
    assert servo_after and all(m.servo3_raw == 1500 for m in servo_after)
    # a new override stream clears the failsafe
    for _ in range(10):
        _override(gcs, 1500, 1500)
        gcs.pump(sim, 0.1)
    assert "Radio Failsafe Cleared" in [m.text for m in gcs.received if m.get_type() == "STATUSTEXT"]


def test_override_expires_after_rc_override_time_without_failsafe(free_tcp_port):
    sim = make_sim(free_tcp_port, params={"FS_THR_ENABLE": 0, "RC_OVERRIDE_TIME": 1.0})
    try:
        gcs = _manual_armed(sim)
        _override(gcs, 1500, 1850)
        gcs.pump(sim, 0.5)
        assert gcs.last("RC_CHANNELS").chan3_raw == 1850
        gcs.pump(sim, 1.0)
        assert gcs.last("RC_CHANNELS").chan3_raw == 0 and sim.autopilot.output.throttle == 0.0
        assert sim.autopilot.mode == 0  # no failsafe: FS_THR_ENABLE = 0
    finally:
        sim.stop()
