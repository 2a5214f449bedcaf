"""The simulated boat ("truth" model): the plant the companion controls.

INTERFACE CONTRACT (used by sitl.autopilot, identification, control tests,
scenario runner):

    boat = Boat(load_boat_config(), rng=np.random.default_rng(1))
    boat.command(throttle=0.5, steering=0.2)   # normalised, tau_m in [0,1], tau_delta in [-1,1]
    boat.step(0.1)                             # advance the physics by 0.1 s (fixed internal substeps)
    boat.truth                                 # BoatTruth, exact state
    boat.sense()                               # SensorReading, with GNSS/compass noise

Physics: 3DOF planing hull (:mod:`sitl.hull`), actuators with control delay,
throttle lag and a rate-limited PD hydraulic steering servo
(:mod:`sitl.actuators`), constant current, sea-state forces and sensor noise
(:mod:`sitl.environment`). Integration is fixed-step RK4 with ``substep_s``
(0.01 s = 100 Hz) independent of any clock: ``step(dt)`` runs
floor(dt / substep) substeps and carries the remainder (< one substep) to the
next call, so step(1.0) and 100 x step(0.01) give identical trajectories.
Positive steering gives a positive (starboard, clockwise) yaw rate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from companion.config import CONFIG_DIR, load, param
from companion.geo import wrap_pi
from sitl.actuators import ActuatorConfig, ActuatorModel, ControlDelay
from sitl.boat_rk4 import constants as rk4_constants
from sitl.boat_rk4 import rk4_substeps
from sitl.environment import Disturbance, EnvironmentConfig, SensorNoise
from sitl.hull import HullConfig, HullModel

#: Default boat parameters shipped with the project.
DEFAULT_CONFIG_PATH = CONFIG_DIR / "sitl_boat.yaml"
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class BoatConfig:
    """All parameters of the simulated boat (YAML section ``boat`` of config/sitl_boat.yaml)."""

    hull: HullConfig = param(default_factory=HullConfig)
    actuators: ActuatorConfig = param(default_factory=ActuatorConfig)
    environment: EnvironmentConfig = param(default_factory=EnvironmentConfig)
    substep_s: float = param(0.01, min=0.001, max=0.05, doc="fixed RK4 integration step (100 Hz)")


def load_boat_config(path: str | Path | None = None) -> BoatConfig:
    """BoatConfig from the ``boat`` section of ``path`` (default config/sitl_boat.yaml). A relative path
    that is not there is looked up in the shipped config/ too (``sitl_boats/agile.yaml`` works installed)."""
    p = Path(path) if path else DEFAULT_CONFIG_PATH
    if not p.is_absolute() and not p.exists() and (CONFIG_DIR / p).is_file():
        p = CONFIG_DIR / p
    return load(p, BoatConfig, section="boat")


class _OverGround:
    """SOG and COG from the NED velocity over ground (v_north_mps, v_east_mps)."""

    v_north_mps: float
    v_east_mps: float

    @property
    def sog_mps(self) -> float:
        return math.hypot(self.v_north_mps, self.v_east_mps)

    @property
    def cog_rad(self) -> float:
        return math.atan2(self.v_east_mps, self.v_north_mps)


@dataclass(frozen=True)
class BoatTruth(_OverGround):
    """Exact boat state. NED position, heading psi, body velocities through the water (u, v),
    yaw rate r, velocity over ground (incl. current), SOG U and COG chi, actuator states."""

    time_s: float
    north_m: float
    east_m: float
    heading_rad: float
    surge_mps: float  # u, relative to the water
    sway_mps: float  # v, relative to the water
    yaw_rate_rps: float
    v_north_mps: float
    v_east_mps: float
    throttle: float  # actual throttle after delay and lag, [0, 1] (negative only with allow_reverse)
    rudder: float  # actual rudder (outboard angle) normalised by max_rudder_deg, [-1, 1]
    rudder_angle_rad: float = 0.0  # actual outboard angle
    rudder_rate_rps: float = 0.0  # actual outboard angle rate
    current_north_mps: float = 0.0
    current_east_mps: float = 0.0
    disturbance: tuple[float, float, float] = (0.0, 0.0, 0.0)  # sea-state forces X [N], Y [N], N [N m]

    @property
    def speed_through_water_mps(self) -> float:
        return math.hypot(self.surge_mps, self.sway_mps)

    @property
    def sideslip_rad(self) -> float:
        """beta = chi - psi of the water-relative velocity (Paper B Fig. 2)."""
        return math.atan2(self.sway_mps, self.surge_mps)


@dataclass(frozen=True)
class SensorReading(_OverGround):
    """What the autopilot's sensors report (noisy), in the local NED frame."""

    time_s: float
    north_m: float
    east_m: float
    v_north_mps: float
    v_east_mps: float
    heading_rad: float
    yaw_rate_rps: float


