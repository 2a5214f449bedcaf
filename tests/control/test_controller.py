"""The VesselController facade and its config: paper defaults, setpoint vs ready trajectory."""

import math

import pytest

from companion.config import ConfigError, from_mapping
from companion.control import ControlConfig, Setpoint, VesselController, load_control_config
from companion.state import MotionReference, VesselState
from tests.control.conftest import linear_model

VESSEL = VesselState(0.0, 0.0, 0.0, 8.0, 0.2, 0.15, 0.0)


def test_shipped_config_is_the_papers_defaults():
    cfg = load_control_config()
    assert cfg == ControlConfig()
    assert (cfg.speed_course.kp_u, cfg.speed_course.kp_r, cfg.speed_course.kp_chi) == (0.6, 0.35, 0.15)
    assert (cfg.speed_course.ki_u, cfg.speed_course.ki_chi) == (0.01, 0.015)  # Paper E eq. 20
    assert cfg.speed_yaw_rate.for_law("FF-FB", "slight").ki_u == 0.0067  # Paper B Table 3
    assert cfg.reference_filter.speed_omega_rps == 0.4 and cfg.reference_filter.yaw_accel_max_rps2 == 0.1
    assert cfg.law == "FF-FB-C" and cfg.vessel_path().exists()
    with pytest.raises(ConfigError, match="did you mean 'kp_chi'"):
        from_mapping(ControlConfig, {"speed_course": {"kp_chj": 0.1}})
    with pytest.raises(ConfigError, match="law"):
        from_mapping(ControlConfig, {"law": "PID"})


def test_setpoint_goes_through_the_filters_and_reference_is_used_as_given():
    ctrl = VesselController(linear_model())
    s0 = ctrl.initial_state(VESSEL)
    out = ctrl.step_setpoint(s0, VESSEL, Setpoint(12.0, course_rad=1.0), 0.1)
    assert out.reference.speed_mps == pytest.approx(8.0 + 0.5 * 0.1 * 0.1 * 0.75, abs=0.01)  # rate-limited start
    assert 0.0 < out.reference.accel_mps2 <= 0.75 * 0.1 + 1e-9
    assert out.reference.course_rad == pytest.approx(0.2, abs=1e-3)
    ref = MotionReference(10.0, 0.3, 0.5, 0.05, 0.01)
    out2 = ctrl.step_reference(out.state, VESSEL, ref, 0.1)
    assert out2.reference == ref
    # bumpless: the filter states now sit on the given reference
    assert out2.state.speed.value == 10.0 and out2.state.course.course_rad == 0.5
    assert out2.state.integrator.speed == pytest.approx(out.state.integrator.speed + 0.1 * (8.0 - 10.0))


def test_yaw_rate_setpoint_only_for_yaw_rate_laws():
    with pytest.raises(ValueError, match="course setpoint"):
        VesselController(linear_model()).step_setpoint(
            VesselController(linear_model()).initial_state(VESSEL), VESSEL, Setpoint(8.0, yaw_rate_rps=0.1), 0.1)
    ctrl = VesselController(linear_model(), law="FF-FB", sea_state="calm")
    out = ctrl.step_setpoint(ctrl.initial_state(VESSEL), VESSEL, Setpoint(8.0, yaw_rate_rps=0.1), 0.1)
    assert out.reference.course_rate_rps == pytest.approx(0.1 * 0.1 * 0.1 / 2, abs=1e-3)  # r_d from the r filter
    with pytest.raises(ValueError, match="exactly one"):
        Setpoint(8.0, course_rad=math.pi, yaw_rate_rps=0.1)
