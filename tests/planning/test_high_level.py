"""High-level planner: A* path, the eq. 5 trajectory, the energy OCP (small N) and plan_mission's outcomes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from companion.chart import Chart, chart_from_fence, load_geojson_chart
from companion.config import CONFIG_DIR, ConfigError
from companion.geo import GeoOrigin
from companion.model import load_vessel_model
from companion.model.current import relative_dynamics
from companion.planning.ellipse import EllipticObstacle, h_o
from companion.planning.high_level.config import HighLevelConfig, load_high_level_config
from companion.planning.high_level.ocp import solve_energy_ocp, trajectory_figures
from companion.planning.high_level.path import Grid, astar_path, path_length, trajectory_along
from companion.planning.high_level.plan import plan_mission
from companion.state import Mission, VesselState, Waypoint
from tests.test_chart import fence_from_fjord as fjord_fence


@pytest.fixture(scope="module")
def model():
    return load_vessel_model(CONFIG_DIR / "vessels" / "sitl_boat.yaml")


@pytest.fixture(scope="module")
def cfg() -> HighLevelConfig:
    return dataclasses.replace(load_high_level_config(), steps=25)


def test_config_is_paper_i_table_1(tmp_path):
    c = load_high_level_config()
    assert (c.energy_gain_s3pm, c.yaw_control_gain, c.motor_lever_m, c.margin_m) == (1.0, 1.0, 4.0, 150.0)
    bad = tmp_path / "hl.yaml"
    bad.write_text("high_level:\n  stepz: 10\n")
    with pytest.raises(ConfigError, match="stepz.*did you mean 'steps'"):
        load_high_level_config(bad)


def test_astar_goes_round_a_circle_nearly_as_short_as_the_geodesic():
    r, d = 1000.0, 3000.0
    disc = (EllipticObstacle(0.0, 0.0, r, r),)
    path = astar_path((-d, 0.0), (d, 0.0), disc, Grid.around([(-d, 0), (d, 0)], 1500.0, 25.0))
    assert path is not None
    samples = np.concatenate([np.linspace(a, b, 50) for a, b in zip(path[:-1], path[1:], strict=True)])
    assert np.all(h_o(samples[:, 0], samples[:, 1], disc[0]) <= 1e-9)
    # oracle: two tangents and the arc between them. The grid path pulled taut keeps grid corners: a few %
    # longer than the geodesic (4 % here; the best one-corner polyline is 0.4 % longer)
    geodesic = 2 * math.sqrt(d**2 - r**2) + r * (math.pi - 2 * math.acos(r / d))
    assert geodesic <= path_length(path) <= 1.05 * geodesic


def test_astar_reports_no_path_when_walled_in():
    ring = tuple(EllipticObstacle(800 * math.cos(a), 800 * math.sin(a), 350, 200, a + math.pi / 2)
                 for a in np.linspace(0, 2 * np.pi, 12, endpoint=False))
    assert astar_path((0.0, 0.0), (5000.0, 0.0), ring, Grid.around([(0, 0), (5000, 0)], 1500.0, 50.0)) is None


def test_eq5_trajectory_keeps_u_nom_over_ground_and_crabs_in_a_cross_current(model):
    path = np.array([(0.0, 0.0), (3000.0, 0.0), (3000.0, 3000.0)])
    vc = np.array([0.0, 1.5])
    tr = trajectory_along(path, 800.0, 400, model, vc)
    ground = np.hypot(*np.diff(tr.z[:, :2], axis=0).T) / tr.step_s
    u_nom = ground.sum() * tr.step_s / 800.0
    assert np.allclose(ground, u_nom, rtol=0.02)
    assert tr.z[-1, :2] == pytest.approx(path[-1], abs=1.0)
    # with zero relative sway the water-relative velocity is along the heading: u_r [cos, sin] = v_g - V_c
    k = 50  # on the first (northward) leg
    v_g = np.array([u_nom, 0.0])
    rel = v_g - vc
    assert tr.z[k, 2] == pytest.approx(math.atan2(rel[1], rel[0]), abs=1e-4)
    assert tr.z[k, 3] == pytest.approx(np.hypot(*rel), rel=1e-4)


CURRENTS = {"with": (1.5, 0.0), "against": (-1.5, 0.0)}


def _scene(model, cfg, current):
    ell = (EllipticObstacle(1200.0, 0.0, 400.0, 200.0, math.radians(20)).padded(150.0),)
    start, goal = (0.0, 0.0), (2400.0, 200.0)
    path = astar_path(start, goal, ell, Grid.around([start, goal], 800.0, 50.0))
    guess = trajectory_along(path, 300.0, cfg.steps, model, current)
    return ell, goal, guess


@pytest.fixture(scope="module")
def solved(model, cfg):
    out = {}
    for name, vc in CURRENTS.items():
        ell, goal, guess = _scene(model, cfg, vc)
        out[name] = (ell, goal, guess, solve_energy_ocp(guess, goal, ell, model, vc, cfg))
    return out


@pytest.mark.parametrize("name", list(CURRENTS))
def test_ocp_is_feasible_better_than_its_warm_start_and_true_to_the_model(model, cfg, solved, name):
    current = CURRENTS[name]
    ell, goal, guess, res = solved[name]
    assert res.success, res.status
    z, tau = res.trajectory.z, res.trajectory.tau
    assert z[-1, :2] == pytest.approx(goal, abs=0.5)
    assert np.all(h_o(z[:, 0], z[:, 1], ell[0]) <= 1e-6)
    d = model.params.domain
    assert np.all((z[:, 3] >= d.u_min_mps - 1e-6) & (z[:, 3] <= d.u_max_mps + 1e-6))
    assert np.all(np.abs(z[:, 4]) <= d.r_max_rps + 1e-6)
    assert np.all((tau[:, 0] >= -1e-9) & (tau[:, 0] <= 1 + 1e-9)) and np.all(np.abs(tau[:, 1]) <= 1 + 1e-9)
    # optimality against the warm start, both measured the same way
    cost_guess, _ = trajectory_figures(guess, model, current, cfg)
    cost_opt, _ = trajectory_figures(res.trajectory, model, current, cfg)
    assert cost_opt <= cost_guess + 1e-6
    # second oracle: integrate the model (scipy, adaptive) under the OCP's held inputs
    t = res.trajectory.times_s
    for k in range(0, len(tau), 3):  # multiple shooting: each interval from its own node (every third, for time)
        sol = solve_ivp(lambda _t, y, u=tau[k]: relative_dynamics(model, y, u, current), (t[k], t[k + 1]), z[k],
                        method="LSODA", rtol=1e-7, atol=1e-6)
        assert np.hypot(*(sol.y[:2, -1] - z[k + 1, :2])) < 2.0


def test_current_from_astern_saves_energy(model, cfg, solved):
    energy = {name: trajectory_figures(solved[name][3].trajectory, model, CURRENTS[name], cfg)[1]
              for name in CURRENTS}
    assert energy["with"] < 0.8 * energy["against"]


FJORD_ORIGIN = GeoOrigin(63.45, 10.30)


@pytest.fixture(scope="module")
def fjord():
    return load_geojson_chart(CONFIG_DIR / "charts" / "fjord.geojson", FJORD_ORIGIN)


@pytest.mark.slow
@pytest.mark.parametrize("source", ["geojson", "fence"])
def test_plan_through_the_fjord_stays_outside_the_margin(model, cfg, fjord, source):
    # from a quay 70 m off the west shore, past the island Holmen (N 2700-3350 m, E -650-50 m), which lies
    # across the straight line; the same obstacles from the GeoJSON file or uploaded as a geofence
    chart = fjord if source == "geojson" else chart_from_fence(fjord_fence(), FJORD_ORIGIN)
    quay = (1000.0, -1450.0) if source == "geojson" else (1000.0, -1250.0)
    assert 0.0 < chart.clearance([quay])[0] < 150.0
    mission = Mission((Waypoint(5000.0, 300.0, 10.0),), home_north_m=quay[0], home_east_m=quay[1])
    plan = plan_mission(mission, chart, model, dataclasses.replace(cfg, steps=30))
    assert plan.status == "optimal", plan.reason
    assert "the start within the 150 m margin" in plan.reason
    fjord = chart
    assert plan.usable and plan.energy is not None and plan.energy_initial_guess is not None
    assert (plan.trajectory.north_m[-1], plan.trajectory.east_m[-1]) == pytest.approx((5000.0, 300.0), abs=1.0)
    nodes = np.column_stack([plan.trajectory.north_m, plan.trajectory.east_m])
    clear = fjord.clearance(nodes)
    away = np.hypot(nodes[:, 0] - quay[0], nodes[:, 1] - quay[1]) > 400.0
    assert clear[away].min() >= 150.0 - 1.0  # the margin, at every node away from the quay (eq. 6c)
    assert clear.min() >= 0.9 * clear[0]  # and never much closer to land than the quay itself
    t = np.linspace(0.0, plan.trajectory.times_s[-1], 2000)
    n, e, _, _ = plan.trajectory.sample(t)
    far = np.hypot(n - quay[0], e - quay[1]) > 400.0
    assert fjord.clearance(np.column_stack([n, e])[far]).min() >= 130.0  # the chords between nodes may cut in
    straight = np.column_stack([np.linspace(1000, 5000, 200), np.linspace(-1450, 300, 200)])
    assert fjord.clearance(straight).min() == 0.0  # the straight leg crosses Holmen; the plan goes round
    assert len(plan.speed_mps) == len(plan.trajectory.times_s)
    later = plan.trajectory_at(100.0)
    assert later.sample(150.0)[0] == pytest.approx(plan.trajectory.sample(50.0)[0])


def test_plan_refuses_a_goal_on_land(model, cfg, fjord):
    plan = plan_mission(Mission((Waypoint(5000.0, 0.0), Waypoint(3050.0, -300.0))), fjord, model, cfg)
    assert plan.status == "refused" and not plan.usable and plan.trajectory is None
    assert "waypoint 2" in plan.reason and "Holmen" in plan.reason
    assert plan.summary().startswith("mission refused: waypoint 2")


def test_plan_falls_back_to_the_straight_legs(model, cfg):
    walled = Chart.from_polygons_ne([[(1000, -5000), (1000, 5000), (1200, 5000), (1200, -5000)]])
    # (a repeated waypoint is one point; the legs keep their own speeds)
    mission = Mission((Waypoint(500.0, 0.0, 6.0), Waypoint(500.0, 0.0, 7.0), Waypoint(3000.0, 0.0, 5.0)))
    plan = plan_mission(mission, walled, model, dataclasses.replace(cfg, grid_pad_m=500.0))
    assert plan.status == "fallback" and plan.source == "straight"
    assert "no A* path to waypoint 3" in plan.reason
    # the mission legs at the mission's speeds
    assert plan.trajectory.north_m == (0.0, 500.0, 3000.0)
    assert plan.trajectory.times_s == pytest.approx((0.0, 500.0 / 6.0, 500.0 / 6.0 + 2500.0 / 5.0))


def test_plan_reports_a_failed_ocp(model, cfg):
    # 4 km in 100 s needs 40 m/s: beyond the model's u_max, so the OCP cannot succeed
    c = dataclasses.replace(cfg, arrival_time_s=100.0, ipopt_max_iter=30, on_ocp_failure="straight")
    plan = plan_mission(Mission((Waypoint(4000.0, 0.0, 8.0),)), Chart(), model, c)
    assert plan.status == "fallback" and plan.source == "straight"
    assert plan.reason.startswith("OCP failed")
    assert plan.trajectory.times_s[-1] == pytest.approx(500.0)  # the mission's 8 m/s, not the failed plan
    assert "fell back to straight" in plan.summary()


def test_plan_starts_from_the_vessel_state(model, cfg):
    own = VesselState(0.0, 0.0, 0.0, 6.0, 0.3, 0.3, 0.0)  # 6 m/s, heading and course 0.3 rad
    c = dataclasses.replace(cfg, steps=20)
    plan = plan_mission(Mission((Waypoint(2000.0, 0.0, 8.0),)), Chart(), model, c, start=own,
                        current_ne=(0.5, 0.0))
    assert plan.status == "optimal", plan.reason
    z0 = plan.states.z[0]
    assert z0[2] == pytest.approx(0.3, abs=1e-6)  # the heading is the boat's, not the path's
    # u_r from the measured ground velocity and the current (Paper G eq. 4, zero relative sway)
    v_rel = 6.0 * np.array([math.cos(0.3), math.sin(0.3)]) - np.array([0.5, 0.0])
    assert z0[3] == pytest.approx(v_rel @ [math.cos(0.3), math.sin(0.3)], abs=1e-6)
    assert (plan.trajectory.north_m[-1], plan.trajectory.east_m[-1]) == pytest.approx((2000.0, 0.0), abs=1.0)


@pytest.mark.parametrize("course_deg", [0.0, 30.0])
def test_plan_at_engagement_past_the_start_waypoint_is_optimal_within_its_iteration_budget(model, cfg, course_deg):
    # a scenario or an uploaded mission starts with the waypoint the boat engages at; at 5 m/s the boat is
    # ~0.8 m past it when the plan starts. It is reached, not a leg: passing it again at node 1 made the OCP
    # infeasible (IPOPT ran to its CPU-time limit on every paper scenario and the plan fell back)
    c = math.cos(math.radians(course_deg)), math.sin(math.radians(course_deg))
    own = VesselState(0.0, 0.8 * c[0], 0.8 * c[1], 5.0, math.radians(course_deg), math.radians(course_deg), 0.0)
    mission = Mission((Waypoint(0.0, 0.0, 5.0), Waypoint(1500.0 * c[0], 1500.0 * c[1], 5.0),
                       Waypoint(1500.0 * c[0] + 800.0, 1500.0 * c[1] + 800.0, 5.0)))
    budget = dataclasses.replace(cfg, ipopt_max_iter=40)
    plan = plan_mission(mission, Chart(), model, budget, start=own)
    assert plan.status == "optimal" and plan.source == "ocp", plan.reason
    assert plan.ocp_iterations <= 40
    z = plan.states.z
    along = (z[:, 0] - own.north_m) * c[0] + (z[:, 1] - own.east_m) * c[1]
    assert along.min() >= -1e-6  # never back towards the start waypoint
    d_wp2 = np.hypot(z[:, 0] - 1500.0 * c[0], z[:, 1] - 1500.0 * c[1]).min()
    assert d_wp2 <= mission.waypoints[1].acceptance_radius_m + 1e-3  # the next waypoint is still passed
    assert z[-1, :2] == pytest.approx([1500.0 * c[0] + 800.0, 1500.0 * c[1] + 800.0], abs=1.0)
