"""Traffic behaviours towards the own ship: reactive (COLREGs of its own), ignore, dangerous turn."""

import math

import numpy as np
import pytest

from companion.config import ConfigError
from companion.geo import wrap_pi
from sitl.traffic import Traffic, load_vessels

OWN_SPEED = 5.0  # own ship sails north from the origin at 5 m/s, never manoeuvring


def own_at(t):
    return (OWN_SPEED * t, 0.0, 0.0, OWN_SPEED)


def sail(items, duration_s=700.0, call_every_s=0.5):
    """Run the traffic beside a straight own ship; (times, own (T, 2), vessels (V, T, 4), states)."""
    traffic = Traffic(load_vessels([{"ais_class": "none", **item} for item in items]), step_s=0.5)
    times = np.arange(0.0, duration_s + 1e-9, call_every_s)
    own = np.array([own_at(t)[:2] for t in times])
    out = np.zeros((len(items), len(times), 4))
    states = [set() for _ in items]
    for k, t in enumerate(times):
        for i, v in enumerate(traffic.advance_to(float(t), own=own_at(t))):
            out[i, k] = (v.north_m, v.east_m, v.course_rad, v.speed_mps)
            states[i].add(v.state)
    return times, own, out, states


def closest(own, vessel):
    d = np.hypot(vessel[:, 0] - own[:, 0], vessel[:, 1] - own[:, 1])
    return float(d.min()), int(d.argmin())


def crossing(behaviour, **extra):
    # from the west, heading east: the own ship is on her starboard bow -> she is the give-way vessel (Rule 15)
    return {"name": "x", "north_m": 1500, "east_m": -1500, "course_deg": 90, "speed_mps": 5,
            "behaviour": behaviour, **extra}


def test_give_way_crossing_turns_to_starboard_passes_astern_and_resumes():
    _, own, out, states = sail([crossing("reactive"), crossing("ignore")], duration_s=900.0)
    react, ignore = out
    d_ignore, _ = closest(own, ignore)
    assert d_ignore < 30.0  # the same vessel ignoring its duty collides
    d, k = closest(own, react)
    assert d > 400.0, d
    courses = np.degrees(react[:, 2])
    assert courses.max() - 90.0 >= 40.0  # a substantial alteration ...
    assert courses.min() >= 90.0 - 1e-6  # ... to starboard only
    # she passes astern: where she crosses the own ship's track (east = 0), the own ship is already north of her
    j = int(np.argmax(react[:, 1] >= 0.0))
    assert react[j, 1] >= 0.0 and own[j, 0] > react[j, 0] + 300.0
    assert states[0] == {"cruise", "give-way"} and states[1] == {"cruise"}
    assert abs(courses[-1] - 90.0) < 1.0  # resumed her course after the pass


def test_stand_on_vessel_keeps_course_and_speed():
    # from the east heading west: the own ship is on her port bow -> she stands on (Rule 17(a)(i)), even though
    # the own ship never gives way here
    item = {"name": "so", "north_m": 1500, "east_m": 1500, "course_deg": 270, "speed_mps": 5, "behaviour": "reactive"}
    _, own, out, states = sail([item], duration_s=280.0)  # they would meet at 300 s
    assert np.allclose(out[0, :, 2], wrap_pi(math.radians(270.0))) and np.allclose(out[0, :, 3], 5.0)
    assert states[0] == {"cruise"}


def test_head_on_alters_to_starboard_and_passes_port_to_port():
    item = {"name": "ho", "north_m": 3000, "east_m": 20, "course_deg": 180, "speed_mps": 5, "behaviour": "reactive"}
    _, own, out, _ = sail([item], duration_s=600.0)
    d, k = closest(own, out[0])
    assert d > 300.0
    assert np.degrees(wrap_pi(out[0, :, 2] - math.pi)).max() >= 40.0  # course increased: starboard
    assert out[0, k, 1] < own[k, 1]  # she passes on the own ship's port side: port to port (Rule 14(a))


def test_overtaking_vessel_keeps_clear():
    item = {"name": "ot", "north_m": -600, "east_m": 0, "course_deg": 0, "speed_mps": 9, "behaviour": "reactive"}
    _, own, out, states = sail([item], duration_s=500.0)
    d, _ = closest(own, out[0])
    assert d > 300.0 and "give-way" in states[0]
    assert out[0, -1, 0] > own[-1, 0] + 500.0  # and she did get past


def test_reactive_vessel_on_a_route_returns_to_it():
    item = crossing("reactive", route=[[1500, 1500], [1500, 3000]])
    _, own, out, _ = sail([item], duration_s=1000.0)
    assert closest(own, out[0])[0] > 400.0
    assert np.hypot(out[0, :, 0] - 1500.0, out[0, :, 1] - 3000.0).min() < 25.0  # reached her last waypoint


