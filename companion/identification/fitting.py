"""Parameter identification (Paper B Sec. 3.4, Appendix A Algorithms 1-4).

- eq. (11): l1-regularised weighted least squares (lasso), solved by
  scikit-learn's coordinate-descent :class:`~sklearn.linear_model.Lasso` with
  sample weights. Scaling: with weights normalised to mean 1, sklearn's
  objective (1/(2N)) sum W (y - phi b)^2 + alpha |b|_1 is eq. (11) / 2 with
  alpha = lambda / 2, so ``lambda`` here is the paper's.
- Algorithm 1: lambda by leave-one-out CV where "one" is a group of
  neighbouring measurements (same input, up/down staircases and mirror
  images; Sec. 3.4.2), via sklearn's LeaveOneGroupOut.
- Algorithm 2: the damping terms sigma_U, sigma_r (regressor eq. 12).
- Algorithm 3: (a, b) of tanh(a (U - b)) by the same CV on unregularised
  weighted least squares (eq. 9, LAPACK lstsq), plus lambda_hyp |[a b]|_1.
- Algorithm 4: the inertia terms m_U, m_r (regressor eq. 13).

Each measurement set has its own zero-mean, unit-variance normalisation of
x (Sec. 3.3.3); (a, b) act on the normalised U.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import Lasso, lasso_path
from sklearn.model_selection import LeaveOneGroupOut

from companion.config import param
from companion.identification.extraction import DataSet
from companion.model.vessel_model import Normalisation, TermParams, inertia_regressor, poly_regressor


@dataclass(frozen=True)
class FittingConfig:
    """Grids and tuning of Algorithms 1 and 3 (the paper gives none of their values)."""

    lambdas: tuple[float, float, int] = param((1e-7, 1e-1, 25), doc="log grid (min, max, n) of lambda, Algorithm 1")
    tanh_a: tuple[float, ...] = param((0.5, 1.0, 2.0, 3.0, 5.0, 8.0), doc="grid of a (1/normalised U), Algorithm 3")
    tanh_b: tuple[float, ...] = param((-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0),
                                      doc="grid of b (normalised U), Algorithm 3")
    hyper_l1_rel: float = param(1e-3, min=0.0, doc="lambda_hyp of Algorithm 3, relative to the weighted variance of y")
    lasso_max_iter: int = param(20000, min=100)
    lasso_tol: float = param(1e-6, min=0.0)

    def lambda_grid(self) -> np.ndarray:
        lo, hi, n = self.lambdas
        return np.geomspace(lo, hi, int(n))


def normalisation_of(x: np.ndarray) -> Normalisation:
    """Zero-mean, unit-variance normalisation of a measurement set's x (Sec. 3.3.3)."""
    mean = x.mean(axis=0)
    std = x.std(axis=0)
    std = np.where(std > 1e-12, std, 1.0)
    return Normalisation((float(mean[0]), float(mean[1])), (float(std[0]), float(std[1])))


def _normed(x: np.ndarray, norm: Normalisation) -> tuple[np.ndarray, np.ndarray]:
    return (x[:, 0] - norm.mean[0]) / norm.scale[0], (x[:, 1] - norm.mean[1]) / norm.scale[1]


def weighted_loss(phi: np.ndarray, y: np.ndarray, w: np.ndarray, beta: np.ndarray) -> float:
    """Eq. (9): (1/N) sum W_ii (y_i - phi_i^T beta)^2."""
    return float(np.mean(w * (y - phi @ beta) ** 2))


def lasso(phi: np.ndarray, y: np.ndarray, w: np.ndarray, lam: float, cfg: FittingConfig | None = None) -> np.ndarray:
    """Eq. (11) with R = |.|_1: the lasso solution beta for the paper's lambda (weights normalised to mean 1)."""
    cfg = cfg or FittingConfig()
    model = Lasso(alpha=lam / 2.0, fit_intercept=False, max_iter=cfg.lasso_max_iter, tol=cfg.lasso_tol,
                  selection="cyclic")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # at the smallest lambdas; CV judges the result
        model.fit(phi, y, sample_weight=w / np.mean(w))
    return np.asarray(model.coef_, dtype=float)


