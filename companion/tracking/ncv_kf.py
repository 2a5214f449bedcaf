"""Nearly-constant-velocity (NCV) Kalman filter of one target, Paper D eqs. 1-4.

State x = [p_N, v_N, p_E, v_E] (the paper's order), position measurements
z = H x + w with w ~ N(0, r^2 I). The filter is filterpy's ``KalmanFilter``;
F(T) and Q(T) are built for the actual time step T between updates (Q is
eq. 4, the discrete white-noise acceleration model).
"""

from __future__ import annotations

import numpy as np
from filterpy.kalman import KalmanFilter

#: H extracts [p_N, p_E] from [p_N, v_N, p_E, v_E] (eq. 2).
H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])

#: Index permutation from the paper's order to companion.state.Track's [N, E, vN, vE].
TO_TRACK_ORDER = np.array([0, 2, 1, 3])


def transition(dt_s: float) -> np.ndarray:
    """F(T) of eq. 3."""
    return np.array([[1.0, dt_s, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, dt_s], [0.0, 0.0, 0.0, 1.0]])


def process_noise(dt_s: float, q_mps2: float) -> np.ndarray:
    """Q(T) of eq. 4: q^2 [[T^4/4, T^3/2], [T^3/2, T^2]] per axis.

    Written out rather than filterpy's Q_discrete_white_noise (which gives the
    same matrix, see the tests) because that builds it with scipy block_diag,
    10x slower, and this runs twice per track and scan."""
    t2 = dt_s * dt_s
    a, b, c = 0.25 * t2 * t2, 0.5 * t2 * dt_s, t2
    q2 = q_mps2 * q_mps2
    return q2 * np.array([[a, b, 0.0, 0.0], [b, c, 0.0, 0.0], [0.0, 0.0, a, b], [0.0, 0.0, b, c]])


class NcvFilter:
    """One target's NCV Kalman filter (filterpy) with an explicit time stamp."""

    def __init__(self, time_s: float, x0: np.ndarray, p0: np.ndarray, q_mps2: float = 0.5, r_m: float = 6.86):
        self.kf = KalmanFilter(dim_x=4, dim_z=2)
        self.kf.x = np.asarray(x0, dtype=float).reshape(4, 1)
        self.kf.P = np.asarray(p0, dtype=float).reshape(4, 4).copy()
        self.kf.H = H
        self.kf.R = np.eye(2) * r_m**2
        self.q_mps2 = q_mps2
        self.time_s = time_s

    @classmethod
    def from_position(cls, time_s: float, north_m: float, east_m: float, speed_std_mps: float,
                      q_mps2: float = 0.5, r_m: float = 6.86) -> NcvFilter:
        """A track started from one plot: zero velocity with ``speed_std_mps`` per axis."""
        p0 = np.diag([r_m**2, speed_std_mps**2, r_m**2, speed_std_mps**2])
        return cls(time_s, np.array([north_m, 0.0, east_m, 0.0]), p0, q_mps2, r_m)

    @property
    def x(self) -> np.ndarray:
        """State [p_N, v_N, p_E, v_E] (a 1-D view)."""
        return self.kf.x[:, 0]

    @property
    def P(self) -> np.ndarray:  # noqa: N802 - the paper's symbol
        return self.kf.P

    @property
    def R(self) -> np.ndarray:  # noqa: N802
        return self.kf.R

    def predict_to(self, time_s: float) -> None:
        """Time update with F(T), Q(T) for T = time_s - self.time_s (eqs. 1, 3, 4)."""
        dt = time_s - self.time_s
        if dt < 0.0:
            raise ValueError(f"cannot predict backwards: {time_s} < {self.time_s}")
        if dt > 0.0:
            self.kf.predict(F=transition(dt), Q=process_noise(dt, self.q_mps2))
        self.time_s = time_s

    def innovation_covariance(self) -> np.ndarray:
        """S = H P H^T + R at the current (predicted) state."""
        return H @ self.kf.P @ H.T + self.kf.R

    def update(self, z: np.ndarray) -> None:
        """Standard Kalman measurement update with one plot z = [N, E] (eq. 2)."""
        self.kf.update(np.asarray(z, dtype=float).reshape(2, 1))

    def set_posterior(self, x: np.ndarray, p: np.ndarray) -> None:
        """Install an externally computed posterior (the PDAF update)."""
        self.kf.x = np.asarray(x, dtype=float).reshape(4, 1)
        self.kf.P = 0.5 * (p + p.T)

    def predicted(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(x, P) predicted to ``time_s`` without changing the filter."""
        dt = time_s - self.time_s
        f = transition(dt)
        return f @ self.x, f @ self.kf.P @ f.T + process_noise(abs(dt), self.q_mps2)
