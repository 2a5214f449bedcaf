"""The simulated boat ("truth" model): the plant the companion controls.

INTERFACE CONTRACT (used by sitl.autopilot, identification, control tests,
scenario runner). The physics behind it is replaced by the 3DOF planing-hull
model of issue 2; this placeholder keeps the interface so that other parts
can be built against it.

    boat = Boat(BoatConfig(), rng=np.random.default_rng(1))
    boat.command(throttle=0.5, steering=0.2)   # normalised, tau_m in [0,1], tau_delta in [-1,1]
    boat.step(0.1)                             # advance the physics by 0.1 s (fixed internal substeps)
    boat.truth                                 # BoatTruth, exact state
    boat.sense()                               # SensorReading, with GNSS/compass noise
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from companion.config import param
from companion.geo import wrap_pi


@dataclass(frozen=True)
class BoatConfig:
    """Placeholder parameters (replaced by the 3DOF hull's)."""

    top_speed_mps: float = param(17.5, min=1.0, max=30.0)
    max_yaw_rate_rps: float = param(0.25, min=0.01, max=2.0)
    speed_time_constant_s: float = param(5.0, min=0.1)
    yaw_time_constant_s: float = param(1.5, min=0.1)
    substep_s: float = param(0.01, min=0.001, max=0.1)


@dataclass(frozen=True)
class BoatTruth:
    """Exact boat state. NED position, heading psi, body velocities (u, v), yaw rate r,
    velocity over ground (incl. current), SOG U and COG chi, actuator states."""

    time_s: float
    north_m: float
    east_m: float
    heading_rad: float
    surge_mps: float
    sway_mps: float
    yaw_rate_rps: float
    v_north_mps: float
    v_east_mps: float
    throttle: float  # actual throttle after lag, [0, 1]
    rudder: float  # actual rudder (outboard angle) normalised, [-1, 1]

    @property
    def sog_mps(self) -> float:
        return math.hypot(self.v_north_mps, self.v_east_mps)

    @property
    def cog_rad(self) -> float:
        return math.atan2(self.v_east_mps, self.v_north_mps)


@dataclass(frozen=True)
class SensorReading:
    """What the autopilot's sensors report (noisy), in the local NED frame."""

    time_s: float
    north_m: float
    east_m: float
    v_north_mps: float
    v_east_mps: float
    heading_rad: float
    yaw_rate_rps: float


class Boat:
    """Placeholder first-order boat with the final interface."""

    def __init__(self, config: BoatConfig | None = None, rng: np.random.Generator | None = None,
                 north_m: float = 0.0, east_m: float = 0.0, heading_rad: float = 0.0, speed_mps: float = 0.0):
        self.config = config or BoatConfig()
        self.rng = rng or np.random.default_rng(0)
        self._t = 0.0
        self._n, self._e, self._psi = north_m, east_m, heading_rad
        self._u, self._r = speed_mps, 0.0
        self._cmd = (0.0, 0.0)

    def command(self, throttle: float, steering: float) -> None:
        """Set the normalised actuator command (held until the next call)."""
        self._cmd = (min(max(throttle, 0.0), 1.0), min(max(steering, -1.0), 1.0))

    def step(self, dt_s: float) -> None:
        c = self.config
        n = max(1, round(dt_s / c.substep_s))
        h = dt_s / n
        for _ in range(n):
            thr, steer = self._cmd
            self._u += h * (c.top_speed_mps * thr - self._u) / c.speed_time_constant_s
            r_ss = c.max_yaw_rate_rps * steer * min(self._u / 5.0, 1.0)
            self._r += h * (r_ss - self._r) / c.yaw_time_constant_s
            self._psi = wrap_pi(self._psi + h * self._r)
            self._n += h * self._u * math.cos(self._psi)
            self._e += h * self._u * math.sin(self._psi)
            self._t += h

    @property
    def truth(self) -> BoatTruth:
        thr, steer = self._cmd
        return BoatTruth(self._t, self._n, self._e, self._psi, self._u, 0.0, self._r,
                         self._u * math.cos(self._psi), self._u * math.sin(self._psi), thr, steer)

    def sense(self) -> SensorReading:
        t = self.truth
        return SensorReading(t.time_s, t.north_m, t.east_m, t.v_north_mps, t.v_east_mps, t.heading_rad,
                             t.yaw_rate_rps)
