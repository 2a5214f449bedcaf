"""Environment of the SITL boat (pure, seeded): ocean current, sea-state forces, sensor noise.

* Ocean current: constant and irrotational in NED (Paper G eq. 3-5 and
  Paper I use 1-2.5 m/s); velocity over ground = R(psi) nu_r + V_c.
* Wind/wave disturbance: band-limited random forces [X, Y, N] on the hull
  (Paper B eq. 1b tau_wind + tau_wave). Each channel is the sum of a wave
  force and a wind-gust force. The wave force is white noise through the
  linear second-order wave-response filter of Fossen (Handbook of Marine
  Craft Hydrodynamics, Sec. 8.2.5), h(s) = K s / (s^2 + 2 zeta w0 s + w0^2),
  a band-pass around the peak wave frequency w0 = 2 pi / T_p with no DC part
  (first-order wave forces oscillate, they do not push the boat away),
  followed by a first-order low-pass T_s so that the force is smooth; the
  gust force is a slow Ornstein-Uhlenbeck process (correlation time T_g).
  Stepped once per integration substep (semi-implicit Euler for the wave
  filter, exact for the OU); Gaussian numbers are drawn in blocks
  at fixed substep indices, so the forces do not depend on how a caller splits
  time into step() calls. ``calm`` has no forces and draws nothing.
* Sensors: GNSS position error = Gauss-Markov (sigma, T) + white; GNSS
  velocity, compass heading and gyro yaw rate with white noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from companion.config import param

SEA_STATES = ("calm", "slight")
_BLOCK = 1024


@dataclass(frozen=True)
class SeaStateForces:
    """Standard deviations and time constants of the random forces of one sea state."""

    wave_surge_std_n: float = param(150.0, min=0.0, doc="std of the wave surge force X, N")
    wave_sway_std_n: float = param(250.0, min=0.0, doc="std of the wave sway force Y, N")
    wave_yaw_std_nm: float = param(200.0, min=0.0, doc="std of the wave yaw moment N, N m")
    wave_period_s: float = param(3.0, min=0.5, max=30.0, doc="T_p: peak period of the wave forces (slight sea)")
    wave_damping: float = param(0.2, min=0.01, max=1.0, doc="zeta: relative damping = width of the wave band")
    wave_smoothing_s: float = param(0.25, min=0.01, max=5.0, doc="T_s: first-order low-pass on the wave force")
    gust_surge_std_n: float = param(40.0, min=0.0, doc="std of the gust surge force, N")
    gust_sway_std_n: float = param(60.0, min=0.0, doc="std of the gust sway force, N")
    gust_yaw_std_nm: float = param(60.0, min=0.0, doc="std of the gust yaw moment, N m")
    gust_correlation_s: float = param(20.0, min=0.1, max=600.0, doc="T_g of the wind gusts")


@dataclass(frozen=True)
class SensorNoiseConfig:
    """GNSS and compass noise in sense() (Hemisphere VS330 class receiver; zero disables)."""

    gnss_pos_bias_std_m: float = param(0.3, min=0.0, doc="Gauss-Markov part of the position error")
    gnss_pos_bias_time_s: float = param(30.0, min=0.1, doc="its correlation time")
    gnss_pos_white_std_m: float = param(0.05, min=0.0, doc="white part of the position error (per axis)")
    gnss_vel_std_mps: float = param(0.05, min=0.0, doc="GNSS velocity noise (per axis)")
    heading_std_deg: float = param(0.2, min=0.0, doc="compass (GNSS dual-antenna) heading noise")
    yaw_rate_std_dps: float = param(0.2, min=0.0, doc="gyro yaw-rate noise")


@dataclass(frozen=True)
class EnvironmentConfig:
    """Current, sea state and sensor noise."""

    current_speed_mps: float = param(0.0, min=0.0, max=5.0, doc="constant ocean current (papers: 1-2.5 m/s)")
    current_direction_deg: float = param(0.0, min=-360.0, max=360.0, doc="direction it flows towards, from north")
    sea_state: str = param("calm", choices=SEA_STATES, doc="calm: no disturbance; slight: random forces")
    slight: SeaStateForces = param(default_factory=SeaStateForces)
    sensors: SensorNoiseConfig = param(default_factory=SensorNoiseConfig)

    @property
    def current_ned_mps(self) -> tuple[float, float]:
        d = math.radians(self.current_direction_deg)
        return self.current_speed_mps * math.cos(d), self.current_speed_mps * math.sin(d)


class Disturbance:
    """Band-limited random forces (fx, fy, fn), advanced once per integration substep."""

    def __init__(self, config: EnvironmentConfig, rng: np.random.Generator, substep_s: float):
        self.active = config.sea_state != "calm"
        self.force = (0.0, 0.0, 0.0)
        if not self.active:
            return
        f = getattr(config, config.sea_state)
        self._rng = rng
        h = substep_s
        self._h = h
        w0, zeta = 2.0 * math.pi / f.wave_period_s, f.wave_damping
        self._w0sq_h, self._damp_h = w0 * w0 * h, 2.0 * zeta * w0 * h
        self._a_g = math.exp(-h / f.gust_correlation_s)
        self._b = math.exp(-h / f.wave_smoothing_s)
        # the low-pass attenuates the band by ~|H(j w0)|; compensate so the std stays as configured
        self._gain = math.hypot(1.0, w0 * f.wave_smoothing_s)
        wave = [f.wave_surge_std_n, f.wave_sway_std_n, f.wave_yaw_std_nm]
        gust = [f.gust_surge_std_n, f.gust_sway_std_n, f.gust_yaw_std_nm]
        # white-noise intensity q giving std(x2) = std: var(x2) = q^2 / (4 zeta w0); per step q sqrt(h)
        self._in_w = [sd * math.sqrt(4.0 * zeta * w0 * h) for sd in wave]
        self._in_g = [sd * math.sqrt(1.0 - self._a_g**2) for sd in gust]
        z = rng.standard_normal(9).tolist()  # start in the stationary distribution
        self._x1 = [sd / w0 * zi for sd, zi in zip(wave, z[0:3], strict=True)]  # filter state (N s)
        self._x2 = [sd * zi for sd, zi in zip(wave, z[3:6], strict=True)]  # band-pass output (N, N m)
        self._y = [x / self._gain for x in self._x2]  # low-passed
        self._g = [sd * zi for sd, zi in zip(gust, z[6:9], strict=True)]  # gust force
        self._block: list[list[float]] = []
        self._k = 0
        #: stationary standard deviation of each force channel (X N, Y N, N N m)
        self.std = tuple(math.hypot(w, g) for w, g in zip(wave, gust, strict=True))
        self.force = tuple(self._gain * y + g for y, g in zip(self._y, self._g, strict=True))

    def advance(self) -> None:
        """Move the forces on by one substep."""
        if not self.active:
            return
        if self._k >= len(self._block):
            self._block = self._rng.standard_normal((_BLOCK, 6)).tolist()
            self._k = 0
        z0, z1, z2, z3, z4, z5 = self._block[self._k]
        self._k += 1
        w0sq_h, damp_h, h, a_g = self._w0sq_h, self._damp_h, self._h, self._a_g
        iw, ig = self._in_w, self._in_g
        x1, x2, y, g, b = self._x1, self._x2, self._y, self._g, self._b
        # unrolled over the channels X, Y, N (this runs 100 times per simulated second)
        x2[0] += -w0sq_h * x1[0] - damp_h * x2[0] + iw[0] * z0
        x2[1] += -w0sq_h * x1[1] - damp_h * x2[1] + iw[1] * z1
        x2[2] += -w0sq_h * x1[2] - damp_h * x2[2] + iw[2] * z2
        x1[0] += h * x2[0]
        x1[1] += h * x2[1]
        x1[2] += h * x2[2]
        y[0] = b * y[0] + (1.0 - b) * x2[0]
        y[1] = b * y[1] + (1.0 - b) * x2[1]
        y[2] = b * y[2] + (1.0 - b) * x2[2]
        g[0] = a_g * g[0] + ig[0] * z3
        g[1] = a_g * g[1] + ig[1] * z4
        g[2] = a_g * g[2] + ig[2] * z5
        k = self._gain
        self.force = (k * y[0] + g[0], k * y[1] + g[1], k * y[2] + g[2])


class SensorNoise:
    """GNSS/compass/gyro errors; Gauss-Markov parts advanced by the time since the last call."""

    def __init__(self, config: SensorNoiseConfig, rng: np.random.Generator):
        self.config = config
        self._rng = rng
        self._t_last: float | None = None
        self._bias = [0.0, 0.0]

    def sample(self, time_s: float) -> tuple[float, float, float, float, float, float]:
        """(dn, de, dvn, dve, dpsi, dr) errors at ``time_s``."""
        c = self.config
        z = self._rng.standard_normal(8).tolist()
        s = c.gnss_pos_bias_std_m
        if self._t_last is None:
            self._bias = [s * z[0], s * z[1]]
        else:
            a = math.exp(-max(time_s - self._t_last, 0.0) / c.gnss_pos_bias_time_s)
            q = s * math.sqrt(1.0 - a * a)
            self._bias = [a * self._bias[0] + q * z[0], a * self._bias[1] + q * z[1]]
        self._t_last = time_s
        w = c.gnss_pos_white_std_m
        return (self._bias[0] + w * z[2], self._bias[1] + w * z[3],
                c.gnss_vel_std_mps * z[4], c.gnss_vel_std_mps * z[5],
                math.radians(c.heading_std_deg) * z[6], math.radians(c.yaw_rate_std_dps) * z[7])
