"""What every law of Papers B and E shares (Paper B Sec. 4.2, Fig. 12):

tau = sat(feedforward) + proportional + sat(integral), then clipped to the
actuator range. "Saturation elements are placed at each output except for the
proportional feedback element": the feedforward output is clipped to the
actuator range and the integral output to +-integral limit; the proportional
term is not. Anti-windup is conditional integration: an integrator does not
integrate in the direction that would push an already saturated command
further, and is clamped where its output saturates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config import param
from companion.model.vessel_model import VesselModel
from companion.state import ActuatorCommand


@dataclass(frozen=True)
class Saturation:
    """Saturation elements of Fig. 12 (normalised actuator units)."""

    throttle_min: float = param(0.0, min=0.0, max=1.0, doc="tau_m lower limit (forward gear only)")
    throttle_max: float = param(1.0, min=0.0, max=1.0, doc="tau_m upper limit")
    rudder_max: float = param(1.0, min=0.0, max=1.0, doc="|tau_delta| limit")
    integral_throttle_max: float = param(1.0, min=0.0, max=2.0, doc="|K_i int U~| limit")
    integral_rudder_max: float = param(1.0, min=0.0, max=2.0, doc="|K_i int r~ (or chi~)| limit")


@dataclass(frozen=True)
class IntegratorState:
    """The controller's only memory: int U~ dt and int r~ dt (Paper B) or int chi~ dt (Paper E)."""

    speed: float = 0.0
    second: float = 0.0


@dataclass(frozen=True)
class ControlTerms:
    """The parts of one command, for logs and plots: [throttle, rudder] each."""

    feedforward: tuple[float, float]
    proportional: tuple[float, float]
    integral: tuple[float, float]
    unclipped: tuple[float, float]


@dataclass(frozen=True)
class ControlStep:
    """One controller step: the command, the next integrator state and the terms."""

    command: ActuatorCommand
    integrator: IntegratorState
    terms: ControlTerms


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


class ModelTerms:
    """M(x) and sigma(.) of eq. (4), evaluated in the model's valid domain (x clamped into its box)."""

    def __init__(self, model: VesselModel):
        self.model = model
        d = model.params.domain
        self._u_lo, self._u_hi, self._r_max = d.u_min_mps, d.u_max_mps, d.r_max_rps

    def inertia(self, u: float, r: float) -> tuple[float, float]:
        return self.model.inertia_at(_clip(u, self._u_lo, self._u_hi), _clip(r, -self._r_max, self._r_max))

    def damping(self, u: float, r: float) -> tuple[float, float]:
        return self.model.damping_at(_clip(u, self._u_lo, self._u_hi), _clip(r, -self._r_max, self._r_max))


class LawBase:
    """What every law holds: its name (checked), gains, saturation elements and the model terms."""

    LAWS: tuple[str, ...] = ()

    def __init__(self, model: VesselModel, law: str, gains, saturation: Saturation | None = None):
        if law not in self.LAWS:
            raise ValueError(f"unknown law {law!r} for {type(self).__name__}; expected one of {self.LAWS}")
        self.law = law
        self.gains = gains
        self.saturation = saturation or Saturation()
        self.terms = ModelTerms(model)


def compose(sat: Saturation, integ: IntegratorState, feedforward: tuple[float, float] | None,
            proportional: tuple[float, float], ki: tuple[float, float], error_i: tuple[float, float],
            dt_s: float) -> ControlStep:
    """tau = sat(ff) + p - sat(K_i z) with conditional-integration anti-windup; z += e dt."""
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be positive, got {dt_s!r}")
    lo = (sat.throttle_min, -sat.rudder_max)
    hi = (sat.throttle_max, sat.rudder_max)
    imax = (sat.integral_throttle_max, sat.integral_rudder_max)
    z = (integ.speed, integ.second)
    ff = (0.0, 0.0) if feedforward is None else (_clip(feedforward[0], lo[0], hi[0]),
                                                   _clip(feedforward[1], lo[1], hi[1]))
    integral = [0.0, 0.0]
    raw = [0.0, 0.0]
    out = [0.0, 0.0]
    z_next = [0.0, 0.0]
    for k in (0, 1):
        integral[k] = _clip(-ki[k] * z[k], -imax[k], imax[k])
        raw[k] = ff[k] + proportional[k] + integral[k]
        out[k] = _clip(raw[k], lo[k], hi[k])
        push = -ki[k] * error_i[k]  # direction the integral term would move
        blocked = (raw[k] >= hi[k] and push > 0.0) or (raw[k] <= lo[k] and push < 0.0)
        zk = z[k] if (blocked or ki[k] == 0.0) else z[k] + error_i[k] * dt_s
        if ki[k] > 0.0:
            zmax = imax[k] / ki[k]
            zk = _clip(zk, -zmax, zmax)
        z_next[k] = zk
    return ControlStep(
        ActuatorCommand(out[0], out[1]),
        IntegratorState(z_next[0], z_next[1]),
        ControlTerms(ff, (proportional[0], proportional[1]), (integral[0], integral[1]), (raw[0], raw[1])),
    )


def check_finite(**values: float) -> None:
    """Bad input gets a clear error: no command from NaN/inf data."""
    for name, v in values.items():
        if not math.isfinite(v):
            raise ValueError(f"controller input {name} is not finite: {v!r}")
