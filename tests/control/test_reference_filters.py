"""Reference filters: linear response as derived, acceleration limits, smoothness, course wrapping."""

import math

import numpy as np
import pytest

from companion.control.reference_filters import (
    CourseFilter,
    CourseFilterState,
    ReferenceFilterConfig,
    SecondOrderFilter,
    SecondOrderState,
    SpeedFilterBank,
)


def run_second(f, x0, sp, t_end, dt=0.1):
    s = SecondOrderState(x0)
    out = [(s.value, s.rate)]
    for _ in range(int(round(t_end / dt))):
        s = f.step(s, sp, dt)
        out.append((s.value, s.rate))
    return np.array(out)


def test_small_step_matches_critically_damped_response():
    f = SecondOrderFilter(0.4, 1.0, -0.75, 0.75, substep_s=0.001)
    y = run_second(f, 0.0, 0.5, 20.0)
    t = np.arange(len(y)) * 0.1
    analytic = 0.5 * (1 - (1 + 0.4 * t) * np.exp(-0.4 * t))
    assert np.max(np.abs(y[:, 0] - analytic)) < 2e-3


def test_speed_filter_respects_paper_b_acceleration_limit_and_is_c1():
    bank = SpeedFilterBank.from_config(ReferenceFilterConfig())
    y = run_second(bank.speed, 2.0, 16.0, 60.0)  # big step: limited at 0.75 m/s^2
    accel = np.diff(y[:, 1]) / 0.1
    assert np.max(np.abs(accel)) <= 0.75 + 1e-9
    assert np.max(accel) == pytest.approx(0.75)  # the limit is active
    assert np.max(np.abs(np.diff(y[:, 1]))) <= 0.075 + 1e-9  # U_dot_d continuous: bounded jumps
    assert y[-1, 0] == pytest.approx(16.0, abs=0.05)
    assert np.max(y[:, 0]) < 16.0 + 1e-6  # no overshoot


def test_yaw_rate_filter_limit():
    bank = SpeedFilterBank.from_config(ReferenceFilterConfig())
    y = run_second(bank.yaw_rate, 0.2, -0.2, 20.0)
    assert np.min(np.diff(y[:, 1]) / 0.1) >= -0.1 - 1e-9
    assert np.min(np.diff(y[:, 1]) / 0.1) == pytest.approx(-0.1)
    assert y[-1, 0] == pytest.approx(-0.2, abs=1e-3)


def run_course(f, chi0, sp, t_end, dt=0.1):
    s = CourseFilterState(chi0)
    out = [(s.course_rad, s.rate_rps, s.accel_rps2)]
    for _ in range(int(round(t_end / dt))):
        s = f.step(s, sp, dt)
        out.append((s.course_rad, s.rate_rps, s.accel_rps2))
    return np.array(out)


def test_course_filter_small_step_is_third_order_binomial():
    f = CourseFilter(0.5, 1.0, 1.0, substep_s=0.001)
    y = run_course(f, 0.0, 0.05, 30.0)
    wt = 0.5 * np.arange(len(y)) * 0.1
    analytic = 0.05 * (1 - np.exp(-wt) * (1 + wt + wt**2 / 2))
    assert np.max(np.abs(y[:, 0] - analytic)) < 2e-4


def test_course_filter_limits_and_c2():
    c = ReferenceFilterConfig()
    f = SpeedFilterBank.from_config(c).course
    y = run_course(f, 0.0, math.radians(120.0), 60.0)
    assert np.max(np.abs(y[:, 2])) <= c.course_accel_max_rps2 + 1e-9
    assert np.max(np.abs(y[:, 1])) <= c.course_rate_max_rps * 1.05  # small overshoot of the rate loop only
    # C^2: chi_ddot_d is a continuous state -- its per-step change is bounded by jerk * dt
    assert np.max(np.abs(np.diff(y[:, 2]))) < 0.05
    # consistency: chi_dot_d is the derivative of chi_d, chi_ddot_d that of chi_dot_d
    assert np.allclose(np.diff(np.unwrap(y[:, 0])) / 0.1, (y[1:, 1] + y[:-1, 1]) / 2, atol=5e-3)
    assert y[-1, 0] == pytest.approx(math.radians(120.0), abs=1e-3)


def test_course_wraps_and_turns_the_short_way():
    f = SpeedFilterBank.from_config(ReferenceFilterConfig()).course
    y = run_course(f, math.radians(170.0), math.radians(-170.0), 60.0)
    assert np.all(y[:, 1] >= -1e-12)  # turns to starboard through 180 deg (20 deg, not 340)
    assert np.all((y[:, 0] >= -math.pi) & (y[:, 0] < math.pi))
    assert y[-1, 0] == pytest.approx(math.radians(-170.0), abs=1e-3)


def test_bad_filter_input():
    f = SecondOrderFilter(0.4, 1.0, -0.75, 0.75)
    with pytest.raises(ValueError):
        f.step(SecondOrderState(0.0), float("nan"), 0.1)
    with pytest.raises(ValueError):
        f.step(SecondOrderState(0.0), 1.0, -0.1)
    with pytest.raises(ValueError):
        CourseFilter(0.5, 0.1, 0.1, substep_s=1.0)
