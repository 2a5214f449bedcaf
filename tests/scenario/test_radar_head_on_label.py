"""Issue 14: Paper F exp. 1 (a head-on) with radar tracks must be labelled HO from the first track.

Lock-step run of the shipped scenario (seed 1, the BC-MPC alone) cut to its first 60 s: the radar
track's course is still noisy then (30 deg off at the first label, tracker sigma 14 deg), which made
the interpreter latch SO for the whole encounter before the Rule 14(c) course doubt.
"""

import dataclasses

import pytest

from companion.config import CONFIG_DIR
from companion.scenario.format import load_scenario
from companion.scenario.runner import run


@pytest.mark.parametrize("layers", ["short", "mid"])
def test_radar_head_on_is_head_on_from_the_first_track(layers):
    """short: first track 30 deg off (sigma 14 deg); mid (other random draws): 57 deg off (sigma 28 deg)."""
    sc = load_scenario(CONFIG_DIR / "scenarios" / "paper-f-exp1-head-on.yaml")
    assert sc.sensors.mode == "radar"
    log = run(dataclasses.replace(sc, duration_s=60.0, layers=layers), progress=False)
    labels = [row[0] for row in log.vessel_labels]
    tracked = [x for x in labels if x != "-"]
    assert len(tracked) > 40  # tracked for most of the minute
    assert set(tracked) <= {"SF", "HO"} and "HO" in tracked, labels
    first = next(x for x in log.labels if x["label"] != "SF")
    assert first["label"] == "HO" and "HEAD-ON" in first["message"]
