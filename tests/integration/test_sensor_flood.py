"""Issue 17 items 5-7 end to end: the real onboard pipeline engaged on the bundled SITL (lock-step, real TCP
and UDP sockets) while a hostile sender floods its AIS port with 2000 targets (2000 NMEA lines a second),
two vessels share one MMSI, and the radar port receives scans stamped an hour in the future. The boat keeps
sailing under the companion, the operator gets a handful of STATUSTEXTs (not one per target or datagram),
and the tracker keeps the nearest targets, both holders of the MMSI and the honest radar boat."""

from __future__ import annotations

import dataclasses
import math
import socket

import numpy as np
from pyais import encode_dict

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.connection import mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.run_cli import CompanionApp
from companion.scenario.format import scenario_from_mapping
from companion.sensors.radar import RadarPlot, encode_plots
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.scenario_traffic import simulator_for_scenario

STEP_S = 0.02
DURATION_S = 30.0
COMPANION = (1, 191)
TWIN_MMSI = 257555555


def _nmea(origin, mmsi: int, north: float, east: float, second: int, speed_kn: float = 6.0) -> str:
    r = 6371000.0  # spherical offsets: fast enough for thousands of lines, the decoder converts back exactly
    lat = origin.lat_deg + math.degrees(north / r)
    lon = origin.lon_deg + math.degrees(east / (r * math.cos(math.radians(origin.lat_deg))))
    return encode_dict({"type": 1, "mmsi": mmsi, "lat": lat, "lon": lon, "speed": speed_kn, "course": 180.0,
                        "second": second % 60}, talker_id="AI", sentence_type="VDM")[0]


