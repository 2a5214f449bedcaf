"""Closest point of approach and critical point (Paper I Sec. 4.2.2, eqs. 9-11).

All functions are vectorised: positions and velocities of the target
relative to own ship may be scalars or arrays of any common shape (one
element per target). Relative quantities: ``dp = p_o - p`` (target minus own
ship, NED metres) and ``dv = v_o - v`` (m/s).

Degenerate cases, explicitly:

- zero relative velocity (``|dv| < min_relative_speed_mps``): the distance
  never changes, there is no approach, so ``t_CPA = +inf`` and ``d_CPA`` is
  the current range (eq. 9 with its epsilon would give ``t_CPA = 0``, which
  would make a vessel keeping station within the entry distance a permanent
  COLREGs situation; the limit of eq. 9 for ``|dv| -> 0`` is unbounded);
- already inside ``d_crit``: ``t_crit = 0`` (the critical point is now);
- never closer than ``d_crit`` (diverging, or passing outside it): ``t_crit
  = +inf`` (undefined in the paper; +inf fails the EM entry criterion and
  satisfies its exit criterion, eqs. 12-13).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Paper I eq. 9's epsilon (m^2/s^2): only guards the division.
DEFAULT_EPSILON = 1e-6
#: Below this relative speed (m/s) the relative velocity counts as zero.
DEFAULT_MIN_RELATIVE_SPEED_MPS = 0.01


@dataclass(frozen=True)
class CpaResult:
    """CPA figures per target (arrays of the input's broadcast shape)."""

    range_m: np.ndarray
    t_cpa_s: np.ndarray
    d_cpa_m: np.ndarray
    t_crit_s: np.ndarray


def _arrays(*xs):
    return tuple(np.asarray(x, dtype=float) for x in xs)


def time_to_cpa(dp_n, dp_e, dv_n, dv_e, *, epsilon: float = DEFAULT_EPSILON,
                min_relative_speed_mps: float = DEFAULT_MIN_RELATIVE_SPEED_MPS) -> np.ndarray:
    """t_CPA = -(dp . dv) / (|dv|^2 + eps) (Paper I eq. 9); +inf for zero relative velocity."""
    dp_n, dp_e, dv_n, dv_e = _arrays(dp_n, dp_e, dv_n, dv_e)
    dv2 = dv_n * dv_n + dv_e * dv_e
    t = -(dp_n * dv_n + dp_e * dv_e) / (dv2 + epsilon)
    return np.where(dv2 < min_relative_speed_mps**2, np.inf, t)


def distance_at(dp_n, dp_e, dv_n, dv_e, t_s) -> np.ndarray:
    """||dp + t dv|| (Paper I eq. 10 evaluated at ``t_s``); at t = inf the current range."""
    dp_n, dp_e, dv_n, dv_e, t_s = _arrays(dp_n, dp_e, dv_n, dv_e, t_s)
    t = np.where(np.isfinite(t_s), t_s, 0.0)
    return np.hypot(dp_n + t * dv_n, dp_e + t * dv_e)


def time_to_critical(dp_n, dp_e, dv_n, dv_e, d_crit_m: float) -> np.ndarray:
    """Earliest t >= 0 with ||dp + t dv|| = d_crit (Paper I eq. 11, the lower root).

    0 when already inside d_crit, +inf when the distance never falls to d_crit.
    """
    dp_n, dp_e, dv_n, dv_e = _arrays(dp_n, dp_e, dv_n, dv_e)
    a = dv_n * dv_n + dv_e * dv_e
    b = dp_n * dv_n + dp_e * dv_e  # half the linear coefficient
    c = dp_n * dp_n + dp_e * dp_e - d_crit_m * d_crit_m
    disc = b * b - a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        t_low = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    reaches = (a > 0.0) & (disc >= 0.0) & (t_low >= 0.0)
    return np.where(c <= 0.0, 0.0, np.where(reaches, t_low, np.inf))


def cpa(dp_n, dp_e, dv_n, dv_e, *, d_crit_m: float, epsilon: float = DEFAULT_EPSILON,
        min_relative_speed_mps: float = DEFAULT_MIN_RELATIVE_SPEED_MPS) -> CpaResult:
    """Range, t_CPA, d_CPA and t_crit (eqs. 9-11) of targets at ``dp`` moving at ``dv`` relative to own ship."""
    dp_n, dp_e, dv_n, dv_e = _arrays(dp_n, dp_e, dv_n, dv_e)
    t = time_to_cpa(dp_n, dp_e, dv_n, dv_e, epsilon=epsilon, min_relative_speed_mps=min_relative_speed_mps)
    return CpaResult(
        range_m=np.hypot(dp_n, dp_e),
        t_cpa_s=t,
        d_cpa_m=distance_at(dp_n, dp_e, dv_n, dv_e, t),
        t_crit_s=time_to_critical(dp_n, dp_e, dv_n, dv_e, d_crit_m),
    )
