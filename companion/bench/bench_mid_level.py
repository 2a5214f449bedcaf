"""Mid-level NLP speed: one mid-level run (all homotopy steps, Rule 8 decided before the last one, and
the re-solves when the check of the decision fails) per call,
with 1, 3, 5 and 10 moving obstacles and 2 static ellipses (budget: median < 150 ms, p99 < 600 ms;
Paper I: 0.60 s mean, 2.1 s max), and which IPOPT/CasADi options (and fatrop, solver.name) pay off.

Each row is a receding-horizon sequence as in a run: own ship at 10 m/s on a straight nominal
trajectory through a field of straight-line targets (a third on collision courses), the COLREGs
interpreter and the planner at the same instant every 60 s, the own ship then put six steps down
its plan. The NLP of each slot bucket is built before timing (build time reported separately).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from companion.bench import BenchResult
from companion.colregs.encounters import Mover, on_collision_course
from companion.model.steady_state import envelope_of
from companion.model.vessel_model import load_vessel_model
from companion.planning.ellipse import EllipticObstacle
from companion.planning.guidance import DesiredTrajectory
from companion.planning.mid_level import MidLevelLayer, load_mid_level_config
from companion.state import VesselState

MEDIAN_BUDGET_S, P99_BUDGET_S = 0.150, 0.600
STATICS = (EllipticObstacle(4000.0, -1400.0, 600.0, 300.0, math.radians(20)),
           EllipticObstacle(9000.0, 1500.0, 500.0, 400.0, math.radians(-30)))


def _targets(n: int, rng: np.random.Generator) -> list[Mover]:
    own = Mover(0.0, 0.0, 0.0, 10.0)
    out = []
    for i in range(n):
        if i % 3 == 0:
            out.append(on_collision_course(own, float(rng.uniform(-180, 180)), float(rng.uniform(3, 10)),
                                           float(rng.uniform(200, 700)), float(rng.uniform(-300, 300))))
        else:
            out.append(Mover(float(rng.uniform(1500, 12000)), float(rng.uniform(-3000, 3000)),
                             float(rng.uniform(-180, 180)), float(rng.uniform(2, 10))))
    return out


def _sequence(cfg, envelope, n_moving: int, calls: int, seed: int):
    """Per-call wall seconds, IPOPT iterations, statuses and the build seconds of one sequence."""
    rng = np.random.default_rng(seed)
    targets = _targets(n_moving, rng)
    nominal = DesiredTrajectory.from_waypoints([(0.0, 0.0), (20000.0, 0.0)], 10.0)
    layer = MidLevelLayer(cfg, envelope)
    t0 = time.perf_counter()
    layer.planner.nlp_for(n_moving, len(STATICS))
    build = time.perf_counter() - t0
    own = VesselState(0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0)
    secs, cpu, iters, status, steps = [], [], [], [], []
    for k in range(calls):
        t = k * cfg.period_s
        tracks = [m.track(i + 1, t) for i, m in enumerate(targets)]
        c0, p0 = time.perf_counter(), time.process_time()
        res = layer.step(own, tracks, nominal, STATICS, (0.0, 0.0), t).result
        secs.append(time.perf_counter() - c0)
        cpu.append(time.process_time() - p0)
        iters.append(sum(res.iterations))
        status.append(res.status)
        steps.append((res.homotopy_steps, len(res.iterations) - res.homotopy_steps))
        n_, e_, vn, ve = res.trajectory.sample(t + cfg.period_s)
        psi = math.atan2(float(ve), float(vn))
        own = VesselState(t + cfg.period_s, float(n_), float(e_), float(math.hypot(vn, ve)), psi, psi, 0.0)
    return np.array(secs), np.array(cpu), np.array(iters), status, build, np.array(steps, dtype=float)


def _row(label, secs, cpu, iters, status, build, steps) -> dict:
    ms, cms = 1e3 * secs, 1e3 * cpu
    solved = steps[:, 0] > 0
    return {**label, "median ms": float(np.median(ms)), "p99 ms": float(np.percentile(ms, 99)),
            "max ms": float(ms.max()), "mean ms": float(ms.mean()), "CPU median ms": float(np.median(cms)),
            "CPU p99 ms": float(np.percentile(cms, 99)), "IPOPT iterations / call (median)":
            float(np.median(iters)), "homotopy steps / call (mean)": float(steps[solved, 0].mean()) if solved.any()
            else 0.0, "Rule-8 re-solves / call (mean)": float(steps[solved, 1].mean()) if solved.any() else 0.0,
            "ok": f"{status.count('ok')}/{len(status)}", "build s": build}


def run(quick: bool) -> BenchResult:
    result = BenchResult(name="mid_level", title="Mid-level NLP: one run (5 homotopy steps + Rule 8) per call "
                                                 "(budget median 150 ms, p99 600 ms)")
    base = load_mid_level_config()
    base = dataclasses.replace(base, solver=dataclasses.replace(base.solver, timeout_s=60.0))
    envelope = envelope_of(load_vessel_model("config/vessels/sitl_boat.yaml"))
    calls = 6 if quick else 20
    fatrop = dataclasses.replace(base, solver=dataclasses.replace(base.solver, name="fatrop"))
    for n in (1, 3, 5, 10):
        out = _sequence(base, envelope, n, calls, seed=n)
        result.rows.append(_row({"moving": n, "static": 2, "options": "default"}, *out))
        out = _sequence(fatrop, envelope, n, calls, seed=n)  # the same NLP, per-stage order
        result.rows.append(_row({"moving": n, "static": 2, "options": "solver fatrop"}, *out))
    variants = {  # name: (MidLevelConfig changes, SolverOptions changes)
        "all 5 homotopy steps every call (warm_homotopy off, as Paper I)": ({"warm_homotopy": False}, {}),
        "Rule 8 decided on the whole plan (rule8_window_steps 0)": ({"rule8_window_steps": 0}, {}),
        "steps before the last capped at 40 iterations": ({}, {"max_iter_step": 40}),
        "warm_start (multipliers, mu_init 1e-4)": ({}, {"warm_start": True, "mu_init": 1e-4}),
        "linear solver spral": ({}, {"linear_solver": "spral"}),
        "tol 1e-4 (IPOPT default 1e-8, ours 1e-6)": ({}, {"tol": 1e-4}),
        "warm homotopy's clear check strict (homotopy_clear_h 0, as before)": ({"homotopy_clear_h": 0.0}, {}),
        "violating tail of the shifted plan turned clear (guess_tail_from_step 14)": ({"guess_tail_from_step": 14}, {}),
    }
    for name, (top, opts) in variants.items():
        cfg = dataclasses.replace(base, **top, solver=dataclasses.replace(base.solver, **opts))
        out = _sequence(cfg, envelope, 5, max(4, calls // 2), seed=5)
        result.rows.append(_row({"moving": 5, "static": 2, "options": name}, *out))
    result.notes.append(
        f"{calls} consecutive 60 s mid-level runs per default row ({max(4, calls // 2)} per option row), "
        "wall time of MidLevelLayer.step (interpreter + planner: all homotopy steps K_xi = 0.1, 1, 10, 100, inf, "
        "the last one with the Rule-8 decision's course-step bounds, and the re-solves when the check of the "
        "decision fails; 'Rule-8 re-solves' counts them). Slot buckets (2, 5, 10): 1 obstacle uses the 2-slot NLP. "
        "'solver fatrop' rows: the same sequence (seed) with solver.name fatrop, the same NLP in per-stage "
        "order (stagewise.py); its plans can part from IPOPT's after a different local optimum, so later "
        "calls of a row need not see the same inputs. "
        "Option rows change one option against the default (warm homotopy, no iteration cap before the last "
        "step, mumps, expand on, no warm-start multipliers, mu_init 1e-2, tol 1e-6, no NLP scaling). "
        "Homotopy steps: 5 (fewer when a step needed no slack: homotopy_exit_xi), or 1 when no moving obstacle "
        "is constrained or the shifted previous plan is clear "
        "and no label changed. CPU ms is the process CPU time of the call: on a shared, loaded "
        "machine it is the better figure of the work done (IPOPT runs single-threaded here).")
    return result
