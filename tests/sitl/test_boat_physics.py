"""Behaviour of the SITL boat's hull and actuators (issue 2, "The boat (truth) model")."""

import dataclasses
import math

import numpy as np
import pytest

from companion.config import ConfigError, load
from sitl.boat import DEFAULT_CONFIG_PATH, Boat, BoatConfig, load_boat_config
from sitl.characterize import steady_state, throttle_for_turn_speed
from sitl.hull import HullModel


@pytest.fixture(scope="module")
def config() -> BoatConfig:
    return load_boat_config()


def run(boat: Boat, seconds: float) -> None:
    boat.step(seconds)


def test_shipped_yaml_is_the_documented_default(config):
    assert config == BoatConfig()


def test_bad_key_in_yaml_names_it(tmp_path):
    f = tmp_path / "b.yaml"
    f.write_text("boat:\n  hull:\n    mass_kgs: 1000\n")
    with pytest.raises(ConfigError, match=r"boat\.hull\.mass_kgs.*mass_kg"):
        load(f, BoatConfig, section="boat")
    assert DEFAULT_CONFIG_PATH.exists()


def test_top_speed_in_calm_water_is_17_to_18_mps(config):
    boat = Boat(config, np.random.default_rng(1))
    boat.command(1.0, 0.0)
    run(boat, 60.0)
    t = boat.truth
    assert 17.0 <= t.sog_mps <= 18.0
    assert t.yaw_rate_rps == 0.0 and t.sway_mps == 0.0
    assert t.sog_mps == pytest.approx(steady_state(config, 1.0, 0.0).speed_mps, abs=1e-3)


@pytest.mark.parametrize("speed_mps", [5.0, 10.0, 15.0])
def test_full_rudder_steady_turn_rate_is_0p1_to_0p3_rad_s(config, speed_mps):
    thr = throttle_for_turn_speed(config, speed_mps)
    s = steady_state(config, thr, 1.0)
    assert s.speed_mps == pytest.approx(speed_mps, abs=1e-6)
    assert 0.1 <= s.yaw_rate_rps <= 0.3
    mirrored = steady_state(config, thr, -1.0)
    assert mirrored.yaw_rate_rps == pytest.approx(-s.yaw_rate_rps, abs=1e-9)


