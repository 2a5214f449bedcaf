"""Environment of the SITL boat (pure, seeded): ocean current, sea-state forces, sensor noise.

* Ocean current: constant and irrotational in NED (Paper G eq. 3-5 and
  Paper I use 1-2.5 m/s); velocity over ground = R(psi) nu_r + V_c.
* Wind/wave disturbance: band-limited random forces [X, Y, N] on the hull
  (Paper B eq. 1b tau_wind + tau_wave). Each channel is the sum of a wave
  band (Ornstein-Uhlenbeck process of correlation time T_w, smoothed by a
  first-order filter T_s, so the force is continuous with a spectrum rolling
  off as 1/omega^2 above 1/T_s) and a slow gust process (OU, T_g). Exact
  discretisation per integration substep; Gaussian numbers are drawn in blocks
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

    wave_surge_std_n: float = param(150.0, min=0.0)
    wave_sway_std_n: float = param(250.0, min=0.0)
    wave_yaw_std_nm: float = param(200.0, min=0.0)
    wave_correlation_s: float = param(1.0, min=0.05, max=60.0, doc="T_w: correlation time of the wave forces")
    wave_smoothing_s: float = param(0.3, min=0.01, max=10.0, doc="T_s, band limit of the wave forces")
    gust_surge_std_n: float = param(80.0, min=0.0)
    gust_sway_std_n: float = param(120.0, min=0.0)
    gust_yaw_std_nm: float = param(100.0, min=0.0)
    gust_correlation_s: float = param(20.0, min=0.1, max=600.0, doc="T_g of the wind gusts")


@dataclass(frozen=True)
class SensorNoiseConfig:
    """GNSS and compass noise in sense() (Hemisphere VS330 class receiver; zero disables)."""

    gnss_pos_bias_std_m: float = param(0.3, min=0.0, doc="Gauss-Markov part of the position error")
    gnss_pos_bias_time_s: float = param(30.0, min=0.1, doc="its correlation time")
    gnss_pos_white_std_m: float = param(0.05, min=0.0)
    gnss_vel_std_mps: float = param(0.05, min=0.0)
    heading_std_deg: float = param(0.2, min=0.0)
    yaw_rate_std_dps: float = param(0.2, min=0.0)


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
        tw, ts, tg = f.wave_correlation_s, f.wave_smoothing_s, f.gust_correlation_s
        self._a_w, self._b = math.exp(-h / tw), math.exp(-h / ts)
        self._a_g = math.exp(-h / tg)
        # OU std so that the smoothed wave force has the configured std: var_y = var_x T_w / (T_w + T_s)
        wave = np.array([f.wave_surge_std_n, f.wave_sway_std_n, f.wave_yaw_std_nm]) * math.sqrt((tw + ts) / tw)
        gust = np.array([f.gust_surge_std_n, f.gust_sway_std_n, f.gust_yaw_std_nm])
        self._in_w = (wave * math.sqrt(1.0 - self._a_w**2)).tolist()
        self._in_g = (gust * math.sqrt(1.0 - self._a_g**2)).tolist()
        x0 = rng.standard_normal(6)
        self._x = (wave * x0[:3]).tolist()  # OU wave state
        self._y = list(self._x)  # smoothed wave force
        self._g = (gust * x0[3:]).tolist()  # gusts
        self._block = np.empty((0, 6))
        self._k = 0
        self.std = tuple(math.hypot(w, g) for w, g in zip(
            (f.wave_surge_std_n, f.wave_sway_std_n, f.wave_yaw_std_nm), gust.tolist(), strict=True))
        self._update()

    def _update(self) -> None:
        self.force = (self._y[0] + self._g[0], self._y[1] + self._g[1], self._y[2] + self._g[2])

    def advance(self) -> None:
        """Move the forces on by one substep."""
        if not self.active:
            return
        if self._k >= len(self._block):
            self._block = self._rng.standard_normal((_BLOCK, 6)).tolist()
            self._k = 0
        xi = self._block[self._k]
        self._k += 1
        a_w, b, a_g = self._a_w, self._b, self._a_g
        x, y, g = self._x, self._y, self._g
        for i in range(3):
            x[i] = a_w * x[i] + self._in_w[i] * xi[i]
            y[i] = b * y[i] + (1.0 - b) * x[i]
            g[i] = a_g * g[i] + self._in_g[i] * xi[3 + i]
        self._update()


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
