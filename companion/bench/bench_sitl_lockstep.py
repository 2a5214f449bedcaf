"""Lock-step speed of the whole SITL (physics + autopilot + MAVLink telemetry encoding and socket I/O).

Figure: simulated time / wall time (target >= 100x, issue 2). The boat sails an
AUTO mission while one TCP client (the GCS port) receives all telemetry, at the
default rates and at the companion's recommended rates (reference section 0).
"""

from __future__ import annotations

import os
import socket
import time

os.environ.setdefault("MAVLINK20", "1")

from companion.bench import BenchResult  # noqa: E402
from sitl.mavlink_endpoints import free_local_port

COMPANION_RATES_HZ = {"ATTITUDE": 20.0, "GLOBAL_POSITION_INT": 10.0, "LOCAL_POSITION_NED": 10.0, "GPS_RAW_INT": 5.0,
                      "VFR_HUD": 5.0, "SERVO_OUTPUT_RAW": 10.0, "RC_CHANNELS": 5.0, "SYS_STATUS": 2.0,
                      "MISSION_CURRENT": 1.0, "HOME_POSITION": 1.0, "HEARTBEAT": 1.0, "SYSTEM_TIME": 1.0}


def _measure(sim_s: float, rates_hz: dict[str, float] | None, with_client: bool) -> dict[str, object]:
    from sitl.autopilot import NavItem
    from sitl.config import EndpointsConfig, SitlConfig
    from sitl.simulator import Simulator

    port = free_local_port() if with_client else 0
    kw = {"rates_hz": rates_hz} if rates_hz else {}
    sim = Simulator(SitlConfig(endpoints=EndpointsConfig(gcs_tcp_port=port, companion_tcp_port=0, udp_out_port=0),
                               **kw))
    client = None
    try:
        if with_client:
            client = socket.create_connection(("127.0.0.1", port))
            client.setblocking(False)
        ap = sim.autopilot
        ap.set_mission([NavItem(0, 16, 0, 0), NavItem(1, 16, 600, 0), NavItem(2, 16, 600, 600),
                        NavItem(3, 16, 0, 600), NavItem(4, 16, 0, 0)])
        ap.arm(0.0, True)
        ap.set_mode(0.0, 10)
        received = 0
        t0, cpu0 = time.perf_counter(), time.process_time()
        for _ in range(int(sim_s)):
            sim.step(1.0)
            if client is not None:
                try:
                    while True:
                        chunk = client.recv(1 << 20)
                        if not chunk:
                            break
                        received += len(chunk)
                except BlockingIOError:
                    pass
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    finally:
        if client is not None:
            client.close()
        sim.stop()
    return {
        "case": ("companion rates" if rates_hz else "default rates") if with_client else "no link (physics + autopilot)",
        "sim s": sim_s,
        "wall s": wall,
        "speed-up (sim/wall)": sim_s / wall,
        "speed-up (sim/CPU)": sim_s / cpu if cpu > 0 else float("nan"),
        "us per 20 ms loop": wall / (sim_s / sim.config.loop_period_s) * 1e6,
        "telemetry kB/sim s": received / 1024 / sim_s,
    }


def run(quick: bool) -> BenchResult:
    sim_s = 60.0 if quick else 600.0
    rows = [_measure(sim_s, None, with_client=False), _measure(sim_s, None, with_client=True),
            _measure(sim_s, COMPANION_RATES_HZ, with_client=True)]
    return BenchResult(
        name="sitl_lockstep",
        title="SITL lock-step speed (physics 100 Hz RK4 + autopilot 50 Hz + MAVLink telemetry)",
        rows=rows,
        notes=["Boat in AUTO on a 600 m square; one TCP client drains the GCS port. Target >= 100x real time."],
    )
