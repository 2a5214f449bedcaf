"""Rule 14(a) for the short-term layer (issue 14): a head-on vessel not yet passed, no turn to port of the course
held as the head-on began; and the first plan of a run made on the mission leg, not on a leg back to the start
waypoint the boat is already at (that plan turned 10 deg to port at t = 0 and put the head-on test's return to
the path before the pass: 24 deg to port at the CPA)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from companion.colregs.config import ColregsConfig
from companion.colregs.geometry import Situation
from companion.config import CONFIG_DIR
from companion.core import AutonomyCore
from companion.model.vessel_model import load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc
from companion.planning.guidance import DesiredTrajectory
from companion.scenario.format import scenario_from_mapping
from companion.scenario.runner import run
from companion.state import Track, VesselState

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
CFG = BcmpcConfig()


def _min_course_before(res, until_s: float) -> float:
    return min(res.plan.reference(float(t)).course_rad for t in np.arange(0.0, until_s, 1.0))


def test_no_return_to_port_before_the_head_on_vessel_is_passed():
    """110 m to starboard of the path after the starboard alteration (the head-on test at 175 s), the head-on
    vessel 20 m ahead to port: without the guard the BC-MPC turns back to the path, 18 deg to port, before she is
    passed; with it the desired course stays within the tolerance of the held course until then, collision-free."""
    own = VesselState(0.0, 850.0, 110.0, 5.0, math.radians(3.0), 5.0, 0.0)
    head_on = [Track(1, 0.0, 870.0, 0.0, -2.5, 0.0)]  # abeam in ~3 s, passed (t_CPA + 20 s) at ~23 s
    traj = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0, start_time_s=-175.0)  # p_d 25 m ahead
    free = BranchingCourseMpc(CFG, MODEL).step(own, head_on, traj, 0.0)
    bound = BranchingCourseMpc(CFG, MODEL)
    bound.no_port_turn_head_on = (0.0, 23.0)
    held = bound.step(own, head_on, traj, 0.0)
    assert _min_course_before(free, 23.0) < math.radians(-10.0)  # what Rule 14(a) forbids
    assert _min_course_before(held, 23.0) >= -CFG.rule14_port_tolerance_rad - 1e-9
    assert not held.all_in_collision and np.isfinite(held.cost[held.chosen])


def _update(label: Situation, t_cpa_s: float):
    return SimpleNamespace(situations={1: SimpleNamespace(label=label, t_cpa_s=t_cpa_s)})


def test_core_holds_the_head_on_reference_until_the_vessel_is_passed():
    ref = SimpleNamespace(course_rad=0.02)
    core = SimpleNamespace(_head_on_course=None, last_reference=ref, colregs=SimpleNamespace(config=ColregsConfig()),
                           short_term=SimpleNamespace(no_port_turn_head_on=None))

    def step(label, t_cpa_s, now, cog_deg=3.0):
        AutonomyCore._rule14_port(core, _update(label, t_cpa_s), SimpleNamespace(cog_rad=math.radians(cog_deg)), now)
        return core.short_term.no_port_turn_head_on

    assert step(Situation.HO, 100.0, 10.0) == (0.02, 130.0)  # the reference followed, CPA + the 20 s exit window
    ref.course_rad = 0.3  # turned to starboard meanwhile: the course held as the head-on began stays
    assert step(Situation.HO, 40.0, 70.0) == (0.02, 130.0)
    assert step(Situation.HO, -5.0, 115.0) == (0.02, 130.0)  # just passed: still held for the exit window
    assert step(Situation.SF, -25.0, 135.0) is None  # the head-on is over: free
    assert step(Situation.GW, 50.0, 140.0) is None  # other roles: Rule 14 silent


def test_first_plan_follows_the_mission_leg_from_a_start_the_boat_is_at():
    """The boat starts 0.8 m from the first waypoint (navigation noise): the short-term layer's first plan is
    made on the leg to the second waypoint, so the first seconds hold the course (they turned 10 deg to port)."""
    sc = scenario_from_mapping({
        "name": "start-at-waypoint", "duration_s": 15,
        "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 5,
                     "trajectory": {"waypoints": [[0, 0], [3000, 0]], "speed_mps": 5}},
        "traffic": [], "sensors": {"mode": "truth"}, "layers": "short"})
    log = run(sc, progress=False)
    assert log.plans and log.plans[0].time_s == 0.0
    assert np.abs(np.degrees(log.reference[:, 1])).max() < 2.0
    assert np.abs(np.degrees(log.own[:, 2])).max() < 2.0 and log.own[-1, 0] > 70.0
