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


def test_the_record_names_the_cap_its_nominal_speed_and_the_rule_that_decided():
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = BranchingCourseMpc(BcmpcConfig(), MODEL).step(own, [], TRAJ, 0.0)
    assert (res.speed_cap_mps, res.nominal_speed_mps, res.decided_by) == (pytest.approx(6.25), pytest.approx(5.0),
                                                                         "normal")
    fields = plan_speed_fields(res, TRAJ)
    assert fields["cap"] == 6.25 and fields["U_nom"] == 5.0 and fields["rule"] == "normal"
    assert fields["U_max"] == pytest.approx(_top_speed(res, 0.0), abs=1e-3) and fields["U_max"] <= 6.25
    assert fields["nominal_end_t"] == 1000.0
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
