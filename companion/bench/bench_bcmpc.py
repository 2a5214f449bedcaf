"""BC-MPC iteration time: the Paper H tree (B = 3, T = [20, 30, 30] s, N_U = [5, 1, 1],
N_chi = [5, 3, 3], with Paper I's extra guidance samples) with 1, 5 and 10 moving
obstacles and a chart, as a fraction of the 5 s period (target < 20 ms for 10)."""

from __future__ import annotations

import numpy as np

from companion.bench import BenchResult, summarize, time_calls
from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.bcmpc import BcmpcConfig, BranchingCourseMpc
from companion.planning.guidance import DesiredTrajectory
from companion.planning.occupancy import build_grid
from companion.state import Track, VesselState

#: Paper H-like chart: two islands near the desired trajectory.
CHART = ([(700, -450), (900, -500), (1000, -200), (800, -100)], [(1800, 150), (2000, 200), (2050, 550), (1850, 600)])


def traffic(n: int, rng: np.random.Generator) -> list[Track]:
    """``n`` vessels within 1.5 km ahead, on random courses at 2-8 m/s (most inside the horizon)."""
    out = []
    for i in range(n):
        rng_m, brg = rng.uniform(300, 1500), rng.uniform(-1.2, 1.2)
        course, speed = rng.uniform(-np.pi, np.pi), rng.uniform(2, 8)
        out.append(Track(i + 1, 0.0, rng_m * np.cos(brg), rng_m * np.sin(brg), speed * np.cos(course),
                         speed * np.sin(course), 12.0, 3.0))
    return out


def run(quick: bool) -> BenchResult:
    cfg = BcmpcConfig()
    model = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")
    grid = build_grid(CHART, padding_m=150.0, cell_m=5.0)
    traj = DesiredTrajectory.from_waypoints([(0, 0), (5000, 0)], 5.0)
    own = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    res = BenchResult("bcmpc", "BC-MPC iteration time (Paper H tree, chart, moving obstacles)")
    repeats = 10 if quick else 60
    for n in (1, 5, 10):
        planner = BranchingCourseMpc(cfg, model, grid)
        tracks = traffic(n, np.random.default_rng(n))
        planner.step(own, tracks, traj, 0.0)
        state = {"k": 0}

        def once(planner=planner, tracks=tracks, state=state):
            # replan every period as in the loop (the previous plan drives the transitional costs)
            state["k"] += 1
            planner.step(own, tracks, traj, 0.0)

        row = {"obstacles": n, "trajectories": int(planner.step(own, tracks, traj, 0.0).valid.size)}
        row.update(summarize(time_calls(once, repeats), cfg.period_s))
        res.rows.append(row)
    res.notes.append(f"Tree: {cfg.step_times_s} s, N_U {cfg.n_speed}, N_chi {cfg.n_course}, +1 guidance sample "
                     f"per level with more than one sample (Paper I); objective on a {cfg.sample_time_s} s grid "
                     "(81 samples); chart rasterised at 5 m with 150 m padding.")
    res.notes.append("Paper I: 0.29 s mean, 0.63 s max (MATLAB). DESIGN.md budget: < 20 ms for 10 obstacles.")
    return res
