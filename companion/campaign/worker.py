"""One campaign run, as a process-pool or Dask worker executes it: the scenario file through the lock-step
driver (companion.scenario.runner.run, exactly what ``companion scenario run`` does), its metrics split into
the deterministic outcome and the compute times."""

from __future__ import annotations

import os
import socket
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from companion.campaign.store import Task
from companion.planning.high_level.cache import PlanCache

#: high-level plans kept in this worker process from run to run, keyed by everything the planner reads (the
#: mission, chart, vessel model, configuration, start state, current): a campaign's generated cases share the
#: own ship's start, mission and seed, so a worker solves the high level's OCP once per campaign and not once
#: per run, and every run gets the plan a solve of its own inputs gives (bit for bit: the same object)
PLANS = PlanCache(max_plans=16)

#: metrics keys that are outcomes of the run (deterministic for a file, configuration and seed)
OUTCOME_KEYS = ("scenario", "layer", "sensors", "seed", "duration_s", "collision", "vessels", "min_distance_m",
                "static_min_distance_m", "path_deviation", "plan_iterations", "plan_switches", "course_reversals",
                "all_candidates_in_collision_iterations", "operator_messages", "mission_refused", "colregs_score",
                "track_course_error_deg")


def outcome_of(m: dict[str, Any], log) -> dict[str, Any]:
    """The deterministic part of a run's metrics (companion.scenario.report.metrics) plus the mid level's
    runs and failures."""
    out = {k: m.get(k) for k in OUTCOME_KEYS}
    out["mid_runs"] = len(log.mid)
    out["mid_failures"] = sum(1 for r in log.mid if r.result.status != "ok")
    return out


def _ms(xs) -> list[float]:
    return [round(float(x) * 1e3, 3) for x in xs]


def timing_of(log) -> dict[str, Any]:
    """Compute times per layer (ms): every short-term and mid-level iteration, the controller summarised."""
    ctrl = np.asarray(log.controller_s) * 1e3
    return {
        "wall_s": round(float(log.wall_s), 3),
        "short_term_ms": _ms(p.compute_s for p in log.plans),
        "mid_level_ms": _ms(r.compute_s for r in log.mid),
        "controller_ms": ({"mean": float(ctrl.mean()), "p95": float(np.percentile(ctrl, 95)),
                           "max": float(ctrl.max())} if ctrl.size else None),
        "tasks_ms": {name: {"mean": st.mean_ms, "max": st.max_ms} for name, st in log.task_stats.items()},
    }


def _local_file(path: str, text: str, tmp: Path, name: str) -> Path:
    """``path`` if it holds ``text`` (the same disk), else a copy in ``tmp`` (a remote worker)."""
    p = Path(path)
    try:
        if p.is_file() and p.read_text(encoding="utf-8") == text:
            return p
    except OSError:
        pass
    q = tmp / name
    q.write_text(text, encoding="utf-8")
    return q


def execute(task: Task) -> dict[str, Any]:
    """Run one task; never raises for a failing run (the error text is the result, the campaign goes on)."""
    from companion.scenario.format import load_scenario, with_overrides
    from companion.scenario.report import metrics
    from companion.scenario.runner import run

    worker = f"{socket.gethostname()}:{os.getpid()}"
    cfg = task.config
    try:
        with tempfile.TemporaryDirectory(prefix="campaign-") as tmp:
            path = _local_file(task.scenario_file, task.scenario_text, Path(tmp), Path(task.scenario_file).name)
            bcmpc = (_local_file(cfg["bcmpc_config"], task.bcmpc_text, Path(tmp), "bcmpc.yaml")
                     if cfg.get("bcmpc_config") else None)
            sc = with_overrides(load_scenario(path), seed=task.seed, layer=cfg["layer"], layers=cfg["layers"],
                                sensors=cfg.get("sensors"))
            cpu0 = time.process_time()
            log = run(sc, progress=False, bcmpc_file=bcmpc, plan_cache=PLANS)
            cpu_s = time.process_time() - cpu0
            m = metrics(log)
            timing = {**timing_of(log), "cpu_s": round(cpu_s, 3)}  # CPU of the run: load-independent-ish
            return {"key": task.key, "outcome": outcome_of(m, log), "timing": timing, "error": None, "worker": worker}
    except Exception as exc:  # the run failed: say so in the store, keep the campaign going
        tb = traceback.format_exc(limit=6)
        return {"key": task.key, "outcome": None, "timing": None, "error": f"{type(exc).__name__}: {exc}\n{tb}",
                "worker": worker}