def test_simulated_turn_settles_on_the_solved_steady_state_with_sideslip(config):
    thr = throttle_for_turn_speed(config, 10.0)
    boat = Boat(config, np.random.default_rng(1), speed_mps=10.0)
    boat.command(thr, 1.0)
    run(boat, 60.0)
    t, s = boat.truth, steady_state(config, thr, 1.0)
    assert t.speed_through_water_mps == pytest.approx(s.speed_mps, abs=1e-3)
    assert t.yaw_rate_rps == pytest.approx(s.yaw_rate_rps, abs=1e-4)
    # positive rudder -> positive (starboard, clockwise) yaw rate; bow points into the turn (beta < 0)
    assert t.yaw_rate_rps > 0.1
    assert math.degrees(t.sideslip_rad) < -1.0
    # course = heading + sideslip
    assert math.remainder(t.cog_rad - t.heading_rad - t.sideslip_rad, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_no_turning_at_rest(config):
    boat = Boat(config, np.random.default_rng(1), north_m=3.0, east_m=-2.0, heading_rad=0.5)
    boat.command(0.0, 1.0)
    run(boat, 30.0)
    t = boat.truth
    assert t.rudder == pytest.approx(1.0)  # the outboard did turn ...
    assert (t.yaw_rate_rps, t.heading_rad, t.north_m, t.east_m, t.sog_mps) == (0.0, 0.5, 3.0, -2.0, 0.0)


def test_rudder_effectiveness_and_yaw_damping_grow_with_speed(config):
    rates = [steady_state(config, thr, 1.0).yaw_rate_rps for thr in (0.02, 0.05, 0.1, 0.2)]
    assert rates == sorted(rates) and rates[0] < 0.02
    hull = HullModel(config.hull)
    # yaw-rate decay of the bare hull (no thrust, no rudder) is faster at speed
    decay = [-hull.accelerations(u, 0.0, 0.1, 0.0, 0.0)[2] for u in (0.0, 5.0, 15.0)]
    assert decay == sorted(decay)


def test_resistance_passes_a_froude_hump_between_displacement_and_planing(config):
    hull = HullModel(config.hull)
    speeds = np.linspace(0.5, 18.0, 200)
    fn = np.array([hull.froude(u) for u in speeds])
    coeff = np.array([hull.resistance_n(u) for u in speeds]) / (hull.weight_n * fn**2)
    fn_peak = fn[np.argmax(coeff)]
    assert 0.4 <= fn_peak <= 1.2  # semi-displacement region of Paper B Sec. 2
    resistance = np.array([hull.resistance_n(u) for u in speeds])
    assert np.all(np.diff(resistance) > 0)  # one steady speed per throttle


def test_boat_started_at_speed_holds_it(config):
    boat = Boat(config, np.random.default_rng(1), speed_mps=8.0)
    run(boat, 20.0)
    assert boat.truth.sog_mps == pytest.approx(8.0, abs=1e-6)


@pytest.mark.parametrize("servo", [{}, {"max_rudder_deg": 20.0, "max_rudder_rate_dps": 40.0, "control_delay_s": 0.3}])
def test_rudder_servo_respects_delay_and_rate_limit(config, servo):
    config = dataclasses.replace(config, actuators=dataclasses.replace(config.actuators, **servo))
    act = config.actuators
    boat = Boat(config, np.random.default_rng(1), speed_mps=10.0)
    boat.command(boat.last_command[0], 1.0)
    delay_steps = round(act.control_delay_s / config.substep_s)
    angles = []
    for _ in range(400):
        boat.step(config.substep_s)
        angles.append(boat.truth.rudder_angle_rad)
    angles = np.array(angles)
    assert np.all(angles[: delay_steps - 1] == 0.0)  # nothing moves before the delay has passed
    assert angles[delay_steps + 1] > 0.0
    rate = np.diff(angles) / config.substep_s
    assert rate.max() <= math.radians(act.max_rudder_rate_dps) * (1 + 1e-9)
    assert rate.max() >= 0.95 * math.radians(act.max_rudder_rate_dps)  # slews at the limit
    assert angles[-1] == pytest.approx(math.radians(act.max_rudder_deg), abs=1e-4)
    full = act.control_delay_s + act.max_rudder_deg / act.max_rudder_rate_dps
    reach = (np.argmax(angles >= 0.99 * math.radians(act.max_rudder_deg)) + 1) * config.substep_s
    assert full <= reach <= full + 0.5


def test_throttle_acts_after_delay_with_first_order_lag(config):
    act = config.actuators
    boat = Boat(config, np.random.default_rng(1))
    boat.command(1.0, 0.0)
    boat.step(act.control_delay_s - 0.02)
    assert boat.truth.throttle == 0.0
    boat.step(0.02 + act.throttle_time_constant_s)
    assert boat.truth.throttle == pytest.approx(1 - math.exp(-1), abs=0.02)


def test_throttle_is_forward_gear_only_by_default(config):
    boat = Boat(config, np.random.default_rng(1), speed_mps=5.0)
    boat.command(-1.0, 0.0)
    assert boat.last_command == (0.0, 0.0)
    rev = dataclasses.replace(config, actuators=dataclasses.replace(config.actuators, allow_reverse=True))
    boat = Boat(rev, np.random.default_rng(1))
    boat.command(-1.0, 0.0)
    run(boat, 10.0)
    t = boat.truth
    assert t.throttle < -0.9 and t.v_north_mps < -1.0


def test_bad_commands_and_steps_are_refused(config):
    boat = Boat(config, np.random.default_rng(1))
    with pytest.raises(ValueError):
        boat.command(float("nan"), 0.0)
    for dt in (-0.1, float("inf"), float("nan")):
        with pytest.raises(ValueError):
            boat.step(dt)
    with pytest.raises(ValueError):
        Boat(config, speed_mps=30.0)
