"""Mid-level NLP and planner (Papers C, G, I): behaviour on pure calls, each against a simple oracle."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from companion.colregs.geometry import Situation
from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.ellipse import EllipticObstacle, h_o
from companion.planning.guidance import DesiredTrajectory
from companion.planning.mid_level import MidLevelPlanner, load_mid_level_config, terms
from companion.planning.mid_level.nlp import MOVING_PARAMS, STATIC_PARAMS, NlpInput
from companion.planning.mid_level.planner import manoeuvres
from companion.planning.mid_level.reference import path_reference, relative_reference, time_offset
from companion.planning.mid_level.roles import roles_from_labels
from companion.state import Track, VesselState

_BASE = load_mid_level_config()
# wall-clock budget out of the way (the machine may be loaded); the timeout test sets its own
CFG = dataclasses.replace(_BASE, max_moving=2, slot_buckets=(2,), max_static=2,
                          solver=dataclasses.replace(_BASE.solver, timeout_s=600.0))
NOMINAL = DesiredTrajectory.from_waypoints([(0, 0), (12000, 0)], 10.0)
OWN = VesselState(0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def envelope():
    return envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml"))


@pytest.fixture(scope="module")
def planner(envelope):
    return MidLevelPlanner(CFG, envelope)


def _fresh(planner):
    planner.reset()
    return planner


def _rule8(plan) -> bool:
    """Every planned course change that starts in the part of the plan Rule 8 is decided on (the first
    rule8_window_steps: the six steps sailed before the next plan and the BC-MPC's lookahead; the rest is
    re-planned) is none (below no_change_deg) or at least min_course_change_deg. A change is a maximal run
    of same-sign steps above 0.2 deg, its size the net change (the per-plan oracle of issue 12)."""
    d = np.degrees(np.diff(plan.course_rad))
    w = CFG.rule8_window_steps or len(d)
    k = 0
    while k < min(w, len(d)):
        if abs(d[k]) <= 0.2:
            k += 1
            continue
        j = k
        while j + 1 < len(d) and abs(d[j + 1]) > 0.2 and np.sign(d[j + 1]) == np.sign(d[k]):
            j += 1
        net = d[k:j + 1].sum()
        if CFG.no_change_deg <= abs(net) < CFG.min_course_change_deg - 1e-6:
            return False
        k = j + 1
    return True


def _obstacle_frame(plan, tr: Track):
    """Own-ship plan nodes in the obstacle's course-fixed frame (eq. 25), the obstacle moving on a line."""
    t = plan.times_s - tr.time_s
    on, oe = tr.north_m + tr.v_north_mps * t, tr.east_m + tr.v_east_mps * t
    chi = math.atan2(tr.v_east_mps, tr.v_north_mps)
    return terms.course_frame(plan.north_m, plan.east_m, on, oe, chi)


# ---------------------------------------------------------------- terms against oracles
def test_ellipse_term_is_the_shared_eq4():
    e = EllipticObstacle(300.0, -200.0, 400.0, 150.0, math.radians(30))
    n, ee = np.meshgrid(np.linspace(-500, 1000, 17), np.linspace(-800, 500, 13))
    ours = terms.h_ellipse(n, ee, e.north_m, e.east_m, 1 / 400, 1 / 150, math.cos(e.orientation_rad),
                           math.sin(e.orientation_rad), 1e-6)
    np.testing.assert_allclose(ours, h_o(n, ee, e, epsilon=1e-6), atol=1e-12)


def test_rule8_penalty_shape():
    # Paper C eq. 17: scaled to 100 at the maximum, 0 at rest; a 30 deg turn in one 10 s step costs
    # less than the same turn spread over three steps (readily apparent manoeuvres are cheaper).
    qs = lambda z: terms.q_scaled(z, 112.0, 1.875e-4, 0.25)  # noqa: E731
    assert qs(0.0) == 0.0 and qs(0.25) == pytest.approx(100.0)
    turn = math.radians(30)
    assert qs(turn / 10) < 3 * qs(turn / 30)


