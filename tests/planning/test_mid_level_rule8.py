"""Rule 8 on planned course profiles (companion.planning.mid_level.rule8): none or readily apparent."""

import math

import numpy as np
import pytest

from companion.colregs.geometry import Situation
from companion.planning.mid_level.rule8 import (
    HOLD_STEP_RAD,
    apparent_changes_deg,
    applies,
    commanded_anchor,
    course_before_manoeuvre,
    decide,
    manoeuvre_runs,
    passes,
    restore_bound,
    rotated_path,
    rule8_bounds,
)

H = 10.0  # s per step (Paper I Table 2)


def profile(steps_deg):
    return np.radians(np.concatenate([[5.0], 5.0 + np.cumsum(steps_deg)]))


def test_a_turn_with_creep_is_not_a_large_turn():
    # what the planner passed before (m02 at 240 s): a 26.7 deg step, then 0.7 deg per step for 29 steps,
    # 47 deg net. The apparent turn is the 26.7 deg; the creep (20 deg) is a succession of small changes.
    steps = [-0.5, -26.7] + [-0.7] * 29 + [0.0] * 5
    (m,) = manoeuvre_runs(np.radians(steps), H)
    assert math.degrees(m.net_rad) < -45
    assert abs(math.degrees(m.apparent_rad) + 26.7) < 1e-9
    assert not passes(m, 30.0, 3.0)
    lb, ub = rule8_bounds(profile(steps), H, 30.0, 3.0)
    # the turn goes into its largest step and its larger neighbour, at least 15 deg to port each (30 deg in
    # 20 s: one 10 s step of 30 deg may be over the yaw-rate limit); every other step of it is held
    assert ub[1] == ub[2] == -math.radians(15.0) and lb[1] == lb[2] == -math.inf
    held = [k for k in range(len(steps)) if k not in (1, 2) and k <= 30]
    assert np.all(lb[held] == -HOLD_STEP_RAD) and np.all(ub[held] == HOLD_STEP_RAD)
    assert np.all(np.isinf(lb[31:])) and np.all(np.isinf(ub[31:]))


def test_apparent_turns_and_none_pass():
    # a 32 deg turn spread over four steps, then nothing; a 2 deg drift; both fine
    assert rule8_bounds(profile([0, 8, 8, 8, 8] + [0] * 10), H, 30.0, 3.0) is None
    assert rule8_bounds(profile([0.4] * 5 + [0] * 10), H, 30.0, 3.0) is None
    # a bell-shaped 31 deg turn with a little creep at its ends (under the 3 deg "none") passes
    assert rule8_bounds(profile([0.5, 1.5, 6, 10, 8, 4, 1.2, 0.6, 0, 0]), H, 30.0, 3.0) is None
    assert apparent_changes_deg(profile([0, 8, 8, 8, 8, 0, -0.4, -0.4]), H) == pytest.approx([32.0])


def test_small_changes_are_held_and_mid_ones_rounded_up():
    # 10 deg: held to none; 20 deg (at least half the minimum): rounded up to 30 deg on its two largest steps
    lb, ub = rule8_bounds(profile([0, 4, 6, 0, 0]), H, 30.0, 3.0)
    np.testing.assert_allclose(ub[1:3], HOLD_STEP_RAD)
    lb, ub = rule8_bounds(profile([0, 8, 12, 0, 0]), H, 30.0, 3.0)
    assert lb[1] == lb[2] == math.radians(15.0) and np.isinf(lb[0]) and np.isinf(lb[3])
    # after holding failed (round_up), a small change is left free, never rounded up the wrong way
    lb, ub = rule8_bounds(profile([0, 4, 6, 0, 0]), H, 30.0, 3.0, round_up=True)
    assert np.all(np.isinf(lb)) and np.all(np.isinf(ub))


def test_round_up_goes_to_the_minimum_plus_the_margin():
    lb, _ = rule8_bounds(profile([0, 8, 12, 0, 0]), H, 30.0, 3.0, margin_deg=2.0)
    assert lb[1] == lb[2] == pytest.approx(math.radians(16.0))


