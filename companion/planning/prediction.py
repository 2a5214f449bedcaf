"""Feedback-corrected prediction (Paper F eqs. 16-20).

The closed-loop speed and course errors follow first-order models (eq. 16),
so the predicted speed/course is the desired one plus the initial error
decaying with the time constants (eq. 17); positions follow from the
kinematics (eq. 19), integrated with the trapezoidal rule.
"""

from __future__ import annotations

import numpy as np

from companion.geo import wrap_pi


def predicted_velocity(t_rel, u_d, chi_d, speed_error0, course_error0, speed_tc_s: float, course_tc_s: float):
    """Eq. (17): U_bar = U~0 exp(-t/T_U~) + U_d, chi_bar = chi~0 exp(-t/T_chi~) + chi_d.

    ``t_rel`` (M,) time since the prediction start; ``u_d``, ``chi_d`` (..., M).
    """
    t_rel = np.asarray(t_rel, dtype=float)
    return (u_d + speed_error0 * np.exp(-t_rel / speed_tc_s),
            chi_d + course_error0 * np.exp(-t_rel / course_tc_s))


def initial_errors(speed_mps: float, course_rad: float, u_d0: float, chi_d0: float):
    """U~0 = U0 - U_d0 and chi~0 = wrap(chi0 - chi_d0) (eq. 17)."""
    return speed_mps - u_d0, wrap_pi(course_rad - chi_d0)


def integrate_positions(north0, east0, speed, course, dt_s: float):
    """Eq. (19) on a uniform grid: positions (..., M) from speed/course (..., M) sampled at
    t = 0, dt, ..., starting at (north0, east0) (broadcast to (...,))."""
    out = []
    for v in (speed * np.cos(course), speed * np.sin(course)):
        d = np.empty(v.shape)
        d[..., 0] = 0.0
        np.cumsum(0.5 * (v[..., 1:] + v[..., :-1]), -1, out=d[..., 1:])  # in place: the same running sums
        out.append(d)
    return np.asarray(north0)[..., None] + dt_s * out[0], np.asarray(east0)[..., None] + dt_s * out[1]
