"""Speed of the in-process lock-step driver (companion/scenario/runner.py): simulated seconds per CPU second.

Issue 15: at least 300x real time per core with the full stack on a three-vessel encounter, results
unchanged. Each case is one whole scenario run; the CPU time (one core: the run is single-threaded) is
split by component by timing the components' entry points on that run only:

* physics: ``Boat.step`` (100 Hz RK4, actuators, sea state); own-ship sensor noise: ``Boat.sense``;
* traffic: ``Traffic.advance_to``; sensors: the radar / AIS emitters and the core's sensor intake;
* tracker: the tracker's radar / AIS updates and its (or the truth's) tracks; COLREGs: the interpreter's update;
* high / mid / short: the layers' tasks; controller: the core's controller tick;
* driver + logging: the rest (the runner's loop, its logs and listeners, the scheduler, the set-up).

CPU time (``time.process_time``) and not wall time: the machine is shared, a loaded machine stretches
wall time but much less the CPU time of a single-threaded run. Figures are still "loaded".
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Callable, Iterator

from companion.bench import BenchResult

#: (label, scenario, overrides, report-only note). The short stack on Paper F sim. 1 and the full hybrid
#: stack (high + mid + short) on the three-vessel multi-encounter m06.
CASES = (
    ("short stack (BC-MPC), Paper F sim 1, 2 vessels", "paper-f-sim1-ho-cs", {}),
    ("full hybrid (high + mid + BC-MPC), m06, 3 vessels", "multi/m06-ho-gw-so", {"layers": "full"}),
)

COMPONENTS = ("physics", "own sensors", "traffic", "sensors", "tracker", "colregs", "high", "mid", "short",
              "controller")


class _Meter:
    """CPU seconds per component; nested timed calls are charged to the innermost component only."""

    def __init__(self):
        self.cpu_s = dict.fromkeys(COMPONENTS, 0.0)
        self._stack: list[list] = []

    def wrap(self, name: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            frame = [name, time.process_time(), 0.0]  # name, start, CPU time of timed calls inside
            self._stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                self._stack.pop()
                spent = time.process_time() - frame[1]
                self.cpu_s[name] += spent - frame[2]
                if self._stack:
                    self._stack[-1][2] += spent

        return timed


@contextlib.contextmanager
def _patched(meter: _Meter) -> Iterator[None]:
    """Time the simulator's classes (made inside ``run``) for the duration of one run."""
    from companion.core import AutonomyCore
    from sitl.ais_emitter import AisEmitter
    from sitl.boat import Boat
    from sitl.radar_emitter import RadarEmitter
    from sitl.traffic import Traffic

    targets = [(Boat, "step", "physics"), (Boat, "sense", "own sensors"), (Traffic, "advance_to", "traffic"),
               (RadarEmitter, "scan", "sensors"), (AisEmitter, "step", "sensors"),
               (AutonomyCore, "high_level_task", "high"), (AutonomyCore, "mid_level_task", "mid"),
               (AutonomyCore, "short_term_task", "short")]
    saved = [(cls, attr, getattr(cls, attr)) for cls, attr, _ in targets]
    try:
        for cls, attr, name in targets:
            setattr(cls, attr, meter.wrap(name, getattr(cls, attr)))
        yield
    finally:
        for cls, attr, fn in saved:
            setattr(cls, attr, fn)


def _instrument(meter: _Meter) -> Callable:
    def prepare(core) -> None:
        core.command = meter.wrap("controller", core.command)
        core.colregs.update = meter.wrap("colregs", core.colregs.update)
        core.intake.drain = meter.wrap("sensors", core.intake.drain)
        for method in ("tracks", "update_radar", "update_ais"):
            setattr(core.tracker, method, meter.wrap("tracker", getattr(core.tracker, method)))
        if core.truth_tracks is not None:
            core.truth_tracks = meter.wrap("tracker", core.truth_tracks)

    return prepare


def measure(name: str, overrides: dict, duration_s: float | None = None,
            keep: Callable | None = None) -> dict[str, object]:
    """One instrumented run of the shipped scenario ``name``: CPU split, sim s per CPU s, wall s
    (``keep(log)``: also hand the run's log to the caller)."""
    from companion.scenario.cli import scenario_path
    from companion.scenario.format import load_scenario, with_overrides
    from companion.scenario.runner import run

    sc = with_overrides(load_scenario(scenario_path(name)), **overrides)
    if duration_s is not None:
        sc = dataclasses.replace(sc, duration_s=duration_s)
    meter = _Meter()
    load0 = os.getloadavg()[0]
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with _patched(meter):
        log = run(sc, progress=False, prepare=_instrument(meter))
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    sim_s = float(log.times_s[-1])
    if keep is not None:
        keep(log)
    split = dict(meter.cpu_s)
    split["driver + logging"] = cpu - sum(split.values())
    return {"sim_s": sim_s, "cpu_s": cpu, "wall_s": wall, "split_cpu_s": split, "load": load0,
            "mid_runs": len(log.mid), "plans": len(log.plans)}


def rows_of(label: str, m: dict) -> dict[str, object]:
    cpu = m["cpu_s"]
    row: dict[str, object] = {"case": label, "sim s": m["sim_s"], "CPU s": cpu,
                              "sim s / CPU s": m["sim_s"] / cpu, "sim s / wall s": m["sim_s"] / m["wall_s"],
                              "load avg": m["load"]}
    for k, v in m["split_cpu_s"].items():
        row[f"{k} %"] = 100.0 * v / cpu
    return row


def run(quick: bool) -> BenchResult:
    rows = []
    for label, name, overrides in CASES:
        m = measure(name, overrides, duration_s=120.0 if quick else None)
        rows.append(rows_of(label, m))
        excl = m["cpu_s"] - m["split_cpu_s"]["high"] - m["split_cpu_s"]["mid"]
        if m["split_cpu_s"]["high"] or m["split_cpu_s"]["mid"]:
            rows.append({"case": f"{label}: without the high and mid solves", "sim s": m["sim_s"], "CPU s": excl,
                         "sim s / CPU s": m["sim_s"] / excl})
    return BenchResult(
        name="lockstep",
        title="Lock-step driver speed: simulated seconds per CPU second (one core), split by component",
        rows=rows,
        notes=["One whole run per case (CPU time of this process; the run is single-threaded). "
               "The split is the CPU time inside each component's entry points (see the module docstring); "
               "'driver + logging' is the rest, set-up included. Target (issue 15): >= 300 sim s per CPU s.",
               "Timing figures on a shared machine are 'loaded' (load average in the table): compare ratios "
               "measured in the same conditions (bench/lockstep.md)."],
    )
