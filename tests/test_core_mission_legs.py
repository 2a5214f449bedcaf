"""The mission legs as p_d(t) (companion.core.mission_trajectory): a reached waypoint is no leg."""

import math

import numpy as np
import pytest

from companion.core import mission_trajectory
from companion.state import Mission, Waypoint

M = Mission((Waypoint(0.0, 0.0), Waypoint(8000.0, 0.0, 10.0)))


@pytest.mark.parametrize("start", [(0.0, 0.0), (0.68, 0.36), (-6.0, 7.0)])
def test_the_active_leg_is_the_next_waypoint_not_the_reached_start(start):
    # lock-step engage with the boat 0.8 m from the start waypoint (inside its 10 m acceptance radius): the
    # active leg (legs=1) was the 0.8 m to the start, continued past it towards the south-west, and the BC-MPC
    # chased it 33 deg to port at 6 m/s for the first 5 s of every short-term scenario run
    traj = mission_trajectory(M, start, 0.0, 0, 10.0, legs=1)
    assert (traj.north_m[-1], traj.east_m[-1]) == (8000.0, 0.0)
    _, _, vn, ve = traj.sample(np.array([1.0, 20.0]))
    assert np.all(np.degrees(np.abs(np.arctan2(ve, vn))) < 0.1) and np.all(vn > 9.9)


def test_a_start_waypoint_outside_its_acceptance_radius_is_still_a_leg():
    traj = mission_trajectory(M, (-50.0, 0.0), 0.0, 0, 5.0, legs=1)
    assert (traj.north_m[-1], traj.east_m[-1]) == (0.0, 0.0)
    assert traj.times_s[-1] == pytest.approx(10.0)
    assert math.isclose(traj.north_m[0], -50.0)
