"""Speed and yaw-rate controllers of Paper B Sec. 4.1 on the 2DOF model (eq. 4).

With x = [U, r], x~ = x - x_d and z = int x~ dt:

* FB    (eq. 15): tau = -M(x) K_p x~ - K_i z
* FF    (eq. 17): tau = M(x) x_dot_d + sigma(x_d)
* FF-FB (eq. 19): tau = M(x) x_dot_d + sigma(x_d) - M(x) K_p x~ - K_i z
* FBL   (eq. 21): tau = M(x) x_dot_d + sigma(x)   - M(x) K_p x~ - K_i z

Saturations and anti-windup: :mod:`companion.control.core`.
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
from companion.model.vessel_model import VesselModel

YawRateLaw = Literal["FB", "FF", "FF-FB", "FBL"]
YAW_RATE_LAWS: tuple[str, ...] = ("FB", "FF", "FF-FB", "FBL")


@dataclass(frozen=True)
class PIGains:
    """K_p = diag(kp_u, kp_r), K_i = diag(ki_u, ki_r) (Paper B Table 3)."""

    kp_u: float = param(0.15, min=0.0, max=10.0)
    kp_r: float = param(0.75, min=0.0, max=10.0)
    ki_u: float = param(0.015, min=0.0, max=10.0)
    ki_r: float = param(0.5, min=0.0, max=10.0)


@dataclass(frozen=True)
class RateReference:
    """x_d = [U_d, r_d] and x_dot_d = [U_dot_d, r_dot_d]."""

    speed_mps: float
    accel_mps2: float
    yaw_rate_rps: float
    yaw_accel_rps2: float


class SpeedYawRateController(LawBase):
    """One of the four laws of Paper B, pure: ``step`` maps (integrator, x, reference, dt) to a command."""

    LAWS = YAW_RATE_LAWS

    def __init__(self, model: VesselModel, law: YawRateLaw, gains: PIGains, saturation: Saturation | None = None):
        super().__init__(model, law, gains, saturation)
        self._feedforward = law != "FB"
        self._feedback = law != "FF"

    def step(self, integ: IntegratorState, speed_mps: float, yaw_rate_rps: float, ref: RateReference,
             dt_s: float) -> ControlStep:
        check_finite(speed_mps=speed_mps, yaw_rate_rps=yaw_rate_rps, speed_d=ref.speed_mps,
                     yaw_rate_d=ref.yaw_rate_rps, accel_d=ref.accel_mps2, yaw_accel_d=ref.yaw_accel_rps2)
        g = self.gains
        m_u, m_r = self.terms.inertia(speed_mps, yaw_rate_rps)
        e_u, e_r = speed_mps - ref.speed_mps, yaw_rate_rps - ref.yaw_rate_rps
        ff = None
        if self._feedforward:
            if self.law == "FBL":
                s_u, s_r = self.terms.damping(speed_mps, yaw_rate_rps)
            else:
                s_u, s_r = self.terms.damping(ref.speed_mps, ref.yaw_rate_rps)
            ff = (m_u * ref.accel_mps2 + s_u, m_r * ref.yaw_accel_rps2 + s_r)
        if self._feedback:
            p = (-m_u * g.kp_u * e_u, -m_r * g.kp_r * e_r)
            ki = (g.ki_u, g.ki_r)
        else:
            p, ki = (0.0, 0.0), (0.0, 0.0)
        return compose(self.saturation, integ, ff, p, ki, (e_u, e_r), dt_s)
