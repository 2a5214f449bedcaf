"""A synthetic vessel with known answers (first-order in U and r), and a vessel wrapper that drops telemetry."""

from __future__ import annotations

import math

from companion.identification.experiment import Sample


class FirstOrderVessel:
    """U_dot = (K_U tau_m - U) / T_U,  r_dot = (K_r tau_delta min(U / 3, 1) - r) / T_r, noise-free.

    Its eq. (4) inertias are m_U = T_U / K_U and (for U >= 3) m_r = T_r / K_r.
    """

    def __init__(self, k_u=16.0, t_u=4.0, k_r=0.2, t_r=1.0, period_s=0.1):
        self.k_u, self.t_u, self.k_r, self.t_r, self.h = k_u, t_u, k_r, t_r, period_s
        self.t = self.n = self.e = self.psi = self.u = self.r = 0.0
        self.cmd = (0.0, 0.0)

    def command(self, throttle, rudder):
        self.cmd = (throttle, rudder)

    def next_sample(self):
        thr, rud = self.cmd
        for _ in range(5):
            h = self.h / 5
            self.u += h * (self.k_u * thr - self.u) / self.t_u
            self.r += h * (self.k_r * rud * min(self.u / 3.0, 1.0) - self.r) / self.t_r
            self.psi = (self.psi + h * self.r + math.pi) % (2 * math.pi) - math.pi
            self.n += h * self.u * math.cos(self.psi)
            self.e += h * self.u * math.sin(self.psi)
            self.t += h
        return Sample(self.t, self.n, self.e, self.u, self.psi, self.r)


class DroppingVessel:
    """Wraps a vessel; samples with time in any of ``windows`` [(t0, t1), ...] are lost."""

    def __init__(self, inner, windows):
        self.inner, self.windows = inner, windows

    def command(self, throttle, rudder):
        self.inner.command(throttle, rudder)

    def next_sample(self):
        s = self.inner.next_sample()
        return None if any(a <= s.time_s <= b for a, b in self.windows) else s
