"""Where the runs execute: a local process pool (one scenario per process, all cores by default) or a Dask
distributed cluster (``--dask ADDRESS``, or ``local`` for a LocalCluster on this machine). Results stream into
the store as they finish, whatever the order; an interrupted campaign keeps every stored run."""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass

from companion.campaign.progress import Progress
from companion.campaign.store import Store, Task
from companion.campaign.worker import execute


@dataclass
class ExecutionSummary:
    executor: str
    workers: int
    ran: int
    failed: int
    skipped: int  # already in the store
    wall_s: float


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def _single_thread_env() -> None:
    # one scenario per process: BLAS/OpenMP threads would fight over the same cores
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops them (a worker would else report it as a result)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool(tasks: list[Task], workers: int, in_flight: int) -> Iterator[dict]:
    """Process pool with at most ``in_flight`` tasks submitted, so an interrupt leaves little queued work
    behind. Workers fork from a fork server that imported the lock-step driver once (the parent's sys.path,
    so the same code; no threads of the parent are forked)."""
    _single_thread_env()
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["companion.campaign.worker", "companion.scenario.runner", "companion.scenario.report"])
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint) as ex:
        todo = iter(tasks)
        running = set()
        try:
            while True:
                while len(running) < in_flight:
                    t = next(todo, None)
                    if t is None:
                        break
                    running.add(ex.submit(execute, t))
                if not running:
                    return
                finished, running = wait(running, return_when=FIRST_COMPLETED)
                for f in finished:
                    yield f.result()
        except BaseException:  # Ctrl-C, a closed generator: stop the runs in flight (they are not stored)
            for f in running:
                f.cancel()
            for proc in list(getattr(ex, "_processes", {}).values()):
                proc.terminate()
            ex.shutdown(wait=False, cancel_futures=True)
            raise


def _dask(tasks: list[Task], address: str, workers: int) -> Iterator[dict]:
    """Dask distributed: ``address`` of a running scheduler, or ``local`` for a LocalCluster of ``workers``
    single-threaded worker processes."""
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if address == "local":
        _single_thread_env()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(address)
    try:
        futures = [client.submit(execute, t, key=f"campaign-run-{t.key}", pure=False) for t in tasks]
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _case_hash(t: Task) -> str:
    return hashlib.sha256(t.scenario_text.encode()).hexdigest()


def run_tasks(tasks: list[Task], store: Store, *, workers: int | None = None, dask: str | None = None,
              progress: bool = True, limit: int | None = None,
              on_result: Callable[[dict], None] | None = None) -> ExecutionSummary:
    """Run every task whose key is not in ``store`` yet (at most ``limit``), storing each result on arrival."""
    workers = workers or default_workers()
    done = store.done_keys()
    # in the order of a hash of the case, then the configuration: a campaign stopped part way has run an
    # unbiased sample of its cases, each under every configuration (paired comparisons)
    pending = sorted((t for t in tasks if t.key not in done), key=lambda t: (_case_hash(t), t.config["name"], t.seed))
    skipped = len(tasks) - len(pending)
    if limit is not None:
        pending = pending[:limit]
    bar = Progress(len(tasks), done=skipped, enabled=progress,
                   label=f"campaign ({'dask ' + dask if dask else 'pool'}, {workers} workers)")
    t0 = time.perf_counter()
    ran = failed = 0
    stream = _dask(pending, dask, workers) if dask else _pool(pending, workers, in_flight=2 * workers)
    try:
        for res in stream:
            store.put(res)
            ran += 1
            failed += res.get("error") is not None
            bar.update(error=res.get("error") is not None)
            if on_result is not None:
                on_result(res)
    finally:
        bar.close()
    return ExecutionSummary("dask" if dask else "pool", workers, ran, failed, skipped, time.perf_counter() - t0)
