"""BC-MPC objective terms on hand-made trajectories (Paper F eq. 28, Paper H eqs. 6-8)
and the tree / iteration contract."""

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc, MotionPlan, _Tree
from companion.planning.guidance import DesiredTrajectory
from companion.state import Track, VesselState

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
CFG = BcmpcConfig()
TRAJ = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0)
TIMES = np.arange(0, 81.0)


def hand_tree(north, east, chi, u):
    k = north.shape[0]
    return _Tree(TIMES, u, chi, u, chi, north, east, np.ones(k, bool), np.zeros((k, 3, 4)), np.array([0, 20, 50.0]))


def straight_plan(speed, course):
    return MotionPlan((0.0, 20.0, 50.0), (speed,) * 3, (0.0,) * 3, (course,) * 3, (0.0,) * 3, 5.0, 5.0, 1.0)


def test_alignment_cost_eq28():
    on_path = 5.0 * TIMES
    north = np.stack([on_path, on_path, on_path])
    east = np.stack([0 * TIMES, 0 * TIMES + 100.0, 0 * TIMES])
    chi = np.stack([0 * TIMES, 0 * TIMES, 0 * TIMES + 0.1])
    u = np.full_like(north, 5.0)
    cost, terms, _, _, _ = BranchingCourseMpc(CFG, MODEL).objective(hand_tree(north, east, chi, u), [], TRAJ, None)
    assert terms["align"][0] == pytest.approx(0.0, abs=1e-9)
    assert terms["align"][1] == pytest.approx(CFG.w_align * 100.0 * 80.0)  # w_p = 1, 100 m for 80 s
    assert terms["align"][2] == pytest.approx(CFG.w_align * CFG.w_course * 0.1 * 80.0)
    assert cost == pytest.approx(terms["align"])


def test_split_transitional_costs_eq6_8():
    prev = straight_plan(5.0, 0.0)
    north = np.stack([5.0 * TIMES] * 4)
    east = np.zeros_like(north)
    u = np.full_like(north, 5.0)
    chi = np.zeros_like(north)
    u[1] = 6.0  # speed changed only
    chi[2] = 0.3  # course changed only
    u[3], chi[3] = 6.0, 0.3  # both
    planner = BranchingCourseMpc(CFG, MODEL)
    cost, terms, _, tran_u, tran_chi = planner.objective(hand_tree(north, east, chi, u), [], TRAJ, prev)
    assert list(tran_u) == [False, True, False, True]
    assert list(tran_chi) == [False, False, True, True]
    assert terms["tran_speed"][1] == CFG.w_tran_speed and terms["tran_course"][2] == CFG.w_tran_course
    # the difference only counts over the first step T_1: a change after 20 s costs nothing
    u2 = np.full((2, TIMES.size), 5.0)
    u2[1, 30:] = 7.0
    _, _, _, tran_u2, _ = planner.objective(hand_tree(north[:2], east[:2], chi[:2], u2), [], TRAJ, prev)
    assert not tran_u2.any()


def test_moving_obstacle_prefers_starboard_pass():
    north = np.stack([5.0 * TIMES] * 2)
    east = np.stack([0 * TIMES + 80.0, 0 * TIMES - 80.0])  # passing the obstacle on its port / starboard side
    u = np.full_like(north, 5.0)
    chi = np.zeros_like(north)
    # head-on obstacle coming south along east = 0
    obstacle = Track(1, 0.0, 400.0, 0.0, -2.5, 0.0)
    _, terms, collide, _, _ = BranchingCourseMpc(CFG, MODEL).objective(hand_tree(north, east, chi, u), [obstacle],
                                                                       TRAJ, None)
    # own ship east of a southbound obstacle is on the obstacle's port side: cheaper (rule 14)
    assert terms["avoid_moving"][0] < terms["avoid_moving"][1]
    assert not collide[0] and collide[1]  # 80 m on its starboard side is inside the expanded collision region


def test_step_returns_continuous_plan_and_flags_unavoidable_collision():
    planner = BranchingCourseMpc(CFG, MODEL)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = planner.step(own, [], TRAJ, 0.0)
    assert res.valid.sum() > 50 and not res.all_in_collision
    assert res.plan.reference(0.0).speed_mps == pytest.approx(5.0)
    assert res.plan.reference(3.0).course_rad == pytest.approx(0.0, abs=1e-9)  # on the path: keep course
    ref5 = res.plan.reference(5.0)
    res2 = planner.step(VesselState(5.0, 25.0, 0.0, 5.0, 0.0, 0.0, 0.0), [], TRAJ, 5.0)
    assert res2.plan.reference(5.0).speed_mps == pytest.approx(ref5.speed_mps)  # continuity of U_d
    assert not res2.switched_course and not res2.switched_speed
    # an obstacle sitting on the own ship: every candidate is in its collision region, a plan is still given
    res3 = planner.step(VesselState(10.0, 50.0, 0.0, 5.0, 0.0, 0.0, 0.0), [Track(1, 10.0, 55.0, 0.0, 0.0, -0.1)],
                        TRAJ, 10.0)
    assert res3.all_in_collision and np.isfinite(res3.cost[res3.chosen])