def test_an_ais_flood_twin_mmsi_and_future_radar_scans_do_not_take_the_boat_or_the_operator(free_tcp_port,
                                                                                            tmp_path):
    ais_port, radar_port = free_local_port(socket.SOCK_DGRAM), free_local_port(socket.SOCK_DGRAM)
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(f"inputs: {{ais_udp_port: {ais_port}, radar_udp_port: {radar_port}}}\n")  # default bind
    sc = scenario_from_mapping({
        "name": "flood", "duration_s": DURATION_S,
        "own_ship": {"speed_mps": 0, "trajectory": {"waypoints": [[0, 0], [2000, 0]], "speed_mps": 5}},
        "traffic": [{"name": "rib", "ais_class": "none", "north_m": 500, "east_m": 400, "course_deg": 90,
                     "speed_mps": 3, "length_m": 8}],
        "sensors": {"mode": "radar", "radar": {"clutter_density_per_m2": 1e-6}}})
    cfg = load_sitl_config()
    port2 = free_local_port()
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=free_tcp_port, companion_tcp_port=port2, udp_out_port=0)
    sim, traffic = simulator_for_scenario(dataclasses.replace(cfg, endpoints=ep), sc, ais_mavlink=False,
                                          radar_udp=f"127.0.0.1:{radar_port}")
    pipeline = AutonomyPipeline(AutonomyConfig(sensor_inputs=True, sensors_file=str(sensors)),
                                load_follower_config(), "direct")
    app = CompanionApp(dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{port2}"), pipeline,
                       clock=lambda: sim.time_s)
    app.scheduler.threaded = False
    pipeline.attach(app)
    assert {r.sock.getsockname()[0] for _, r in pipeline.core.intake.readers} == {"127.0.0.1"}  # loopback by default
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{free_tcp_port}", source_system=255, source_component=190)
    gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
    lat, lon, _ = sim.origin.to_geodetic(2000.0, 0.0, 0.0)
    sim.mission.set_items([MissionItem(0, 2, 178, 0, 1, 0.0, 5.0, -1.0, 0.0, 0, 0, 0.0),
                           MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)),
                                       int(round(lon * 1e7)), 0.0)])
    rng = np.random.default_rng(3)
    far = rng.uniform(4000.0, 30000.0, 2000) * np.exp(1j * rng.uniform(0, 2 * np.pi, 2000))
    flood = [_nmea(sim.origin, 211000000 + i, z.real, z.imag, i) for i, z in enumerate(far)]
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    texts: list[str] = []
    engaged_steps = steps = 0
    ais_addr, radar_addr = ("127.0.0.1", ais_port), ("127.0.0.1", radar_port)

    def step(k: int, hostile: bool) -> None:
        nonlocal engaged_steps, steps
        sim.step(STEP_S)
        if hostile:
            batch = flood[(k * 40) % 2000:(k * 40) % 2000 + 40]  # 40 lines per 20 ms step: 2000 a second
            if k % 50 == 0:  # the twins: one MMSI, 330 m and 2.3 km away, each every second
                t = int(sim.time_s)
                batch = [*batch, _nmea(sim.origin, TWIN_MMSI, 330.0, -200.0, t, 0.0),  # both at anchor
                         _nmea(sim.origin, TWIN_MMSI, -2300.0, 0.0, t + 1, 0.0)]
            tx.sendto("\r\n".join(batch).encode(), ais_addr)
            if k % 25 == 0:  # radar scans an hour in the future, 2 a second
                t_f = sim.time_s + 3600.0
                tx.sendto(encode_plots(t_f, [RadarPlot(t_f, 700.0, 0.5)] * 20), radar_addr)
        app.scheduler.step()
        while (m := gcs.recv_msg()) is not None:
            if m.get_type() == "STATUSTEXT" and (m.get_srcSystem(), m.get_srcComponent()) == COMPANION:
                texts.append(m.text)
        if hostile:
            steps += 1
            engaged_steps += app.session.supervisor.engaged

    try:
        k = 0
        while (app.session.mission is None or not app.session.output
               or not app.session.supervisor.idle_confirmed) and k < 1000:
            step(k, False)
            k += 1
        gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)  # arm
        for _ in range(50):
            step(k, False)
            k += 1
        gcs.mav.command_long_send(1, 1, 176, 0, 1, 0, 0, 0, 0, 0, 0)  # MANUAL: the engage mode
        while not app.session.supervisor.engaged and k < 2000:
            step(k, False)
            k += 1
        quiet_texts = len(texts)
        for _ in range(int(DURATION_S / STEP_S)):
            step(k, True)
            k += 1
        tracks = pipeline.tracker.tracks(sim.time_s)
        rib = next(v for v in traffic.traffic.truths if v.name == "rib")
        counts = pipeline.core.intake.counts
    finally:
        tx.close()
        app.shutdown()
        pipeline.close()
        gcs.close()
        traffic.close()
        sim.stop()

    assert engaged_steps == steps  # the companion kept the boat throughout the flood
    assert sim.boat.truth.sog_mps > 3.0, sim.boat.truth  # and sails the mission
    flood_texts = texts[quiet_texts:]
    assert len(flood_texts) <= 40, flood_texts  # rate-limited: not one per target or datagram (issue: 1400)
    joined = "".join(flood_texts)  # 50-character chunks of longer texts
    assert f"MMSI {TWIN_MMSI}" in joined and "time stamp" in joined, flood_texts
    # decoded, or (on a machine that cannot decode it in the 10 ms tick budget) shed and counted: how much is
    # shed depends on the machine, so it is not asserted here (the accounting: tests/sensors/test_intake.py)
    assert counts["ais_nmea"] > 5000, counts
    assert counts["radar_rejected_time"] >= 0.9 * DURATION_S * 2
    cap = pipeline.core.tracking_cfg.limits.max_ais_targets
    ais_tracks = [t for t in tracks if t.source == "ais"]
    assert len(ais_tracks) <= cap
    twins = [t for t in tracks if t.mmsi == TWIN_MMSI]
    assert sorted(round(t.north_m, -2) for t in twins) == [-2300.0, 300.0], twins  # both holders are tracks
    assert any(math.hypot(t.north_m - rib.north_m, t.east_m - rib.east_m) < 40 and t.source == "radar"
               for t in tracks), (rib, [t for t in tracks if t.source != "ais"])  # the honest radar boat
