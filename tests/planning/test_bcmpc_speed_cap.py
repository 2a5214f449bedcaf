"""The BC-MPC speed cap near the goal (the demo's 13.73 m/s spike) and the cap's record in the result."""

import math

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.control import load_control_config
from companion.core import plan_speed_fields
from companion.model.vessel_model import load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc, MotionPlan
from companion.planning.guidance import DesiredTrajectory
from companion.state import Track, VesselState

DEMO_MODEL = load_vessel_model(load_control_config(CONFIG_DIR / "control.yaml").vessel_path())  # the SITL boat's
MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
TRAJ = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0)
# the harbour plan's end: 6 m/s to 900 s, then the OCP's short last segment at 4.8 m/s to the goal at 905 s
# (demo-harbour's high-level plan: 5.98, 5.81, 4.82 m/s on its last segments); past the goal p_d(t) is its
# extension at 4.8 m/s, so the cap falls from 7.5 to 6.0 m/s as the horizon leaves the 6 m/s segments
NOMINAL = DesiredTrajectory((0.0, 900.0, 905.0), (0.0, 5400.0, 5424.0), (0.0, 0.0, 0.0))


def _held(speed, t):
    return MotionPlan((t - 5.0, t + 15.0, t + 45.0), (speed,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 5.0, 5.0, 1.0)


def _top_speed(res, t0):
    return max(res.plan.reference(float(t)).speed_mps for t in np.arange(t0, t0 + 80.0))


def test_a_speed_reference_above_a_fallen_cap_does_not_ratchet_up_near_the_goal():
    """40 s past the nominal's end, the boat 500 m behind p_d(t) (late after the encounters) and still at
    6.2 m/s, just above the cap of 1.25 x 4.8 = 6.0 m/s: every candidate started above the cap, the cap
    lapsed and the plan asked for 13.73 m/s (the demo's run 3 spike, 1036-1047 s, to the hundredth). Now a plan
    above the cap may hold or slow down, never speed up; over 12 iterations of 5 s it never rises."""
    t = 945.0
    planner = BranchingCourseMpc(BcmpcConfig(), DEMO_MODEL)
    planner.speed_reference_of = NOMINAL
    north, speed = 5424.0 + 4.8 * 40.0 - 500.0, 6.2
    planner.previous = _held(speed, t)
    tops = []
    for _ in range(12):
        own = VesselState(t, north, 0.0, speed, 0.0, 0.0, 0.0)
        res = planner.step(own, [], NOMINAL, t)
        assert res.speed_cap_mps == pytest.approx(6.0, abs=0.01)
        assert res.nominal_speed_mps == pytest.approx(4.8, abs=0.01)
        assert res.decided_by == "normal"
        tops.append(_top_speed(res, t))
        # the boat follows the plan for one period (ideal tracking)
        north += sum(res.plan.reference(t + k * 0.5).speed_mps * 0.5 for k in range(10))
        t += 5.0
        speed = res.plan.reference(t).speed_mps
    assert max(tops) <= 6.2 + 1e-6  # was 13.73 m/s at the first iteration


def test_the_record_names_the_cap_its_nominal_speed_and_the_rule_that_decided():
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = BranchingCourseMpc(BcmpcConfig(), MODEL).step(own, [], TRAJ, 0.0)
    assert (res.speed_cap_mps, res.nominal_speed_mps, res.decided_by) == (pytest.approx(6.25), pytest.approx(5.0),
                                                                         "normal")
    fields = plan_speed_fields(res, TRAJ)
    assert fields["cap"] == 6.25 and fields["U_nom"] == 5.0 and fields["rule"] == "normal"
    assert fields["U_max"] == pytest.approx(_top_speed(res, 0.0), abs=1e-3) and fields["U_max"] <= 6.25
    assert fields["nominal_end_t"] == 1000.0 and "U_follow" not in fields
    fast = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 7.0)  # a mid-level plan, followed
    assert plan_speed_fields(res, TRAJ, TRAJ)["follows"] == "nominal"
    assert (plan_speed_fields(res, TRAJ, fast)["U_follow"], plan_speed_fields(res, TRAJ, fast)["follows"]) == (
        7.0, "mid level")
    # a vessel on top of us: every candidate enters her collision region, the cap holds
    res = BranchingCourseMpc(BcmpcConfig(), MODEL).step(own, [Track(1, 0.0, 0.0, 0.0, 5.0, 0.0)], TRAJ, 0.0)
    assert res.decided_by == "all_in_collision" and _top_speed(res, 0.0) <= 6.25 + 1e-9


def test_the_cap_exception_is_recorded_when_only_faster_candidates_stay_out_of_collision():
    """Straight candidates only (one course per level), a 7 m/s vessel 150 m astern on our line: within the cap
    she runs us down inside the horizon, only a faster candidate stays clear; the record says so."""
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = BranchingCourseMpc(BcmpcConfig(n_course=(1, 1, 1)), MODEL).step(
        own, [Track(1, 0.0, -150.0, 0.0, 7.0, 0.0)], TRAJ, 0.0)
    assert res.decided_by == "cap_exception" and not res.all_in_collision
    assert _top_speed(res, 0.0) > res.speed_cap_mps
    assert math.isfinite(res.cost[res.chosen])


def test_the_record_says_whether_the_rule_17c_filter_was_applied_or_waived():
    """Standing on with a crossing vessel on the port side: on a route bending to port the filter drops the port
    turns ("rule17c"); with a vessel on top of us no candidate stays free, the filter is waived and says so."""
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    to_port = DesiredTrajectory.from_waypoints([(0, 0), (100, 0), (1500, -1400)], 5.0)
    planner = BranchingCourseMpc(BcmpcConfig(), MODEL)
    planner.no_port_turn_from = 0.0
    res = planner.step(own, [Track(1, 0.0, 400.0, -500.0, 0.0, 5.0)], to_port, 0.0)
    assert res.course_filters == ("rule17c",)
    assert plan_speed_fields(res, to_port)["filters"] == ["rule17c"]
    planner.reset()
    res = planner.step(own, [Track(1, 0.0, 0.0, 0.0, 5.0, 0.0)], to_port, 0.0)
    assert res.course_filters == ("rule17c_waived",) and res.all_in_collision
