"""Experiment runner and measurement extraction (Paper B Secs. 3.2-3.3) on a synthetic vessel with known answers,
including bad data that must be reported, not averaged."""

import numpy as np
import pytest

from companion.identification.experiment import ExperimentConfig, Step, build_schedule, run_experiment
from companion.identification.extraction import (
    ExtractionConfig,
    damping_set,
    extract,
    fit_step_inertia,
    inertia_set,
)

from .synthetic import DroppingVessel, FirstOrderVessel

CFG = ExperimentConfig()
XCFG = ExtractionConfig(throttle_cut=1.0)


def test_schedule_is_the_paper_staircase():
    s = build_schedule(CFG)
    first = [st.throttle for st in s if st.staircase == 0]
    assert first == pytest.approx([0, .1, .2, .3, .4, .5, .6, .7, .8, .9, 1, .9, .8, .7, .6, .5, .4, .3, .2, .1, 0])
    rud = [st.rudder for st in s if st.staircase == len(CFG.throttle_staircase_rudders)]
    assert max(rud) == 1.0 and min(rud) == 0.0 and len(rud) == 21  # positive rudder only
    assert all(st.throttle >= 0 for st in s)  # forward gear only


@pytest.mark.parametrize("m_true,k", [(0.25, 1 / 16), (3.0, 0.5)])
def test_inertia_of_a_known_first_order_step(m_true, k):
    """Eq. (6): the search over inertias finds m of m dU_dot + k dU = dtau from a (noisy) step."""
    t = np.arange(0, 60, 0.1)
    dtau = 0.1
    dy = dtau / k * (1 - np.exp(-k * t / m_true)) + np.random.default_rng(0).normal(0, 0.005 * dtau / k, t.size)
    m, rms = fit_step_inertia(t, dy, k, dtau)
    assert m == pytest.approx(m_true, rel=0.02)
    assert rms < 0.01 * dtau / k


def _schedule():
    """Two short staircases: throttle at rudder 0.5, rudder at throttle 0.5 (step 0.2)."""
    steps = [Step(0, "throttle", t, 0.5) for t in (0.2, 0.4, 0.6, 0.4, 0.2)]
    steps += [Step(1, "rudder", 0.5, d) for d in (0.0, 0.4, 0.8, 0.4)]
    return tuple(steps)


def test_runner_and_extraction_recover_known_steady_states_and_inertias():
    v = FirstOrderVessel()
    log = run_experiment(v, CFG, _schedule())
    assert not log.aborted and all(s.status == "ok" for s in log.segments)
    ex = extract(log, CFG.criteria, XCFG)
    assert ex.rejections == []
    for p in ex.steady:  # steady state of the known plant
        assert p.x[0] == pytest.approx(16.0 * p.tau[0], rel=0.01)
        assert p.x[1] == pytest.approx(0.2 * p.tau[1] * min(p.x[0] / 3, 1), abs=5e-4)
        if abs(p.x[1]) >= CFG.criteria.r_turn_min_rps:
            assert p.turns >= 0.9  # averaged over (about) a full turn
    m_u = [p.inertia for p in ex.inertia if p.channel == "U"]
    m_r = [p.inertia for p in ex.inertia if p.channel == "r"]
    assert len(m_u) == 4 and len(m_r) == 3  # the change-over (both inputs) is no SISO step
    np.testing.assert_allclose(m_u, 4.0 / 16.0, rtol=0.03)  # m_U = T_U / K_U
    np.testing.assert_allclose(m_r, 1.0 / 0.2, rtol=0.03)  # m_r = T_r / K_r
    ds = damping_set(ex.steady, CFG.criteria, XCFG)
    # mirrored: every turning steady state has its negative-rudder twin in the same CV group
    assert len(ds) == len(ex.steady) + sum(p.tau[1] != 0 for p in ex.steady)
    for g in np.unique(ds.group):
        assert np.allclose(np.abs(ds.y[ds.group == g]), np.abs(ds.y[ds.group == g][0]))
    # zero yaw rate at zero rudder
    assert np.all(ds.x[ds.y[:, 1] == 0, 1] == 0.0)
    mu = inertia_set(ex.inertia, "U", XCFG)
    assert len(mu) == 2 * len(m_u)


