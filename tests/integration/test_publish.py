"""Tracks re-published to the ground station by the real onboard pipeline, over real sockets.

The bundled SITL with scenario traffic (two AIS class A vessels relayed by the autopilot as AIS_VESSEL,
beyond the radar's 1500 m, and one vessel without AIS seen only by the radar over UDP) and the companion
pipeline in lock-step; a ground station on the SITL's GCS port sees what the companion broadcasts.
"""

from __future__ import annotations

import dataclasses
import math
import socket

import numpy as np

from companion.autonomy import AutonomyConfig, AutonomyPipeline, autopilot_ais_echo
from companion.link.connection import mavutil
from companion.link.settings import LinkConfig, load_follower_config
from companion.run_cli import CompanionApp
from companion.scenario.format import scenario_from_mapping
from companion.state import Track
from companion.tracking.publish import PSEUDO_MMSI_BASE
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.scenario_traffic import simulator_for_scenario

STEP_S = 0.02
DURATION_S = 45.0
COMPANION = (1, 191)
MMSI = {"coaster": 257111001, "tanker": 257111002}
SCENARIO = {
    "name": "publish", "duration_s": DURATION_S,
    "own_ship": {"speed_mps": 0, "trajectory": {"waypoints": [[0, 0], [1000, 0]], "speed_mps": 5}},
    "traffic": [
        {"name": "coaster", "ais_class": "A", "mmsi": MMSI["coaster"], "north_m": 1700, "east_m": 300,
         "course_deg": 270, "speed_mps": 4, "length_m": 40, "width_m": 8},
        {"name": "tanker", "ais_class": "A", "mmsi": MMSI["tanker"], "north_m": -600, "east_m": -1700,
         "course_deg": 0, "speed_mps": 5, "length_m": 90, "width_m": 16},
        {"name": "rib", "ais_class": "none", "north_m": 600, "east_m": 300, "course_deg": 270, "speed_mps": 4,
         "length_m": 8},
    ],
    "sensors": {"mode": "radar", "radar": {"clutter_density_per_m2": 1e-6}},
}


def test_an_autopilot_ais_only_track_is_an_echo_and_radar_fused_or_own_receiver_ones_are_not():
    ais = Track(4, 100.0, 0.0, 0.0, 1.0, 0.0, mmsi=257000001, source="ais")
    window = 90.0
    assert autopilot_ais_echo(ais, {}, 100.0, window)  # only the autopilot's AIS_VESSEL
    assert not autopilot_ais_echo(ais, {257000001: 50.0}, 100.0, window)  # also from our NMEA receiver
    assert autopilot_ais_echo(ais, {257000001: 5.0}, 100.0, window)  # our receiver lost it long ago
    assert not autopilot_ais_echo(dataclasses.replace(ais, source="fused"), {}, 100.0, window)
    assert not autopilot_ais_echo(dataclasses.replace(ais, source="radar"), {}, 100.0, window)
    assert not autopilot_ais_echo(dataclasses.replace(ais, source="radar", mmsi=None), {}, 100.0, window)


def test_confirmed_tracks_reach_the_ground_station_without_echoing_the_autopilots_ais(free_tcp_port, tmp_path):
    radar_port = free_local_port(socket.SOCK_DGRAM)
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(f"inputs: {{ais_udp_port: null, radar_udp_port: {radar_port}, bind_host: 127.0.0.1}}\n")
    sc = scenario_from_mapping(SCENARIO)
    cfg = load_sitl_config()
    companion_port = free_local_port()
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=free_tcp_port, companion_tcp_port=companion_port,
                             udp_out_port=0)
    sim, traffic = simulator_for_scenario(dataclasses.replace(cfg, endpoints=ep), sc,
                                          radar_udp=f"127.0.0.1:{radar_port}")
    pipeline = AutonomyPipeline(AutonomyConfig(sensor_inputs=True, sensors_file=str(sensors)),
                                load_follower_config(), "direct")
    period_s = pipeline.cfg.publish.period_s
    app = CompanionApp(dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{companion_port}"), pipeline,
                       clock=lambda: sim.time_s)
    app.scheduler.threaded = False
    pipeline.attach(app)
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{free_tcp_port}", source_system=255, source_component=190)
    gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
    lat, lon, _ = sim.origin.to_geodetic(1000.0, 0.0, 0.0)
    sim.mission.set_items([MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)),
                                       int(round(lon * 1e7)), 0.0)])
    adsb: dict[int, list] = {}  # ICAO address -> [(receive time, message, {vessel: truth (n, e)})]
    ais_from_companion: list = []
    ais_from_autopilot: set[int] = set()
    try:
        for _ in range(int(DURATION_S / STEP_S)):
            sim.step(STEP_S)
            app.scheduler.step()
            while (m := gcs.recv_msg()) is not None:
                src = (m.get_srcSystem(), m.get_srcComponent())
                if m.get_type() == "ADSB_VEHICLE" and src == COMPANION:
                    truth = {v.name: (v.north_m, v.east_m) for v in traffic.traffic.truths}
                    adsb.setdefault(m.ICAO_address, []).append((sim.time_s, m, truth))
                elif m.get_type() == "AIS_VESSEL" and src == COMPANION:
                    ais_from_companion.append(m)
                elif m.get_type() == "AIS_VESSEL" and src == (1, 1):
                    ais_from_autopilot.add(m.MMSI)
    finally:
        app.shutdown()
        pipeline.close()
        gcs.close()
        traffic.close()
        sim.stop()

    assert ais_from_autopilot == set(MMSI.values())  # the GCS has these from the autopilot already
    radar_icao = [a for a in adsb if a >= PSEUDO_MMSI_BASE]
    assert set(adsb) - set(radar_icao) == set(MMSI.values()) and len(radar_icao) == 1, sorted(adsb)
    expected = {MMSI["coaster"]: ("coaster", "A", 30.0), MMSI["tanker"]: ("tanker", "A", 30.0),
                radar_icao[0]: ("rib", "R", 40.0)}  # AIS: latency + dead reckoning; radar: Paper D r = 6.86 m
    for icao, (vessel, letter, tol_m) in expected.items():
        rx = adsb[icao]
        assert len(rx) >= 5, (vessel, len(rx))
        times = np.array([t for t, _, _ in rx])
        gaps = np.diff(times)
        assert gaps.min() >= period_s - STEP_S - 1e-9, (vessel, gaps)  # rate-limited (one lock-step of jitter)
        assert np.median(gaps) <= period_s + STEP_S + 1e-9, (vessel, gaps)  # and at its period
        for _, m, truth in rx:
            assert m.callsign.startswith(letter) and m.callsign[1:].isdigit(), m.callsign
            assert m.flags & 1 and m.emitter_type == 18 and m.altitude == 0
            n, e, _ = sim.origin.to_ned(m.lat / 1e7, m.lon / 1e7, 0.0)
            assert math.hypot(n - truth[vessel][0], e - truth[vessel][1]) < tol_m, (vessel, n, e, truth[vessel])
        if letter == "R":
            assert icao == PSEUDO_MMSI_BASE + int(rx[0][1].callsign[1:])  # the pseudo-MMSI keys the track id
    # AIS_VESSEL from the companion: the radar-only vessel, never the autopilot's AIS-only tracks
    assert ais_from_companion and {m.MMSI for m in ais_from_companion} == {radar_icao[0]}
    assert pipeline.counts["ais_echo_withheld"] >= 10
    assert pipeline.counts["published_adsb_vehicle"] == sum(len(v) for v in adsb.values())