def _lasso_path(phi: np.ndarray, y: np.ndarray, w: np.ndarray, lambdas: np.ndarray, cfg: FittingConfig) -> np.ndarray:
    """Lasso solutions for decreasing ``lambdas`` (columns), by sklearn's warm-started coordinate descent.

    Without an intercept the weighted problem is the unweighted one on rows scaled by sqrt(W).
    """
    sw = np.sqrt(w / np.mean(w))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        _, coefs, _ = lasso_path(phi * sw[:, None], y * sw, alphas=lambdas / 2.0, max_iter=cfg.lasso_max_iter,
                                 tol=cfg.lasso_tol)
    return coefs


def weighted_lstsq(phi: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Eq. (10): the minimiser of eq. (9) (minimum-norm where rank deficient; LAPACK)."""
    sw = np.sqrt(w)
    beta, *_ = np.linalg.lstsq(phi * sw[:, None], y * sw, rcond=None)
    return beta


@dataclass(frozen=True)
class CVResult:
    """Algorithm 1: mean validation loss per lambda, and the chosen lambda."""

    lambdas: tuple[float, ...]
    loss: tuple[float, ...]
    best_lambda: float
    n_groups: int


def cv_lambda(phi: np.ndarray, y: np.ndarray, w: np.ndarray, groups: np.ndarray,
              cfg: FittingConfig | None = None, lambdas: np.ndarray | None = None) -> CVResult:
    """Algorithm 1: lambda minimising the leave-one-group-out validation loss (eq. 9) of the lasso."""
    cfg = cfg or FittingConfig()
    lambdas = cfg.lambda_grid() if lambdas is None else np.asarray(lambdas, dtype=float)
    splits = list(LeaveOneGroupOut().split(phi, y, groups))
    if len(splits) < 3:
        raise ValueError(f"need at least 3 groups for leave-one-out CV, got {len(splits)}")
    loss = np.zeros(len(lambdas))
    order = np.argsort(lambdas)[::-1]  # lasso_path runs from large to small, warm-starting each
    for tr, va in splits:
        betas = _lasso_path(phi[tr], y[tr], w[tr], lambdas[order], cfg)
        for k, i in enumerate(order):
            loss[i] += weighted_loss(phi[va], y[va], w[va], betas[:, k]) / len(splits)
    best = float(lambdas[int(np.argmin(loss))])
    return CVResult(tuple(float(v) for v in lambdas), tuple(float(v) for v in loss), best, len(splits))


@dataclass(frozen=True)
class HyperResult:
    """Algorithm 3: CV loss over the (a, b) grid and the chosen pair."""

    a_grid: tuple[float, ...]
    b_grid: tuple[float, ...]
    loss: tuple[tuple[float, ...], ...]  # [i][j] for a_i, b_j
    a: float
    b: float


def cv_tanh_hyperparameters(xn_u: np.ndarray, xn_r: np.ndarray, y: np.ndarray, w: np.ndarray, groups: np.ndarray,
                            cfg: FittingConfig | None = None) -> HyperResult:
    """Algorithm 3 on normalised states: (a, b) minimising the CV loss of eq. (9) + lambda_hyp |[a b]|_1."""
    cfg = cfg or FittingConfig()
    splits = list(LeaveOneGroupOut().split(xn_u, y, groups))
    if len(splits) < 3:
        raise ValueError(f"need at least 3 groups for leave-one-out CV, got {len(splits)}")
    lam_hyp = cfg.hyper_l1_rel * float(np.average((y - np.average(y, weights=w)) ** 2, weights=w))
    loss = np.zeros((len(cfg.tanh_a), len(cfg.tanh_b)))
    for i, a in enumerate(cfg.tanh_a):
        for j, b in enumerate(cfg.tanh_b):
            phi = inertia_regressor(xn_u, xn_r, a, b)
            for tr, va in splits:
                beta = weighted_lstsq(phi[tr], y[tr], w[tr])
                loss[i, j] += (weighted_loss(phi[va], y[va], w[va], beta) + lam_hyp * (abs(a) + abs(b))) / len(splits)
    i, j = np.unravel_index(int(np.argmin(loss)), loss.shape)
    return HyperResult(tuple(cfg.tanh_a), tuple(cfg.tanh_b), tuple(tuple(float(v) for v in row) for row in loss),
                       float(cfg.tanh_a[i]), float(cfg.tanh_b[j]))


@dataclass(frozen=True)
class TermFit:
    """One identified term with how it was chosen."""

    term: TermParams
    cv: CVResult
    hyper: HyperResult | None
    train_rms: float
    n: int


def fit_damping(ds: DataSet, cfg: FittingConfig | None = None) -> tuple[TermFit, TermFit]:
    """Algorithm 2: sigma_U and sigma_r from D_sigma (ds.y columns [tau_m, tau_delta])."""
    cfg = cfg or FittingConfig()
    norm = normalisation_of(ds.x)
    phi = poly_regressor(*_normed(ds.x, norm))
    fits = []
    for col in (0, 1):
        y = ds.y[:, col]
        cv = cv_lambda(phi, y, ds.weight, ds.group, cfg)
        beta = lasso(phi, y, ds.weight, cv.best_lambda, cfg)
        rms = float(np.sqrt(np.average((phi @ beta - y) ** 2, weights=ds.weight)))
        fits.append(TermFit(TermParams(tuple(float(v) for v in beta), norm), cv, None, rms, len(ds)))
    return fits[0], fits[1]


def fit_inertia(ds: DataSet, cfg: FittingConfig | None = None) -> TermFit:
    """Algorithm 4 for one inertia term: (a, b) by Algorithm 3, lambda by Algorithm 1, then the lasso."""
    cfg = cfg or FittingConfig()
    norm = normalisation_of(ds.x)
    xu, xr = _normed(ds.x, norm)
    y = np.asarray(ds.y, dtype=float)
    hyper = cv_tanh_hyperparameters(xu, xr, y, ds.weight, ds.group, cfg)
    phi = inertia_regressor(xu, xr, hyper.a, hyper.b)
    cv = cv_lambda(phi, y, ds.weight, ds.group, cfg)
    beta = lasso(phi, y, ds.weight, cv.best_lambda, cfg)
    rms = float(np.sqrt(np.average((phi @ beta - y) ** 2, weights=ds.weight)))
    return TermFit(TermParams(tuple(float(v) for v in beta), norm, hyper.a, hyper.b), cv, hyper, rms, len(ds))


def fit_linear_terms(d_sigma: DataSet, d_mu: DataSet, d_mr: DataSet) -> tuple[TermParams, ...]:
    """The baseline: a linear first-order model on the same data -- sigma linear in [1, U, r]
    (weighted least squares on D_sigma) and constant inertias (weighted means of D_mU, D_mr).
    Returned as eq. 12/13 terms (the other coefficients zero) so VesselModel evaluates it."""
    norm = normalisation_of(d_sigma.x)
    xu, xr = _normed(d_sigma.x, norm)
    phi = np.stack([np.ones_like(xu), xu, xr], axis=-1)
    terms = []
    for col in (0, 1):
        b = weighted_lstsq(phi, d_sigma.y[:, col], d_sigma.weight)
        terms.append(TermParams(tuple(float(v) for v in b) + (0.0,) * 12, norm))
    for ds in (d_mu, d_mr):
        m = float(np.average(ds.y, weights=ds.weight))
        terms.append(TermParams((m,) + (0.0,) * 15, Normalisation()))
    return tuple(terms)
