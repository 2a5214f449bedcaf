"""Motion primitives (Paper F eqs. 7-14) and guidance samples (eq. 24, Paper I Sec. 5)."""

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.guidance import DesiredTrajectory, LosGains, desired_accelerations, los_guidance
from companion.planning.motion_primitives import (
    acceleration_limits,
    acceleration_samples,
    course_primitive,
    speed_primitive,
    steady_state_input,
)

T = np.linspace(0.0, 20.0, 20001)


@pytest.mark.parametrize("rdot", [0.3, -0.12, 0.05])
def test_course_primitive_ends_at_stated_course_with_zero_yaw_rate(rdot):
    acc, r, dchi = course_primitive(T, np.array([rdot]), 5.0, 1.0)
    assert r[0, -1] == pytest.approx(0.0, abs=1e-12)  # eq. 13 integrates to zero
    assert dchi[0, -1] == pytest.approx(rdot * 1.0 * (5.0 - 2.0), rel=1e-12)  # eq. 24 inverted
    # analytic integrals agree with numerical integration of the acceleration profile
    r_num = np.concatenate([[0], np.cumsum((acc[0, 1:] + acc[0, :-1]) / 2 * np.diff(T))])
    assert np.max(np.abs(r_num - r[0])) < 1e-6
    chi_num = np.concatenate([[0], np.cumsum((r[0, 1:] + r[0, :-1]) / 2 * np.diff(T))])
    assert np.max(np.abs(chi_num - dchi[0])) < 1e-6
    # peak yaw rate rdot * T_ramp held between the ramps
    assert np.max(np.abs(r)) == pytest.approx(abs(rdot), rel=1e-3)
    assert np.all(acc[0, T >= 5.0] == 0)


def test_speed_primitive_ends_at_stated_speed():
    acc, du = speed_primitive(T, np.array([0.8, -0.4]), 5.0, 1.0)
    assert du[:, -1] == pytest.approx([0.8 * 4.0, -0.4 * 4.0])
    assert np.all(acc[:, T >= 5.0] == 0)
    assert np.all(np.abs(np.diff(acc, axis=1)) < 0.8 * 1e-3 + 1e-9)  # continuous acceleration


def test_acceleration_limits_follow_model_and_rate_limits():
    model = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
    tau0 = steady_state_input(model, 8.0, 0.0)
    lim = acceleration_limits(model, 8.0, 0.0, tau0, 1.0)
    # eq. 7-8: throttle +/- 0.5 in one ramp second, rudder to the +/-1 stop
    x = np.array([8.0, 0.0])
    hi = model.acceleration(x, [tau0[0] + 0.5, 1.0])
    assert lim.udot_max == pytest.approx(hi[0])
    assert lim.rdot_max == pytest.approx(hi[1])
    assert lim.udot_min < 0 < lim.udot_max and lim.rdot_min < 0 < lim.rdot_max


def test_zero_fix_keeps_zero_and_adds_desired_sample():
    # asymmetric window: the uniform samples miss zero
    s, v = acceleration_samples(np.array([-1.0]), np.array([4.0]), 5, desired=np.array([0.7]), mode="separate")
    assert 0.0 in s[0] and s[0, -1] == 0.7 and v[0].all() and s.shape == (1, 6)
    s, v = acceleration_samples(np.array([-1.0]), np.array([4.0]), 5, desired=np.array([5.0]), mode="separate")
    assert not v[0, -1]  # infeasible desired acceleration is not a sample
    s, _ = acceleration_samples(np.array([-1.0]), np.array([4.0]), 5, desired=np.array([0.7]), mode="replace")
    assert 0.7 in s[0] and 0.0 not in s[0]  # Paper F: nearest sample replaced, zero missing


@pytest.mark.parametrize("course_off_deg", [0.0, 30.0, 60.0, 88.0, 92.0, 120.0])
def test_los_speed_stays_near_trajectory_speed_when_course_is_off_the_path(course_off_deg):
    """The avoidance case: 150 m to starboard of the path and 40 m behind the particle with the
    course far off the path course. Eq. 23 with the vessel course asked up to 17.5 m/s for a 6 m/s
    trajectory; with chi_d,LOS the reference is the bound U_t - gamma_s s times sqrt(1 + (e/Delta)^2)."""
    traj = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 6.0)
    north, east = 6.0 * 100.0 - 40.0, 150.0
    course = np.radians(course_off_deg)
    _, u = los_guidance(traj, 100.0, north, east, course, LosGains())
    bound = (6.0 + 0.005 * 40.0) * np.sqrt(1 + (150.0 / 500.0) ** 2)
    assert u == pytest.approx(bound)
    assert u < 6.5  # vs. the 6 m/s mission speed
    _, u_paper = los_guidance(traj, 100.0, north, east, course, LosGains(speed_course="vessel"))
    if 60.0 <= course_off_deg <= 88.0:
        assert u_paper > 12.0  # the spike the literal law gives (the demo's 11 m/s, the fjord's 14)


def test_los_speed_course_mode_is_checked():
    with pytest.raises(ValueError, match="speed_course"):
        LosGains(speed_course="ground")


def test_los_desired_acceleration_converges_to_path():
    traj = DesiredTrajectory.from_waypoints([(0, 0), (1000, 0)], 5.0)
    chi, u = los_guidance(traj, 10.0, 50.0, 100.0, 0.0, LosGains())
    assert -np.pi / 2 < chi < 0  # right of the path: steer to port
    assert chi == pytest.approx(np.arctan(-100 / 500))
    # at the particle: trajectory speed, along the path once on the LOS course (eq. 22)
    assert u * np.cos(chi) == pytest.approx(5.0 - 0.005 * 0.0)
    udot, rdot = desired_accelerations(u, chi, 4.0, 0.0, 5.0, 5.0, 1.0)
    _, du = speed_primitive(np.array([5.0]), udot, 5.0, 1.0)
    _, _, dchi = course_primitive(np.array([5.0]), rdot, 5.0, 1.0)
    assert 4.0 + du[0] == pytest.approx(u) and dchi[0] == pytest.approx(chi)
