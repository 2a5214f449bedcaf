"""Speed and course controllers of Paper E Sec. 3 on the 2DOF model.

zeta~ = [U~, r~, wrap(chi - chi_d)], zeta~_1 = [U~, chi~], r_d = chi_dot_d and
r_dot_d = chi_ddot_d (eq. 18, constant sideslip). With z = int zeta~_1 dt:

* FF-FB-C (eq. 15): tau = M(x) x_dot_d + sigma(x_d) - M(x) Kp_bar zeta~ - Ki_bar z
* FB-C    (eq. 19): tau = -M(x) Kp_bar zeta~ - Ki_bar z

Kp_bar zeta~ = [kp_U U~, kp_r r~ + kp_chi chi~], Ki_bar z = [ki_U z_U, ki_chi z_chi] (eq. 17).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from companion.config import param
from companion.control.core import (
    ControlStep,
    IntegratorState,
    LawBase,
    Saturation,
    check_finite,
    compose,
)
from companion.geo import wrap_pi
from companion.model.vessel_model import VesselModel
from companion.state import MotionReference

CourseLaw = Literal["FF-FB-C", "FB-C"]
COURSE_LAWS: tuple[str, ...] = ("FF-FB-C", "FB-C")


@dataclass(frozen=True)
class CourseGains:
    """Paper E eq. (20); used for both FF-FB-C and FB-C."""

    kp_u: float = param(0.6, min=0.0, max=10.0, doc="k_pU")
    kp_r: float = param(0.35, min=0.0, max=10.0, doc="k_pr")
    kp_chi: float = param(0.15, min=0.0, max=10.0, doc="k_pchi")
    ki_u: float = param(0.01, min=0.0, max=10.0, doc="k_iU")
    ki_chi: float = param(0.015, min=0.0, max=10.0, doc="k_ichi")


class SpeedCourseController(LawBase):
    """FF-FB-C or FB-C, pure: ``step`` maps (integrator, U, r, chi, reference, dt) to a command."""

    LAWS = COURSE_LAWS

    def __init__(self, model: VesselModel, law: CourseLaw, gains: CourseGains, saturation: Saturation | None = None):
        super().__init__(model, law, gains, saturation)
        self._feedforward = law == "FF-FB-C"

    def step(self, integ: IntegratorState, speed_mps: float, yaw_rate_rps: float, course_rad: float,
             ref: MotionReference, dt_s: float) -> ControlStep:
        check_finite(speed_mps=speed_mps, yaw_rate_rps=yaw_rate_rps, course_rad=course_rad,
                     speed_d=ref.speed_mps, accel_d=ref.accel_mps2, course_d=ref.course_rad,
                     course_rate_d=ref.course_rate_rps, course_accel_d=ref.course_accel_rps2)
        g = self.gains
        r_d, r_dot_d = ref.course_rate_rps, ref.course_accel_rps2  # eq. (18)
        m_u, m_r = self.terms.inertia(speed_mps, yaw_rate_rps)
        e_u, e_r = speed_mps - ref.speed_mps, yaw_rate_rps - r_d
        e_chi = wrap_pi(course_rad - ref.course_rad)
        ff = None
        if self._feedforward:
            s_u, s_r = self.terms.damping(ref.speed_mps, r_d)
            ff = (m_u * ref.accel_mps2 + s_u, m_r * r_dot_d + s_r)
        p = (-m_u * g.kp_u * e_u, -m_r * (g.kp_r * e_r + g.kp_chi * e_chi))
        return compose(self.saturation, integ, ff, p, (g.ki_u, g.ki_chi), (e_u, e_chi), dt_s)
