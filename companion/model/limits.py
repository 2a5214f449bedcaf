"""Acceleration limits from the current state and the actuator rate limits (Paper F eqs. 7-8).

Given the current velocity X_0 = [U, r] and input tau_0 = [tau_m, tau_delta],
the inputs reachable within the ramp time T_ramp are (eq. 8)

    tau_max = sat(tau_0 + T_ramp tau_dot_max, tau_min, tau_max)
    tau_min = sat(tau_0 + T_ramp tau_dot_min, tau_min, tau_max)

and the accelerations they give at X_0 are (eq. 7)

    X_dot_max = M(X_0)^-1 (tau_max - sigma(X_0)),  X_dot_min = M(X_0)^-1 (tau_min - sigma(X_0)).

Vectorised over any leading shape of ``x0``/``tau0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from companion.model.vessel_model import VesselModel

#: Magnitude limits of the normalised inputs [tau_m, tau_delta] (Paper B Sec. 2).
TAU_MIN = np.array([0.0, -1.0])
TAU_MAX = np.array([1.0, 1.0])


@dataclass(frozen=True)
class AccelerationLimits:
    """The box A_d of Paper F eq. (10): accelerations in [x_dot_min, x_dot_max], with the inputs giving them."""

    x_dot_min: np.ndarray  # (..., 2) [U_dot_min, r_dot_min]
    x_dot_max: np.ndarray  # (..., 2) [U_dot_max, r_dot_max]
    tau_low: np.ndarray  # (..., 2) the eq. 8 tau_min
    tau_high: np.ndarray  # (..., 2) the eq. 8 tau_max


def reachable_inputs(tau0, ramp_time_s: float, rate_max, rate_min=None, tau_min=TAU_MIN, tau_max=TAU_MAX):
    """Eq. (8): the saturated inputs reachable from ``tau0`` within ``ramp_time_s``.

    ``rate_max`` (and ``rate_min``, default ``-rate_max``) are the input rates per second.
    Returns ``(tau_low, tau_high)``.
    """
    if ramp_time_s <= 0:
        raise ValueError(f"ramp time must be positive, got {ramp_time_s}")
    tau0 = np.asarray(tau0, dtype=float)
    rate_max = np.asarray(rate_max, dtype=float)
    rate_min = -rate_max if rate_min is None else np.asarray(rate_min, dtype=float)
    if np.any(rate_max < 0) or np.any(rate_min > 0):
        raise ValueError("rate_max must be >= 0 and rate_min <= 0")
    high = np.clip(tau0 + ramp_time_s * rate_max, tau_min, tau_max)
    low = np.clip(tau0 + ramp_time_s * rate_min, tau_min, tau_max)
    return low, high


def acceleration_limits(model: VesselModel, x0, tau0, ramp_time_s: float, rate_max=None, rate_min=None,
                        tau_min=TAU_MIN, tau_max=TAU_MAX) -> AccelerationLimits:
    """Eqs. (7)-(8): the acceleration box reachable from state ``x0`` with current input ``tau0``.

    ``rate_max`` defaults to the vessel file's actuator rate limits
    ([throttle_rate_per_s, rudder_rate_per_s]).
    """
    if rate_max is None:
        act = model.params.actuators
        rate_max = np.array([act.throttle_rate_per_s, act.rudder_rate_per_s])
    x0 = np.asarray(x0, dtype=float)
    low, high = reachable_inputs(tau0, ramp_time_s, rate_max, rate_min, tau_min, tau_max)
    low, high = np.broadcast_arrays(low, high, x0)[:2]
    sigma = model.damping(x0)
    m = model.inertia(x0)
    return AccelerationLimits((low - sigma) / m, (high - sigma) / m, np.array(low), np.array(high))