def test_potentials_favour_the_colregs_side():
    # Eq. 24: head-on potential positive on the obstacle's starboard side (y > 0), negative on port.
    assert terms.v_head_on(0.0, 500.0, 1 / 500, 1 / 400, 1000.0) > 0.5
    assert terms.v_head_on(0.0, -500.0, 1 / 500, 1 / 400, 1000.0) < -0.5
    assert abs(terms.v_head_on(5000.0, -500.0, 1 / 500, 1 / 400, 1000.0)) < 0.01  # attenuated far ahead
    # Eq. 26: give-way potential positive ahead of the obstacle, negative astern.
    assert terms.v_give_way(500.0, 0.0, 1 / 400, 1 / 500, -500.0) > 0.5
    assert terms.v_give_way(-500.0, 0.0, 1 / 400, 1 / 500, -500.0) < -0.5


def test_roles_per_label():
    r = roles_from_labels({1: Situation.HO, 2: Situation.GW, 3: Situation.SO, 4: Situation.EM, 5: Situation.SF,
                           6: Situation.OT})
    # a stand-on vessel keeps its ellipse while the own ship gives way to another one (our addition)
    assert [r[i].constrained for i in range(1, 7)] == [True, True, True, False, True, True]
    assert (r[1].potential, r[2].potential, r[3].amplify, r[4].amplify) == ("HO", "GW", "SO", "EM")
    # Paper I: standing on alone, the stand-on vessel is no constraint (eq. 31), only the control gain
    r = roles_from_labels({3: Situation.SO, 5: Situation.SF, 6: Situation.OT, 4: Situation.EM})
    assert [r[i].constrained for i in (3, 4, 5, 6)] == [False, False, True, True]


def test_manoeuvre_grouping():
    d = np.radians([0, 30, 0, 0, -1, -1, -1, 0, 0.1])
    np.testing.assert_allclose(np.degrees(manoeuvres(d)), [30, -3])


# ---------------------------------------------------------------- relative trajectory tracking
def test_time_offset_is_the_closest_point():
    traj = DesiredTrajectory.from_waypoints([(0, 0), (1000, 0), (1000, 1000)], 5.0)
    # beside the first leg at north 400: closest point reached at t = 80 s
    assert time_offset(traj, 30.0, 400.0, -50.0) == pytest.approx(50.0)
    # beside the second leg, east 300: t = (1000 + 300) / 5
    assert time_offset(traj, 0.0, 1100.0, 300.0) == pytest.approx(260.0)
    ref = relative_reference(traj, [30.0, 40.0], time_offset(traj, 30.0, 400.0, -50.0))
    np.testing.assert_allclose(ref, [[400.0, 0.0], [450.0, 0.0]])


def test_path_parameter_variant():
    pts = [(0, 0), (1000, 0), (1000, 1000)]
    traj = DesiredTrajectory.from_waypoints(pts, 5.0)
    t = 100.0 + np.arange(1, 40) * 10.0
    same = path_reference(pts, [5.0, 5.0], 100.0, t, 400.0, -50.0)
    np.testing.assert_allclose(same, relative_reference(traj, t, time_offset(traj, 100.0, 400.0, -50.0)), atol=1e-9)
    # eq. 15 with a slower second leg: 600 m to the corner at 5 m/s, then 2 m/s
    p = path_reference(pts, [5.0, 2.0], 0.0, [120.0, 170.0], 400.0, 0.0)
    np.testing.assert_allclose(p, [[1000.0, 0.0], [1000.0, 100.0]], atol=1e-9)


# ---------------------------------------------------------------- the planner
def test_free_water_follows_the_nominal_and_huber_lift_is_exact(planner):
    res = _fresh(planner).plan(dataclasses.replace(OWN, east_m=60.0), [], {}, NOMINAL)  # 60 m off the track
    assert res.ok, res.reason
    p = res.plan
    assert abs(p.east_m[-1]) < 1.0  # back on the track
    assert p.east_m.min() > -1.0  # without overshooting it
    # nobody to keep clear of: the return is no collision-avoidance manoeuvre, Rule 8 leaves it alone
    assert not res.rule8_adjusted and len(res.iterations) == 1
    assert res.homotopy_steps == 1  # no moving obstacle: the slack changes nothing, one step is the homotopy
    # the lifted Huber (eqs. 20-21) equals K_p sum H(rho) of eq. 19 at the solution
    rho = np.column_stack([p.north_m[1:], p.east_m[1:]]) - p.reference_ne
    assert p.costs["cost_position"] == pytest.approx(CFG.k_p * terms.huber(rho, CFG.sigma).sum(), rel=1e-4, abs=1e-6)


