"""companion replay: a real companion session (CompanionApp + the autonomy pipeline against the bundled SITL over
TCP, lock-step on simulation time, the ferry's AIS as AIS_VESSEL on the link, radar plots and NMEA AIS over real
UDP sockets, tlog + decision log written to real files) is replayed offline. The replay reproduces its decisions
and tracks; a tampered tlog, and a decision log without the UDP datagrams, are reported as divergences where they
change a decision. One module-scoped recording serves every test."""

from __future__ import annotations

import dataclasses
import json
import socket

import pytest

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.connection import mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.link.tlog import read_frames
from companion.replay import Recording, Tolerance, load_recording, replay
from companion.run_cli import CompanionApp
from companion.scenario.format import scenario_from_mapping
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.scenario_traffic import simulator_for_scenario

STEP_S = 0.02
ENGAGED_S = 16.0
EPOCH = 1.8e9  # the tlog's UNIX time = EPOCH + simulation time (lock-step: the wall clock is the simulator's)
ENCOUNTER = {
    "name": "replay-head-on", "duration_s": 60,
    "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 0,
                 "trajectory": {"waypoints": [[0, 0], [900, 0]], "speed_mps": 5}},
    "traffic": [
        {"name": "ferry", "colregs": "head-on", "ais_class": "A", "north_m": 300, "east_m": 10,
         "course_deg": 180, "speed_mps": 3, "length_m": 30, "width_m": 8},
        # no AIS: only the radar over UDP sees it
        {"name": "skiff", "north_m": 250, "east_m": 200, "course_deg": 270, "speed_mps": 2, "length_m": 8,
         "width_m": 3},
    ],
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
    """~16 s engaged on a head-on encounter with a radar-only crosser: tlog + decision log of a real session."""
    out, sent = _record(tmp_path_factory.mktemp("replay"), ENCOUNTER)
    assert sent["radar_scans"] >= 5 and sent["nmea_lines"] >= 2
    return out


def _record(out, encounter: dict, chart=None, fence_ne=None, engaged_s: float = ENGAGED_S):
    """A real session on ``encounter``; ``chart(sim) -> GeoJSON text`` for autonomy.chart_file, ``fence_ne``
    an exclusion polygon (north, east) on the autopilot's geofence."""
    sc = scenario_from_mapping(encounter)
    cfg = load_sitl_config()
    gcs_port, port = free_local_port(), free_local_port()
    radar_port, nmea_port = free_local_port(socket.SOCK_DGRAM), free_local_port(socket.SOCK_DGRAM)
    (out / "sensors.yaml").write_text(f"inputs:\n  ais_udp_port: {nmea_port}\n  radar_udp_port: {radar_port}\n")
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=gcs_port, companion_tcp_port=port, udp_out_port=0)
    sim, traffic = simulator_for_scenario(dataclasses.replace(cfg, endpoints=ep), sc, start_s=None,
                                          radar_udp=f"127.0.0.1:{radar_port}", ais_udp=f"127.0.0.1:{nmea_port}")
    chart_file = None
    if chart is not None:
        chart_file = out / "chart.geojson"
        chart_file.write_text(chart(sim))
    pipeline = AutonomyPipeline(AutonomyConfig(pipeline="bcmpc", log_path=str(out / "autonomy.jsonl"),
                                               sensor_inputs=True, sensors_file=str(out / "sensors.yaml"),
                                               chart_file=str(chart_file) if chart_file else None),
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
        if fence_ne:
            sim.mission.set_fence([_fence_vertex(sim, n, e, len(fence_ne)) for n, e in fence_ne])
        sim.mission.set_items([MissionItem(0, 2, 178, 0, 1, 0.0, 5.0, -1.0, 0.0, 0, 0, 0.0),
                               MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)),
                                           int(round(lon * 1e7)), 0.0)])
        assert _run(sim, app, gcs, 20.0, until=lambda: app.session.mission is not None and app.session.output
                    and app.session.supervisor.idle_confirmed)
        gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)  # arm
        _run(sim, app, gcs, 0.5)
        gcs.mav.command_long_send(1, 1, 176, 0, 1, 0, 0, 0, 0, 0, 0)  # MANUAL
        assert _run(sim, app, gcs, 10.0, until=lambda: app.session.supervisor.engaged)
        traffic.begin(sim.time_s)
        probes = []

        def probe() -> bool:  # after every step: the core's own-ship state vs the session's newest fix
            own, fix = pipeline.core.own, app.session.telemetry.sample(sim.time_s).state
            if own is not None and fix is not None:
                probes.append([own.time_s, own.north_m, own.east_m, fix.time_s, fix.north_m, fix.east_m])
            return False

        _run(sim, app, gcs, engaged_s, until=probe)
        (out / "own_probes.json").write_text(json.dumps(probes))
    finally:
        app.shutdown()
        pipeline.close()
        gcs.close()
        traffic.close()
        sim.stop()
    return out, traffic.sent


