"""Probabilistic data association filter (PDAF) update, Bar-Shalom & Li (1995),
as used by Paper D Sec. 3 for each radar track (a parallel bank of PDAFs).

Parametric (Poisson clutter) PDAF: with the validated plots z_i, innovations
nu_i = z_i - H x_pred and innovation covariance S,

    L_i    = P_D N(nu_i; 0, S) / lambda
    beta_i = L_i / (1 - P_D P_G + sum_j L_j),   beta_0 = (1 - P_D P_G) / (...)

and the update x = x_pred + K nu,  nu = sum_i beta_i nu_i,
P = beta_0 P_pred + (1 - beta_0) P_c + K (sum_i beta_i nu_i nu_i^T - nu nu^T) K^T,
P_c = P_pred - K S K^T, K = P_pred H^T S^-1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.stats import chi2


@lru_cache(maxsize=32)
def gate_threshold(gate_probability: float, dim: int = 2) -> float:
    """gamma with P(chi^2_dim <= gamma) = P_G (the validation gate)."""
    return float(chi2.ppf(gate_probability, dim))


def mahalanobis_sq(innovations: np.ndarray, s: np.ndarray, s_inv: np.ndarray | None = None) -> np.ndarray:
    """nu_i^T S^-1 nu_i for each row of ``innovations`` (n x 2)."""
    s_inv = np.linalg.inv(s) if s_inv is None else s_inv
    return np.einsum("ij,jk,ik->i", innovations, s_inv, innovations)


def association_probabilities(innovations: np.ndarray, s: np.ndarray, detection_probability: float,
                              gate_probability: float, clutter_density_per_m2: float,
                              d2: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """(beta_0, beta_1..m) for the validated innovations (m x 2): probability that
    none / plot i is the target (parametric PDAF). ``d2``: their nu^T S^-1 nu, if known."""
    pd, pg, lam = detection_probability, gate_probability, clutter_density_per_m2
    nu = np.asarray(innovations, dtype=float).reshape(-1, 2)
    d2 = mahalanobis_sq(nu, s) if d2 is None else d2
    norm = 1.0 / (2.0 * math.pi * math.sqrt(s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]))
    likelihood_ratio = pd * norm * np.exp(-0.5 * d2) / lam
    denom = 1.0 - pd * pg + likelihood_ratio.sum()
    return (1.0 - pd * pg) / denom, likelihood_ratio / denom


@dataclass(frozen=True)
class PdafResult:
    x: np.ndarray  # posterior state
    p: np.ndarray  # posterior covariance
    beta0: float  # probability that no validated plot is the target
    betas: np.ndarray  # per validated plot
    validated: np.ndarray  # indices of the plots inside the gate


def pdaf_update(x_pred: np.ndarray, p_pred: np.ndarray, h: np.ndarray, r: np.ndarray, plots: np.ndarray,
                detection_probability: float, gate_probability: float,
                clutter_density_per_m2: float) -> PdafResult:
    """Gate ``plots`` (n x 2) and do the PDAF measurement update."""
    x_pred = np.asarray(x_pred, dtype=float).reshape(-1)
    ph_t = p_pred @ h.T
    s = h @ ph_t + r
    plots = np.asarray(plots, dtype=float).reshape(-1, 2)
    det = s[0, 0] * s[1, 1] - s[0, 1] * s[1, 0]
    s_inv = np.array([[s[1, 1], -s[0, 1]], [-s[1, 0], s[0, 0]]]) / det
    innovations = plots - h @ x_pred
    d2 = mahalanobis_sq(innovations, s, s_inv)
    validated = np.flatnonzero(d2 <= gate_threshold(gate_probability))
    if validated.size == 0:
        return PdafResult(x_pred, p_pred, 1.0, np.zeros(0), validated)
    nu_i = innovations[validated]
    beta0, betas = association_probabilities(nu_i, s, detection_probability, gate_probability,
                                             clutter_density_per_m2, d2[validated])
    k = ph_t @ s_inv
    nu = betas @ nu_i
    x = x_pred + k @ nu
    p_c = p_pred - k @ s @ k.T
    spread = (nu_i * betas[:, None]).T @ nu_i - np.outer(nu, nu)
    p = beta0 * p_pred + (1.0 - beta0) * p_c + k @ spread @ k.T
    return PdafResult(x, 0.5 * (p + p.T), beta0, betas, validated)
