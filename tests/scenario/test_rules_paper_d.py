"""Paper D's radar head-on (thesis Sec. 6, experiment 2) through the lock-step core: the dynamic window with
radar tracks (PDAF + least-squares retrodiction, Table 2) keeps the ASV outside its 225 m collision region."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.planning.dynamic_window import DwConfig
from companion.scenario.format import load_scenario
from companion.scenario.report import metrics
from companion.scenario.runner import run

pytestmark = pytest.mark.slow


def test_paper_d_experiment_2_stays_outside_the_collision_region():
    sc = load_scenario(CONFIG_DIR / "scenarios" / "paper-d-radar-head-on.yaml")
    assert (sc.layer, sc.sensors.mode, sc.sensors.radar.scan_period_s) == ("dw", "radar", 2.4)
    log = run(dataclasses.replace(sc, duration_s=180.0), progress=False)  # the closest approach is near 115 s
    m = metrics(log)
    (v,) = m["vessels"]
    assert not m["collision"]
    assert 0.0 < v["time_of_cpa_s"] < 170.0  # the pass happened inside the shortened run
    assert v["min_distance_m"] > DwConfig().collision_radius_m  # 225 m (Paper D, thesis line 2047)
    assert not v["entered_dw_collision_region"]
    # the DW saw radar tracks, not the truth: the track course was noisy (Paper D Fig. 9), yet it held
    assert m["track_course_error_deg"] is not None and m["track_course_error_deg"]["std"] > 1.0
    # and it got back towards its line once past (Fig. 8): heading north again at the end
    assert abs(np.degrees(log.own[-1, 2])) < 45.0