def _fence_vertex(sim, n: float, e: float, count: int) -> MissionItem:
    lat, lon, _ = sim.origin.to_geodetic(n, e, 0.0)  # MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    return MissionItem(0, 0, 5002, 0, 1, float(count), 0.0, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)


def _load(out, tlog=None) -> Recording:
    return load_recording([tlog or out / "companion.tlog"], [out / "autonomy.jsonl"])


def _replay(rec: Recording, **kw):
    return replay(rec, AutonomyConfig(), load_follower_config(), LinkConfig(), **kw)


def _records(out) -> list[dict]:
    return [json.loads(x) for x in (out / "autonomy.jsonl").read_text().splitlines()]


def test_the_replay_reproduces_the_recorded_decisions_and_tracks(recorded):
    records = _records(recorded)
    assert {r["src"] for r in records if r["kind"] == "udp"} == {"ais", "radar"}  # both UDP inputs were recorded
    last = [r for r in records if r["kind"] == "tracks"][-1]["tracks"]
    sources = {t["src"] for t in last}
    assert "radar" in sources, last  # the skiff: a track only the radar datagrams made
    report = _replay(_load(recorded))
    assert report.ticks >= 140 and report.ticks_compared == report.ticks  # every engaged 10 Hz tick
    assert report.plans_recorded >= 3 and report.plans_compared == report.plans_recorded
    assert "HO" in report.labels_recorded  # the head-on situation was labelled, and the replay labels it alike
    assert report.ok, report.summary()
    assert report.max_d_throttle <= Tolerance().command and report.max_d_rudder <= Tolerance().command
    assert report.tracks_compared >= 10 and report.label_mismatches == 0 and report.track_mismatches == 0
    assert report.max_track_m <= Tolerance().track_m and report.plan_mismatches == 0


