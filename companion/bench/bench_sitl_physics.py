"""Lock-step speed of the SITL boat: simulated seconds per wall-clock second of Boat.step
(RK4 at 100 Hz with actuators, environment; issue 2 asks for >= 100x real time)."""

from __future__ import annotations

import dataclasses

import numpy as np

from companion.bench import BenchResult, summarize, time_calls
from sitl.boat import Boat, load_boat_config

#: (label, sea state, current m/s, step() chunk s)
CASES = (
    ("calm, step(1.0)", "calm", 0.0, 1.0),
    ("calm, step(0.1)", "calm", 0.0, 0.1),
    ("slight sea + 1.5 m/s current, step(0.1) + sense()", "slight", 1.5, 0.1),
)


def run(quick: bool) -> BenchResult:
    base = load_boat_config()
    result = BenchResult("sitl_physics", "SITL boat lock-step speed (Boat.step, RK4 100 Hz)")
    sim_s = 10.0
    repeats = 3 if quick else 15
    for label, sea, current, chunk in CASES:
        cfg = dataclasses.replace(base, environment=dataclasses.replace(
            base.environment, sea_state=sea, current_speed_mps=current))
        boat = Boat(cfg, np.random.default_rng(1), speed_mps=8.0)
        calls = round(sim_s / chunk)

        def simulate(boat=boat, calls=calls, chunk=chunk, sense=(sea != "calm")):
            # a manoeuvring boat: reverse the rudder every simulated 10 s block
            boat.command(0.6, -1.0 if boat.last_command[1] > 0 else 1.0)
            for _ in range(calls):
                boat.step(chunk)
                if sense:
                    boat.sense()

        seconds = time_calls(simulate, repeats=repeats, warmup=1)
        row = {"case": label, "simulated s per call": sim_s}
        row.update(summarize(seconds, period_s=sim_s))
        row["speed-up (x real time)"] = float(sim_s / np.median(seconds))
        result.rows.append(row)
    result.notes.append(
        "speed-up = simulated seconds / median wall seconds of one 10 s block (1000 RK4 substeps). "
        "'mean / period' is the wall-clock fraction of real time. The machine's 2 cores are shared "
        "with other processes, so figures vary with load.")
    return result