def test_dangerous_turn_by_range_and_by_time():
    rogue = {"name": "rogue", "north_m": 2000, "east_m": 300, "course_deg": 180, "speed_mps": 5,
             "behaviour": "ignore", "dangerous_turn": {"range_m": 700, "turn_deg": -60, "turn_rate_dps": 20}}
    timed = {"name": "timed", "north_m": 0, "east_m": 2000, "course_deg": 0, "speed_mps": 5,
             "dangerous_turn": {"time_s": 50, "course_deg": 270}}
    times, own, out, states = sail([rogue, timed], duration_s=200.0)
    rng = np.hypot(out[0, :, 0] - own[:, 0], out[0, :, 1] - own[:, 1])
    k = int(np.argmax(rng < 700.0))
    assert np.allclose(wrap_pi(out[0, :k, 2] - math.pi), 0.0)  # straight until the range falls below 700 m ...
    later = int(np.argmax(times >= times[k] + 4.0))
    assert math.degrees(wrap_pi(out[0, later, 2])) == pytest.approx(120.0, abs=1.0)  # ... 60 deg to port, fast
    assert states[0] == {"cruise", "turned"}
    assert np.allclose(out[1, times < 50.0, 2], 0.0) and math.degrees(wrap_pi(out[1, -1, 2])) == pytest.approx(-90.0)


def test_decisions_do_not_depend_on_the_call_rate():
    items = [crossing("reactive"), {"name": "ho", "north_m": 3000, "east_m": 20, "course_deg": 180,
                                    "speed_mps": 5, "behaviour": "reactive"}]
    t1, _, fine, _ = sail(items, duration_s=600.0, call_every_s=0.5)
    t2, _, coarse, _ = sail(items, duration_s=600.0, call_every_s=5.0)
    idx = np.searchsorted(t1, t2 - 1e-9)
    assert np.allclose(fine[:, idx], coarse, atol=1e-6)


def test_bad_behaviour_input_is_refused_clearly():
    with pytest.raises(ConfigError, match="behaviour"):
        load_vessels([{"name": "x", "ais_class": "none", "behaviour": "polite"}])
    with pytest.raises(ConfigError, match="route"):
        load_vessels([{"name": "x", "ais_class": "none", "behaviour": "route"}])
    with pytest.raises(ConfigError, match="exactly one trigger"):
        load_vessels([{"name": "x", "ais_class": "none", "dangerous_turn": {"course_deg": 10}}])
    with pytest.raises(ConfigError, match="min_turn_deg"):
        load_vessels([{"name": "x", "ais_class": "none", "reactive": {"min_turn_deg": 60, "max_turn_deg": 30}}])
    traffic = Traffic(load_vessels([{"ais_class": "none", **crossing("reactive")}]))
    with pytest.raises(ValueError, match="needs own="):
        traffic.advance_to(1.0)
    with pytest.raises(ValueError, match="not finite"):
        traffic.advance_to(1.0, own=(0.0, math.nan, 0.0, 5.0))
    assert traffic.time_s == 0.0  # nothing was stepped


HEAD_ON_SCENARIO = {
    "name": "reactive-head-on", "duration_s": 35, "layers": "short",
    "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 5,
                 "trajectory": {"waypoints": [[0, 0], [4000, 0]], "speed_mps": 5}},
    "traffic": [
        {"name": "polite", "colregs": "head-on", "behaviour": "reactive", "north_m": 1400, "east_m": 30,
         "course_deg": 180, "speed_mps": 5},
        {"name": "rogue", "colregs": "none", "behaviour": "ignore", "north_m": 1000, "east_m": 2000,
         "course_deg": 0, "speed_mps": 4, "dangerous_turn": {"time_s": 15, "course_deg": 270}},
    ],
    "sensors": {"mode": "truth"},
}


def _reacted(own, polite):
    """The polite vessel's largest course change (deg, + starboard) and its closest pass."""
    change = float(np.degrees(wrap_pi(polite[:, 2] - math.pi)).max())
    return change, float(np.hypot(polite[:, 0] - own[:, 0], polite[:, 1] - own[:, 1]).min())


def test_behaviours_in_the_lock_step_runner():
    from companion.scenario.format import scenario_from_mapping
    from companion.scenario.runner import run

    log = run(scenario_from_mapping(HEAD_ON_SCENARIO), progress=False)
    change, _ = _reacted(log.own[:, :2], log.traffic[0])
    assert change >= 40.0  # the runner hands the own ship's truth to the traffic: the head-on vessel altered
    rogue = log.traffic[1]
    assert np.abs(rogue[log.times_s < 15.0, 2]).max() < 1e-9
    assert math.degrees(wrap_pi(rogue[-1, 2])) == pytest.approx(-90.0)


def test_behaviours_in_the_sitl_with_a_shifted_start():
    """In the MAVLink SITL the traffic steps with the autopilot loop; scenario time 0 = simulated 10 s."""
    import dataclasses

    from companion.scenario.format import scenario_from_mapping
    from sitl.config import SitlConfig
    from sitl.scenario_traffic import simulator_for_scenario

    sc = scenario_from_mapping(HEAD_ON_SCENARIO)
    logs = []
    for _ in range(2):
        cfg = dataclasses.replace(SitlConfig(), loop_period_s=0.05)
        sim, traffic = simulator_for_scenario(cfg, sc, open_links=False, start_s=10.0)
        sim.step(50.0)
        logs.append(traffic.truth_log())
        traffic.close()
    log = logs[0]
    change, _ = _reacted(log.own[:, :2], log.traffic[0])
    assert change >= 40.0
    rogue_course = np.degrees(wrap_pi(log.traffic[1, :, 2]))
    assert np.abs(rogue_course[log.times_s < 25.0 - 0.05]).max() < 1e-6  # the turn at scenario time 15 s ...
    assert rogue_course[-1] == pytest.approx(-90.0)  # ... = simulated 25 s
    assert np.array_equal(logs[0].traffic, logs[1].traffic)  # deterministic
