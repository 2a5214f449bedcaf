"""Mission progress with the real pipeline (BC-MPC + FF-FB-C) over MAVLink, lock-step (issue 17 item 4).

The BC-MPC sails the mission trajectory and cuts the corners by tens of metres, so a waypoint counted only
inside its 10 m acceptance radius kept the active index at 0 for a whole loop. With the bisector rule
(companion.planning.progress) the index follows the boat, the ground station is told, and the mission ends.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.connection import mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.run_cli import CompanionApp
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.simulator import Simulator

STEP_S = 0.02
LOOP_NE = [(250.0, 0.0), (250.0, 250.0), (0.0, 250.0), (0.0, 30.0)]


@pytest.fixture
def rig(tmp_path, request):
    cfg = load_sitl_config()
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=free_local_port(), companion_tcp_port=free_local_port(),
                             udp_out_port=0)
    sim = Simulator(dataclasses.replace(cfg, endpoints=ep, params={**cfg.params, "RC_OVERRIDE_TIME": 1.0}))
    link_cfg = dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{ep.companion_tcp_port}")
    legs = getattr(request, "param", "all")  # all: the layers follow every remaining leg and cut the corners
    pipeline = AutonomyPipeline(AutonomyConfig(pipeline="bcmpc", mission_legs=legs), load_follower_config(), "direct")
    app = CompanionApp(link_cfg, pipeline, clock=lambda: sim.time_s)
    app.scheduler.threaded = False
    pipeline.attach(app)
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{ep.gcs_tcp_port}", source_system=255, source_component=190)
    yield sim, app, pipeline, gcs
    app.shutdown()
    pipeline.close()
    gcs.close()
    sim.stop()


def _sail_loop(rig):
    sim, app, pipeline, gcs = rig
    items = [MissionItem(0, 2, 178, 0, 1, 0.0, 5.0, -1.0, 0.0, 0, 0, 0.0)]
    for n, e in LOOP_NE:
        lat, lon, _ = sim.origin.to_geodetic(n, e, 0.0)
        items.append(MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                 0.0))
    sim.mission.set_items(items)
    got, track = [], []

    def step(seconds, until=None):
        for _ in range(int(round(seconds / STEP_S))):
            sim.step(STEP_S)
            app.scheduler.step()
            while (m := gcs.recv_msg()) is not None:
                if m.get_type() in ("MISSION_ITEM_REACHED", "STATUSTEXT", "MISSION_CURRENT"):
                    got.append(m)
            track.append((sim.boat.truth.north_m, sim.boat.truth.east_m))
            if until is not None and until():
                return True
        return until is None

    s = app.session
    assert step(30.0, until=lambda: s.mission is not None and s.output is not None and s.supervisor.idle_confirmed)
    gcs.mav.command_long_send(1, 1, 400, 0, 1.0, 0, 0, 0, 0, 0, 0)  # arm
    step(1.0)
    gcs.mav.command_long_send(1, 1, 176, 0, 1.0, 0.0, 0, 0, 0, 0, 0)  # MANUAL
    assert step(10.0, until=lambda: s.supervisor.engaged), s.supervisor.last_reason
    done = step(400.0, until=lambda: any(m.get_type() == "STATUSTEXT" and "mission complete" in m.text for m in got))
    closest = [min(math.hypot(n - wn, e - we) for n, e in track) for wn, we in LOOP_NE]
    reached = [m.seq for m in got if m.get_type() == "MISSION_ITEM_REACHED" and m.get_srcComponent() == 191]
    print("closest approach to each waypoint (m):", [round(c, 1) for c in closest], "complete at", sim.time_s)
    assert done, (closest, reached, pipeline.follower.index)
    assert reached == [2, 3, 4, 5]
    assert pipeline.follower.index == len(LOOP_NE) and pipeline.report()["wp"] == len(LOOP_NE)
    return closest


def test_a_corner_cutting_boat_advances_through_the_mission_and_completes_it(rig):
    closest = _sail_loop(rig)  # mission_legs: all
    assert min(closest[:3]) > 10.0, closest  # every corner cut (75-93 m measured): the 10 m radius never fires


def test_the_layers_follow_the_leg_to_the_active_waypoint_and_the_next_from_the_boat():
    """mission_legs: active (the default): the trajectory ends with the leg to the active waypoint (so the
    boat sails through it instead of turning when the path particle turns, ~the boat's lag before it); once
    the waypoint is passed the next leg starts where the boat is."""
    from companion.core import AutonomyCore
    from companion.state import Mission, VesselState, Waypoint

    core = AutonomyCore(AutonomyConfig(pipeline="bcmpc"), load_follower_config())
    mission = Mission(tuple(Waypoint(n, e, 5.0) for n, e in LOOP_NE))
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    core.observe_own(own)
    core.set_mission(mission, 0.0)
    core.on_engage(own, 0.0)
    core.command(own, mission, 0.0)
    traj = core.trajectory
    assert (traj.north_m, traj.east_m) == ((0.0, 250.0), (0.0, 0.0))  # one leg, to waypoint 1 only
    past = VesselState(60.0, 253.0, 4.0, 5.0, 0.3, 0.3, 0.0)  # just past waypoint 1, a little off the line
    core.observe_own(past)
    core.command(past, mission, 60.0)
    assert core.follower.index == 1
    traj = core.trajectory
    assert (traj.north_m, traj.east_m) == ((253.0, 250.0), (4.0, 250.0)) and traj.times_s[0] == pytest.approx(60.0)
    core_all = AutonomyCore(AutonomyConfig(pipeline="bcmpc", mission_legs="all"), load_follower_config())
    core_all.observe_own(own)
    core_all.set_mission(mission, 0.0)
    core_all.on_engage(own, 0.0)
    assert len(core_all.trajectory.north_m) == len(LOOP_NE) + 1  # every remaining leg
