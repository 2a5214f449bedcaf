"""COLREGs interpreter speed: one ``ColregsInterpreter.update`` over N tracks vs the 1 ms budget (DESIGN.md).

Targets are scattered around own ship (range 300 m - 8 km, random courses and speeds, a third on
collision courses so the machines really change state); tracks are prepared beforehand, so only
the interpreter is timed. "mean / period" is the mean time over the 1 ms budget.
"""

from __future__ import annotations

import numpy as np

from companion.bench import BenchResult, summarize
from companion.colregs import ColregsInterpreter
from companion.colregs.encounters import Mover, on_collision_course

BUDGET_S = 1e-3
SCAN_S = 2.4


def _scene(n: int, rng: np.random.Generator) -> tuple[Mover, list[Mover]]:
    own = Mover(0.0, 0.0, 0.0, 10.0)
    targets = []
    for i in range(n):
        if i % 3 == 0:
            targets.append(on_collision_course(own, float(rng.uniform(-180, 180)), float(rng.uniform(2, 15)),
                                               float(rng.uniform(100, 500)), float(rng.uniform(-500, 500))))
        else:
            r, b = rng.uniform(300, 8000), rng.uniform(-np.pi, np.pi)
            targets.append(Mover(r * np.cos(b), r * np.sin(b), float(rng.uniform(-180, 180)),
                                 float(rng.uniform(0, 15))))
    return own, targets


def run(quick: bool) -> BenchResult:
    import time

    result = BenchResult(name="colregs", title="COLREGs interpreter: one update over N tracks (budget 1 ms)")
    steps = 60 if quick else 400
    rng = np.random.default_rng(7)
    for n in (1, 5, 20, 50, 200):
        own, targets = _scene(n, rng)
        inputs = [(own.own_state(k * SCAN_S), [m.track(i + 1, k * SCAN_S) for i, m in enumerate(targets)])
                  for k in range(steps)]
        interp = ColregsInterpreter()
        seconds = np.empty(steps)
        changes = 0
        for k, (o, tracks) in enumerate(inputs):
            t0 = time.perf_counter()
            update = interp.update(o, tracks)
            seconds[k] = time.perf_counter() - t0
            changes += len(update.events)
        row = {"tracks": n, **summarize(seconds[2:], BUDGET_S)}
        row["track evaluations / s"] = float(n / seconds[2:].mean())
        row["label changes"] = changes
        result.rows.append(row)
    result.notes.append(
        f"{steps} consecutive updates per row at the radar scan period ({SCAN_S} s of scene time); "
        "the CPA and geometry are vectorised over all tracks, the state machines are a Python loop.")
    return result
