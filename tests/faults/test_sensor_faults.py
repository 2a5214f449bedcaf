"""Sensor-input faults against the real pipeline (tracker, COLREGs, BC-MPC, FF-FB-C) in the companion,
over real sockets in lock-step: AIS garbage over UDP, an AIS_VESSEL flood over MAVLink, a radar clutter
storm over UDP. The boat must stay safe (still commanded at the controller rate, no task starving the
loop thread, clear of the real vessel) and the operator told without a flood of STATUSTEXT.

Wall-time bounds here are per task of the loop thread (``Scheduler.stats``): lock-step keeps simulated
time exact whatever the machine's load, so the loop-thread cost is what shows starvation. The bounds
are generous (the machine running the tests is shared).
"""

from __future__ import annotations

import dataclasses
import math
import socket
import time

import pytest

from companion.autonomy import AutonomyConfig, AutonomyPipeline
from companion.link.settings import LinkConfig, load_follower_config
from companion.run_cli import CompanionApp
from companion.scenario.format import scenario_from_mapping
from sitl.config import load_sitl_config
from sitl.mavlink_endpoints import free_local_port
from sitl.mission_server import MissionItem
from sitl.scenario_traffic import simulator_for_scenario
from tests.faults.common import PARAMS, SignedGcs, texts
from tests.link.harness import sent_by

STEP_S = 0.02
# The loop thread's work per tick under a flood is a benchmark (companion bench sensors, bench/sensors.md),
# not a timed assertion: here the controller's 10 Hz in simulated time is what is asserted.

SCENARIO = {
    "name": "sensor-faults", "duration_s": 600,
    "own_ship": {"speed_mps": 0, "trajectory": {"waypoints": [[0, 0], [3000, 0]], "speed_mps": 5}},
    "traffic": [{"name": "coaster", "ais_class": "A", "mmsi": 257999001, "north_m": 1200, "east_m": 600,
                 "course_deg": 270, "speed_mps": 3, "length_m": 40}],
    "sensors": {"mode": "radar"},
}


class Rig:
    def __init__(self, tmp_path):
        self.ais_port, self.radar_port = free_local_port(socket.SOCK_DGRAM), free_local_port(socket.SOCK_DGRAM)
        sensors = tmp_path / "sensors.yaml"
        sensors.write_text(f"inputs: {{ais_udp_port: {self.ais_port}, radar_udp_port: {self.radar_port}, "
                           f"bind_host: 127.0.0.1}}\n")
        sc = scenario_from_mapping(SCENARIO)
        cfg = load_sitl_config()
        gcs_port, ap_port = free_local_port(), free_local_port()
        ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=gcs_port, companion_tcp_port=ap_port, udp_out_port=0)
        self.sim, self.traffic = simulator_for_scenario(
            dataclasses.replace(cfg, endpoints=ep, params={**cfg.params, **PARAMS}), sc, ais_mavlink=False,
            ais_udp=f"127.0.0.1:{self.ais_port}", radar_udp=f"127.0.0.1:{self.radar_port}")
        self.sim.faults.ais_udp = ("127.0.0.1", self.ais_port)
        self.pipeline = AutonomyPipeline(AutonomyConfig(sensor_inputs=True, sensors_file=str(sensors)),
                                         load_follower_config(), "direct")
        self.app = CompanionApp(dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{ap_port}"),
                                self.pipeline, clock=lambda: self.sim.time_s)
        self.app.scheduler.threaded = False
        self.pipeline.attach(self.app)
        self.gcs = SignedGcs(gcs_port)
        self.s = self.app.session
        self.sc = sc
        self.step_wall_s: list[float] = []  # wall time of every loop-thread step (all tasks due at that instant)

    def run(self, seconds: float, until=None, stall_s: float = math.inf) -> bool:
        for _ in range(int(round(seconds / STEP_S))):
            self.sim.step(STEP_S)
            c0 = time.perf_counter()
            self.app.scheduler.step()
            self.step_wall_s.append(time.perf_counter() - c0)
            # one loop-thread step this long is starvation whatever the load: fail now, not after the run
            assert self.step_wall_s[-1] < stall_s, f"loop thread stalled {self.step_wall_s[-1]:.1f} s at " \
                                                   f"{self.sim.time_s:.1f} s"
            self.gcs.drain()
            if until is not None and until():
                return True
        return until is None

    def engage(self) -> None:
        lat, lon, _ = self.sim.origin.to_geodetic(3000.0, 0.0, 0.0)
        self.sim.mission.set_items([MissionItem(0, 2, 178, 0, 1, 0.0, 5.0, -1.0, 0.0, 0, 0, 0.0),
                                    MissionItem(0, 3, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, int(round(lat * 1e7)),
                                                int(round(lon * 1e7)), 0.0)])
        assert self.run(20.0, until=lambda: self.s.mission is not None and self.s.output is not None
                        and self.s.supervisor.idle_confirmed)
        self.gcs.arm()
        self.run(1.0)
        self.gcs.mode("MANUAL")
        assert self.run(10.0, until=lambda: self.s.supervisor.engaged), self.s.supervisor.last_reason
        assert self.run(30.0, until=lambda: self.sim.boat.truth.sog_mps > 4.0)

    def cmp_texts(self) -> list[str]:
        return [t for t in texts(self.gcs) if t.startswith("CMP:")]

    def close(self) -> None:
        self.app.shutdown()
        self.pipeline.close()
        self.gcs.close()
        self.traffic.close()
        self.sim.stop()


