"""Controller step time (reference filters + law + model terms) against its 0.1 s period."""

from __future__ import annotations

import math

from companion.bench import BenchResult, summarize, time_calls
from companion.control.config import load_control_config
from companion.control.controller import Setpoint, VesselController
from companion.model.vessel_model import load_vessel_model
from companion.state import MotionReference, VesselState


def run(quick: bool) -> BenchResult:
    cfg = load_control_config()
    model = load_vessel_model(cfg.vessel_path())
    repeats = 300 if quick else 5000
    result = BenchResult("controller", "Controller step time (period 0.1 s, budget < 1 ms)")
    vessel = VesselState(0.0, 0.0, 0.0, 9.0, 0.2, 0.15, 0.05)
    for law in ("FF-FB-C", "FB-C", "FF-FB", "FB", "FF", "FBL"):
        ctrl = VesselController(model, cfg, law=law)
        box = [ctrl.initial_state(vessel)]
        course_law = ctrl.is_course_law
        sp = Setpoint(12.0, course_rad=math.radians(40.0)) if course_law else Setpoint(12.0, yaw_rate_rps=0.1)

        def step_setpoint(ctrl=ctrl, box=box, sp=sp):
            box[0] = ctrl.step_setpoint(box[0], vessel, sp, cfg.period_s).state

        result.rows.append({"law": law, "input": "setpoint (filters)",
                            **summarize(time_calls(step_setpoint, repeats), cfg.period_s)})
        if course_law:
            ref = MotionReference(12.0, 0.2, math.radians(30.0), 0.05, 0.01)

            def step_reference(ctrl=ctrl, box=box, ref=ref):
                box[0] = ctrl.step_reference(box[0], vessel, ref, cfg.period_s).state

            result.rows.append({"law": law, "input": "MotionReference",
                                **summarize(time_calls(step_reference, repeats), cfg.period_s)})
    result.notes.append(f"{repeats} steps per row; vessel model {cfg.vessel_file}; one step = filters "
                        "(5 sub-steps) + M(x), sigma(.) evaluation + law + saturation/anti-windup.")
    return result
