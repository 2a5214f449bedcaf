"""Elliptical COLREGs ship domain (Paper F eqs. 33-36)."""

import numpy as np
import pytest

from companion.planning.ship_domain import ShipDomain, colregs_penalty, region_size, region_size_at_bearing

A, B, DC = 50.0, 25.0, 100.0
C = B + DC


@pytest.mark.parametrize("beta_deg", [-170, -120, -90, -60, -30, 0, 20, 45, 89, 90, 100, 135, 179])
def test_region_size_matches_eq33(beta_deg):
    beta = np.radians(beta_deg)
    x, y = np.cos(beta) * 10.0, np.sin(beta) * 10.0
    assert region_size(np.array(x), np.array(y), A, B, C) == pytest.approx(region_size_at_bearing(beta, A, B, C))


def test_region_size_key_bearings():
    # ahead a, to starboard c = b + d_COLREGs, astern and to port b
    assert region_size_at_bearing(0.0, A, B, C) == pytest.approx(A)
    assert region_size_at_bearing(np.pi / 2, A, B, C) == pytest.approx(C)
    assert region_size_at_bearing(-np.pi / 2, A, B, C) == pytest.approx(B)
    assert region_size_at_bearing(np.pi - 1e-9, A, B, C) == pytest.approx(B)
    assert region_size_at_bearing(-3.0, A, B, C) == pytest.approx(B)
    # eq. 33 at 45 deg starboard-ahead
    b45 = np.radians(45)
    assert region_size_at_bearing(b45, A, B, C) == pytest.approx(A * C / np.sqrt((C * np.cos(b45)) ** 2 +
                                                                                 (A * np.sin(b45)) ** 2))


def test_penalty_levels_and_inner_penalty():
    dom = ShipDomain()
    pen, inside = colregs_penalty(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 300.0]),
                                  np.array([-10.0, -24.9, 60.0, 124.0, -100.0, 0.0]), dom)
    # inside D0* (port): 1 + 1; starboard expansion: inner falls with y_b (eq. 35)
    assert pen[0] == pytest.approx(2.0) and pen[1] == pytest.approx(2.0)
    assert pen[2] == pytest.approx(1 + (1 - (60 - 25) / 100))
    assert pen[3] == pytest.approx(1 + (1 - 99 / 100))
    assert inside[:4].all()
    # port, between D1 = 75 and D2 = 125: gamma_1 slope (eq. 34)
    assert pen[4] == pytest.approx(0.1 - 0.1 * (100 - 75) / (125 - 75))
    assert pen[5] == 0 and not inside[5]
    # starboard needs more clearance than port at the same distance
    p_port, _ = colregs_penalty(np.array([0.0]), np.array([-150.0]), dom)
    p_stbd, _ = colregs_penalty(np.array([0.0]), np.array([150.0]), dom)
    assert p_port[0] == 0 and p_stbd[0] > 0.5
