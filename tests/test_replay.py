"""companion replay: a real companion session (CompanionApp + the autonomy pipeline against the bundled SITL over
TCP, lock-step on simulation time, tlog + decision log written to real files) is replayed offline; the replay
reproduces its decisions, and a tampered tlog is reported as a divergence."""

from __future__ import annotations

import dataclasses
import json

import pytest

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.connection import mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.link.tlog import read_frames
from companion.replay import Tolerance, load_recording, replay
from companion.run_cli import CompanionApp
from companion.scenario.format import scenario_from_mapping
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.scenario_traffic import simulator_for_scenario

STEP_S = 0.02
EPOCH = 1.8e9  # the tlog's UNIX time = EPOCH + simulation time (lock-step: the wall clock is the simulator's)
ENCOUNTER = {
    "name": "replay-head-on", "duration_s": 60,
    "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 0,
                 "trajectory": {"waypoints": [[0, 0], [900, 0]], "speed_mps": 5}},
    "traffic": [{"name": "ferry", "colregs": "head-on", "ais_class": "A", "north_m": 420, "east_m": 10,
                 "course_deg": 180, "speed_mps": 3, "length_m": 30, "width_m": 8}],
}


def _run(sim, app, gcs, seconds, until=None):
    for _ in range(int(round(seconds / STEP_S))):
        sim.step(STEP_S)
        app.scheduler.step()
        while gcs.recv_msg() is not None:
            pass
        if until is not None and until():
            return True
    return until is None


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """~25 s engaged on a head-on encounter: tlog + decision log of a real session."""
    out = tmp_path_factory.mktemp("replay")
    sc = scenario_from_mapping(ENCOUNTER)
    cfg = load_sitl_config()
    gcs_port, port = free_local_port(), free_local_port()
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=gcs_port, companion_tcp_port=port, udp_out_port=0)
    sim, traffic = simulator_for_scenario(dataclasses.replace(cfg, endpoints=ep), sc)
    pipeline = AutonomyPipeline(AutonomyConfig(pipeline="bcmpc", log_path=str(out / "autonomy.jsonl")),
                                load_follower_config(), "direct")
    app = CompanionApp(dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{port}"), pipeline,
                       clock=lambda: sim.time_s, tlog_path=out / "companion.tlog")
    app.tlog.wall_clock = lambda: EPOCH + sim.time_s
    app.scheduler.threaded = False
    pipeline.attach(app)
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{gcs_port}", source_system=255, source_component=190)
    try:
        gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
        lat, lon, _ = sim.origin.to_geodetic(*sc.own_ship.trajectory.waypoints[-1], 0.0)
        sim.mission.set_items([MissionItem(0, 2, 178, 0, 1, 0.0, 5.0, -1.0, 0.0, 0, 0, 0.0),
                               MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)),
                                           int(round(lon * 1e7)), 0.0)])
        assert _run(sim, app, gcs, 20.0, until=lambda: app.session.mission is not None and app.session.output
                    and app.session.supervisor.idle_confirmed)
        gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)  # arm
        _run(sim, app, gcs, 1.0)
        gcs.mav.command_long_send(1, 1, 176, 0, 1, 0, 0, 0, 0, 0, 0)  # MANUAL
        assert _run(sim, app, gcs, 10.0, until=lambda: app.session.supervisor.engaged)
        traffic.begin(sim.time_s)
        _run(sim, app, gcs, 25.0)
    finally:
        app.shutdown()
        pipeline.close()
        gcs.close()
        traffic.close()
        sim.stop()
    return out


def _replay(out, tlog=None, **kw):
    link = LinkConfig()
    rec = load_recording([tlog or out / "companion.tlog"], [out / "autonomy.jsonl"])
    return replay(rec, AutonomyConfig(), load_follower_config(), link, **kw)


def test_the_replay_reproduces_the_recorded_decisions(recorded):
    report = _replay(recorded)
    assert report.ticks >= 200 and report.ticks_compared == report.ticks  # every engaged 10 Hz tick
    assert report.plans_recorded >= 4 and report.plans_compared == report.plans_recorded
    assert "HO" in report.labels_recorded  # the head-on situation was labelled, and the replay labels it alike
    assert report.ok, report.summary()
    assert report.max_d_throttle <= Tolerance().command and report.max_d_rudder <= Tolerance().command
    assert report.label_mismatches == 0 and report.plan_mismatches == 0


def test_a_tampered_inbound_message_is_a_divergence(recorded, tmp_path):
    """One GLOBAL_POSITION_INT in the middle of the engagement says the boat goes 2 m/s faster: the replayed
    controller answers it differently from the recorded one, and the replay says where."""
    records = [json.loads(x) for x in (recorded / "autonomy.jsonl").read_text().splitlines()]
    refs = [r for r in records if r["kind"] == "ref"]
    target_wall = refs[len(refs) // 2]["wall"] - 0.05
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    data = bytearray()
    tampered = None
    raw = (recorded / "companion.tlog").read_bytes()
    frames = list(read_frames(recorded / "companion.tlog"))
    for wall, m in frames:
        buf = m.get_msgbuf()
        if tampered is None and m.get_type() == "GLOBAL_POSITION_INT" and wall >= target_wall:
            m.vx += 200  # cm/s north
            mav.seq = m.get_seq()
            buf = m.pack(mav)
            tampered = wall
        data += int(wall * 1e6).to_bytes(8, "big") + bytes(buf)
    assert tampered is not None and len(data) == len(raw)
    path = tmp_path / "tampered.tlog"
    path.write_bytes(bytes(data))
    report = _replay(recorded, tlog=path)
    assert not report.ok
    first = report.first
    assert first.kind == "command" and abs((first.time_s + EPOCH) - tampered) < 0.5, report.summary()
