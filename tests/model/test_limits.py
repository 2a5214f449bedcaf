"""Acceleration limits from the state and actuator rate limits (Paper F eqs. 7-8)."""

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.model import load_vessel_model
from companion.model.limits import acceleration_limits, reachable_inputs

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")


def test_reachable_inputs_are_saturated_eq8():
    low, high = reachable_inputs([[0.5, 0.0], [0.95, -0.9]], 1.0, [0.5, 1.0])
    np.testing.assert_allclose(high, [[1.0, 1.0], [1.0, 0.1]])
    np.testing.assert_allclose(low, [[0.0, -1.0], [0.45, -1.0]])
    with pytest.raises(ValueError):
        reachable_inputs([0.5, 0.0], 0.0, [0.5, 1.0])


def test_limits_bracket_zero_at_steady_state_and_match_eq7():
    x0 = np.array([[8.0, 0.0], [12.0, 0.05], [4.0, -0.1]])
    tau0 = MODEL.damping(x0)  # steady state: x_dot = 0 with tau0
    lim = acceleration_limits(MODEL, x0, tau0, ramp_time_s=0.5)
    assert np.all(lim.x_dot_min <= 1e-12) and np.all(lim.x_dot_max >= -1e-12)
    rates = np.array([MODEL.params.actuators.throttle_rate_per_s, MODEL.params.actuators.rudder_rate_per_s])
    high = np.clip(tau0 + 0.5 * rates, [0, -1], [1, 1])
    np.testing.assert_allclose(lim.x_dot_max, (high - MODEL.damping(x0)) / MODEL.inertia(x0))
    assert lim.x_dot_max.shape == (3, 2)


def test_longer_ramp_widens_the_window_until_saturation():
    x0, tau0 = np.array([10.0, 0.0]), MODEL.damping(np.array([10.0, 0.0]))
    short = acceleration_limits(MODEL, x0, tau0, 0.2)
    long = acceleration_limits(MODEL, x0, tau0, 2.0)
    huge = acceleration_limits(MODEL, x0, tau0, 100.0)
    assert np.all(long.x_dot_max >= short.x_dot_max) and np.all(long.x_dot_min <= short.x_dot_min)
    # saturated: tau reaches [1, 1] and [0, -1]
    np.testing.assert_allclose(huge.tau_high, [1.0, 1.0])
    np.testing.assert_allclose(huge.tau_low, [0.0, -1.0])
