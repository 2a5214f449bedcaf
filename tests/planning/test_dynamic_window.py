"""Dynamic window (Paper D): admissible set, acceleration-window trajectories, avoidance."""

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.dynamic_window import DwConfig, DwPlan, DynamicWindow
from companion.planning.guidance import DesiredTrajectory
from companion.state import Track, VesselState

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
TRAJ = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 4.0)


def test_eq19_trajectory_is_continuous_and_holds_reached_velocity():
    plan = DwPlan(0.0, 4.0, 0.2, 0.5, 0.0, 0.0, 0.01, 0.1, 0.7, 1.0)
    t = np.linspace(0, 5, 501)
    u, a, _, r, ra = plan.arrays(t)
    assert a[0] == pytest.approx(0.2) and ra[0] == pytest.approx(0.01)  # starts at the current acceleration
    assert np.max(np.abs(np.diff(a))) < 0.02  # piecewise linear, continuous
    assert a[-1] == 0 and ra[-1] == 0
    # reached speed: U0 + a0 T_act/2 + a' (T_act/2 + T_acc - T_act + T_act/2)
    assert u[-1] == pytest.approx(4.0 + 0.2 * 0.35 + 0.5 * (0.35 + 0.3 + 0.35))
    assert r[-1] == pytest.approx(0.01 * 0.35 + 0.1 * 1.0)


def test_dw_keeps_course_when_clear_and_turns_away_from_head_on():
    dw = DynamicWindow(DwConfig(), MODEL)
    own = VesselState(0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0)
    res = dw.step(own, [], TRAJ, 0.0)
    assert abs(res.final_yaw_rate) < 0.02 and not res.all_in_collision
    dw.reset()
    obstacle = Track(1, 0.0, 600.0, 0.0, -5.0, 0.0)
    res = dw.step(own, [obstacle], TRAJ, 0.0)
    on, oe = obstacle.predict(res.times_s)
    clearance = np.hypot(res.north_m - on, res.east_m - oe).min(axis=1)
    straight = int(np.argmin(np.abs(res.north_m[:, -1] - 120.0) + np.abs(res.east_m[:, -1])))
    # straight on enters the 350 m safety region within the 30 s horizon; the choice keeps more clearance
    assert clearance[straight] < 340.0 and clearance[res.chosen] > clearance[straight] + 20.0
    # inside the collision region nothing is admissible: the best pair is still returned, flagged
    dw.reset()
    res = dw.step(own, [Track(1, 0.0, 100.0, 0.0, -5.0, 0.0)], TRAJ, 0.0)
    assert res.all_in_collision and np.isfinite(res.objective[res.chosen])
