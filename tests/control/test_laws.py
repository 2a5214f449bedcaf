"""Each control law against a hand-computed value (Paper B eqs. 15, 17, 19, 21; Paper E eqs. 15-19)."""

import math

import pytest

from companion.control.core import IntegratorState, Saturation
from companion.control.speed_course import CourseGains, SpeedCourseController
from companion.control.speed_yaw_rate import PIGains, RateReference, SpeedYawRateController
from companion.state import MotionReference
from tests.control.conftest import C0, D_R, D_U, M_R, M_U

GAINS = PIGains(kp_u=0.2, kp_r=0.5, ki_u=0.01, ki_r=0.1)
# x = (U, r) = (8, 0.05); x_d = (9, 0.1); x_dot_d = (0.3, 0.02); z = (2, -0.1); dt = 0.1
X, XD, XDOT_D, Z = (8.0, 0.05), (9.0, 0.1), (0.3, 0.02), IntegratorState(2.0, -0.1)
REF = RateReference(XD[0], XDOT_D[0], XD[1], XDOT_D[1])


def _step(model, law):
    c = SpeedYawRateController(model, law, GAINS)
    return c.step(Z, X[0], X[1], REF, 0.1)


def test_fb_eq15(model):
    s = _step(model, "FB")
    # -M Kp x~ - Ki z = -(0.2*0.2*(-1)) - 0.01*2 = 0.04 - 0.02 ; -(3*0.5*(-0.05)) - 0.1*(-0.1) = 0.075 + 0.01
    assert s.command.throttle == pytest.approx(0.02)
    assert s.command.rudder == pytest.approx(0.085)
    assert s.integrator.speed == pytest.approx(2.0 + 0.1 * (-1.0))
    assert s.integrator.second == pytest.approx(-0.1 + 0.1 * (-0.05))


def test_ff_eq17_uses_desired_state_in_damping(model):
    s = _step(model, "FF")
    # M x_dot_d + sigma(x_d): 0.2*0.3 + 0.02 + 0.05*9 ; 3*0.02 + 2*0.1
    assert s.command.throttle == pytest.approx(M_U * 0.3 + C0 + D_U * 9.0)  # 0.53
    assert s.command.rudder == pytest.approx(M_R * 0.02 + D_R * 0.1)  # 0.26
    assert s.integrator == Z  # no integral action


def test_ff_fb_eq19(model):
    s = _step(model, "FF-FB")
    assert s.command.throttle == pytest.approx(0.53 + 0.04 - 0.02)
    assert s.command.rudder == pytest.approx(0.26 + 0.075 + 0.01)


def test_fbl_eq21_uses_measured_state_in_damping(model):
    s = _step(model, "FBL")
    # sigma(x) = (0.02 + 0.05*8, 2*0.05) = (0.42, 0.1)
    assert s.command.throttle == pytest.approx(0.2 * 0.3 + 0.42 + 0.04 - 0.02)
    assert s.command.rudder == pytest.approx(3 * 0.02 + 0.1 + 0.075 + 0.01)


COURSE_GAINS = CourseGains(kp_u=0.6, kp_r=0.35, kp_chi=0.15, ki_u=0.01, ki_chi=0.015)
# chi = 3.0, chi_d = -3.0: wrapped error = 6 - 2 pi = -0.2832 (the short way round)
CREF = MotionReference(speed_mps=9.0, accel_mps2=0.3, course_rad=-3.0, course_rate_rps=0.1, course_accel_rps2=0.02)
CZ = IntegratorState(2.0, 0.5)


def test_ff_fb_c_eq15_with_wrapped_course_error(model):
    c = SpeedCourseController(model, "FF-FB-C", COURSE_GAINS)
    s = c.step(CZ, 8.0, 0.05, 3.0, CREF, 0.1)
    e_chi = 6.0 - 2 * math.pi
    ff = (M_U * 0.3 + C0 + D_U * 9.0, M_R * 0.02 + D_R * 0.1)
    p = (-M_U * 0.6 * (-1.0), -M_R * (0.35 * (-0.05) + 0.15 * e_chi))
    i = (-0.01 * 2.0, -0.015 * 0.5)
    assert s.terms.feedforward == pytest.approx(ff)
    assert s.terms.proportional == pytest.approx(p)
    assert s.command.throttle == pytest.approx(ff[0] + p[0] + i[0])
    assert s.command.rudder == pytest.approx(ff[1] + p[1] + i[1])
    # the course integrator integrates chi~ (eq. 16: zeta~_1 = [U~, chi~]), not r~
    assert s.integrator.second == pytest.approx(0.5 + 0.1 * e_chi)


def test_fb_c_eq19_is_ff_fb_c_without_feedforward(model):
    a = SpeedCourseController(model, "FF-FB-C", COURSE_GAINS).step(CZ, 8.0, 0.05, 3.0, CREF, 0.1)
    b = SpeedCourseController(model, "FB-C", COURSE_GAINS).step(CZ, 8.0, 0.05, 3.0, CREF, 0.1)
    assert b.command.throttle == pytest.approx(a.command.throttle - a.terms.feedforward[0])
    assert b.command.rudder == pytest.approx(a.command.rudder - a.terms.feedforward[1])
    assert b.terms.feedforward == (0.0, 0.0)


def test_saturation_on_feedforward_and_integral_but_not_proportional(model):
    gains = PIGains(kp_u=10.0, kp_r=0.0, ki_u=0.5, ki_r=0.0)
    sat = Saturation(integral_throttle_max=0.3)
    c = SpeedYawRateController(model, "FF-FB", gains, sat)
    ref = RateReference(30.0, 5.0, 0.0, 0.0)  # FF = 0.2*5 + 0.02 + 0.05*30 = 2.52 -> clipped to 1
    s = c.step(IntegratorState(-10.0, 0.0), 29.0, 0.0, ref, 0.1)
    assert s.terms.feedforward[0] == 1.0
    assert s.terms.integral[0] == pytest.approx(0.3)  # -0.5 * -10 = 5 -> clipped to 0.3
    assert s.terms.proportional[0] == pytest.approx(-0.2 * 10.0 * (-1.0))  # 2.0, not clipped
    assert s.terms.unclipped[0] == pytest.approx(1.0 + 2.0 + 0.3)
    assert s.command.throttle == 1.0
    # anti-windup: command saturated high and the error asks for more -> integrator frozen
    # (and clamped to |Ki z| <= 0.3, i.e. z >= -0.6)
    assert s.integrator.speed == pytest.approx(-0.6)


def test_integrator_unwinds_when_error_reverses(model):
    c = SpeedYawRateController(model, "FB", PIGains(0.0, 0.0, 0.5, 0.0))
    s = c.step(IntegratorState(-1.0, 0.0), 10.0, 0.0, RateReference(9.0, 0.0, 0.0, 0.0), 0.1)
    assert s.integrator.speed == pytest.approx(-1.0 + 0.1 * 1.0)


def test_bad_input_is_an_error(model):
    c = SpeedCourseController(model, "FF-FB-C", COURSE_GAINS)
    with pytest.raises(ValueError, match="not finite"):
        c.step(CZ, float("nan"), 0.0, 0.0, CREF, 0.1)
    with pytest.raises(ValueError, match="unknown"):
        SpeedCourseController(model, "PID", COURSE_GAINS)
    with pytest.raises(ValueError, match="dt_s"):
        c.step(CZ, 8.0, 0.0, 0.0, CREF, 0.0)
