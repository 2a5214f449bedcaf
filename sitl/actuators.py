"""Actuators of the SITL boat (pure): control delay, throttle lag, hydraulic steering servo.

Paper B Table 2: "electro-mechanical actuation of throttle valve" and
"hydraulic actuation of outboard engine angle with proportional-derivative
(PD) feedback control". Modelled as

* control delay: a command reaches the actuators ``control_delay_s`` after it
  was given (rounded to whole integration substeps, so it is exact and
  deterministic);
* throttle: first-order lag  tau_thr * thr_dot = thr_cmd - thr, and a static
  valve-to-rpm map n(thr) = n_idle + (1 - n_idle) (1 - e^(-k thr)) / (1 - e^(-k))
  whose response flattens at high throttle (Paper B Sec. 3.3.1 observes a much
  reduced motor response above tau_m = 0.6);
* steering: the PD servo asks the hydraulic valve for the angle rate
  w_cmd = sat(K_p (delta_cmd - delta) - K_d delta_dot, +-w_max) (valve flow
  limit = rate limit), and the cylinder follows with a first-order hydraulic
  lag  tau_h * delta_ddot = w_cmd - delta_dot; mechanical stops at +-delta_max.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from companion.config import param


@dataclass(frozen=True)
class ActuatorConfig:
    """Throttle, steering servo and control delay parameters."""

    control_delay_s: float = param(0.2, min=0.0, max=2.0, doc="command transport delay (issue 2: ~0.1-0.3 s)")
    throttle_time_constant_s: float = param(0.6, min=0.01, max=10.0, doc="throttle valve + engine first-order lag")
    throttle_map_curvature: float = param(1.5, min=0.0, max=10.0, doc="k of the valve-to-rpm map (0 = linear)")
    idle_rpm_frac: float = param(0.0, min=0.0, max=0.5, doc="engine speed fraction at throttle 0 in gear (0: no idle thrust)")
    allow_reverse: bool = param(False, doc="accept throttle in [-1, 0) as reverse gear (default: forward gear only)")
    max_rudder_deg: float = param(30.0, min=1.0, max=60.0, doc="outboard angle at full steering (mechanical stop)")
    max_rudder_rate_dps: float = param(20.0, min=1.0, max=200.0, doc="hydraulic valve flow limit = servo rate limit")
    servo_kp_per_s: float = param(6.0, min=0.1, max=100.0, doc="PD servo proportional gain (rate per angle error)")
    servo_kd: float = param(0.05, min=0.0, max=10.0, doc="PD servo derivative gain (dimensionless, on angle rate)")
    hydraulic_time_constant_s: float = param(0.05, min=0.001, max=1.0, doc="cylinder rate response lag")


class ActuatorModel:
    """Derivatives of the actuator states; constants precomputed as floats."""

    __slots__ = ("config", "inv_tau_thr", "k", "inv_norm", "idle", "delta_max", "rate_max", "kp", "kd",
                 "inv_tau_h")

    def __init__(self, config: ActuatorConfig):
        c = config
        self.config = c
        self.inv_tau_thr = 1.0 / c.throttle_time_constant_s
        self.k = c.throttle_map_curvature
        self.inv_norm = 1.0 / (1.0 - math.exp(-self.k)) if self.k > 0 else 1.0
        self.idle = c.idle_rpm_frac
        self.delta_max = math.radians(c.max_rudder_deg)
        self.rate_max = math.radians(c.max_rudder_rate_dps)
        self.kp, self.kd = c.servo_kp_per_s, c.servo_kd
        self.inv_tau_h = 1.0 / c.hydraulic_time_constant_s

    def rpm_frac(self, throttle: float) -> float:
        """Engine speed fraction n(thr) in [-1, 1] for the actual throttle (negative = reverse)."""
        a = abs(throttle)
        shaped = (1.0 - math.exp(-self.k * a)) * self.inv_norm if self.k > 0 else a
        n = self.idle + (1.0 - self.idle) * shaped
        return n if throttle >= 0.0 else -n

    def derivatives(self, throttle: float, delta: float, delta_rate: float, throttle_cmd: float,
                    delta_cmd: float) -> tuple[float, float, float, float]:
        """(n, thr_dot, delta_dot, delta_ddot): engine speed fraction for the actual throttle, the
        throttle lag, and the rate-limited PD hydraulic servo."""
        w_cmd = self.kp * (delta_cmd - delta) - self.kd * delta_rate
        w_cmd = min(max(w_cmd, -self.rate_max), self.rate_max)
        return (self.rpm_frac(throttle), (throttle_cmd - throttle) * self.inv_tau_thr,
                delta_rate, (w_cmd - delta_rate) * self.inv_tau_h)

    def limit_servo(self, delta: float, delta_rate: float) -> tuple[float, float]:
        """Mechanical stops and the valve rate limit (applied after each integration step)."""
        rate = min(max(delta_rate, -self.rate_max), self.rate_max)
        if delta > self.delta_max:
            return self.delta_max, min(rate, 0.0)
        if delta < -self.delta_max:
            return -self.delta_max, max(rate, 0.0)
        return delta, rate


class ControlDelay:
    """FIFO that releases a command ``delay_steps`` integration substeps after it was given."""

    __slots__ = ("delay_steps", "_queue", "current")

    def __init__(self, delay_steps: int, initial: tuple[float, float]):
        if delay_steps < 0:
            raise ValueError("delay_steps must be >= 0")
        self.delay_steps = delay_steps
        self._queue: deque[tuple[int, tuple[float, float]]] = deque()
        self.current = initial

    def push(self, step_index: int, command: tuple[float, float]) -> None:
        """Command given before substep ``step_index`` starts."""
        self._queue.append((step_index + self.delay_steps, command))

    def at(self, step_index: int) -> tuple[float, float]:
        """The command acting during substep ``step_index``."""
        q = self._queue
        while q and q[0][0] <= step_index:
            self.current = q.popleft()[1]
        return self.current
