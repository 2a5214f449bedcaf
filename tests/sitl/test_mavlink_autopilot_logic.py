"""The Rover logic without sockets (sitl.autopilot): ArduPilot's edge rules that the socket tests do not reach."""

from __future__ import annotations

import math

import pytest

from sitl.autopilot import (
    FRAME_BODY_NED,
    FRAME_LOCAL_NED,
    Autopilot,
    ItemReached,
    Mode,
    NavItem,
    NavState,
    StatusText,
)
from sitl.params import ParamStore

AT_REST = NavState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
IGN = 65535


def _ap(**params) -> Autopilot:
    ap = Autopilot(ParamStore(params))
    ap.update(0.0, AT_REST)
    ap.arm(0.0, True)
    return ap


def _run(ap: Autopilot, t0: float, t1: float, nav: NavState = AT_REST, dt: float = 0.02) -> None:
    t = t0
    while t < t1 - 1e-9:
        t += dt
        ap.update(t, nav)


def _texts(ap: Autopilot) -> list[str]:
    return [e.text for e in ap.pop_events() if isinstance(e, StatusText)]


def test_override_channel_rules():
    ap = _ap()
    ap.set_mode(0.0, Mode.MANUAL)
    ch = [IGN] * 18
    ch[0], ch[2], ch[9] = 1600, 1800, 1234
    assert ap.rc_override(0.0, 255, ch)
    assert (ap.channel_pwm(1), ap.channel_pwm(3), ap.channel_pwm(10)) == (1600, 1800, 1234)
    ch = [IGN] * 18
    ch[9] = 0  # channels 9-18: 0 is "ignore", not release
    ap.rc_override(0.1, 255, ch)
    assert ap.channel_pwm(10) == 1234
    ch[9] = IGN - 1  # UINT16_MAX-1 releases channels 9-18
    ap.rc_override(0.2, 255, ch)
    assert ap.channel_pwm(10) == 0
    assert not ap.rc_override(0.3, 254, [1900] * 18)  # not the GCS
    assert ap.channel_pwm(3) == 1800


def test_rc_override_time_zero_disables_and_minus_one_never_expires():
    ap = _ap(RC_OVERRIDE_TIME=0.0, FS_THR_ENABLE=0)
    ap.rc_override(0.0, 255, [1700] * 8)
    assert ap.channel_pwm(3, 0.0) == 0
    ap = _ap(RC_OVERRIDE_TIME=-1.0, FS_THR_ENABLE=0)
    ap.rc_override(0.0, 255, [1700] * 8)
    assert ap.channel_pwm(3, 1e4) == 1700


def test_manual_control_release_and_target_check():
    ap = _ap()
    assert not ap.manual_control(0.0, 255, 2, 0, 500, 500, 0)  # target is another vehicle
    assert ap.manual_control(0.0, 255, 1, 0, 500, 500, 0)
    assert ap.channel_pwm(1) == 1750 and ap.channel_pwm(3) == 1750
    ap.manual_control(0.1, 255, 1, 0, 32767, 32767, 0)  # INT16_MAX releases
    assert ap.channel_pwm(1) == 0 and ap.channel_pwm(3) == 0


@pytest.mark.parametrize("action, mode", [(1, Mode.RTL), (2, Mode.HOLD), (6, Mode.LOITER)])
def test_fs_action(action, mode):
    ap = _ap(FS_ACTION=action)
    ap.set_mode(0.0, Mode.MANUAL)
    ap.rc_override(0.0, 255, [1500, IGN, 1700] + [IGN] * 5)
    _run(ap, 0.0, 0.5 + 1.5 - 0.05)
    assert ap.mode == Mode.MANUAL and ap.in_failsafe()  # bit set after 0.5 s, action after FS_TIMEOUT more
    _run(ap, 1.95, 2.1)
    assert ap.mode == mode
    assert ap.channel_pwm(3) == 0  # failsafe clears the overrides


def test_gcs_failsafe_only_after_the_gcs_was_seen():
    ap = _ap(FS_GCS_ENABLE=1, FS_THR_ENABLE=0)
    ap.set_mode(0.0, Mode.GUIDED)
    _run(ap, 0.0, 20.0)
    assert ap.mode == Mode.GUIDED  # never seen: never triggers
    ap.gcs_heartbeat(20.0, 254)  # not the GCS sysid
    _run(ap, 20.0, 40.0)
    assert ap.mode == Mode.GUIDED
    ap.gcs_heartbeat(40.0, 255)
    _run(ap, 40.0, 44.9)
    assert ap.mode == Mode.GUIDED
    _run(ap, 44.9, 47.0)  # FS_GCS_TIMEOUT 5 s + FS_TIMEOUT 1.5 s
    assert ap.mode == Mode.HOLD and "GCS Failsafe" in _texts(ap)


