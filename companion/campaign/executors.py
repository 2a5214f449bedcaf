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
from companion.campaign.stopping import exit_with, signals_held, stop_on_signals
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


def _init_worker(campaign_pid: int) -> None:
    """Workers leave Ctrl-C to the parent, which stops them (a worker would else report it as a result), and
    end when the campaign process has ended, however it ended: none outlives the campaign."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    exit_with(campaign_pid)


def _stop_workers(ex: ProcessPoolExecutor, grace_s: float = 5.0) -> None:
    """Terminate the pool's worker processes (the runs in flight are lost, not stored) and wait for them;
    SIGKILL for any still there after ``grace_s``."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    deadline = time.monotonic() + grace_s
    for proc in procs:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join(1.0)


#: modules the pool's fork server imports once, so every worker forks with the lock-step driver loaded
PRELOAD = ["companion.campaign.worker", "companion.scenario.runner", "companion.scenario.report"]


def _pool(tasks: list[Task], workers: int, in_flight: int) -> Iterator[dict]:
    """Process pool with at most ``in_flight`` tasks submitted, so an interrupt leaves little queued work
    behind. Workers fork from a fork server that imported the lock-step driver once (the parent's sys.path,
    so the same code; no threads of the parent are forked)."""
    _single_thread_env()
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(os.getpid(),)) as ex:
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
        except BaseException:  # a stop signal, a closed generator: stop the runs in flight (they are not stored)
            for f in running:
                f.cancel()
            _stop_workers(ex)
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
    futures = []
    try:
        futures = [client.submit(execute, t, key=f"campaign-run-{t.key}", pure=False) for t in tasks]
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    finally:  # stopped part way: the scheduler drops the runs not finished (a run in flight ends on its worker)
        pending = [f for f in futures if not f.done()]
        if pending:
            client.cancel(pending)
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
    # SIGTERM / SIGINT raise CampaignStopped here: the stream's clean-up stops the workers, the store keeps
    # every run committed so far (a write is never cut by a signal), the caller says so and exits
    with stop_on_signals():
        try:
            for res in stream:
                with signals_held():
                    store.put(res)
                ran += 1
                failed += res.get("error") is not None
                bar.update(error=res.get("error") is not None)
                if on_result is not None:
                    on_result(res)
        finally:
            stream.close()  # at once, not when the traceback lets the generator go: its workers stop now
            bar.close()
    return ExecutionSummary("dask" if dask else "pool", workers, ran, failed, skipped, time.perf_counter() - t0)
