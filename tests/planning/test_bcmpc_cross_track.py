"""The BC-MPC back onto a mission leg after an overshot corner (issue 16, docs/identification.md "The agile
boat's square"): the agile hull ran 40-55 m past a corner and then sailed the next leg parallel to it, 40-50 m off.

The state of those runs: the boat on the leg's course, 40 m to port of it and 30 m behind the path particle (which
ran on along the leg while the boat turned). Two things held it there: turning back only traded the cross-track
error for along-track lag behind the particle (|p - p_d(t)| of eq. 28 counts both), and the course term of eq. 28,
measured against the path course, charged the approach angle of the return the LOS guidance (eq. 21) proposes;
the one-off transitional costs (Paper H eqs. 6-8) then made holding the offset the cheapest plan."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from companion.config import CONFIG_DIR, load
from companion.model.vessel_model import load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc, MotionPlan
from companion.planning.guidance import DesiredTrajectory
from companion.planning.handover import join_at_nearest
from companion.state import Track, VesselState

MODEL = load_vessel_model(Path(__file__).parent / "data" / "agile_vessel.yaml")
SHIPPED = load(CONFIG_DIR / "bcmpc.yaml", BcmpcConfig, section="bcmpc")
LEG = DesiredTrajectory.from_waypoints([(0.0, 0.0), (0.0, 2000.0)], 5.0)  # due east at 5 m/s from t = 0
T0 = 20.0  # the particle at east 100 m


def _plan(cfg: BcmpcConfig, off_m: float, behind_m: float, retime: bool, tracks=()):
    """The chosen plan for the boat ``off_m`` to port of the leg (north), ``behind_m`` behind the particle, on the
    leg's course at its speed, the previous plan straight on (the plan it was following)."""
    own = VesselState(T0, off_m, 5.0 * T0 - behind_m, 5.0, math.pi / 2, math.pi / 2, 0.0)
    planner = BranchingCourseMpc(cfg, MODEL)
    planner.previous = MotionPlan((T0 - 5.0, T0 + 15.0, T0 + 45.0), (5.0,) * 3, (0.0,) * 3, (math.pi / 2,) * 3,
                                  (0.0,) * 3, 5.0, 5.0, 1.0)
    traj = join_at_nearest(LEG, own.north_m, own.east_m, T0) if retime else LEG
    return planner.step(own, list(tracks), traj, T0)


@pytest.mark.parametrize("lookahead_m", [100.0, 500.0])
def test_forty_metres_off_the_leg_and_behind_the_particle_the_plan_returns_to_the_leg(lookahead_m):
    cfg = dataclasses.replace(SHIPPED, lookahead_m=lookahead_m)
    north, _ = _plan(cfg, 40.0, 30.0, retime=True).chosen_north_east
    # back within 10 m of the leg by the end of the horizon (80 s, 400 m along it), and closing all the way
    assert abs(north[-1]) < 10.0, north[[0, 20, 50, -1]]
    assert north[50] < 25.0
    # the defect: with the particle left 30 m ahead and the course term against the path course the plan holds
    # the 40 m offset through its first level (the part that is sailed before the next plan) and is not back
    # within 10 m by the end of its horizon (at 100 m lookahead it holds all 40 m to the end)
    before = dataclasses.replace(cfg, align_course="path")
    north_before, _ = _plan(before, 40.0, 30.0, retime=False).chosen_north_east
    assert np.all(np.abs(north_before[:21] - 40.0) < 1.0) and north_before[-1] > 15.0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_twenty_metres_off_the_leg_on_either_side_the_plan_returns_to_within_ten_metres(side):
    cfg = dataclasses.replace(SHIPPED, lookahead_m=100.0)
    north, _ = _plan(cfg, 20.0 * side, 0.0, retime=True).chosen_north_east
    assert abs(north[-1]) < 10.0 and abs(north[50]) < 15.0, north[[0, 20, 50, -1]]
    # Paper F's path-course term alone tolerates these 20 m: the plan sails on parallel to the leg
    north_path, _ = _plan(dataclasses.replace(cfg, align_course="path"), 20.0 * side, 0.0,
                          retime=True).chosen_north_east
    assert np.all(np.abs(north_path - 20.0 * side) < 1.0)


def test_with_a_vessel_to_avoid_the_course_term_is_paper_fs():
    """``los_when_clear``: while any candidate has an obstacle cost the course term is measured against the path
    course, so avoidance (and the COLREGs behaviour built on it) is that of Paper F."""
    cfg = dataclasses.replace(SHIPPED, lookahead_m=100.0)
    assert cfg.align_course == "los_when_clear"
    ship = Track(1, T0, 40.0, 400.0, 0.0, -5.0)  # head-on along the boat's parallel line, 300 m ahead
    near = _plan(cfg, 40.0, 0.0, retime=True, tracks=[ship])
    paper = _plan(dataclasses.replace(cfg, align_course="path"), 40.0, 0.0, retime=True, tracks=[ship])
    assert near.cost_terms["avoid_moving"] > 0.0
    assert near.chosen == paper.chosen
    assert near.cost_terms == pytest.approx(paper.cost_terms)
