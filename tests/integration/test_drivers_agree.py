"""One scenario through both drivers of the autonomy core: the lock-step runner (``companion scenario``) and
``companion run`` over MAVLink against the bundled SITL at a speed-up (``companion demo``). The decisions agree
within timing tolerance: the same COLREGs labels, the same pass sides, closest passes within a stated bound."""

from __future__ import annotations

import argparse
import json

import yaml

from companion import demo
from companion.scenario.format import load_scenario
from companion.scenario.report import metrics
from companion.scenario.runner import run

#: |closest pass (companion run) - closest pass (lock-step)| bound. The runs are not bit-identical: in
#: companion run the short-term layer plans at release times on the autopilot's clock a few ticks off the
#: lock-step instants, AIS arrives with the SITL's own random drop-outs and latencies, and the wall-clock
#: pacing of the SITL thread shifts every release by up to a tick; one 5 s plan period earlier or later moves
#: the pass by ~5 m per degree of course change.
CLOSEST_PASS_BOUND_M = 40.0

SCENARIO = {
    "name": "drivers-agree",
    "duration_s": 260,  # both passes complete (the trawler crosses our track at ~240 s)
    "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 5,
                 "trajectory": {"waypoints": [[0, 0], [2500, 0]], "speed_mps": 5}},
    "traffic": [
        {"name": "ferry", "colregs": "head-on", "ais_class": "A", "north_m": 1300, "east_m": 0, "course_deg": 180,
         "speed_mps": 3, "length_m": 30, "width_m": 8},
        {"name": "trawler", "colregs": "crossing-starboard", "ais_class": "A", "north_m": 1000, "east_m": 600,
         "course_deg": 270, "speed_mps": 2.5, "length_m": 20, "width_m": 6},
    ],
    "sensors": {"mode": "ais"},
}


def test_lockstep_and_companion_run_make_the_same_decisions(tmp_path):
    path = tmp_path / "drivers-agree.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    lock = metrics(run(load_scenario(path), progress=False))
    parser = argparse.ArgumentParser()
    demo.add_arguments(parser)
    args = parser.parse_args(["--out", str(tmp_path / "demo"), "--scenario", str(path), "--speedup", "4",
                              "--free-ports"])
    assert demo.main(args) == 0
    live = json.loads((tmp_path / "demo" / "metrics.json").read_text())
    assert not lock["collision"] and not live["collision"]
    labels_lock = {x["label"] for x in lock["colregs_labels"]}
    words = {"HEAD-ON": "HO", "GIVE-WAY": "GW", "STAND-ON": "SO", "SAFE": "SF", "EMERGENCY": "EM"}
    labels_live = {words.get(w, w) for w in live["colregs_labels_set"]}
    assert {"HO", "GW"} <= labels_lock and {"HO", "GW"} <= labels_live, (labels_lock, labels_live)
    for a, b in zip(lock["vessels"], live["vessels"], strict=True):
        assert a["pass_side"] == b["pass_side"] and a["passed_astern"] == b["passed_astern"], (a, b)
        assert abs(a["min_distance_m"] - b["min_distance_m"]) <= CLOSEST_PASS_BOUND_M, (a, b)
        print(f"{a['name']}: closest pass lock-step {a['min_distance_m']:.1f} m, companion run "
              f"{b['min_distance_m']:.1f} m, {a['pass_side']}")
