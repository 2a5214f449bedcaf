"""The elliptical COLREGs ship domain and penalty of Paper F (eqs. 29-36).

Relative position is taken in the obstacle body frame (x ahead along the
obstacle course, y to its starboard). The relative bearing beta of eq. (30)
is the bearing of the own ship from the obstacle relative to the obstacle's
course, so beta = 0 is dead ahead of the obstacle: with a_k = 2 b_k this puts
the long axis ahead and the starboard expansion c_k = b_k + d_COLREGs on the
obstacle's starboard side, as Fig. 14 and the text describe.
Everything is vectorised: x, y of any (broadcast) shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ShipDomain:
    """Region sizes (Paper F/H Table 2): a_k major (ahead), b_k minor (astern/port),
    c_k = b_k + d_COLREGs (starboard), k = 0 collision, 1 safety, 2 margin."""

    a_m: tuple[float, float, float] = (50.0, 150.0, 250.0)
    b_m: tuple[float, float, float] = (25.0, 75.0, 125.0)
    d_colregs_m: float = 100.0
    gamma_1: float = 0.1

    def __post_init__(self):
        if not (0 < self.b_m[0] < self.b_m[1] < self.b_m[2]) or not (0 < self.a_m[0] < self.a_m[1] < self.a_m[2]):
            raise ValueError("ship-domain sizes must be positive and grow from collision to margin")
        if any(a < b for a, b in zip(self.a_m, self.b_m, strict=True)):
            raise ValueError("major axes a_k must not be smaller than minor axes b_k")
        if self.d_colregs_m <= 0 or not 0 < self.gamma_1 < 1:
            raise ValueError("d_COLREGs must be > 0 and gamma_1 in (0, 1)")


def body_frame(rel_north, rel_east, obstacle_course_rad):
    """Own-ship position relative to the obstacle, rotated into the obstacle body frame."""
    c = np.cos(obstacle_course_rad)
    s = np.sin(obstacle_course_rad)
    return rel_north * c + rel_east * s, -rel_north * s + rel_east * c


def region_size(x, y, a: float, b: float, c: float):
    """D_k(beta) of eq. (33) at the bearing of the point (x, y) (body frame); at the origin
    it returns b."""
    sx = np.where(x >= 0, a, b)
    sy = np.where(y >= 0, c, b)
    d = np.sqrt(x * x + y * y)
    xs = x / sx
    ys = y / sy
    rho = np.sqrt(xs * xs + ys * ys)
    return np.where(rho > 0, d / np.where(rho > 0, rho, 1.0), b)


def region_size_at_bearing(beta_rad, a: float, b: float, c: float):
    """Eq. (33) written with the bearing, as in the paper (for tests and plots)."""
    beta = np.asarray(beta_rad, dtype=float)
    cb, sb = np.cos(beta), np.sin(beta)
    return np.select(
        [beta < -np.pi / 2, beta < 0, beta < np.pi / 2],
        [np.full_like(beta, b), a * b / np.sqrt((b * cb) ** 2 + (a * sb) ** 2),
         a * c / np.sqrt((c * cb) ** 2 + (a * sb) ** 2)],
        b * c / np.sqrt((c * cb) ** 2 + (b * sb) ** 2))


def inner_penalty(x, y, d, d0, domain: ShipDomain):
    """Eqs. (35)-(36): 1 inside D0* (the port half of the collision region mirrored about the
    obstacle surge axis), falling linearly with y_b, the distance from D0* along the
    obstacle's y-axis, across the starboard expansion; 0 outside the collision region."""
    a0, b0 = domain.a_m[0], domain.b_m[0]
    d0_star = region_size(x, -np.abs(y), a0, b0, b0)
    y_star = np.where(x >= 0, b0 * np.sqrt(np.clip(1 - (x / a0) ** 2, 0, None)),
                      np.sqrt(np.clip(b0**2 - x**2, 0, None)))
    y_b = np.clip(np.abs(y) - y_star, 0, None)
    mid = np.clip(1 - y_b / domain.d_colregs_m, 0, 1)
    return np.where(d < d0_star, 1.0, np.where(d < d0, mid, 0.0))


def margin_radius(domain: ShipDomain) -> float:
    """The largest extent of the margin region: beyond it the penalty is zero."""
    return max(domain.a_m[2], domain.b_m[2] + domain.d_colregs_m)


def colregs_penalty(x, y, domain: ShipDomain):
    """Eq. (34): the elliptical COLREGs penalty at body-frame points (x, y).

    Returns (penalty, inside_collision_region)."""
    a, b, dc, g1 = domain.a_m, domain.b_m, domain.d_colregs_m, domain.gamma_1
    d = np.sqrt(x * x + y * y)
    d0, d1, d2 = (region_size(x, y, a[k], b[k], b[k] + dc) for k in range(3))
    outer = np.where(d < d0, 1.0,
                     np.where(d < d1, 1 + (g1 - 1) * (d - d0) / (d1 - d0),
                              np.where(d < d2, g1 - g1 * (d - d1) / (d2 - d1), 0.0)))
    inside = d < d0
    return outer + inner_penalty(x, y, d, d0, domain), inside