def test_a_tracking_error_is_returned_from_not_held():
    # m04 at 120 s: the previous plan holds 29.8 deg, the BC-MPC sails 27.1 deg and the new plan holds that:
    # each plan alone is fine, the sailed alteration is 27 deg. The first step must go back to 29.8 deg.
    anchor = math.radians(29.8)
    held = np.radians([27.1, 27.2, 27.2, 27.3, 27.3, 27.4, 27.4])
    lb, ub = restore_bound(held, anchor, 5.0)
    assert lb[0] == pytest.approx(anchor - held[0] - HOLD_STEP_RAD)
    assert ub[0] == pytest.approx(anchor - held[0] + HOLD_STEP_RAD)
    assert np.all(np.isinf(lb[1:])) and np.all(np.isinf(ub[1:]))
    # on the held course, or a new manoeuvre (the turn back at step 0), or no previous plan: nothing to do
    assert restore_bound(np.radians([29.8, 29.8, 29.8]), anchor, 5.0) is None
    assert restore_bound(np.radians([27.1, -2.5, -2.5]), anchor, 5.0) is None
    assert restore_bound(held, None, 5.0) is None


def test_the_anchor_moves_only_on_a_change_so_drifts_cannot_ratchet():
    # the reverted course-continuity step let each plan drift under 3 deg from the last: 2, 5, 7, 13 deg.
    # The anchor stays where the last real change left it, so the third plan's 2 deg more is still 4 deg off.
    a = commanded_anchor(None, math.radians(0.0), 3.0)
    a = commanded_anchor(a, math.radians(2.0), 3.0)
    assert a == pytest.approx(0.0)
    assert restore_bound(np.radians([2.0, 2.0, 2.0]), a, 5.0) is not None
    a = commanded_anchor(a, math.radians(32.0), 3.0)  # a real turn moves it
    assert a == pytest.approx(math.radians(32.0))
    assert commanded_anchor(a, None, 3.0) is None  # no previous plan now: nothing held


def test_a_manoeuvre_under_way_at_the_handover_is_found():
    # m01 at 180 s: the plan at 120 s turned 19 + 14 deg in its last two executed steps; the BC-MPC had sailed
    # only the 19 deg. Its turn is under way at the handover (it holds the last executed step), from 0 deg.
    prev = profile([0, 0, 0, 0, 19, 14] + [0] * 30)  # starts at 5 deg
    assert math.degrees(course_before_manoeuvre(prev, 6, H, 3.0)) == pytest.approx(5.0)
    # m01 at 180 s: a 32 deg turn planned just after the handover, which the BC-MPC started early
    assert math.degrees(course_before_manoeuvre(profile([0] * 7 + [32] + [0] * 28), 6, H, 3.0)) == pytest.approx(5.0)
    assert course_before_manoeuvre(profile([0] * 12 + [32] + [0] * 23), 6, H, 3.0) is None  # 70 s later: not yet
    # a turn finished earlier is not under way; nor is a drift under the "none" band
    assert course_before_manoeuvre(profile([0, 30, 0, 0, 0, 0] + [0] * 30), 6, H, 3.0) is None
    assert course_before_manoeuvre(profile([0, 0, 0, 0, 1, 1] + [0] * 30), 6, H, 3.0) is None
    # a gradual turn through the handover is under way
    assert math.degrees(course_before_manoeuvre(profile([3.5] * 10 + [0] * 26), 6, H, 3.0)) == pytest.approx(5.0)


def test_rule8_applies_to_collision_avoidance_not_to_a_return_to_the_route():
    closing, opening = np.linspace(900.0, 400.0, 37), np.linspace(570.0, 900.0, 37)
    assert not applies([])  # nobody around
    assert not applies([Situation.SF, Situation.SF], [closing, closing])  # every vessel safe
    assert applies([Situation.GW], [closing]) and applies([Situation.SO]) and applies([Situation.OT], [closing])
    # rule-13-overtaking at 360 s: the overtaken vessel 570 m astern and dropping back (still labelled OT)
    assert not applies([Situation.OT], [opening])
    assert applies([Situation.OT, Situation.HO], [opening, closing])  # but a head-on vessel coming: it does


def _decide(course, labels, held=None, before=None, ranges=None):
    return decide(course, labels, held, before, H, 30.0, 3.0, 5.0, 2.0, ranges)