def test_failsafe_not_in_hold_unless_fs_options():
    ap = _ap()
    ap.rc_override(0.0, 255, [1500, IGN, 1700] + [IGN] * 5)
    ap.set_mode(0.0, Mode.HOLD)
    _run(ap, 0.0, 5.0)
    assert ap.mode == Mode.HOLD and not ap.failsafe_triggered


def test_body_frame_heading_is_relative_and_local_is_absolute():
    ap = _ap()
    nav = NavState(0.0, 0.0, 0.0, 5.0, math.pi / 2, 0.0)  # heading east
    ap.update(0.0, nav)
    ap.set_mode(0.0, Mode.GUIDED)
    assert ap.set_position_target_local_ned(0.0, FRAME_BODY_NED, 2535, 0, 0, 4.0, 0, math.pi / 4, 0) is None
    assert ap.guided_heading_rad == pytest.approx(3 * math.pi / 4)
    ap.set_position_target_local_ned(0.0, FRAME_LOCAL_NED, 2535, 0, 0, 4.0, 0, math.pi / 4, 0)
    assert ap.guided_heading_rad == pytest.approx(math.pi / 4)
    assert ap.guided_speed_mps == pytest.approx(4.0)
    # acceleration fields must be masked (ArduPilot: "set ACC_IGNORE in mask")
    assert ap.set_position_target_local_ned(0.0, FRAME_BODY_NED, 0, 0, 0, 4.0, 0, 0, 0) is not None
    # speeds are clipped to WP_SPEED
    ap.set_position_target_local_ned(0.0, FRAME_BODY_NED, 1511, 0, 0, 40.0, 0, 0, 0.1)
    assert ap.guided_speed_mps == pytest.approx(ap.p["WP_SPEED"])


def test_guided_position_target_goes_there_then_loiters():
    ap = _ap()
    ap.set_mode(0.0, Mode.GUIDED)
    assert ap.set_position_target_local_ned(0.0, FRAME_LOCAL_NED, 0b110111111000, 100.0, 0.0, 0, 0, 0, 0) is None
    ap.update(0.1, NavState(50.0, 0.0, 5.0, 0.0, 0.0, 0.0))
    assert ap.desired_speed_mps > 0 and ap.guided_sub == "wp"
    ap.update(0.2, NavState(95.0, 0.0, 5.0, 0.0, 0.0, 0.0))
    assert ap.guided_sub == "loiter" and ap.loiter_point == (100.0, 0.0)
    _run(ap, 5.0, 5.1)  # no 3 s timeout for position targets
    assert ap.guided_sub == "loiter"


def test_auto_mission_items_and_completion():
    ap = _ap()
    ap.set_mission([NavItem(0, 16, 0, 0), NavItem(1, 178, 0, 0, 0, 7.0, has_position=False),
                    NavItem(2, 16, 100, 0), NavItem(3, 16, 100, 100, param1=2.0)])
    assert ap.set_mode(0.0, Mode.AUTO)
    ap.update(0.02, NavState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert ap.mission_current == 2 and ap.auto_speed_mps == 7.0  # DO_CHANGE_SPEED executed on the way
    ap.update(0.04, NavState(95.0, 0.0, 7.0, 0.0, 0.0, 0.0))
    assert ap.mission_current == 3
    ap.update(0.06, NavState(100.0, 95.0, 0.0, 7.0, math.pi / 2, 0.0))
    assert ap.mission_state == "active" and ap.desired_speed_mps == 0.0  # waiting param1 = 2 s
    ap.update(2.1, NavState(100.0, 100.0, 0.0, 0.0, math.pi / 2, 0.0))
    assert ap.mission_state == "complete"
    reached = [e.seq for e in ap.pop_events() if isinstance(e, ItemReached)]
    assert reached == [2, 3]


def test_disarmed_outputs_neutral():
    ap = _ap()
    ap.arm(0.0, False)
    ap.set_mode(0.0, Mode.MANUAL)
    ap.rc_override(0.0, 255, [2000, IGN, 2000] + [IGN] * 5)
    out = ap.update(0.1, AT_REST)
    assert (out.throttle, out.steering) == (0.0, 0.0) and ap.servo_pwm() == (1500, 1500)
