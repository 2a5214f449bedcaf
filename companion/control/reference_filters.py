"""Reference filters that turn (possibly discontinuous) setpoints into smooth
references with the derivatives the controllers need.

* :class:`SecondOrderFilter` -- Paper B eqs. (23)-(24): a critically damped
  second-order filter per channel, x_d'' = Omega^2 (x_sp - x_d) - 2 Delta Omega x_d',
  with x_d'' clipped to the acceleration limits. Used for speed U_d (Omega 0.4,
  +-0.75 m/s^2) and yaw rate r_d (Omega 1, +-0.1 rad/s^2); x_d is C^1.
* :class:`CourseFilter` -- the third-order course filter of Paper E Sec. 4
  (chi_d is C^2), in cascade form so that the course rate and acceleration
  can be limited: the linear part is omega^3 / (s + omega)^3 on the wrapped
  course error. Course is wrapped to [-pi, pi) and always turns the short way.

The filters are pure: the state is an explicit frozen dataclass, ``dt_s`` is
passed in, nothing reads a clock. Integration is explicit Euler on fixed
sub-steps no longer than ``substep_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config import param
from companion.geo import wrap_pi


@dataclass(frozen=True)
class ReferenceFilterConfig:
    """Filter tuning. Speed/yaw rate: Paper B Sec. 5.1. Course: Paper E is silent (see docs/control.md)."""

    speed_omega_rps: float = param(0.4, min=1e-3, max=10.0, doc="Omega_U, Paper B Sec. 5.1")
    speed_zeta: float = param(1.0, min=0.1, max=5.0, doc="Delta_U (critically damped)")
    speed_accel_min_mps2: float = param(-0.75, min=-10.0, max=0.0, doc="U_dot_d min, eq. 24")
    speed_accel_max_mps2: float = param(0.75, min=0.0, max=10.0, doc="U_dot_d max, eq. 24")
    yaw_rate_omega_rps: float = param(1.0, min=1e-3, max=10.0, doc="Omega_r, Paper B Sec. 5.1")
    yaw_rate_zeta: float = param(1.0, min=0.1, max=5.0, doc="Delta_r")
    yaw_accel_min_rps2: float = param(-0.1, min=-10.0, max=0.0, doc="r_dot_d min, eq. 24")
    yaw_accel_max_rps2: float = param(0.1, min=0.0, max=10.0, doc="r_dot_d max, eq. 24")
    course_omega_rps: float = param(0.5, min=1e-3, max=10.0, doc="bandwidth of the 3rd-order course filter")
    course_rate_max_rps: float = param(0.15, min=1e-3, max=2.0, doc="limit on chi_dot_d (about r of the boat)")
    course_accel_max_rps2: float = param(0.1, min=1e-3, max=10.0, doc="limit on chi_ddot_d (= r_dot_d limit)")
    substep_s: float = param(0.02, min=1e-4, max=1.0, doc="integration sub-step")


@dataclass(frozen=True)
class SecondOrderState:
    """x_d and x_dot_d of one channel of eq. (23)."""

    value: float
    rate: float = 0.0


@dataclass(frozen=True)
class CourseFilterState:
    """chi_d (wrapped), chi_dot_d, chi_ddot_d."""

    course_rad: float
    rate_rps: float = 0.0
    accel_rps2: float = 0.0


def _substeps(dt_s: float, substep_s: float) -> tuple[int, float]:
    if not (dt_s > 0.0 and math.isfinite(dt_s)):
        raise ValueError(f"dt_s must be positive and finite, got {dt_s!r}")
    n = max(1, math.ceil(dt_s / substep_s - 1e-9))
    return n, dt_s / n


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class SecondOrderFilter:
    """One channel of Paper B eqs. (23)-(24) with acceleration limits [accel_min, accel_max]."""

    def __init__(self, omega_rps: float, zeta: float, accel_min: float, accel_max: float, substep_s: float = 0.02):
        if omega_rps <= 0 or zeta <= 0 or accel_min > 0 or accel_max < 0 or substep_s <= 0:
            raise ValueError("need omega > 0, zeta > 0, accel_min <= 0 <= accel_max, substep > 0")
        self.omega, self.zeta = float(omega_rps), float(zeta)
        self.accel_min, self.accel_max = float(accel_min), float(accel_max)
        self.substep_s = float(substep_s)

    def accel(self, state: SecondOrderState, setpoint: float) -> float:
        """x_ddot_d of eq. (23) clipped by eq. (24)."""
        w = self.omega
        a = w * w * (setpoint - state.value) - 2.0 * self.zeta * w * state.rate
        return _clip(a, self.accel_min, self.accel_max)

    def step(self, state: SecondOrderState, setpoint: float, dt_s: float) -> SecondOrderState:
        """Advance by ``dt_s`` towards ``setpoint``."""
        if not math.isfinite(setpoint):
            raise ValueError(f"setpoint must be finite, got {setpoint!r}")
        n, h = _substeps(dt_s, self.substep_s)
        x, v = state.value, state.rate
        w2, c = self.omega * self.omega, 2.0 * self.zeta * self.omega
        for _ in range(n):
            a = _clip(w2 * (setpoint - x) - c * v, self.accel_min, self.accel_max)
            x += h * v
            v += h * a
        return SecondOrderState(x, v)


class CourseFilter:
    """Third-order course reference filter (Paper E Sec. 4) with rate and acceleration limits.

    Cascade form: chi_dot_cmd = sat(w/3 * wrap(chi_sp - chi_d), r_max),
    chi_ddot_cmd = sat(w (chi_dot_cmd - chi_dot_d), a_max),
    chi_dddot_d = 3 w (chi_ddot_cmd - chi_ddot_d). Unsaturated this is exactly
    chi_d / chi_sp = w^3 / (s + w)^3; chi_ddot_d is a continuous state, so chi_d is C^2.
    """

    def __init__(self, omega_rps: float, rate_max_rps: float, accel_max_rps2: float, substep_s: float = 0.02):
        if omega_rps <= 0 or rate_max_rps <= 0 or accel_max_rps2 <= 0 or substep_s <= 0:
            raise ValueError("course filter parameters must be positive")
        if 3.0 * omega_rps * substep_s >= 1.0:
            raise ValueError("course filter sub-step too long for its bandwidth (need 3 omega substep < 1)")
        self.omega = float(omega_rps)
        self.rate_max, self.accel_max = float(rate_max_rps), float(accel_max_rps2)
        self.substep_s = float(substep_s)

    def step(self, state: CourseFilterState, course_sp_rad: float, dt_s: float) -> CourseFilterState:
        """Advance by ``dt_s`` towards ``course_sp_rad`` (any angle; the error is wrapped)."""
        if not math.isfinite(course_sp_rad):
            raise ValueError(f"course setpoint must be finite, got {course_sp_rad!r}")
        n, h = _substeps(dt_s, self.substep_s)
        w = self.omega
        chi, v, a = state.course_rad, state.rate_rps, state.accel_rps2
        for _ in range(n):
            v_cmd = _clip(w / 3.0 * wrap_pi(course_sp_rad - chi), -self.rate_max, self.rate_max)
            a_cmd = _clip(w * (v_cmd - v), -self.accel_max, self.accel_max)
            jerk = 3.0 * w * (a_cmd - a)
            chi += h * v
            v += h * a
            a += h * jerk
        return CourseFilterState(wrap_pi(chi), v, a)


@dataclass(frozen=True)
class SpeedFilterBank:
    """The three filters built from one :class:`ReferenceFilterConfig`."""

    speed: SecondOrderFilter
    yaw_rate: SecondOrderFilter
    course: CourseFilter

    @classmethod
    def from_config(cls, c: ReferenceFilterConfig) -> SpeedFilterBank:
        return cls(
            SecondOrderFilter(c.speed_omega_rps, c.speed_zeta, c.speed_accel_min_mps2, c.speed_accel_max_mps2,
                              c.substep_s),
            SecondOrderFilter(c.yaw_rate_omega_rps, c.yaw_rate_zeta, c.yaw_accel_min_rps2, c.yaw_accel_max_rps2,
                              c.substep_s),
            CourseFilter(c.course_omega_rps, c.course_rate_max_rps, c.course_accel_max_rps2, c.substep_s),
        )
