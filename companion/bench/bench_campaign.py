"""Campaign throughput: the same small campaign on the process pool and on a Dask LocalCluster, each with 1
and 2 workers (in the order pool x1, Dask x1, pool x2, Dask x2, so the rows compared are close in time on a
shared machine; the load average is recorded per row); the scaling, and the executor's overhead per task.

Overhead per task = (wall x workers - sum of the runs' own wall times) / runs: start-up of the workers, the
dispatch, the result's way back and the store, spread over the runs. The dispatch alone is measured with a
no-op task (ms per task once the workers are up). Identical outcomes across the executors are checked.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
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
                                                    "overtaken"], "count": 3, "seed": 4}],
}


def _noop(x: int) -> int:
    return x


def _import_driver() -> None:
    import companion.campaign.worker  # noqa: F401 - the lock-step driver, as a run imports it
    import companion.scenario.runner  # noqa: F401


def _warm_pool(workers: int) -> None:
    """Start the pool's fork server (it preloads the lock-step driver; it stays up for this process)."""
    from companion.campaign import executors

    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(executors.PRELOAD)
    with ProcessPoolExecutor(workers, mp_context=ctx) as ex:
        list(ex.map(_noop, range(workers)))


def _noop_ms(executor: str, n: int, workers: int = 2) -> float:
    """Dispatch overhead of a no-op task with the workers up (ms per task)."""
    if executor == "pool":
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("forkserver")) as ex:
            list(ex.map(_noop, range(4)))
            t0 = time.perf_counter()
            list(ex.map(_noop, range(n)))
            return (time.perf_counter() - t0) / n * 1e3
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as client:
        client.gather(client.map(_noop, range(4), pure=False))
        t0 = time.perf_counter()
        client.gather(client.map(_noop, range(n), pure=False))
        return (time.perf_counter() - t0) / n * 1e3


def run(quick: bool) -> BenchResult:
    from companion.campaign.executors import _single_thread_env, run_tasks
    from companion.campaign.plan import plan
    from companion.campaign.spec import load_campaign
    from companion.campaign.store import Store

    _single_thread_env()  # before any worker starts (the fork server and the LocalClusters inherit it)
    spec_data = dict(BENCH_CAMPAIGN)
    if quick:
        spec_data["generators"] = [{**spec_data["generators"][0], "count": 1}]
    rows, outcomes = [], []
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        camp = Path(tmp) / "bench.yaml"
        camp.write_text(yaml.safe_dump(spec_data))
        spec = load_campaign(camp)
        base = None
        for label, workers, dask in (("pool", 1, None), ("dask LocalCluster", 1, "local"), ("pool", 2, None),
                                     ("dask LocalCluster", 2, "local")):
            d = Path(tmp) / f"{label.split()[0]}-{workers}"
            tasks, _ = plan(spec, d)
            load0 = os.getloadavg()[0]
            with contextlib.ExitStack() as stack:
                # the workers started and the lock-step driver imported in each before the clock starts: the
                # rows compare the executors at work; the start-up is its own column
                t0 = time.perf_counter()
                if dask:
                    from distributed import Client, LocalCluster

                    cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1,
                                                               processes=True, dashboard_address=None))
                    with Client(cluster) as client:
                        client.run(_import_driver)
                    target = cluster.scheduler_address
                else:
                    _warm_pool(workers)
                    target = None
                startup = time.perf_counter() - t0
                store = stack.enter_context(Store(d / "c.sqlite"))
                store.add_tasks(tasks)
                t0 = time.perf_counter()
                summary = run_tasks(tasks, store, workers=workers, dask=target, progress=False)
                wall = time.perf_counter() - t0
                got = store.rows()
            inside = sum(r["timing"]["wall_s"] for r in got if r["timing"])
            cpu = sum(r["timing"].get("cpu_s", 0.0) for r in got if r["timing"])
            outcomes.append({r["key"]: r["outcome"] for r in got})
            rate = summary.ran / wall * 60.0
            base = base or rate
            rows.append({"executor": label, "workers": workers, "runs": summary.ran, "start-up s": startup,
                         "wall s": wall, "runs/min": rate, "scaling vs pool x1": rate / base,
                         "mean run wall s (inside worker)": inside / max(summary.ran, 1),
                         "mean run CPU s": cpu / max(summary.ran, 1),
                         "runs' share of worker time": inside / max(wall * workers, 1e-9),
                         "overhead s per task": (wall * workers - inside) / max(summary.ran, 1),
                         "load avg start / end": f"{load0:.1f} / {os.getloadavg()[0]:.1f}"})
        n = 50 if quick else 200
        dispatch = {(ex, w): _noop_ms(ex, n, w) for ex in ("pool", "dask") for w in (1, 2)}
    same = all(o == outcomes[0] for o in outcomes[1:])
    return BenchResult(
        name="campaign",
        title="Campaign throughput: process pool and Dask LocalCluster, x1 and x2 (the same runs)",
        rows=rows,
        notes=[f"{rows[0]['runs']} runs of about 35 s simulated each (radar noise, BC-MPC, short-term layer); "
               "the workers are started and have imported the lock-step driver before each row's clock starts "
               "(start-up column: the pool's fork server is started once per process, in the first pool row); "
               "overhead per task = (wall x workers - the runs' own wall time) / runs.",
               "Dispatch of a no-op task with the workers up, ms per task (" + str(n) + " tasks): "
               + ", ".join(f"{ex} x{w} {ms:.2f}" for (ex, w), ms in dispatch.items()) + ".",
               f"Outcomes identical across the four executors: {'yes' if same else 'NO'}.",
               "Wall times on a shared 2-core machine are loaded figures: compare the rows of one report only."],
    )
