"""Campaign throughput: the same small campaign on the process pool with 1 and 2 workers and on a Dask
LocalCluster with 2 workers; the scaling, and the executor's overhead per task.

Overhead per task = (wall x workers - sum of the runs' own wall times) / runs: start-up of the workers, the
dispatch, the result's way back and the store, spread over the runs. The dispatch alone is measured with a
no-op task (ms per task once the workers are up). Identical outcomes across the executors are checked.
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import yaml

from companion.bench import BenchResult

#: short encounters (about 35 s simulated each) with radar noise, BC-MPC: the campaign machinery's cost shows
BENCH_CAMPAIGN = {
    "name": "bench",
    "sensors": "radar-raw",
    "encounter": {"range_m": 400, "max_time_to_cpa_s": 30, "after_cpa_s": 5},
    "configurations": [{"name": "bcmpc", "layer": "bcmpc"}],
    "generators": [{"kind": "encounters", "types": ["head-on", "crossing-give-way", "crossing-stand-on",
                                                    "overtaken"], "count": 2, "seed": 4}],
}


def _noop(x: int) -> int:
    return x


def _noop_ms(executor: str, n: int) -> float:
    """Dispatch overhead of a no-op task with the workers up (ms per task, 2 workers)."""
    if executor == "pool":
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("forkserver")) as ex:
            list(ex.map(_noop, range(4)))
            t0 = time.perf_counter()
            list(ex.map(_noop, range(n)))
            return (time.perf_counter() - t0) / n * 1e3
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as client:
        client.gather(client.map(_noop, range(4), pure=False))
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(n), pure=False))
        return (time.perf_counter() - t0) / n * 1e3


def run(quick: bool) -> BenchResult:
    from companion.campaign.executors import run_tasks
    from companion.campaign.plan import plan
    from companion.campaign.spec import load_campaign
    from companion.campaign.store import Store

    spec_data = dict(BENCH_CAMPAIGN)
    if quick:
        spec_data["generators"] = [{**spec_data["generators"][0], "count": 1}]
    rows, outcomes = [], []
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        camp = Path(tmp) / "bench.yaml"
        camp.write_text(yaml.safe_dump(spec_data))
        spec = load_campaign(camp)
        base = None
        for label, workers, dask in (("pool", 1, None), ("pool", 2, None), ("dask LocalCluster", 2, "local")):
            d = Path(tmp) / f"{label.split()[0]}-{workers}"
            tasks, _ = plan(spec, d)
            with Store(d / "c.sqlite") as store:
                store.add_tasks(tasks)
                t0 = time.perf_counter()
                summary = run_tasks(tasks, store, workers=workers, dask=dask, progress=False)
                wall = time.perf_counter() - t0
                got = store.rows()
            inside = sum(r["timing"]["wall_s"] for r in got if r["timing"])
            outcomes.append({r["key"]: r["outcome"] for r in got})
            rate = summary.ran / wall * 60.0
            base = base or rate
            rows.append({"executor": label, "workers": workers, "runs": summary.ran, "wall s": wall,
                         "runs/min": rate, "scaling vs pool x1": rate / base,
                         "mean run wall s (inside worker)": inside / max(summary.ran, 1),
                         "overhead s per task": (wall * workers - inside) / max(summary.ran, 1)})
        n = 50 if quick else 200
        dispatch = {"pool": _noop_ms("pool", n), "dask": _noop_ms("dask", n)}
    same = all(o == outcomes[0] for o in outcomes[1:])
    return BenchResult(
        name="campaign",
        title="Campaign throughput: process pool x1, x2 and Dask LocalCluster x2 (the same runs)",
        rows=rows,
        notes=[f"{rows[0]['runs']} runs of about 35 s simulated each (radar noise, BC-MPC, short-term layer); "
               "overhead per task includes starting the workers (they import the lock-step driver once).",
               f"Dispatch of a no-op task with the workers up: process pool {dispatch['pool']:.2f} ms, Dask "
               f"{dispatch['dask']:.2f} ms per task ({n} tasks, 2 workers).",
               f"Outcomes identical across the three executors: {'yes' if same else 'NO'}.",
               "Wall times on a shared 2-core machine are loaded figures: compare the rows of one report only."],
    )