def test_step_that_never_settles_is_reported():
    """A very slow plant cannot settle within max_dwell: never_settled, not an average."""
    cfg = ExperimentConfig(max_dwell_s=60.0)
    v = FirstOrderVessel(t_u=80.0)
    log = run_experiment(v, cfg, (Step(0, "throttle", 0.5, 0.5),))
    assert log.segments[0].status == "never_settled"
    ex = extract(log, cfg.criteria, XCFG)
    assert ex.steady == []
    assert [r.reason for r in ex.rejections] == ["never_settled"]


def test_dropped_telemetry_window_is_reported():
    """A 3 s hole in the telemetry while averaging: the steady state is rejected as telemetry_gap."""
    v = DroppingVessel(FirstOrderVessel(), [(60.0, 63.0)])
    log = run_experiment(v, CFG, (Step(0, "throttle", 0.5, 0.5),))
    ex = extract(log, CFG.criteria, XCFG)
    assert ex.steady == []
    assert [r.reason for r in ex.rejections] == ["telemetry_gap"]
    assert ex.gaps and ex.gaps[0][1] - ex.gaps[0][0] > 2.5


def test_turn_cut_short_by_the_area_limit_is_reported():
    """A small area: the turn is cut, reported as area_limit, and the step repeated after turning back."""
    cfg = ExperimentConfig(area_radius_m=80.0, straight_clearance_m=0.0, max_retries=1)
    v = FirstOrderVessel()
    log = run_experiment(v, cfg, (Step(0, "throttle", 0.3, 0.2),))  # ~4.8 m/s, r ~0.04: radius 120 m
    statuses = [s.status for s in log.segments]
    assert statuses[0] == "area_limit"
    ex = extract(log, cfg.criteria, XCFG)
    reasons = [r.reason for r in ex.rejections]
    assert "area_limit" in reasons
    assert not any(p.segment == log.segments[0].index for p in ex.steady)
    assert "turns" in ex.rejections[reasons.index("area_limit")].detail


def test_turn_cut_short_offline_is_reported():
    """Offline check: a log whose averaging part covers only part of a turn is rejected (turn_cut_short)."""
    v = FirstOrderVessel()
    log = run_experiment(v, CFG, (Step(0, "throttle", 0.5, 0.5),))
    seg = np.asarray(log.segment)
    t = np.asarray(log.time_s)
    cut = t[seg == 0][0] + 40.0  # settles ~20 s in; 20 s at r = 0.1 is a third of a turn
    keep = (seg != 0) | (t <= cut)
    for name in ("time_s", "north_m", "east_m", "sog_mps", "heading_rad", "yaw_rate_rps", "throttle", "rudder",
                 "segment"):
        setattr(log, name, list(np.asarray(getattr(log, name))[keep]))
    ex = extract(log, CFG.criteria, XCFG)
    assert [r.reason for r in ex.rejections] == ["turn_cut_short"]


def test_speed_limit_stops_the_experiment():
    cfg = ExperimentConfig(max_speed_mps=5.0)
    v = FirstOrderVessel()
    log = run_experiment(v, cfg, (Step(0, "throttle", 0.6, 0.0), Step(0, "throttle", 0.7, 0.0)))
    assert log.segments[-1].status == "max_speed" and "above the limit" in log.aborted
    assert len(log.segments) == 1 and v.cmd == (0.0, 0.0)  # stopped, throttle off


def test_lost_telemetry_stops_the_experiment():
    """Telemetry gone for longer than telemetry_timeout_s: throttle 0, reason recorded, segment rejected."""
    v = DroppingVessel(FirstOrderVessel(), [(30.0, 1e9)])
    log = run_experiment(v, ExperimentConfig(telemetry_timeout_s=2.0), (Step(0, "throttle", 0.5, 0.5),))
    assert "no telemetry" in log.aborted and v.inner.cmd == (0.0, 0.0)
    assert log.segments[-1].status == "telemetry_lost"
    ex = extract(log, CFG.criteria, XCFG)
    assert ex.steady == [] and ex.rejections[0].reason == "telemetry_lost"
