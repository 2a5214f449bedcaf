"""Closed-loop error dynamics on the 2DOF model itself (Paper B eqs. 16, 18, 20, 22; Paper E eq. 15).

Plant: M x_dot + sigma(x) = tau + b (eq. 14), integrated with the controller at dt = 0.01 s.
With the linear test model sigma_U = c0 + d U, m_U = m, the derived dynamics are exact:
FBL (eq. 22, K_i = 0, b = 0): U~ decays at rate K_p; FF-FB (eq. 20): at K_p + d/m;
FF (eq. 18): at d/m, with a steady offset b/d under a bias b.
"""

import math

import numpy as np
import pytest

from companion.control.core import IntegratorState
from companion.control.speed_course import CourseGains, SpeedCourseController
from companion.control.speed_yaw_rate import PIGains, RateReference, SpeedYawRateController
from companion.geo import wrap_pi
from companion.state import MotionReference
from tests.control.conftest import D_R, D_U, M_R, M_U, linear_model

DT = 0.01


def simulate(controller, x0, ref, t_end, bias=(0.0, 0.0), model=None, dt=DT):
    """Closed loop of a speed/yaw-rate law on the model with bias b; returns times and states."""
    model = model or controller.terms.model
    x = np.array(x0, float)
    z = IntegratorState()
    n = int(round(t_end / dt))
    xs = np.empty((n + 1, 2))
    xs[0] = x
    for k in range(n):
        s = controller.step(z, x[0], x[1], ref, dt)
        z = s.integrator
        tau = np.array([s.command.throttle, s.command.rudder]) + bias
        x = x + dt * model.acceleration(x, tau)
        xs[k + 1] = x
    return np.arange(n + 1) * dt, xs


def decay_rate(t, err):
    """Fitted exponential rate of |err| over the first part of the transient."""
    mask = (np.abs(err) > 1e-3 * abs(err[0]))
    return -np.polyfit(t[mask], np.log(np.abs(err[mask])), 1)[0]


REF = RateReference(10.0, 0.0, 0.1, 0.0)
X0 = (8.0, 0.05)


def test_fbl_without_bias_converges_at_rate_kp():
    c = SpeedYawRateController(linear_model(), "FBL", PIGains(kp_u=0.3, kp_r=0.8, ki_u=0.0, ki_r=0.0))
    t, xs = simulate(c, X0, REF, 20.0)
    assert decay_rate(t, xs[:, 0] - 10.0) == pytest.approx(0.3, rel=0.02)
    assert decay_rate(t[:1000], xs[:1000, 1] - 0.1) == pytest.approx(0.8, rel=0.02)


def test_ff_fb_exact_model_converges_at_rate_kp_plus_damping():
    c = SpeedYawRateController(linear_model(), "FF-FB", PIGains(kp_u=0.3, kp_r=0.8, ki_u=0.0, ki_r=0.0))
    t, xs = simulate(c, X0, REF, 20.0)
    # eq. (20): e_dot = -K_p e + M^-1 (sigma(x_d) - sigma(x)) = -(K_p + d/m) e for linear sigma
    assert decay_rate(t, xs[:, 0] - 10.0) == pytest.approx(0.3 + D_U / M_U, rel=0.02)
    assert decay_rate(t[:500], xs[:500, 1] - 0.1) == pytest.approx(0.8 + D_R / M_R, rel=0.02)


def test_ff_with_bias_has_the_predicted_offset():
    b = (0.03, -0.02)
    c = SpeedYawRateController(linear_model(), "FF", PIGains())
    t, xs = simulate(c, X0, REF, 40.0, bias=b, dt=0.02)
    # eq. (18): equilibrium x = sigma^-1(sigma(x_d) + b) = x_d + b / d
    assert xs[-1, 0] == pytest.approx(10.0 + b[0] / D_U, abs=1e-3)
    assert xs[-1, 1] == pytest.approx(0.1 + b[1] / D_R, abs=1e-4)
    assert decay_rate(t[:500], xs[:500, 0] - xs[-1, 0]) == pytest.approx(D_U / M_U, rel=0.02)


@pytest.mark.parametrize("law", ["FF-FB", "FB", "FBL"])
def test_integral_action_removes_the_bias_offset(law):
    b = (0.03, -0.02)
    c = SpeedYawRateController(linear_model(), law, PIGains(kp_u=0.3, kp_r=0.8, ki_u=0.05, ki_r=0.5))
    t, xs = simulate(c, X0, REF, 120.0, bias=b, dt=0.05)
    assert xs[-1, 0] == pytest.approx(10.0, abs=5e-3)
    assert xs[-1, 1] == pytest.approx(0.1, abs=5e-4)


def test_fb_cannot_track_a_ramp_without_error_but_ff_fb_can():
    """eq. (16): with x_dot_d != 0 the FB law lags; eq. (20): FF-FB tracks it (exact model)."""
    model = linear_model()
    errs = {}
    for law in ("FB", "FF-FB"):
        c = SpeedYawRateController(model, law, PIGains(kp_u=0.3, kp_r=0.8, ki_u=0.01, ki_r=0.1))
        x, z = np.array([5.0, 0.0]), IntegratorState()
        for k in range(2000):  # U_d = 5 + 0.2 t
            ref = RateReference(5.0 + 0.2 * k * DT, 0.2, 0.0, 0.0)
            s = c.step(z, x[0], x[1], ref, DT)
            z = s.integrator
            x = x + DT * model.acceleration(x, [s.command.throttle, s.command.rudder])
        errs[law] = abs(x[0] - (5.0 + 0.2 * 2000 * DT))
    assert errs["FF-FB"] < 1e-3
    assert errs["FB"] > 0.1


def test_ff_fb_c_holds_course_and_speed_on_the_model():
    """FF-FB-C on the model plus course kinematics chi_dot = r (constant sideslip) with a bias."""
    model = linear_model()
    c = SpeedCourseController(model, "FF-FB-C", CourseGains())
    ref = MotionReference(10.0, 0.0, math.radians(170.0), 0.0, 0.0)
    x, chi, z = np.array([8.0, 0.0]), math.radians(-170.0), IntegratorState()
    dt = 0.05
    for _ in range(int(150 / dt)):
        s = c.step(z, x[0], x[1], chi, ref, dt)
        z = s.integrator
        x = x + dt * model.acceleration(x, np.array([s.command.throttle, s.command.rudder]) + (0.02, 0.01))
        chi = wrap_pi(chi + dt * x[1])
    assert x[0] == pytest.approx(10.0, abs=1e-2)
    assert wrap_pi(chi - ref.course_rad) == pytest.approx(0.0, abs=2e-3)
