"""Benchmark of the scheduled loop: per-task timing of the companion engaged on the bundled SITL.

The companion (link task 50 Hz, controller 10 Hz with the placeholder follower, housekeeping 1 Hz, and a
stand-in slow task at 5 s) runs against the SITL over real TCP sockets, in lock-step on the simulator's
clock, so that every task's cost is measured with the real sockets and MAVLink parsing but without
waiting for wall time. Durations are wall-clock (perf_counter) per call.
"""

from __future__ import annotations

import dataclasses

from companion.bench import BenchResult
from sitl.mavlink_endpoints import free_local_port


def run(quick: bool) -> BenchResult:
    from companion.link.connection import mavutil
    from companion.link.settings import LinkConfig, load_follower_config
    from companion.run_cli import CompanionApp, PlaceholderGuidance
    from sitl.config import load_sitl_config
    from sitl.mission_server import MissionItem
    from sitl.simulator import Simulator

    cfg = load_sitl_config()
    ep = dataclasses.replace(cfg.endpoints, gcs_tcp_port=free_local_port(), companion_tcp_port=free_local_port(),
                             udp_out_port=0)
    sim = Simulator(dataclasses.replace(cfg, endpoints=ep, params={**cfg.params, "RC_OVERRIDE_TIME": 1.0}))
    link_cfg = dataclasses.replace(LinkConfig(), connect=f"tcp:127.0.0.1:{sim.ports['companion']}")
    app = CompanionApp(link_cfg, PlaceholderGuidance(load_follower_config(), "direct"), clock=lambda: sim.time_s)
    app.scheduler.add("slow_stub", 5.0, lambda now: sum(i * i for i in range(20000)), slow=True)
    gcs = mavutil.mavlink_connection(f"tcp:127.0.0.1:{sim.ports['gcs']}", source_system=255, source_component=190)
    items = []
    for n, e in ((800.0, 0.0), (800.0, 800.0), (0.0, 800.0)):
        lat, lon, _ = sim.origin.to_geodetic(n, e, 0.0)
        items.append(MissionItem(0, 3, 16, 0, 1, 0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), 0.0))
    sim.mission.set_items(items)
    duration_s = 20.0 if quick else 120.0

    def advance(seconds: float) -> None:
        for _ in range(int(seconds / 0.02)):
            sim.step(0.02)
            app.scheduler.step()
            while gcs.recv_msg() is not None:
                pass

    try:
        advance(5.0)
        gcs.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        advance(0.5)
        gcs.mav.command_long_send(1, 1, 176, 0, 1, 0, 0, 0, 0, 0, 0)  # MANUAL
        advance(duration_s)
        engaged = app.session.supervisor.engaged
        stats = app.scheduler.stats()
    finally:
        app.shutdown()
        gcs.close()
        sim.stop()
    rows = [{"task": s.name, "period s": s.period_s, "count": s.count, "mean ms": s.mean_ms, "p99 ms": s.p99_ms,
             "max ms": s.max_ms, "misses": s.misses, "errors": s.errors, "mean / period": s.mean_ms / 1e3 / s.period_s}
            for s in stats.values()]
    notes = [f"Companion engaged for {duration_s:g} s of simulated time (lock-step on the SITL clock, real TCP "
             f"sockets): engaged at the end = {engaged}, commands sent = {app.session.commands_sent}.",
             "Budget (DESIGN.md): controller + actuator output < 1 ms. The controller time includes draining "
             "the socket and parsing the MAVLink received since the last link tick."]
    return BenchResult("loop", "Scheduled loop: per-task timing (companion on the SITL)", rows, notes)
