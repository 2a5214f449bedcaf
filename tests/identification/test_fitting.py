"""Lasso, leave-one-group-out CV and the tanh hyperparameters (Paper B Sec. 3.4, Algorithms 1-4),
on synthetic data with known answers."""

import numpy as np
import pytest

from companion.identification.extraction import DataSet
from companion.identification.fitting import (
    FittingConfig,
    cv_lambda,
    cv_tanh_hyperparameters,
    fit_damping,
    fit_inertia,
    lasso,
    weighted_loss,
)
from companion.model.vessel_model import VesselModel, VesselModelParams, inertia_regressor, poly_regressor

BETA = np.zeros(15)
BETA[[0, 1, 2, 4, 9]] = [0.4, 0.3, 0.5, 0.06, -0.02]  # 1, U, r, U r, r^3


def _grid(n_u=9, n_r=7):
    u, r = np.meshgrid(np.linspace(-1.6, 1.6, n_u), np.linspace(-1.5, 1.5, n_r))
    return u.ravel(), r.ravel()


def test_lasso_recovers_a_known_sparse_polynomial():
    u, r = _grid()
    phi = poly_regressor(u, r)
    y = phi @ BETA
    beta = lasso(phi, y, np.ones(len(y)), 1e-6)
    np.testing.assert_allclose(beta, BETA, atol=2e-3)
    # a larger lambda drives the small terms to exactly zero first (sparsity, Sec. 3.4.1)
    sparse = lasso(phi, y, np.ones(len(y)), 5e-2)
    assert np.count_nonzero(sparse) < np.count_nonzero(np.abs(beta) > 1e-9)
    assert sparse[2] != 0.0  # the dominant r term survives


def test_weights_matter():
    """A weight of zero removes an outlier from eq. (9)."""
    u, r = _grid()
    phi = poly_regressor(u, r)
    y = phi @ BETA
    y_bad = y.copy()
    y_bad[0] += 5.0
    w = np.ones(len(y))
    w[0] = 1e-9
    np.testing.assert_allclose(lasso(phi, y_bad, w, 1e-6), BETA, atol=5e-3)
    assert np.max(np.abs(lasso(phi, y_bad, np.ones(len(y)), 1e-6) - BETA)) > 0.05


def test_cv_chooses_a_sensible_lambda():
    """Noisy data in pairs (like up/down staircases, one group each): the CV lambda lies inside the grid,
    its error on fresh noise-free data is close to the best lambda of the grid (oracle) and far below
    the underfitting large lambda (averaged over seeds)."""
    u, r = _grid(6, 5)
    u, r = np.repeat(u, 2), np.repeat(r, 2)
    groups = np.repeat(np.arange(len(u) // 2), 2)
    phi = poly_regressor(u, r)
    w = np.ones(len(u))
    lambdas = np.geomspace(1e-6, 1.0, 13)
    uf, rf = np.random.default_rng(5).uniform(-1.5, 1.5, (2, 400))
    phif = poly_regressor(uf, rf)
    yf = phif @ BETA
    chosen, oracle, largest = [], [], []
    for seed in range(3):
        y = phi @ BETA + np.random.default_rng(seed).normal(0, 0.1, len(u))
        cv = cv_lambda(phi, y, w, groups, lambdas=lambdas)
        assert lambdas[0] < cv.best_lambda < lambdas[-1] and cv.n_groups == len(u) // 2
        errs = [weighted_loss(phif, yf, np.ones(len(yf)), lasso(phi, y, w, lam)) for lam in lambdas]
        chosen.append(errs[list(lambdas).index(cv.best_lambda)])
        oracle.append(min(errs))
        largest.append(errs[-1])
    assert np.mean(chosen) < 2.0 * np.mean(oracle)
    assert np.mean(chosen) < 0.1 * np.mean(largest)


def test_cv_needs_groups():
    phi = poly_regressor(*_grid(2, 1))
    with pytest.raises(ValueError, match="groups"):
        cv_lambda(phi, phi @ BETA, np.ones(2), np.array([0, 1]))


def test_tanh_hyperparameters_are_recovered_algorithm3():
    rng = np.random.default_rng(6)
    u = rng.uniform(-1.7, 1.7, 120)
    r = rng.uniform(-1.5, 1.5, 120)
    y = 0.3 + 0.05 * u - 0.2 * np.tanh(3.0 * (u - 0.5)) + rng.normal(0, 0.005, u.size)
    cfg = FittingConfig(tanh_a=(0.5, 1.0, 3.0, 8.0), tanh_b=(-1.0, 0.0, 0.5, 1.0))
    res = cv_tanh_hyperparameters(u, r, y, np.ones(u.size), np.arange(u.size), cfg)
    assert (res.a, res.b) == (3.0, 0.5)


def test_fit_damping_and_inertia_give_a_model_that_reproduces_the_data():
    """Algorithms 2 and 4 on data from a known model, in physical units (normalised per set)."""
    u, r = np.meshgrid(np.linspace(2, 16, 12), np.linspace(-0.2, 0.2, 9))
    x = np.stack([u.ravel(), r.ravel()], axis=-1)
    sig = np.stack([0.02 + 0.05 * x[:, 0] + 0.001 * x[:, 0] ** 2, 4.0 * x[:, 1] / (1 + 0.05 * x[:, 0])], axis=-1)
    u_norm = (x[:, 0] - x[:, 0].mean()) / x[:, 0].std()
    m_u = 0.3 - 0.1 * np.tanh(5.0 * (u_norm - 0.5))  # (a, b) = (5, 0.5) on the set's normalised U
    groups = np.arange(len(x))
    d_sigma = DataSet(x, sig, np.ones(len(x)), groups)
    d_mu = DataSet(x, m_u, np.ones(len(x)), groups)
    f_su, f_sr = fit_damping(d_sigma, FittingConfig(lambdas=(1e-8, 1e-2, 7)))
    f_mu = fit_inertia(d_mu, FittingConfig(lambdas=(1e-8, 1e-2, 7)))
    model = VesselModel(VesselModelParams("t", f_su.term, f_sr.term, f_mu.term, f_mu.term))
    np.testing.assert_allclose(model.damping(x), sig, atol=0.02)
    np.testing.assert_allclose(model.inertia(x)[:, 0], m_u, atol=0.02)
    assert (f_mu.term.tanh_a, f_mu.term.tanh_b) == (5.0, 0.5) and len(f_mu.term.beta) == 16
    # the tanh regressor acts on the normalised U of the set
    xn = (x[:, 0] - f_mu.term.norm.mean[0]) / f_mu.term.norm.scale[0]
    assert inertia_regressor(xn, 0 * xn, f_mu.term.tanh_a, f_mu.term.tanh_b).shape == (len(x), 16)