def test_the_decision_before_the_last_step():
    """rule8.decide on the iterate the last homotopy step starts from: free, held, rounded up, or returned."""
    closing = [np.linspace(900.0, 400.0, 37)]
    ret = profile([-1.0] * 10 + [0] * 26)  # a 10 deg return to the route, 1 deg per step
    # nobody in the way (or only a vessel passed and opening): no bounds, the return is left to the tracking cost
    d = _decide(ret, [Situation.OT], held=math.radians(5.0), ranges=[np.linspace(570.0, 900.0, 37)])
    assert not d.applies and d.bounds is None
    # giving way: the 10 deg is neither none nor readily apparent, so it is held (under 15 deg) ...
    d = _decide(ret, [Situation.GW], ranges=closing)
    assert d.applies
    lb, ub = d.bounds
    assert np.all(lb[:10] >= -HOLD_STEP_RAD) and np.all(ub[:10] <= HOLD_STEP_RAD)
    # ... and a 20 deg turn rounded up to 30 + 2 deg in two steps of at least 16 deg each
    d = _decide(profile([0, 5, 10, 5, 0] + [0] * 31), [Situation.GW], ranges=closing)
    lb, _ub = d.bounds
    assert np.count_nonzero(lb >= math.radians(16.0) - 1e-12) == 2
    # a 3 deg tracking error off the held course (m04: 27.4 for 29.8 deg): the first step returns to it
    held = math.radians(29.8)
    d = _decide(np.radians([27.4] * 37), [Situation.GW], held=held, ranges=closing)
    assert d.anchor_rad == held and d.hold_first
    lb, ub = d.bounds
    assert lb[0] == pytest.approx(held - math.radians(27.4) - HOLD_STEP_RAD)
    assert ub[0] == pytest.approx(held - math.radians(27.4) + HOLD_STEP_RAD)
    # a readily apparent turn is kept (at least 16 deg in each of its two steps) and every other step held, so
    # the solve can neither shrink it nor add a small change elsewhere; none stays none
    lb, ub = _decide(profile([0, 16, 16] + [0] * 33), [Situation.HO], ranges=closing).bounds
    assert np.all(lb[1:3] >= math.radians(16.0)) and np.all(np.delete(ub, [1, 2]) <= HOLD_STEP_RAD)
    lb, ub = _decide(profile([0] * 36), [Situation.HO], ranges=closing).bounds
    assert np.all(lb >= -HOLD_STEP_RAD) and np.all(ub <= HOLD_STEP_RAD)
    # a 10 deg change that is needed to keep clear (holding it would run into an ellipse) is rounded up instead
    _lb, ub = decide(ret, [Situation.GW], None, None, H, 30.0, 3.0, 5.0, 2.0, closing, clear=lambda c: False).bounds
    assert np.count_nonzero(ub <= -math.radians(16.0) + 1e-12) == 2 and np.all(ub[:10] <= HOLD_STEP_RAD)
    # the continuation of a manoeuvre under way (m01: 17 of a 32 deg turn sailed): checked from the course before
    d = _decide(np.radians([22.0] * 37), [Situation.HO], before=math.radians(5.0), ranges=closing)
    assert d.anchor_rad == math.radians(5.0) and not d.hold_first and d.bounds is not None
    lb, _ub = d.bounds
    assert math.degrees(math.radians(17.0) + lb[0] + lb[1]) >= 32.0 - 1e-6  # pushed on to 30 + 2 deg, not held


def test_the_roll_out_for_the_hold_decision_turns_the_path_with_the_course():
    # 100 m north per step; the same path with the course 90 deg to starboard from the second step on
    n, e = np.arange(5) * 100.0, np.zeros(5)
    c = np.zeros(5)
    c2 = np.radians([0, 90, 90, 90, 90])
    rn, re = rotated_path(n, e, c, c2)
    np.testing.assert_allclose(rn, [0, 70.7107, 70.7107, 70.7107, 70.7107], atol=1e-3)  # the mean course
    np.testing.assert_allclose(re, [0, 70.7107, 170.7107, 270.7107, 370.7107], atol=1e-3)  # of each step
