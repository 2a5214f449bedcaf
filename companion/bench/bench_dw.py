"""Dynamic-window iteration time (Paper D tuning, 7 x 21 acceleration samples, 30 s horizon)
with 1, 5 and 10 obstacles, as a fraction of its 1 s period."""

from __future__ import annotations

import numpy as np

from companion.bench import BenchResult, summarize, time_calls
from companion.bench.bench_bcmpc import traffic
from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.dynamic_window import DwConfig, DynamicWindow
from companion.planning.guidance import DesiredTrajectory
from companion.state import VesselState


def run(quick: bool) -> BenchResult:
    cfg = DwConfig()
    model = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
    traj = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = BenchResult("dw", "Dynamic window iteration time")
    repeats = 20 if quick else 100
    for n in (1, 5, 10):
        dw = DynamicWindow(cfg, model)
        tracks = traffic(n, np.random.default_rng(n))
        row = {"obstacles": n, "pairs": cfg.n_speed * cfg.n_yaw}
        row.update(summarize(time_calls(lambda dw=dw, tracks=tracks: dw.step(own, tracks, traj, 0.0), repeats),
                             cfg.period_s))
        res.rows.append(row)
    res.notes.append(f"{cfg.n_speed} x {cfg.n_yaw} acceleration pairs, T_p = {cfg.horizon_s} s on a "
                     f"{cfg.sample_time_s} s grid; circular regions {cfg.collision_radius_m:.0f} / "
                     f"{cfg.safety_radius_m:.0f} m.")
    return res