def test_a_tampered_inbound_message_is_a_divergence(recorded, tmp_path):
    """One GLOBAL_POSITION_INT in the middle of the engagement says the boat goes 2 m/s faster: the replayed
    controller answers it differently from the recorded one, and the replay says where."""
    refs = [r for r in _records(recorded) if r["kind"] == "ref"]
    target_wall = refs[len(refs) // 2]["wall"] - 0.05
    mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    data = bytearray()
    tampered = None
    raw = (recorded / "companion.tlog").read_bytes()
    for wall, m in read_frames(recorded / "companion.tlog"):
        buf = m.get_msgbuf()
        if tampered is None and m.get_type() == "GLOBAL_POSITION_INT" and wall >= target_wall:
            m.vx += 200  # cm/s north
            mav.seq = m.get_seq()
            buf = m.pack(mav)
            tampered = wall
        data += int(round(wall * 1e6)).to_bytes(8, "big") + bytes(buf)
    assert tampered is not None and len(data) == len(raw)
    path = tmp_path / "tampered.tlog"
    path.write_bytes(bytes(data))
    report = _replay(_load(recorded, tlog=path))
    assert not report.ok
    first = report.first
    assert first.kind == "command" and abs((first.time_s + EPOCH) - tampered) < 0.5, report.summary()


def test_without_the_radar_datagrams_the_replay_loses_the_radar_track(recorded):
    """The radar plots reached the companion over UDP, not MAVLink: the replay takes them from the decision log's
    ``udp`` records. Without them the radar-only track is not there and the replay reports it."""
    rec = _load(recorded)
    radar_only = {t["id"] for r in rec.records if r["kind"] == "tracks" for t in r["tracks"] if t["src"] == "radar"}
    assert radar_only
    stripped = Recording(rec.frames, [r for r in rec.records if not (r["kind"] == "udp" and r["src"] == "radar")])
    report = _replay(stripped)
    assert not report.ok and report.track_mismatches > 0
    missing = [d for d in report.divergences if d.kind == "track"]
    assert missing and any(str(i) in missing[0].detail for i in radar_only), report.summary()


def test_the_core_plans_from_the_newest_position_fix(recorded):
    """The own-ship state the layers plan from (and the radar compensation's newest pose) is the fix of the
    GLOBAL_POSITION_INT just received, not the one before it: sampled after the session handled the batch."""
    probes = json.loads((recorded / "own_probes.json").read_text())
    assert len(probes) >= 500
    lagging = [p for p in probes if (p[0], p[1], p[2]) != (p[3], p[4], p[5])]
    assert not lagging, f"{len(lagging)} of {len(probes)} steps: core state at t={lagging[0][0]:.3f}, newest fix " \
                        f"at t={lagging[0][3]:.3f}"


# -- the chart: the GeoJSON file (at its recorded content) and the autopilot's geofence ----------------------

CHARTED = {"name": "replay-chart", "duration_s": 60,
           "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 0,
                        "trajectory": {"waypoints": [[0, 0], [900, 0]], "speed_mps": 5}}, "traffic": []}
ISLAND_NE = [(260.0, -60.0), (260.0, 25.0), (340.0, 25.0), (340.0, -60.0)]  # across the leg, more to port
FENCE_NE = [(200.0, 150.0), (200.0, 250.0), (320.0, 250.0), (320.0, 150.0)]  # an exclusion zone to starboard


def _island(sim) -> str:
    ring = [list(sim.origin.to_geodetic(n, e, 0.0)[1::-1]) for n, e in ISLAND_NE + ISLAND_NE[:1]]
    return json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "islet", "kind": "land"},
         "geometry": {"type": "Polygon", "coordinates": [[[float(x) for x in p] for p in ring]]}}]})


@pytest.fixture(scope="module")
def charted(tmp_path_factory):
    """~16 s engaged towards an islet of the chart file across the leg, beside a geofence exclusion zone."""
    out, _ = _record(tmp_path_factory.mktemp("replay-chart"), CHARTED, chart=_island, fence_ne=FENCE_NE)
    return out


def test_a_replay_with_the_chart_and_geofence_reproduces_the_decisions_near_them(charted):
    records = _records(charted)
    charts = [r for r in records if r["kind"] == "chart"]
    assert charts and charts[-1]["geojson"] == (charted / "chart.geojson").read_text()
    assert len(charts[-1]["fence"]["polygons"]) == 1  # the geofence came over MAVLink and was recorded as parsed
    rec = _load(charted)
    report = _replay(rec)
    assert report.charts_applied == len(charts) and report.chart_obstacles == 2  # the islet and the exclusion zone
    assert report.plans_recorded >= 3 and report.plans_compared == report.plans_recorded
    assert report.ok, report.summary()
    # the chart shaped those decisions: without its inputs the replayed plans differ from the recorded ones
    bare = _replay(Recording(rec.frames, [r for r in rec.records if r["kind"] != "chart"]))
    assert not bare.ok and bare.plan_mismatches > 0, bare.summary()


def test_the_chart_file_is_replayed_at_its_recorded_content(charted, tmp_path):
    """The chart file changed on disk after the session (the islet removed): the replay uses the content the
    companion read, so it still reproduces the recorded decisions."""
    (charted / "chart.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": []}))
    report = _replay(_load(charted))
    assert report.ok and report.chart_obstacles == 2, report.summary()
