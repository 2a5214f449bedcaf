"""A late plan is joined where the boat is, and waits while the own ship stands on (companion.planning.handover)."""

import pytest

from companion.planning.guidance import DesiredTrajectory
from companion.planning.handover import hold_reason, join_at_nearest, nearest_time_s

# an L-shaped route at 5 m/s from t = 100 s: north 1000 m, then east 1000 m
ROUTE = DesiredTrajectory.from_waypoints([(0, 0), (1000, 0), (1000, 1000)], 5.0, start_time_s=100.0)


def test_a_late_plan_is_joined_at_the_point_nearest_the_boat_not_where_its_clock_says():
    # the plan arrives at 250 s; by its clock p_d(250) is 750 m up the first leg, but the boat (held back by
    # an avoidance) is 60 m to starboard at 400 m: it joins there, 80 s of the route later than released
    joined = join_at_nearest(ROUTE, 400.0, 60.0, 250.0)
    n, e, vn, ve = joined.sample(250.0)
    assert (float(n), float(e)) == pytest.approx((400.0, 0.0))
    assert (float(vn), float(ve)) == pytest.approx((5.0, 0.0))  # the route's own speed from there
    n2, e2, _, _ = joined.sample(250.0 + 600 / 5.0 + 200 / 5.0)  # and its geometry is unchanged
    assert (float(n2), float(e2)) == pytest.approx((1000.0, 200.0))


def test_the_route_is_not_joined_on_a_later_leg_that_passes_near_the_boat():
    loop = DesiredTrajectory.from_waypoints([(0, 0), (1000, 0), (1000, 300), (100, 300)], 5.0)
    assert nearest_time_s(loop, 120.0, 260.0) == pytest.approx((1000 + 300 + 880) / 5.0)  # the return leg
    assert nearest_time_s(loop, 120.0, 260.0, t_max_s=100.0) == pytest.approx(120.0 / 5.0)  # not within reach


def test_a_new_route_waits_while_standing_on():
    assert hold_reason([]) is None
    assert hold_reason({7, 3}) == "standing on for 3, 7 (Rule 17)"
