"""NCV Kalman filter, PDAF and retrodiction against hand-computed numbers (Paper D eqs. 1-9)."""

import numpy as np
import pytest

from companion.tracking.ncv_kf import H, NcvFilter, process_noise, transition
from companion.tracking.pdaf import association_probabilities, gate_threshold, pdaf_update
from companion.tracking.retrodiction import retrodict


def test_matrices_are_paper_d_eqs_3_and_4():
    f = transition(2.4)
    assert f[0, 1] == 2.4 and f[2, 3] == 2.4 and f[1, 0] == 0.0
    q = process_noise(2.4, 0.5)
    # q^2 [T^4/4, T^3/2; T^3/2, T^2] = 0.25 * [8.2944, 6.912; 6.912, 5.76]
    assert q[0, 0] == pytest.approx(2.0736) and q[0, 1] == pytest.approx(1.728) and q[1, 1] == pytest.approx(1.44)
    assert q[2, 2] == pytest.approx(2.0736) and q[0, 2] == 0.0
    from filterpy.common import Q_discrete_white_noise

    assert q == pytest.approx(Q_discrete_white_noise(dim=2, dt=2.4, var=0.25, block_size=2, order_by_dim=True))


def test_one_predict_update_step_by_hand():
    kf = NcvFilter(0.0, np.array([0.0, 1.0, 0.0, 0.0]), np.diag([100.0, 4.0, 100.0, 4.0]), q_mps2=0.5, r_m=6.86)
    kf.predict_to(2.4)
    # x = F x0 ; P = F P0 F^T + Q, north axis by hand
    assert kf.x == pytest.approx([2.4, 1.0, 0.0, 0.0])
    assert kf.P[0, 0] == pytest.approx(100 + 2.4**2 * 4 + 2.0736)  # 125.1136
    assert kf.P[0, 1] == pytest.approx(2.4 * 4 + 1.728)  # 11.328
    assert kf.P[1, 1] == pytest.approx(4 + 1.44)
    kf.update(np.array([3.0, 0.5]))
    s = 125.1136 + 6.86**2  # innovation variance per axis
    k_p, k_v = 125.1136 / s, 11.328 / s
    assert kf.x[0] == pytest.approx(2.4 + k_p * 0.6)
    assert kf.x[1] == pytest.approx(1.0 + k_v * 0.6)
    assert kf.x[2] == pytest.approx(125.1136 / s * 0.5)
    assert kf.P[0, 0] == pytest.approx((1 - k_p) * 125.1136)
    with pytest.raises(ValueError):
        kf.predict_to(1.0)


def test_pdaf_known_clutter_example():
    # S = P_pos + R = 50 + 50 = 100 I; plots at innovations (0,0), (10,0) and clutter at (40,0) (d^2 = 16, out of gate)
    x_pred = np.zeros(4)
    p_pred = np.diag([50.0, 1.0, 50.0, 1.0])
    r = 50.0 * np.eye(2)
    plots = np.array([[0.0, 0.0], [10.0, 0.0], [40.0, 0.0]])
    res = pdaf_update(x_pred, p_pred, H, r, plots, detection_probability=0.9, gate_probability=0.99,
                      clutter_density_per_m2=1e-4)
    assert list(res.validated) == [0, 1]
    # by hand: N(0;S) = 1/(200 pi) = 1.5915e-3; L1 = 0.9 N / 1e-4 = 14.324; L2 = L1 e^-0.5 = 8.688;
    # denominator 1 - 0.891 + 23.012 = 23.121
    assert res.beta0 == pytest.approx(0.0047144, rel=1e-4)
    assert res.betas == pytest.approx([0.619525, 0.375761], rel=1e-5)
    assert res.beta0 + res.betas.sum() == pytest.approx(1.0)
    # x = x_pred + K nu with K_pos = 50/100 and nu = beta2 * (10, 0)
    assert res.x[0] == pytest.approx(1.878804, rel=1e-5)
    assert res.x[2] == pytest.approx(0.0)
    # spread of innovations inflates the covariance above the single-plot update 25
    p_c = 25.0
    spread = 0.5**2 * (0.375761 * 100 - (0.375761 * 10) ** 2)
    assert res.p[0, 0] == pytest.approx(0.0047144 * 50 + (1 - 0.0047144) * p_c + spread, rel=1e-4)
    assert gate_threshold(0.99) == pytest.approx(9.2103, rel=1e-4)


def test_no_plot_in_gate_keeps_prediction():
    p = np.diag([50.0, 1.0, 50.0, 1.0])
    res = pdaf_update(np.zeros(4), p, H, 50 * np.eye(2), np.array([[100.0, 0.0]]), 0.9, 0.99, 1e-4)
    assert res.beta0 == 1.0 and res.validated.size == 0
    assert np.array_equal(res.p, p)


def test_association_probabilities_favour_the_closer_plot():
    b0, b = association_probabilities(np.array([[1.0, 0.0], [5.0, 5.0]]), 25 * np.eye(2), 0.9, 0.99, 1e-5)
    assert b[0] > b[1] > 0.0 and b0 < 0.05


def test_retrodiction_recovers_a_straight_line_and_smooths_noise():
    times = np.arange(5) * 2.4
    truth = [np.array([10 + 3 * t, 3.0, -5 + 4 * t, 4.0]) for t in times]
    p = np.diag([25.0, 2.0, 25.0, 2.0])
    r = retrodict(times, truth, [p] * 5)
    assert r.time_s == pytest.approx(9.6) and r.scans == 5
    assert r.x == pytest.approx(truth[-1])
    rng = np.random.default_rng(3)
    v_err_raw, v_err_retro = [], []
    for _ in range(300):
        noisy = [x + rng.multivariate_normal(np.zeros(4), p) for x in truth]
        v_err_raw.append(noisy[-1][1] - 3.0)
        v_err_retro.append(retrodict(times, noisy, [p] * 5).x[1] - 3.0)
    assert np.std(v_err_retro) < 0.5 * np.std(v_err_raw)
    with pytest.raises(ValueError):
        retrodict(times[:1], truth[:1], [p])
