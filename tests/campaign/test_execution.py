"""A tiny campaign (2 very short encounters x BC-MPC and DW, radar noise) on the process pool and on a Dask
LocalCluster: identical stored outcomes; killed half way and resumed: the same table; the worst case rerun
alone with `companion scenario run` reproduces its numbers."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from companion.campaign.executors import run_tasks
from companion.campaign.plan import plan
from companion.campaign.report import compare, outcome_tables, severity_key
from companion.campaign.spec import load_campaign
from companion.campaign.store import Store
from companion.cli import main as companion_main

TINY = {
    "name": "tiny",
    "sensors": "radar-raw",
    "encounter": {"range_m": 300, "max_time_to_cpa_s": 25, "after_cpa_s": 5},
    "configurations": [{"name": "bcmpc", "layer": "bcmpc"}, {"name": "dw", "layer": "dw"}],
    "generators": [{"kind": "single", "bearing_deg": [0, 45], "course_deg": [180, 270], "speed_mps": [4]}],
    "variations": {"radar_noise_m": [10.0]},
    "seeds": {"first": 3, "count": 1},
}


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("camp") / "tiny.yaml"
    p.write_text(yaml.safe_dump(TINY))
    return p


def _tasks(campaign_file, store_dir):
    tasks, _ = plan(load_campaign(campaign_file), store_dir)
    return tasks


def _outcomes(store_path):
    with Store(store_path) as s:
        return {r["key"]: r["outcome"] for r in s.rows()}, s.rows()


@pytest.fixture(scope="module")
def pool_store(campaign_file, tmp_path_factory):
    d = tmp_path_factory.mktemp("pool")
    tasks = _tasks(campaign_file, d)
    assert len(tasks) == 4
    with Store(d / "c.sqlite") as s:
        s.add_tasks(tasks)
        summary = run_tasks(tasks, s, workers=2, progress=False)
    assert summary.ran == 4 and summary.failed == 0
    return d / "c.sqlite"


def test_the_pool_stores_every_run_with_its_outcome(pool_store):
    outcomes, rows = _outcomes(pool_store)
    assert len(outcomes) == 4 and all(o is not None for o in outcomes.values())
    assert {r["config"] for r in rows} == {"bcmpc", "dw"}
    for r in rows:
        assert r["outcome"]["layer"] == r["config"] and r["outcome"]["sensors"] == "radar-raw"
        assert r["outcome"]["seed"] == 3 and r["outcome"]["min_distance_m"] > 0


def test_dask_local_cluster_gives_identical_outcomes_and_resumes(pool_store, campaign_file, tmp_path):
    from distributed import LocalCluster

    tasks = _tasks(campaign_file, tmp_path)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Store(tmp_path / "d.sqlite") as s:
        s.add_tasks(tasks)  # through the scheduler's address, as with a remote cluster
        first = run_tasks(tasks, s, workers=2, dask=cluster.scheduler_address, progress=False, limit=2)
        assert first.ran == 2 and len(s.done_keys()) == 2  # stopped half way
        second = run_tasks(tasks, s, workers=2, dask=cluster.scheduler_address, progress=False)
        assert second.ran == 2 and second.skipped == 2
    pool, pool_rows = _outcomes(pool_store)
    dask, dask_rows = _outcomes(tmp_path / "d.sqlite")
    assert dask == pool  # bit-identical metrics, keyed by the same stable hashes
    assert outcome_tables(dask_rows, root=tmp_path) == outcome_tables(pool_rows, root=pool_store.parent)


def test_a_campaign_killed_half_way_resumes_to_the_same_table(pool_store, campaign_file, tmp_path):
    store = tmp_path / "k.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "companion.cli", "campaign", "run", str(campaign_file), "--store",
                             str(store), "--workers", "1", "--no-report", "--no-progress"],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if store.exists():
                with Store(store) as s:
                    if s.done_keys():
                        break
            time.sleep(0.2)
        os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its worker, mid-run
    finally:
        proc.wait()
    with Store(store) as s:
        interrupted = len(s.done_keys())
        assert interrupted in (1, 2, 3), f"killed half way: {interrupted} of 4 runs stored"  # a precondition of the resume
        tasks = _tasks(campaign_file, tmp_path)
        s.add_tasks(tasks)
        resumed = run_tasks(tasks, s, workers=1, progress=False)
    assert resumed.skipped == interrupted and resumed.ran == 4 - interrupted
    resumed_out, rows = _outcomes(store)
    pool, pool_rows = _outcomes(pool_store)
    assert resumed_out == pool
    assert outcome_tables(rows, root=tmp_path) == outcome_tables(pool_rows, root=pool_store.parent)


def test_the_worst_run_rerun_alone_reproduces_its_numbers(pool_store, tmp_path):
    _, rows = _outcomes(pool_store)
    worst = sorted(rows, key=severity_key)[0]
    c = worst["config_json"]
    assert companion_main(["scenario", "run", worst["scenario_file"], "--seed", str(worst["seed"]), "--layer",
                           c["layer"], "--layers", c["layers"], "--no-plot", "--out", str(tmp_path)]) == 0
    import json

    rerun = json.loads(next(Path(tmp_path).glob("*.json")).read_text())
    assert compare(worst["outcome"], rerun)
    assert rerun["min_distance_m"] == worst["outcome"]["min_distance_m"]


def _dask_cli(*args, cwd, log):
    """A ``dask`` command line (scheduler or worker) as its own process group, with this checkout first on the
    path (a remote worker needs the package installed; here it is this tree)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path.cwd()), os.environ.get("PYTHONPATH", "")]),
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "dask", *args], cwd=cwd, env=env, start_new_session=True,
                            stdout=log, stderr=subprocess.STDOUT)


def test_a_remote_dask_scheduler_over_tcp_gives_the_pool_table(pool_store, campaign_file, tmp_path):
    """A real `dask scheduler` and `dask worker` (subprocesses on localhost, tcp), the campaign through
    `companion campaign run --dask tcp://127.0.0.1:PORT`: the same outcomes and table as the process pool."""
    import json

    from distributed import Client

    sched_file = tmp_path / "scheduler.json"
    procs = []
    with open(tmp_path / "dask.log", "w") as log:
        try:
            procs.append(_dask_cli("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                   "--scheduler-file", str(sched_file), cwd=tmp_path, log=log))
            deadline = time.monotonic() + 120
            while not sched_file.exists() and time.monotonic() < deadline and procs[0].poll() is None:
                time.sleep(0.2)
            assert sched_file.exists(), (tmp_path / "dask.log").read_text()
            address = json.loads(sched_file.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:")
            procs.append(_dask_cli("worker", address, "--nthreads", "1", "--nworkers", "1", "--no-nanny",
                                   "--no-dashboard", "--local-directory", str(tmp_path / "w"), cwd=tmp_path,
                                   log=log))
            with Client(address, timeout=60) as client:
                client.wait_for_workers(1, timeout=120)
            store = tmp_path / "r.sqlite"
            assert companion_main(["campaign", "run", str(campaign_file), "--dask", address, "--store", str(store),
                                   "--no-progress", "--no-report"]) == 0
        finally:
            for p in reversed(procs):
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGTERM)
            for p in procs:
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
    remote, remote_rows = _outcomes(store)
    pool, pool_rows = _outcomes(pool_store)
    assert remote == pool
    assert outcome_tables(remote_rows, root=tmp_path) == outcome_tables(pool_rows, root=pool_store.parent)