def test_head_on_passes_port_to_port(planner):
    tr = Track(1, 0.0, 3500.0, 0.0, -5.0, 0.0)
    res = _fresh(planner).plan(OWN, [tr], {1: Situation.HO}, NOMINAL)
    assert res.ok, res.reason
    x, y = _obstacle_frame(res.plan, tr)
    k = int(np.argmin(np.hypot(x, y)))
    assert y[k] < -200.0  # own ship on the obstacle's port side: port to port (Rule 14)
    assert np.all(h_o(x, y, EllipticObstacle(0, 0, 600, 225)) <= 1e-6)  # outside the moving ellipse
    changes = res.plan.course_changes_deg()
    assert changes and changes[0] >= 30.0 - 1e-6  # first manoeuvre to starboard, readily apparent
    assert _rule8(res.plan)


def test_a_homotopy_step_without_slack_goes_straight_to_the_last_with_the_same_plan(envelope):
    """xi = 0 at K_xi stays optimal for every larger K_xi (eq. 29 is linear in xi >= 0): skipping to the last
    step gives the plan of all five steps. In this head-on the first step (K_xi = 0.1) already needs no slack."""
    tr = Track(1, 0.0, 3500.0, 0.0, -5.0, 0.0)
    every = MidLevelPlanner(dataclasses.replace(CFG, homotopy_exit_xi=0.0), envelope).plan(
        OWN, [tr], {1: Situation.HO}, NOMINAL)
    early = MidLevelPlanner(CFG, envelope).plan(OWN, [tr], {1: Situation.HO}, NOMINAL)
    assert every.ok and early.ok
    assert every.homotopy_steps == 5 and early.homotopy_steps < 5
    assert sum(early.iterations) < sum(every.iterations)
    assert np.max(np.hypot(early.plan.north_m - every.plan.north_m, early.plan.east_m - every.plan.east_m)) < 0.01


def test_give_way_crossing_passes_astern(planner):
    tr = Track(1, 0.0, 2000.0, 2000.0, 0.0, -8.0)  # crossing from starboard, heading west
    res = _fresh(planner).plan(OWN, [tr], {1: Situation.GW}, NOMINAL)
    assert res.ok, res.reason
    x, y = _obstacle_frame(res.plan, tr)
    cross = np.nonzero(np.diff(np.sign(y)))[0]  # own ship crosses the obstacle's track line
    assert cross.size and np.all(x[cross] < 0) and np.all(x[cross + 1] < 0)  # astern of it (Rule 15)
    assert _rule8(res.plan)


def test_stand_on_keeps_course_and_speed(planner):
    tr = Track(1, 0.0, 2000.0, -2000.0, 0.0, 10.0)  # from port, collision course
    res = _fresh(planner).plan(OWN, [tr], {1: Situation.SO}, NOMINAL)
    assert res.ok, res.reason
    assert np.ptp(np.degrees(res.plan.course_rad)) < 0.5
    assert np.ptp(res.plan.sog_mps) < 0.1
    assert not res.roles[1].constrained


def test_stand_on_off_the_route_holds_course_and_speed_until_the_cpa(planner):
    """Rule 17(a)(i) with reasons to change: own ship at 10 m/s, 300 m off a route scheduled at 12 m/s (the
    return is a port turn), stands on for a vessel crossing from port (CPA at 200 s). With the gain K_SO alone
    (the paper) the plan takes the route's speed at once and drifts to port; with the hold it keeps the course
    and speed she had to the CPA, then rejoins."""
    own = dataclasses.replace(OWN, east_m=300.0)
    tr = Track(1, 0.0, 2000.0, -1700.0, 0.0, 10.0)  # collision course from port, CPA (2000, 300) at 200 s
    nominal = DesiredTrajectory.from_waypoints([(0, 0), (12000, 0)], 12.0)
    k_cpa = 20
    free = _fresh(planner).plan(own, [tr], {1: Situation.SO}, nominal)
    assert free.ok and free.stand_on == ""
    assert np.abs(free.plan.sog_mps[:k_cpa + 1] - 10.0).max() > 1.5  # the paper's plan: the route's speed at once
    assert np.ptp(np.degrees(free.plan.course_rad[:k_cpa + 1])) > 0.5  # and drifting to port
    held = _fresh(planner).plan(own, [tr], {1: Situation.SO}, nominal, stand_on_until_s=200.0)
    assert held.ok, held.reason
    assert held.stand_on == "held to 200 s"
    assert np.ptp(np.degrees(held.plan.course_rad[:k_cpa + 1])) < 0.5
    assert np.abs(held.plan.sog_mps[:k_cpa] - 10.0).max() < 0.01 * 10.0  # node k: the speed of step k
    assert np.abs(held.plan.east_m[k_cpa] - 300.0) < 1.0  # on her line at the CPA
    assert held.plan.east_m[-1] < 150.0  # and back towards the route after it
    # a later run of the same duty keeps the course and speed held at its start, not the ones sailed since
    later = dataclasses.replace(own, time_s=60.0, north_m=600.0, cog_rad=math.radians(3), heading_rad=math.radians(3),
                                sog_mps=9.0)
    again = planner.plan(later, [tr], {1: Situation.SO}, nominal, stand_on_until_s=200.0, time_s=60.0)
    assert again.ok and np.degrees(np.abs(again.plan.course_rad[1:15])).max() < 0.5
    assert np.abs(again.plan.sog_mps[:14] - held.plan.sog_mps[0]).max() < 0.05


