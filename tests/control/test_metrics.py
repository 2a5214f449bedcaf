"""Metrics of Paper B eqs. (25)-(30) and Paper E eqs. (21)-(26) against hand-computed values."""

import math

import numpy as np
import pytest

from companion.control.config import MetricsConfig
from companion.control.metrics import compute_metrics, normalise_table, normalised_error

T = np.array([0.0, 1.0, 2.0, 3.0])


def test_normalised_error_paper_b_and_e():
    cfg = MetricsConfig(speed_span_mps=18.0, yaw_rate_span_rps=0.6, course_span_rad=2 * math.pi)
    e = normalised_error([9.0], [7.2], [0.1], [-0.14], course=False, cfg=cfg)
    assert e[0] == pytest.approx(math.hypot(0.1, 0.4))
    # course error wraps: 179 deg vs -179 deg is 2 deg, not 358
    e = normalised_error([5.0], [5.0], [math.radians(179)], [math.radians(-179)], course=True, cfg=cfg)
    assert e[0] == pytest.approx(math.radians(2) / (2 * math.pi))


def test_iae_ise_iadc_iaew_by_hand():
    err = np.array([0.0, 0.2, 0.2, 0.0])
    thr = np.array([0.3, 0.6, 0.6, 0.3])  # tau_bar = hypot(thr, 0.4): 0.5, 0.7211, 0.7211, 0.5
    rud = np.array([0.4, 0.4, 0.4, 0.4])
    u = np.array([10.0, 10.0, 10.0, 10.0])
    m = compute_metrics(T, err, thr, rud, u, power="tau_m")
    assert m.iae == pytest.approx(0.1 + 0.2 + 0.1)  # trapezoid
    assert m.ise == pytest.approx(0.02 + 0.04 + 0.02)
    assert m.iadc == pytest.approx(2 * (math.hypot(0.6, 0.4) - 0.5))
    assert m.energy == pytest.approx(0.45 + 0.6 + 0.45)
    assert m.iae_adc == pytest.approx(m.iae * m.iadc)
    assert m.iaew == pytest.approx(0.4 * 1.5)
    # Paper B: P = U |n| n with n proportional to tau_m
    mb = compute_metrics(T, err, thr, rud, u, power="U|n|n")
    assert mb.energy == pytest.approx(10 * (0.09 + 0.36) / 2 + 10 * 0.36 + 10 * (0.36 + 0.09) / 2)


def test_paper_b_table_normalisation_and_bad_logs():
    table = normalise_table({"FB": {"IAE": 4.0, "IADC": 1.0}, "FF": {"IAE": 2.0, "IADC": 2.0}})
    assert table == {"FB": {"IAE": 100.0, "IADC": 50.0}, "FF": {"IAE": 50.0, "IADC": 100.0}}
    ok = np.zeros(4)
    with pytest.raises(ValueError, match="same length"):
        compute_metrics(T, ok[:3], ok, ok, ok, power="tau_m")
    with pytest.raises(ValueError, match="increasing"):
        compute_metrics(T[::-1], ok, ok, ok, ok, power="tau_m")
    with pytest.raises(ValueError, match="non-finite"):
        compute_metrics(T, np.array([0, np.nan, 0, 0]), ok, ok, ok, power="tau_m")
    with pytest.raises(ValueError, match="power"):
        compute_metrics(T, ok, ok, ok, ok, power="rpm")