def test_pruned_obstacle_cost_equals_full_evaluation():
    from companion.planning.ship_domain import body_frame, colregs_penalty

    planner = BranchingCourseMpc(CFG, MODEL)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    tree = planner.build_tree(own, TRAJ, 0.0, 5.0, 0.0)
    rng = np.random.default_rng(3)
    tracks = [Track(i, 0.0, rng.uniform(100, 900), rng.uniform(-300, 300), rng.uniform(-5, 5), rng.uniform(-5, 5))
              for i in range(6)]
    w = np.full(tree.times.shape, CFG.sample_time_s)
    w[0] = w[-1] = CFG.sample_time_s / 2
    avoid, collide = planner._moving_obstacle_cost(tree, tracks, w)
    full = np.zeros(tree.valid.shape)
    full_in = np.zeros(tree.valid.shape, dtype=bool)
    for tr in tracks:
        on, oe = tr.predict(tree.times)
        x, y = body_frame(tree.north - on, tree.east - oe, tr.course_rad)
        pen, inside = colregs_penalty(x, y, CFG.domain)
        full += pen @ w
        full_in |= inside.any(axis=1)
    assert np.allclose(avoid, full) and (collide == full_in).all() and full.max() > 0


def test_bad_input_is_an_error():
    planner = BranchingCourseMpc(CFG, MODEL)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="track 7"):
        planner.step(own, [Track(7, 0.0, float("nan"), 0.0, 0.0, 0.0)], TRAJ, 0.0)
    with pytest.raises(ValueError, match="own-ship"):
        planner.step(VesselState(0.0, float("inf"), 0.0, 5.0, 0.0, 0.0, 0.0), [], TRAJ, 0.0)
    with pytest.raises(ValueError, match="T_ramp"):
        BcmpcConfig(ramp_time_s=2.0)


def _min_course(res, times):
    return min(res.plan.reference(float(t)).course_rad for t in times)


def test_rule17c_no_port_turn_for_a_crossing_vessel_on_the_port_side():
    """Stand-on in a crossing, the give-way vessel from port not acting (Rule 17(a)(ii)/(b)): with
    ``no_port_turn_from`` set the chosen trajectory never turns to port of the stand-on course (beyond the
    tolerance) while a collision-free alternative exists; without it the BC-MPC follows its route, which bends
    45 deg to port here (the demo's route round an island), towards the vessel on its port side."""
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    to_port = DesiredTrajectory.from_waypoints([(0, 0), (100, 0), (1500, -1400)], 5.0)
    crossing = [Track(1, 0.0, 400.0, -500.0, 0.0, 5.0)]  # from port, heading east, ahead of us at 80-100 s
    free = BranchingCourseMpc(CFG, MODEL).step(own, crossing, to_port, 0.0)
    bound = BranchingCourseMpc(CFG, MODEL)
    bound.no_port_turn_from = 0.0
    held = bound.step(own, crossing, to_port, 0.0)
    times = np.arange(0.0, 80.0, 1.0)
    assert _min_course(free, times) < -CFG.rule17_port_tolerance_rad  # what Rule 17(c) forbids
    assert _min_course(held, times) >= -CFG.rule17_port_tolerance_rad - 1e-9
    assert not held.all_in_collision and np.isfinite(held.cost[held.chosen])


def test_speed_reference_stays_within_the_cap_when_behind_the_path_particle():
    """300 m behind p_d(t) on a 5 m/s trajectory: the alignment cost asks for speed (9 m/s, the demo 10-11);
    the chosen plan's speed reference stays at most max_speed_factor x 5 m/s while nothing forces more."""
    own = VesselState(0.0, -300.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    planner = BranchingCourseMpc(CFG, MODEL)
    cap = planner.speed_cap(TRAJ, 0.0)
    assert cap == pytest.approx(CFG.max_speed_factor * 5.0)
    res = planner.step(own, [], TRAJ, 0.0)
    speeds = [res.plan.reference(float(t)).speed_mps for t in np.arange(0.0, 80.0, 1.0)]
    assert min(speeds) >= 5.0 - 1e-9 and max(speeds) <= cap + 1e-9  # no spike (the coarse samples: 5.0 here)
    loose = BranchingCourseMpc(BcmpcConfig(max_speed_factor=10.0), MODEL).step(own, [], TRAJ, 0.0)
    assert max(loose.plan.reference(float(t)).speed_mps for t in np.arange(0.0, 80.0, 1.0)) > cap  # the spike


def test_speed_cap_follows_the_nominal_route_not_a_fast_plan_to_catch_up():
    fast = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 12.0)  # a mid-level plan catching up
    planner = BranchingCourseMpc(CFG, MODEL)
    assert planner.speed_cap(fast, 0.0) == pytest.approx(CFG.max_speed_factor * 12.0)
    planner.speed_reference_of = TRAJ  # the nominal route at 5 m/s
    assert planner.speed_cap(fast, 0.0) == pytest.approx(CFG.max_speed_factor * 5.0)
    res = planner.step(VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0), [], fast, 0.0)
    assert max(res.plan.reference(float(t)).speed_mps for t in np.arange(0.0, 80.0)) <= 6.25 + 1e-9


def test_speed_cap_holds_when_every_candidate_enters_a_collision_region():
    """300 m behind p_d(t) with a vessel on top of us (every candidate inside her collision region): speed buys
    no way out, so the cap holds (it chose 13.3 m/s on a 5 m/s trajectory, the demo's speed spikes)."""
    own = VesselState(0.0, -300.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    planner = BranchingCourseMpc(CFG, MODEL)
    res = planner.step(own, [Track(1, 0.0, -300.0, 0.0, 5.0, 0.0)], TRAJ, 0.0)
    assert res.all_in_collision
    assert max(res.plan.reference(float(t)).speed_mps for t in np.arange(0.0, 80.0)) <= planner.speed_cap(TRAJ, 0.0)
