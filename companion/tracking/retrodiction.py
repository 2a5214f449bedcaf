"""Least-squares retrodiction over the last N_s scans, Paper D eqs. 5-9.

Assume straight-line motion over the window (eq. 5); each PDAF posterior is
x_hat_k|k = F(t_k - t_K†) x_K† + e_k, e_k ~ N(0, P_k|k) (eq. 6), and the
window-start state is the weighted least-squares solution (eq. 7)

    x_bar_K† = (F_r^T W F_r)^-1 F_r^T W x_hat_r,    W = P_r^-1,

with F_r, x_hat_r stacked and P_r block-diagonal (eqs. 8-9). The paper prints
the weight as P_r; the least-squares estimate under the stated noise model
(eq. 6) weights by the inverse covariance, which is what is implemented here.
The retrodicted state at the newest scan K is F(t_K - t_K†) x_bar_K† (eq. 5).
It is only a post-processing step for the output to COLAV (Paper D): the
PDAF itself is never fed back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from companion.tracking.ncv_kf import transition


@dataclass(frozen=True)
class Retrodicted:
    time_s: float  # t_K, the newest scan in the window
    x: np.ndarray  # [p_N, v_N, p_E, v_E] at t_K
    p: np.ndarray  # covariance of x (treats the e_k as independent, so optimistic)
    scans: int  # number of posteriors used


def retrodict(times_s, states, covariances, informations=None) -> Retrodicted:
    """Eqs. 7-9 over the given posteriors (oldest first); returns the state at the newest time.

    ``informations`` (the inverses P^-1, if the caller has them) saves the inversions."""
    times = np.asarray(times_s, dtype=float)
    n = len(times)
    if n < 2:
        raise ValueError("retrodiction needs at least two scans")
    t0 = times[0]
    w = np.array([np.linalg.inv(p) for p in covariances] if informations is None else informations)
    f = np.zeros((n, 4, 4))  # F_r blocks of eq. 8
    f[:, [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    f[:, 0, 1] = f[:, 2, 3] = times - t0
    ftw = f.transpose(0, 2, 1) @ w  # F_k^T W_k
    info = (ftw @ f).sum(axis=0)  # F_r^T W F_r
    rhs = (ftw @ np.asarray(states, dtype=float).reshape(n, 4, 1)).sum(axis=0)[:, 0]  # F_r^T W x_r
    p_start = np.linalg.inv(info)
    x_start = p_start @ rhs
    f_k = transition(times[-1] - t0)
    return Retrodicted(float(times[-1]), f_k @ x_start, f_k @ p_start @ f_k.T, n)
