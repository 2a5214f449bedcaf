"""Performance metrics of Paper B eqs. (25)-(30) and Paper E eqs. (21)-(26),
computed from a logged run (arrays sampled at the controller period).

e_bar(t) = || [U_bar - U_bar_d, y_bar - y_bar_d] ||_2 where y is the yaw rate
(Paper B) or the course (Paper E, error wrapped to [-pi, pi)); each signal is
normalised by the span of the expected operating space (MetricsConfig).
tau_bar = ||tau||_2.

* IAE  = int e_bar dt,  ISE = int e_bar^2 dt
* IADC = int |d tau_bar / dt| dt (the total variation of tau_bar)
* IAE-ADC = IAE * IADC,  IAEW = IAE * int P dt
* P = U |n| n (Paper B eq. 30) with propeller speed n taken proportional to
  the throttle tau_m (the papers log no rpm), or P = tau_m (Paper E).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from companion.control.config import MetricsConfig
from companion.geo import wrap_pi

PowerModel = Literal["U|n|n", "tau_m"]


@dataclass(frozen=True)
class Metrics:
    """Final values of the metrics of one run."""

    iae: float
    ise: float
    iadc: float
    iae_adc: float
    iaew: float
    energy: float  # int P dt, in the units of the power model

    def as_dict(self) -> dict[str, float]:
        return {"IAE": self.iae, "ISE": self.ise, "IADC": self.iadc, "IAE-ADC": self.iae_adc, "IAEW": self.iaew}


def _integral(time_s: np.ndarray, y: np.ndarray) -> float:
    return float(np.trapezoid(y, time_s)) if len(time_s) > 1 else 0.0


def normalised_error(speed, speed_d, second, second_d, *, course: bool, cfg: MetricsConfig | None = None) -> np.ndarray:
    """e_bar of Paper B eq. (25) (second = yaw rate) or Paper E eq. (21) (second = course)."""
    cfg = cfg or MetricsConfig()
    du = (np.asarray(speed, float) - np.asarray(speed_d, float)) / cfg.speed_span_mps
    if course:
        dy = wrap_pi(np.asarray(second, float) - np.asarray(second_d, float)) / cfg.course_span_rad
    else:
        dy = (np.asarray(second, float) - np.asarray(second_d, float)) / cfg.yaw_rate_span_rps
    return np.hypot(du, dy)


def compute_metrics(time_s, error, throttle, rudder, speed, *, power: PowerModel) -> Metrics:
    """IAE, ISE, IADC, IAE-ADC, IAEW of one run from the normalised error ``error`` (e_bar)."""
    t = np.asarray(time_s, float)
    e = np.asarray(error, float)
    tau_m = np.asarray(throttle, float)
    tau_d = np.asarray(rudder, float)
    u = np.asarray(speed, float)
    n = len(t)
    if not (len(e) == len(tau_m) == len(tau_d) == len(u) == n):
        raise ValueError("all logged signals must have the same length")
    if n > 1 and np.any(np.diff(t) <= 0):
        raise ValueError("time must be strictly increasing")
    if not (np.all(np.isfinite(e)) and np.all(np.isfinite(tau_m)) and np.all(np.isfinite(tau_d))):
        raise ValueError("logged signals contain non-finite values")
    if power == "U|n|n":
        p = u * np.abs(tau_m) * tau_m
    elif power == "tau_m":
        p = tau_m
    else:
        raise ValueError(f"unknown power model {power!r}")
    iae = _integral(t, np.abs(e))
    ise = _integral(t, e * e)
    iadc = float(np.sum(np.abs(np.diff(np.hypot(tau_m, tau_d)))))
    energy = _integral(t, p)
    return Metrics(iae, ise, iadc, iae * iadc, iae * energy, energy)


def normalise_table(values: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """Paper B Table 4 style: each metric scaled so the worst run of the test is 100."""
    if not values:
        return {}
    names = list(next(iter(values.values())))
    worst = {k: max(abs(run[k]) for run in values.values()) for k in names}
    return {label: {k: (100.0 * run[k] / worst[k] if worst[k] > 0 else 0.0) for k in names}
            for label, run in values.items()}
