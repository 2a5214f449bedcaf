"""Stopping a pool campaign (`companion campaign run`, a real subprocess) with SIGTERM, SIGINT or even SIGKILL
sent to the campaign process alone: no process it started (fork server, workers) survives it; SIGTERM and
SIGINT end it with 128 + the signal and a message saying how to resume; the store holds only whole runs,
right ones, and the resumed campaign completes to the same outcomes as an uninterrupted one."""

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
from companion.campaign.spec import load_campaign
from companion.campaign.store import Store

#: 3 short runs (3 encounters, BC-MPC, radar noise) on 2 workers: a stop after the first finds 2 in flight
SPEC = {
    "name": "stop",
    "sensors": "radar-raw",
    "encounter": {"range_m": 500, "max_time_to_cpa_s": 40, "after_cpa_s": 20},
    "configurations": [{"name": "bcmpc", "layer": "bcmpc"}],
    "generators": [{"kind": "single", "bearing_deg": [0, 30, 60], "course_deg": [180, 270], "speed_mps": [4]}],
    "variations": {"radar_noise_m": [10.0]},
    "seeds": {"first": 3, "count": 1},
}


def _proc_stat(pid: int) -> tuple[int, str, int] | None:
    """(parent pid, state, start time in clock ticks) of a process from /proc, None if it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()
    return int(fields[1]), fields[0], int(fields[19])


def _descendants(root: int) -> set[tuple[int, int]]:
    """(pid, start time) of every process below ``root`` (children of children too: the fork server's
    workers), read from /proc."""
    parent_of = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (st := _proc_stat(int(entry))) is not None:
            parent_of[int(entry)] = (st[0], st[2])
    out, frontier = set(), {root}
    while frontier:
        kids = {pid for pid, (ppid, _) in parent_of.items() if ppid in frontier}
        out |= {(pid, parent_of[pid][1]) for pid in kids}
        frontier = kids
    return out


def _alive(procs: set[tuple[int, int]]) -> set[tuple[int, int]]:
    """The processes among ``procs`` still running (the same pid and start time, not a zombie)."""
    return {(pid, t0) for pid, t0 in procs if (st := _proc_stat(pid)) is not None and st[2] == t0 and st[1] != "Z"}


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("stop") / "stop.yaml"
    p.write_text(yaml.safe_dump(SPEC))
    return p


@pytest.fixture(scope="module")
def uninterrupted(campaign_file, tmp_path_factory):
    d = tmp_path_factory.mktemp("whole")
    tasks, _ = plan(load_campaign(campaign_file), d)
    assert len(tasks) == 3
    with Store(d / "c.sqlite") as s:
        s.add_tasks(tasks)
        assert run_tasks(tasks, s, workers=2, progress=False).failed == 0
        return {r["key"]: r["outcome"] for r in s.rows()}


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree from /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL], ids=lambda s: s.name)
def test_a_stopped_pool_campaign_leaves_no_process_and_resumes(sig, campaign_file, uninterrupted, tmp_path):
    store = tmp_path / "c.sqlite"
    cmd = [sys.executable, "-m", "companion.cli", "campaign", "run", str(campaign_file), "--store", str(store),
           "--workers", "2", "--no-report", "--no-progress"]
    # SIGINT as a terminal's Ctrl-C would deliver it (a shell's background job would inherit it ignored)
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    seen: set[tuple[int, int]] = set()
    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and proc.poll() is None:
            seen |= _descendants(proc.pid)
            if store.exists():
                with Store(store) as s:
                    if s.done_keys():
                        break
            time.sleep(0.1)
        seen |= _descendants(proc.pid)
        assert proc.poll() is None, "the campaign ended before it could be stopped"
        assert len(_alive(seen)) >= 2, f"expected the fork server and workers running, saw {seen}"
        os.kill(proc.pid, sig)  # the campaign process alone, as `kill PID` or a batch system does
        _, err = proc.communicate(timeout=60)
        survivors = _alive(seen)
        deadline = time.monotonic() + 15  # the fork server and the workers go as their parents do
        while survivors and time.monotonic() < deadline:
            time.sleep(0.2)
            survivors = _alive(seen)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert not survivors, f"processes left running after {sig.name}: {sorted(survivors)}"
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        assert proc.returncode == 128 + sig, err
        assert f"stopped by {sig.name}" in err and "Run the same command to resume" in err, err

    with Store(store) as s:
        stored = {r["key"]: r["outcome"] for r in s.rows()}
    if sig != signal.SIGKILL:  # the operator is told how many runs the store holds, and it is true
        assert f"{len(stored)} of 3 in {store}" in err, (len(stored), err)
    assert len(stored) < 3, "the stop came after the whole campaign"  # the runs in flight were not stored
    assert all(stored[k] == uninterrupted[k] for k in stored)  # every stored run whole and right
    if sig == signal.SIGINT:
        return  # the same clean-up path as SIGTERM; the resume is checked there (and after a SIGKILL)
    tasks, _ = plan(load_campaign(campaign_file), tmp_path)
    with Store(store) as s:  # resumed (in this process: the executor is the same)
        resumed = run_tasks(tasks, s, workers=2, progress=False)
        assert resumed.skipped == len(stored) and resumed.ran == 3 - len(stored)
        assert {r["key"]: r["outcome"] for r in s.rows()} == uninterrupted
