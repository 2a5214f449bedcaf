"""CPA, d_CPA and the critical point (Paper I eqs. 9-11), including the degenerate cases."""

import math

import numpy as np
import pytest

from companion.colregs.cpa import cpa, distance_at, time_to_cpa, time_to_critical


def test_head_on_collision_course():
    # Target 2000 m ahead closing at 20 m/s: CPA in 100 s at 0 m; d_crit 225 m reached after (2000-225)/20 s.
    r = cpa(2000.0, 0.0, -20.0, 0.0, d_crit_m=225.0)
    assert r.t_cpa_s == pytest.approx(100.0)
    assert r.d_cpa_m == pytest.approx(0.0, abs=1e-4)
    assert r.t_crit_s == pytest.approx(1775.0 / 20.0)
    assert r.range_m == pytest.approx(2000.0)


def test_passing_offset_gives_the_lateral_distance():
    r = cpa(3000.0, 400.0, -15.0, 0.0, d_crit_m=225.0)
    assert r.t_cpa_s == pytest.approx(200.0)
    assert r.d_cpa_m == pytest.approx(400.0)
    assert math.isinf(r.t_crit_s)  # never within 225 m


def test_critical_point_is_the_first_crossing_of_d_crit():
    # Miss distance 100 m < d_crit 300 m: enters the circle sqrt(300^2-100^2) m before CPA.
    t = time_to_critical(1000.0, 100.0, -10.0, 0.0, 300.0)
    assert t == pytest.approx((1000.0 - math.sqrt(300.0**2 - 100.0**2)) / 10.0)
    n = 1000.0 - 10.0 * t
    assert math.hypot(n, 100.0) == pytest.approx(300.0)


def test_zero_relative_velocity_is_no_approach():
    r = cpa(500.0, 200.0, 0.0, 0.0, d_crit_m=225.0)
    assert math.isinf(r.t_cpa_s) and r.t_cpa_s > 0
    assert r.d_cpa_m == pytest.approx(math.hypot(500.0, 200.0))
    assert math.isinf(r.t_crit_s)


def test_already_inside_d_crit_gives_zero_critical_time():
    assert time_to_critical(100.0, 0.0, -5.0, 0.0, 225.0) == 0.0
    assert time_to_critical(100.0, 0.0, 5.0, 0.0, 225.0) == 0.0  # inside and leaving: still 0
    assert time_to_critical(100.0, 0.0, 0.0, 0.0, 225.0) == 0.0  # inside, no motion


def test_diverging_target_has_negative_tcpa_and_no_critical_point():
    r = cpa(1000.0, 0.0, 10.0, 0.0, d_crit_m=225.0)
    assert r.t_cpa_s == pytest.approx(-100.0)
    assert math.isinf(r.t_crit_s)
    # d_CPA of eq. 10 is then the (past) closest distance along the straight lines.
    assert r.d_cpa_m == pytest.approx(0.0, abs=1e-4)


def test_vectorised_matches_elementwise():
    rng = np.random.default_rng(1)
    dp = rng.uniform(-5000, 5000, (2, 300))
    dv = rng.uniform(-20, 20, (2, 300))
    dv[:, :5] = 0.0
    r = cpa(dp[0], dp[1], dv[0], dv[1], d_crit_m=225.0)
    assert r.t_cpa_s.shape == (300,)
    for i in range(0, 300, 17):
        ri = cpa(dp[0, i], dp[1, i], dv[0, i], dv[1, i], d_crit_m=225.0)
        assert float(ri.t_cpa_s) == pytest.approx(float(r.t_cpa_s[i]))
        assert float(ri.d_cpa_m) == pytest.approx(float(r.d_cpa_m[i]))
        assert float(ri.t_crit_s) == pytest.approx(float(r.t_crit_s[i]))
    finite = np.isfinite(r.t_cpa_s)
    # d_CPA is the minimum of the distance over time: no sampled time is closer.
    ts = np.linspace(-600, 600, 2401)[:, None]
    dist = np.hypot(dp[0] + ts * dv[0], dp[1] + ts * dv[1]).min(axis=0)
    assert np.all(r.d_cpa_m[finite] <= dist[finite] + 1e-6)


def test_distance_at_infinite_time_is_current_range():
    assert float(distance_at(3.0, 4.0, 1.0, 1.0, math.inf)) == pytest.approx(5.0)


def test_time_to_cpa_epsilon_guards_division():
    assert float(time_to_cpa(100.0, 0.0, -1e-3, 0.0, min_relative_speed_mps=0.0)) == pytest.approx(5e4, rel=1e-6)  # (1e-3)^2 + eps = 2e-6