def test_plan_no_faster_than_the_short_term_layer_follows(envelope):
    """1500 m behind a 10 m/s schedule, V_s alone (eq. 33, the paper) lets the plan catch up at 17 m/s; the BC-MPC
    caps its speed reference at 1.25 x the route's speed, so the plan is capped the same (12.5 m/s here)."""
    behind = dataclasses.replace(OWN, north_m=-1500.0)
    paper = MidLevelPlanner(dataclasses.replace(CFG, max_speed_factor=0.0), envelope).plan(behind, [], {}, NOMINAL)
    assert paper.ok and paper.plan.sog_mps.max() > 15.0
    capped = MidLevelPlanner(CFG, envelope).plan(behind, [], {}, NOMINAL)
    assert capped.ok and capped.plan.sog_mps.max() <= 1.25 * 10.0 + 1e-3
    assert capped.plan.sog_mps.max() > 12.0  # it still catches up as fast as allowed


def test_no_return_to_the_route_to_port_before_the_head_on_vessel_is_passed(envelope):
    """Rule 14(a): own ship 300 m to starboard of her route, a vessel head-on 6 km ahead (V_HO still weak there):
    V_HO alone lets the plan return to the route, 11 deg to port; with the restriction (to her CPA + 20 s) it
    turns at most the 5 deg tolerance to port of the course it had, and after that time it is free."""
    own = dataclasses.replace(OWN, east_m=300.0)
    tr = Track(1, 0.0, 6000.0, -600.0, -2.0, 0.0)
    paper = MidLevelPlanner(CFG, envelope).plan(own, [tr], {1: Situation.HO}, NOMINAL)
    assert paper.ok and np.degrees(paper.plan.course_rad).min() < -10.0
    ruled = MidLevelPlanner(CFG, envelope).plan(own, [tr], {1: Situation.HO}, NOMINAL, no_port_until_s=520.0)
    assert ruled.ok and np.degrees(ruled.plan.course_rad[1:]).min() >= -5.0 - 1e-3
    assert ruled.plan.east_m[-1] > 50.0  # still on the starboard side of the route at the end of the horizon


def test_no_port_turn_until_names_head_on_and_port_side_stand_on_vessels():
    """roles.no_port_turn_until: a head-on vessel not yet passed (to CPA + 20 s), a stand-on duty towards a vessel
    on the port side (to her CPA); not a stand-on vessel on the starboard side (she overtakes us there)."""
    from companion.colregs.geometry import Duty
    from companion.planning.mid_level.roles import no_port_turn_until

    def sit(label, duty, t_cpa, bearing_deg):
        return type("S", (), {"label": label, "duty": duty, "t_cpa_s": t_cpa, "bearing_rad": math.radians(bearing_deg)})()

    assert no_port_turn_until({}, 10.0) is None
    assert no_port_turn_until({1: sit(Situation.HO, Duty.HEAD_ON, 100.0, 2.0)}, 10.0) == 130.0
    assert no_port_turn_until({1: sit(Situation.HO, Duty.HEAD_ON, -25.0, 2.0)}, 10.0) is None  # passed
    assert no_port_turn_until({1: sit(Situation.SO, Duty.STAND_ON, 80.0, -60.0)}, 10.0) == 90.0
    assert no_port_turn_until({1: sit(Situation.OT, Duty.STAND_ON, 80.0, 120.0)}, 10.0) is None