class Boat:
    """3DOF planing boat with actuators, current, sea state and sensor noise."""

    def __init__(self, config: BoatConfig | None = None, rng: np.random.Generator | None = None,
                 north_m: float = 0.0, east_m: float = 0.0, heading_rad: float = 0.0, speed_mps: float = 0.0):
        """Start at rest or, with ``speed_mps`` > 0, running straight at that speed through the
        water with the throttle trimmed to hold it (command and actuator state)."""
        self.config = c = config or BoatConfig()
        rng = rng if rng is not None else np.random.default_rng(0)
        rng_disturbance, rng_sensors = rng.spawn(2)  # sense() calls never change the trajectory
        self.hull = HullModel(c.hull)
        self.actuators = ActuatorModel(c.actuators)
        self._h = c.substep_s
        self._vc_n, self._vc_e = c.environment.current_ned_mps
        self._rk4_constants = rk4_constants(self.hull, self.actuators, (self._vc_n, self._vc_e))
        self.disturbance = Disturbance(c.environment, rng_disturbance, c.substep_s)
        self._noise = SensorNoise(c.environment.sensors, rng_sensors)
        if speed_mps < 0.0:
            raise ValueError(f"speed_mps must be >= 0, got {speed_mps}")
        thr0 = trim_throttle(self.hull, self.actuators, speed_mps) if speed_mps > 0.0 else 0.0
        self._k = 0  # substeps done
        self._pending_s = 0.0
        # state: n, e, psi, u, v, r, throttle, delta, delta_rate
        self._x = [float(north_m), float(east_m), wrap_pi(heading_rad), float(speed_mps), 0.0, 0.0, thr0, 0.0, 0.0]
        self._cmd = (thr0, 0.0)
        self._truth: BoatTruth | None = None  # truth of the current state, built once per state
        steps = round(c.actuators.control_delay_s / c.substep_s)
        self._delay = ControlDelay(steps, (thr0, 0.0))

    # -- interface -----------------------------------------------------------------------------
    def command(self, throttle: float, steering: float) -> None:
        """Set the normalised actuator command (held until the next call); it acts after the
        control delay. Throttle is clipped to [0, 1] ([-1, 1] with allow_reverse), steering to [-1, 1]."""
        if not (math.isfinite(throttle) and math.isfinite(steering)):
            raise ValueError(f"command must be finite, got throttle={throttle}, steering={steering}")
        lo = -1.0 if self.config.actuators.allow_reverse else 0.0
        self._cmd = (min(max(float(throttle), lo), 1.0), min(max(float(steering), -1.0), 1.0))
        self._delay.push(self._k, self._cmd)

    def step(self, dt_s: float) -> None:
        """Advance the physics by ``dt_s`` (whole RK4 substeps; the remainder is carried)."""
        if not (dt_s >= 0.0 and math.isfinite(dt_s)):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s}")
        h = self._h
        total = self._pending_s + dt_s
        n = int(total / h + 1e-9)
        self._pending_s = max(total - n * h, 0.0)
        if n:
            self._substeps(n, h)

    @property
    def time_s(self) -> float:
        return self._k * self._h

    @property
    def last_command(self) -> tuple[float, float]:
        """The last (throttle, steering) given to command(), after clipping (before the delay)."""
        return self._cmd

    @property
    def truth(self) -> BoatTruth:
        if self._truth is not None:
            return self._truth
        n, e, psi, u, v, r, thr, delta, ddelta = self._x
        c, s = math.cos(psi), math.sin(psi)
        self._truth = BoatTruth(
            self.time_s, n, e, wrap_pi(psi), u, v, r,
            c * u - s * v + self._vc_n, s * u + c * v + self._vc_e,
            thr, delta / self.actuators.delta_max, delta, ddelta, self._vc_n, self._vc_e,
            self.disturbance.force)
        return self._truth

    def sense(self) -> SensorReading:
        """Noisy GNSS position/velocity, compass heading and gyro yaw rate."""
        t = self.truth
        dn, de, dvn, dve, dpsi, dr = self._noise.sample(t.time_s)
        return SensorReading(t.time_s, t.north_m + dn, t.east_m + de, t.v_north_mps + dvn,
                             t.v_east_mps + dve, wrap_pi(t.heading_rad + dpsi), t.yaw_rate_rps + dr)

    # -- integration -----------------------------------------------------------------------------
    def _derivatives(self, psi: float, u: float, v: float, r: float, thr: float, delta: float,
                     ddelta: float, thr_cmd: float, delta_cmd: float, fx: float, fy: float,
                     fn: float) -> tuple[float, ...]:
        """Time derivatives of the state (n, e, psi, u, v, r, thr, delta, delta_rate)."""
        rpm, thr_dot, d_dot, dd_dot = self.actuators.derivatives(thr, delta, ddelta, thr_cmd, delta_cmd)
        u_dot, v_dot, r_dot = self.hull.accelerations(u, v, r, rpm, delta, fx, fy, fn)
        c, s = math.cos(psi), math.sin(psi)
        return (c * u - s * v + self._vc_n, s * u + c * v + self._vc_e, r, u_dot, v_dot, r_dot,
                thr_dot, d_dot, dd_dot)

    def _substeps(self, n_steps: int, h: float) -> None:
        """``n_steps`` RK4 steps: :meth:`_substep` written out (:mod:`sitl.boat_rk4`), bit-identical to it."""
        self._truth = None
        self._x = rk4_substeps(self._x, self._k, n_steps, h, self._rk4_constants, self._delay.at, self.disturbance)
        self._k += n_steps

    def _substep(self, h: float) -> None:
        """One classical RK4 step; commands (after the delay) and sea-state forces held over it (the
        reference form of :meth:`_substeps`)."""
        thr_cmd, steer_cmd = self._delay.at(self._k)
        cmd = (thr_cmd, steer_cmd * self.actuators.delta_max, *self.disturbance.force)
        f = self._derivatives
        n, e, psi, u, v, r, thr, d, dd = self._x
        h2 = 0.5 * h
        k1 = f(psi, u, v, r, thr, d, dd, *cmd)
        k2 = f(psi + h2 * k1[2], u + h2 * k1[3], v + h2 * k1[4], r + h2 * k1[5], thr + h2 * k1[6],
               d + h2 * k1[7], dd + h2 * k1[8], *cmd)
        k3 = f(psi + h2 * k2[2], u + h2 * k2[3], v + h2 * k2[4], r + h2 * k2[5], thr + h2 * k2[6],
               d + h2 * k2[7], dd + h2 * k2[8], *cmd)
        k4 = f(psi + h * k3[2], u + h * k3[3], v + h * k3[4], r + h * k3[5], thr + h * k3[6],
               d + h * k3[7], dd + h * k3[8], *cmd)
        h6 = h / 6.0
        x = [a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(self._x, k1, k2, k3, k4, strict=True)]
        if x[2] >= math.pi:
            x[2] -= _TWO_PI
        elif x[2] < -math.pi:
            x[2] += _TWO_PI
        x[7], x[8] = self.actuators.limit_servo(x[7], x[8])
        self._truth = None
        self._x = x
        self._k += 1
        self.disturbance.advance()


def trim_throttle(hull: HullModel, actuators: ActuatorModel, speed_mps: float) -> float:
    """Throttle that holds ``speed_mps`` straight ahead in calm water (thrust = resistance)."""
    if speed_mps <= 0.0:
        return 0.0
    a = speed_mps / hull.config.pitch_speed_mps
    n = 0.5 * (a + math.sqrt(a * a + 4.0 * hull.resistance_n(speed_mps) / hull.config.bollard_thrust_n))
    shaped = (n - actuators.idle) / (1.0 - actuators.idle)
    if shaped > 1.0:
        raise ValueError(f"speed {speed_mps} m/s is above the boat's top speed")
    if shaped <= 0.0:
        return 0.0
    k = actuators.k
    return -math.log(1.0 - shaped * (1.0 - math.exp(-k))) / k if k > 0 else shaped