@pytest.fixture
def rig(tmp_path):
    r = Rig(tmp_path)
    yield r
    r.close()


def _commanded_throughout(rig, overrides, t0: float, seconds: float) -> None:
    sent = [t for t, m in overrides if t > t0 and m.chan3_raw not in (0, 65535)]
    assert len(sent) >= 0.9 * 10.0 * seconds, len(sent)  # the controller's 10 Hz, in simulated time
    assert rig.s.supervisor.engaged and rig.s.fault is None, rig.s.supervisor.last_reason


def _clear_of_traffic(rig) -> float:
    own = rig.sim.boat.truth
    v = rig.traffic.traffic.truths[0]
    return math.hypot(own.north_m - v.north_m, own.east_m - v.east_m)


def test_ais_garbage_over_udp_is_dropped_and_the_boat_sails_on(rig, caplog):
    rig.engage()
    overrides = sent_by(rig.sim, {"RC_CHANNELS_OVERRIDE"})
    texts_before = len(rig.cmp_texts())
    t0 = rig.sim.time_s
    rig.sim.inject("ais_garbage", duration_s=10.0, rate_hz=200.0)
    rig.run(12.0)
    assert rig.sim.faults.sent["ais_garbage"] >= 1900
    _commanded_throughout(rig, overrides, t0, 12.0)
    assert len(rig.cmp_texts()) - texts_before <= 10  # no STATUSTEXT flood from garbage
    assert len([r for r in caplog.records if r.levelname in ("WARNING", "ERROR")
                and "deadline" not in r.getMessage()]) <= 50, "log flood"  # rate-limited (issue 17 item 9)
    tracks = rig.pipeline.tracker.tracks(rig.sim.time_s)
    assert any(t.mmsi == 257999001 for t in tracks)  # the real AIS target still tracked


def test_ais_vessel_flood_over_mavlink_does_not_starve_the_controller(rig):
    rig.engage()
    overrides = sent_by(rig.sim, {"RC_CHANNELS_OVERRIDE"})
    texts_before = len(rig.cmp_texts())
    t0 = rig.sim.time_s
    rig.sim.inject("ais_flood", duration_s=5.0, rate_hz=1000.0, targets=10000)
    rig.run(7.0, stall_s=5.0)
    assert rig.sim.faults.sent["ais_flood"] >= 4900
    _commanded_throughout(rig, overrides, t0, 7.0)
    assert len(rig.cmp_texts()) - texts_before <= 20  # told, rate-limited (not 1400 chunks)
    assert len(rig.pipeline.tracker.tracks(rig.sim.time_s)) <= 200  # a cap on tracked targets


def test_radar_clutter_storm_keeps_the_boat_safe(rig):
    rig.engage()
    overrides = sent_by(rig.sim, {"RC_CHANNELS_OVERRIDE"})
    t0 = rig.sim.time_s
    rig.sim.inject("radar_clutter", duration_s=12.0, plots=600)  # 30x the usual clutter; a scan fits a datagram
    rig.run(20.0)
    assert rig.sim.faults.sent["radar_clutter"] >= 4 * 600 and rig.pipeline.counts["radar_scans"] >= 6
    _commanded_throughout(rig, overrides, t0, 20.0)
    assert rig.pipeline.counts["plan_failures"] == 0
    assert _clear_of_traffic(rig) > 50.0