def test_stand_on_hold_only_without_a_duty_to_manoeuvre():
    """roles.stand_on_until: the hold lasts to the latest stand-on CPA, and not at all beside a give-way, head-on
    or emergency duty (Rule 2(b)); a vessel overtaking own ship is stood on for too (Rule 13 with 17)."""
    from companion.colregs.geometry import Duty
    from companion.planning.mid_level.roles import stand_on_until

    def sit(duty, t_cpa):
        return type("S", (), {"duty": duty, "t_cpa_s": t_cpa})()

    assert stand_on_until({}, 10.0) is None
    assert stand_on_until({1: sit(Duty.NONE, 50.0)}, 10.0) is None
    assert stand_on_until({1: sit(Duty.STAND_ON, 120.0), 2: sit(Duty.STAND_ON, 80.0), 3: sit(Duty.NONE, 9.0)},
                          10.0) == 130.0
    assert stand_on_until({1: sit(Duty.STAND_ON, -5.0)}, 10.0) == 10.0
    assert stand_on_until({1: sit(Duty.STAND_ON, math.inf)}, 10.0) == math.inf
    for duty in (Duty.GIVE_WAY, Duty.HEAD_ON, Duty.EMERGENCY):
        assert stand_on_until({1: sit(Duty.STAND_ON, 120.0), 2: sit(duty, 300.0)}, 10.0) is None


def test_emergency_obstacle_is_left_to_the_short_term_layer(planner):
    tr = Track(1, 0.0, 1500.0, 0.0, -5.0, 0.0)  # dead ahead; in SF it would be avoided
    res = _fresh(planner).plan(OWN, [tr], {1: Situation.EM}, NOMINAL)
    assert res.ok and not res.roles[1].constrained
    assert np.max(np.abs(res.plan.east_m)) < 1.0  # straight through: no constraint, no potential
    avoided = _fresh(planner).plan(OWN, [tr], {1: Situation.SF}, NOMINAL)
    assert avoided.ok and np.max(np.abs(avoided.plan.east_m)) > 200.0


def test_static_ellipse_is_avoided_with_its_margin(planner):
    rock = EllipticObstacle(3000.0, 100.0, 500.0, 300.0, math.radians(20))
    res = _fresh(planner).plan(OWN, [], {}, NOMINAL, static=[rock])
    assert res.ok, res.reason
    assert np.all(h_o(res.plan.north_m, res.plan.east_m, rock.padded(CFG.static_margin_m)) <= 1e-6)


def test_current_is_compensated(planner):
    # 2 m/s current towards east (eq. 17b): the boat on the nominal track crabs into it, heading
    # -asin(2 / U_r); the plan keeps the track over ground at the nominal speed with that heading.
    crab = -math.asin(2.0 / math.hypot(10.0, 2.0))
    own = dataclasses.replace(OWN, heading_rad=crab)
    res = _fresh(planner).plan(own, [], {}, NOMINAL, current_ned_mps=(0.0, 2.0))
    assert res.ok, res.reason
    assert np.max(np.abs(res.plan.east_m)) < 5.0
    np.testing.assert_allclose(res.plan.heading_rad, crab, atol=math.radians(1))
    np.testing.assert_allclose(res.plan.sog_mps, 10.0, atol=0.1)


def test_second_call_is_warm_started_and_continues(planner):
    pl = _fresh(planner)
    tr = Track(1, 0.0, 3500.0, 0.0, -5.0, 0.0)
    first = pl.plan(OWN, [tr], {1: Situation.HO}, NOMINAL)
    k = 6  # six steps executed
    own2 = VesselState(60.0, first.plan.north_m[k], first.plan.east_m[k], float(first.plan.sog_mps[k]),
                       float(first.plan.course_rad[k]), float(first.plan.heading_rad[k]), 0.0)
    second = pl.plan(own2, [tr], {1: Situation.HO}, NOMINAL)
    assert second.ok and second.plan.times_s[0] == 60.0
    # the same decision one period later: still port to port, still outside the ellipse
    x, y = _obstacle_frame(second.plan, tr)
    assert y[int(np.argmin(np.hypot(x, y)))] < -200.0
    assert np.all(h_o(x, y, EllipticObstacle(0, 0, 600, 225)) <= 1e-6)
    # warm homotopy: the shifted plan was clear and the label the same, so only the last step ran;
    # a changed label runs the homotopy again (from K_xi = 0.1; it ends early once a step needs no slack)
    assert first.homotopy_steps >= 2 and second.homotopy_steps == 1
    third = pl.plan(dataclasses.replace(own2, time_s=61.0), [tr], {1: Situation.SF}, NOMINAL)
    assert third.ok and third.homotopy_steps >= 2 and third.iterations[0] > 0


