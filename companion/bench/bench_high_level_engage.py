"""High-level planner at engagement: the plan of every bundled paper scenario as the autonomy core asks for it.

The core plans the mission (``--layers full``) when the boat engages, from the own ship's state: at the
scenario's speed that is ~0.8 m past the mission's first waypoint (the start of the scenario's
trajectory). ``bench_high_level`` plans from the mission's home at rest and never saw this case; here each
``config/scenarios/paper-*.yaml`` is planned with its chart, current and mission from that engaged state,
with ``plan_mission`` and the configured N. Figures: status, IPOPT iterations, wall and process CPU time.
``--quick``: four scenarios.
"""

from __future__ import annotations

import math
import time

import numpy as np

from companion.bench import BenchResult
from companion.chart import Chart
from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.high_level.config import load_high_level_config
from companion.planning.high_level.plan import plan_mission
from companion.state import VesselState

QUICK = ("paper-c-midlevel", "paper-f-exp1-head-on", "paper-h-scn2-head-on-channel", "paper-i-scn1")
#: how far past the first waypoint the boat is when the plan starts (5 m/s for the scheduler's first offset)
ENGAGE_OFFSET_M = 0.8


def engaged_start(sc) -> VesselState:
    """The own ship as the core sees it at engagement: ENGAGE_OFFSET_M along its course from its start."""
    o = sc.own_ship
    chi = math.radians(o.course_deg)
    return VesselState(0.0, o.north_m + ENGAGE_OFFSET_M * math.cos(chi), o.east_m + ENGAGE_OFFSET_M * math.sin(chi),
                       o.speed_mps, chi, chi, 0.0)


def run(quick: bool) -> BenchResult:
    from companion.scenario.format import load_scenario
    from companion.scenario.runner import scenario_chart, scenario_mission

    model = load_vessel_model(CONFIG_DIR / "vessels" / "sitl_boat.yaml")
    cfg = load_high_level_config()
    files = sorted((CONFIG_DIR / "scenarios").glob("paper-*.yaml"))
    if quick:
        files = [f for f in files if f.stem in QUICK]
    res = BenchResult("high_level_engage", f"High-level planner at engagement, paper scenarios, N = {cfg.steps}")
    cpus = []
    for f in files:
        sc = load_scenario(f)
        chi = math.radians(sc.current.direction_deg)
        vc = (sc.current.speed_mps * math.cos(chi), sc.current.speed_mps * math.sin(chi))
        t0, c0 = time.perf_counter(), time.process_time()
        p = plan_mission(scenario_mission(sc), scenario_chart(sc) or Chart(()), model, cfg, start=engaged_start(sc),
                         current_ne=vc)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        cpus.append(cpu)
        res.rows.append({"scenario": sc.name, "status": p.status, "IPOPT status": p.ocp_status or "-",
                         "iterations": p.ocp_iterations, "t_max s": p.t_max_s, "ellipses": len(p.ellipses),
                         "plan s": wall, "CPU s": cpu, "reason": p.reason or "-"})
    res.notes.append(f"Process CPU time over the {len(cpus)} plans: median {np.median(cpus):.2f} s, max "
                     f"{np.max(cpus):.2f} s (IPOPT's limit max_cpu_time_s = {cfg.max_cpu_time_s:g} s); the wall "
                     "clock includes waiting for the CPU on a loaded machine.")
    import os

    res.notes.append("Load average at the end of the run (1, 5, 15 min): "
                     + ", ".join(f"{v:.1f}" for v in os.getloadavg()) + f" on {os.cpu_count()} cores.")
    return res
