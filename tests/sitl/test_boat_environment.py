"""SITL boat environment, sensors and integration: current, sea state, noise, determinism."""

import dataclasses
import math

import numpy as np
import pytest

from sitl.boat import Boat, BoatConfig, load_boat_config


def with_env(config: BoatConfig, **kw) -> BoatConfig:
    return dataclasses.replace(config, environment=dataclasses.replace(config.environment, **kw))


@pytest.fixture(scope="module")
def config() -> BoatConfig:
    return load_boat_config()


def manoeuvre(boat: Boat, chunk_s: float, seconds: float = 20.0) -> list:
    """A fixed throttle/rudder programme, stepped in chunks of ``chunk_s``; truth every 1 s."""
    out = []
    for k in range(round(seconds)):
        boat.command(0.6 if k < 10 else 0.4, 0.0 if k < 5 else (1.0 if k < 12 else -0.5))
        for _ in range(round(1.0 / chunk_s)):
            boat.step(chunk_s)
        out.append(boat.truth)
    return out


def test_step_1s_equals_100_steps_of_10ms(config):
    slight = with_env(config, sea_state="slight", current_speed_mps=1.0, current_direction_deg=45.0)
    a = manoeuvre(Boat(slight, np.random.default_rng(7)), 1.0)
    b = manoeuvre(Boat(slight, np.random.default_rng(7)), 0.01)
    assert a == b  # bit-identical


def test_uneven_steps_carry_the_remainder(config):
    a, b = Boat(config, np.random.default_rng(1)), Boat(config, np.random.default_rng(1))
    for boat in (a, b):
        boat.command(0.7, 0.3)
    a.step(3.0)
    for _ in range(200):
        b.step(0.015)  # 1.5 substeps each
    assert a.truth == b.truth and b.time_s == pytest.approx(3.0)


def test_same_seed_same_trajectory_other_seed_other(config):
    slight = with_env(config, sea_state="slight")
    a = manoeuvre(Boat(slight, np.random.default_rng(3)), 0.1)
    b = manoeuvre(Boat(slight, np.random.default_rng(3)), 0.1)
    c = manoeuvre(Boat(slight, np.random.default_rng(4)), 0.1)
    assert a == b
    assert a[-1].north_m != c[-1].north_m


def test_sense_calls_do_not_change_the_trajectory(config):
    slight = with_env(config, sea_state="slight")
    a, b = Boat(slight, np.random.default_rng(5)), Boat(slight, np.random.default_rng(5))
    for boat in (a, b):
        boat.command(0.5, 0.2)
    for _ in range(100):
        a.step(0.1)
        b.step(0.1)
        b.sense()
    assert a.truth == b.truth


def test_current_adds_to_ground_velocity(config):
    current = with_env(config, current_speed_mps=2.0, current_direction_deg=90.0)
    still = Boat(current, np.random.default_rng(1))
    still.step(10.0)
    t = still.truth
    assert (t.v_north_mps, t.v_east_mps) == pytest.approx((0.0, 2.0), abs=1e-12)
    assert (t.north_m, t.east_m) == pytest.approx((0.0, 20.0), abs=1e-9)
    assert t.speed_through_water_mps == 0.0
    # a manoeuvring boat: same water-relative motion, displaced by current x time
    a = manoeuvre(Boat(config, np.random.default_rng(1)), 0.1)
    b = manoeuvre(Boat(current, np.random.default_rng(1)), 0.1)
    for ta, tb in zip(a, b, strict=True):
        assert (tb.surge_mps, tb.sway_mps, tb.heading_rad) == pytest.approx((ta.surge_mps, ta.sway_mps, ta.heading_rad))
        assert tb.v_east_mps - ta.v_east_mps == pytest.approx(2.0, abs=1e-9)
        assert tb.v_north_mps - ta.v_north_mps == pytest.approx(0.0, abs=1e-9)
        assert tb.east_m - ta.east_m == pytest.approx(2.0 * tb.time_s, abs=1e-6)


def test_calm_has_no_disturbance(config):
    boat = Boat(config, np.random.default_rng(1), speed_mps=10.0, heading_rad=1.0)
    boat.step(60.0)
    t = boat.truth
    assert t.disturbance == (0.0, 0.0, 0.0)
    assert (t.yaw_rate_rps, t.sway_mps, t.heading_rad) == (0.0, 0.0, 1.0)


def test_slight_sea_gives_bounded_nonzero_disturbance(config):
    slight = with_env(config, sea_state="slight")
    boat = Boat(slight, np.random.default_rng(11), speed_mps=10.0)
    forces, rates, speeds = [], [], []
    for _ in range(3000):  # 300 s
        boat.step(0.1)
        t = boat.truth
        forces.append(t.disturbance)
        rates.append(t.yaw_rate_rps)
        speeds.append(t.sog_mps)
    f = np.array(forces)
    std = np.array(boat.disturbance.std)
    assert np.all(f.std(axis=0) > 0.3 * std) and np.all(f.std(axis=0) < 2.0 * std)
    assert np.all(np.abs(f).max(axis=0) < 6.0 * std)
    # band-limited around the 3 s wave period: 0.1 s increments as small as those of a smooth
    # oscillation (omega0 * 0.1 s * std = 0.21 std), no white-noise jumps
    jumps = np.diff(f, axis=0)
    assert np.all(jumps.std(axis=0) < 0.35 * std) and np.all(np.abs(jumps).max(axis=0) < 1.5 * std)
    # the boat is shaken but keeps going: small yaw-rate and speed fluctuations
    assert 1e-3 < np.std(rates) < 0.03
    assert 0.02 < np.std(speeds) < 0.5 and abs(np.mean(speeds) - 10.0) < 0.3


def test_sensor_noise_has_the_configured_size(config):
    boat = Boat(config, np.random.default_rng(2), speed_mps=10.0)
    err = []
    for _ in range(2000):
        boat.step(0.1)
        t, s = boat.truth, boat.sense()
        err.append((s.north_m - t.north_m, s.v_east_mps - t.v_east_mps,
                    math.remainder(s.heading_rad - t.heading_rad, 2 * math.pi), s.yaw_rate_rps - t.yaw_rate_rps))
        assert isinstance(s.north_m, float) and s.time_s == t.time_s
    e = np.array(err)
    n = config.environment.sensors
    assert np.std(e[:, 1]) == pytest.approx(n.gnss_vel_std_mps, rel=0.15)
    assert np.std(e[:, 2]) == pytest.approx(math.radians(n.heading_std_deg), rel=0.15)
    assert np.std(e[:, 3]) == pytest.approx(math.radians(n.yaw_rate_std_dps), rel=0.15)
    assert 0.02 < np.std(e[:, 0]) < 3 * math.hypot(n.gnss_pos_bias_std_m, n.gnss_pos_white_std_m)
    # position error is correlated (Gauss-Markov), not white
    assert np.corrcoef(e[:-1, 0], e[1:, 0])[0, 1] > 0.8