def test_iteration_cap_returns_the_iterate(envelope):
    # a homotopy step capped at max_iter stops there and hands back its iterate (not a success); the cap
    # (a per-iteration callback) is built only when max_iter_step is below max_iter
    pl = MidLevelPlanner(dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, max_iter_step=40)),
                         envelope)
    nlp = pl.nlp_for(0)
    eta0 = np.zeros(3)
    p_ref = np.column_stack([100.0 * np.arange(1, CFG.n_steps + 1), np.full(CFG.n_steps, 300.0)])
    mov = np.zeros((nlp.m_max, MOVING_PARAMS))
    mov[:, 4] = 1.0
    sta = np.zeros((nlp.d_max, STATIC_PARAMS))
    sta[:, 2:5] = 1.0
    inp = NlpInput(eta0, 10.0, 0.0, np.zeros(2), p_ref, mov, sta, 1.0)
    x0 = pl._guess(nlp, 0.0, eta0, p_ref, (0.0, 0.0))
    capped = nlp.solve(inp, math.inf, x0, max_iter=2)
    assert capped.iterations == 2 and not capped.success and capped.status == "User_Requested_Stop"
    assert np.all(np.isfinite(capped.x)) and not np.allclose(capped.x, x0)  # it moved towards the track
    full = nlp.solve(inp, math.inf, x0)
    assert full.success and full.iterations > 2
    with pytest.raises(ValueError, match="without an iteration cap"):  # the default build has none
        _fresh(MidLevelPlanner(CFG, envelope)).nlp_for(0).solve(inp, math.inf, x0, max_iter=2)


def test_start_within_a_static_margin_plans_with_the_margin_she_has(planner):
    """Own ship 100 m off a rock abeam, inside its 150 m margin (a short-term manoeuvre took her there): the plan keeps
    her outside the margin she still has (the largest leaving her 5 % outside, 85.7 m here), not an infeasible
    start until she is out (Paper I); the full margin again once she is clear of it."""
    rock = EllipticObstacle(0.0, 300.0, 200.0, 200.0)
    pl = _fresh(planner)
    assert pl.static_margins(OWN, [rock]) == [pytest.approx(300.0 / 1.05 - 200.0, abs=0.01)]
    res = pl.plan(OWN, [], {}, NOMINAL, static=[rock])
    assert res.ok, res.reason
    assert np.all(h_o(res.plan.north_m[1:], res.plan.east_m[1:], rock.padded(85.0)) <= 1e-6)
    clear = dataclasses.replace(OWN, east_m=-400.0)
    assert pl.static_margins(clear, [rock]) == [CFG.static_margin_m]


# ---------------------------------------------------------------- failures are reported fallbacks
def test_no_path_clear_of_an_ellipse_follows_the_least_slack_plan_and_says_so(envelope):
    """A vessel 700 m dead ahead closing at 20 m/s: her 600 m ellipse cannot be escaped, so K_xi = inf has no
    solution. The last homotopy step that solved (K_xi = 100, slack) is the plan, made now and reported as
    soft, naming the vessel; with soft_plan off the paper's fallback (previous plan, here the nominal)."""
    tr = Track(1, 0.0, 700.0, 0.0, -10.0, 0.0)
    res = MidLevelPlanner(CFG, envelope).plan(OWN, [tr], {1: Situation.SF}, NOMINAL)
    assert res.status == "soft" and not res.ok and res.fallback is None
    assert "track 1" in res.reason and "K_xi = 100" in res.reason and res.step_status[-1] != "Solve_Succeeded"
    assert res.plan is not None and res.plan.times_s[0] == 0.0 and res.trajectory is not NOMINAL
    paper = MidLevelPlanner(dataclasses.replace(CFG, soft_plan=False), envelope).plan(OWN, [tr], {1: Situation.SF},
                                                                                     NOMINAL)
    assert paper.status == "solver-failed" and paper.trajectory is NOMINAL


def test_start_inside_an_ellipse_keeps_the_previous_plan(planner):
    pl = _fresh(planner)
    rock = EllipticObstacle(40.0, 0.0, 100.0, 100.0)
    res = pl.plan(OWN, [], {}, NOMINAL, static=[rock])
    assert res.status == "infeasible-start" and res.fallback == "nominal trajectory" and res.trajectory is NOMINAL
    good = pl.plan(OWN, [], {}, NOMINAL)
    tr = Track(1, 0.0, 300.0, 0.0, -5.0, 0.0)  # inside the 600 x 225 m ellipse of a head-on track
    res = pl.plan(dataclasses.replace(OWN, time_s=10.0), [tr], {1: Situation.HO}, NOMINAL)
    assert res.status == "infeasible-start" and "track 1" in res.reason
    assert res.fallback == "previous plan" and res.trajectory == good.trajectory


def test_start_inside_the_ellipse_of_an_overtaken_vessel_plans_around_it_shrunk(planner):
    """Own ship (10 m/s) 400 m astern of a 4 m/s vessel on her line, inside her 600 m ellipse (OT): Paper I has
    no feasible start; with the ellipse shrunk to 5 % inside own ship's position the plan passes her and
    never comes closer (in her normalised ellipse radius) than the shrunk boundary."""
    pl = _fresh(planner)
    tr = Track(1, 0.0, 400.0, 0.0, 4.0, 0.0)
    res = pl.plan(OWN, [tr], {1: Situation.OT}, NOMINAL)
    assert res.ok, (res.status, res.reason)
    p = res.plan
    dn = p.north_m - (tr.north_m + tr.v_north_mps * (p.times_s - tr.time_s))
    rho = np.hypot(dn / CFG.moving_semi_major_m, p.east_m / CFG.moving_semi_minor_m)
    assert rho.min() >= (400.0 / 600.0) / CFG.inside_shrink - 1e-3, rho.min()
    assert np.abs(p.east_m).max() > 100.0  # it goes round her, not through
    assert (dn[-1] > 0.0) and pl._scales[1] < 1.0  # past her at the end of the horizon; the scale is kept


def test_bad_input_is_reported(planner):
    res = _fresh(planner).plan(dataclasses.replace(OWN, north_m=math.nan), [], {}, NOMINAL)
    assert res.status == "bad-input" and res.fallback == "nominal trajectory"


def test_solver_failure_and_timeout_are_reported(envelope):
    failing = MidLevelPlanner(dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, max_iter=2)), envelope)
    res = failing.plan(OWN, [Track(1, 0.0, 3500.0, 0.0, -5.0, 0.0)], {1: Situation.HO}, NOMINAL)
    assert res.status == "solver-failed" and "Maximum_Iterations" in res.reason
    assert res.fallback == "nominal trajectory" and res.plan is None
    slow = MidLevelPlanner(dataclasses.replace(CFG, solver=dataclasses.replace(CFG.solver, timeout_s=1e-4)), envelope)
    res = slow.plan(OWN, [], {}, NOMINAL)
    assert res.status == "timeout" and res.fallback == "nominal trajectory"


def test_config_file_holds_the_paper_values(tmp_path):
    from companion.config import ConfigError
    from companion.planning.mid_level import MidLevelConfig

    cfg = load_mid_level_config()
    assert cfg == MidLevelConfig()  # the shipped file is the defaults
    assert (cfg.step_s, cfg.n_steps, cfg.k_p, cfg.sigma, cfg.k_u_dot, cfg.k_chi_dot) == (10.0, 36, 0.02, 1.0, 0.3, 2.5)
    assert (cfg.k_ho, cfg.x0_ho_m, cfg.k_gw, cfg.y0_gw_m, cfg.k_so, cfg.k_em) == (40.0, 1000.0, 40.0, -500.0, 3.0, 3.0)
    assert cfg.homotopy == (0.1, 1.0, 10.0, 100.0, math.inf)
    assert (cfg.moving_semi_major_m, cfg.moving_semi_minor_m) == (600.0, 225.0)
    bad = tmp_path / "m.yaml"
    bad.write_text("mid_level:\n  k_hoo: 3\n")
    with pytest.raises(ConfigError, match="k_hoo.*did you mean 'k_ho'"):
        load_mid_level_config(bad)

