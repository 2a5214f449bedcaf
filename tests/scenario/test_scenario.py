"""Scenario format and a short closed-loop head-on run (real SITL boat, FF-FB-C, BC-MPC)."""

from pathlib import Path

import pytest

from companion.config import CONFIG_DIR, ConfigError
from companion.scenario.format import load_scenario, scenario_from_mapping, with_overrides
from companion.scenario.report import course_reversals, metrics
from companion.scenario.runner import run

HEAD_ON = {
    "name": "head-on-short",
    "duration_s": 200,
    "own_ship": {"north_m": 0, "east_m": 0, "course_deg": 0, "speed_mps": 5,
                 "trajectory": {"waypoints": [[0, 0], [3000, 0]], "speed_mps": 5}},
    "traffic": [{"name": "OSD1", "colregs": "head-on", "north_m": 1300, "east_m": 0, "course_deg": 180,
                 "speed_mps": 2.5, "length_m": 12}],
    "sensors": {"mode": "truth"},
}


def test_all_shipped_scenarios_load():
    files = sorted((CONFIG_DIR / "scenarios").glob("*.yaml"))
    assert len(files) >= 14
    for f in files:
        sc = load_scenario(f)
        assert sc.traffic or sc.chart.polygons or sc.name == "demo"
        assert len(sc.situations) == len(sc.traffic)


def test_bad_scenario_names_the_key(tmp_path: Path):
    bad = dict(HEAD_ON, traffic=[dict(HEAD_ON["traffic"][0], colregs="sideways")])
    with pytest.raises(ConfigError, match=r"traffic\[0\]\.colregs"):
        scenario_from_mapping(bad, "x.yaml")
    with pytest.raises(ConfigError, match="durration_s"):
        scenario_from_mapping(dict(HEAD_ON, durration_s=3), "x.yaml")
    repeated = dict(HEAD_ON, own_ship=dict(HEAD_ON["own_ship"], trajectory={"waypoints": [[0, 0], [9, 9], [9, 9]]}))
    with pytest.raises(ConfigError, match=r"x\.yaml: 'own_ship\.trajectory': waypoints\[2\] .* repeats"):
        scenario_from_mapping(repeated, "x.yaml")
    with pytest.raises(ConfigError, match="--sensors"):
        with_overrides(scenario_from_mapping(HEAD_ON), sensors="sonar")


def test_head_on_ends_without_collision_port_to_port():
    log = run(scenario_from_mapping(HEAD_ON), progress=False)
    m = metrics(log)
    v = m["vessels"][0]
    assert not m["collision"]
    assert v["pass_side"] == "port-to-port"  # starboard manoeuvre, rule 14
    assert not v["entered_bcmpc_collision_region"]
    assert v["min_distance_m"] > 60.0
    assert v["rule_13_15_compliant"] is True
    assert m["compute_ms"]["short_term_mean"] is not None
    score = m["colregs_score"]  # the protocol scorer on the run: a starboard manoeuvre in a head-on
    assert score["encounters"][0]["encounter"] == "head-on"
    # the metrics carry the trajectories (1 s) and each target's label, to analyse without re-running
    tr = m["tracks"]
    assert len(tr["own"]) == 201 and tr["own"][-1][0] == 200.0
    assert tr["own"][-1][1] == pytest.approx(log.own[-1, 0], abs=0.01)
    osd = tr["traffic"]["OSD1"]
    assert len(osd["samples"]) == 201 and "HO" in osd["labels"]["label"]
    # the same scenario and seed give the same run (lock-step, deterministic)
    log2 = run(scenario_from_mapping(HEAD_ON), progress=False)
    assert (log2.own == log.own).all()
    # the 24 deg port turn flagged here after the merges was the engage transient (the active leg to the start
    # waypoint 0.8 m away, continued past it; fixed in core.mission_trajectory), not the head-on
    assert not score["serious"]


def test_course_reversal_count():
    import numpy as np

    r = np.array([0, 0.05, 0.05, 0, -0.03, -0.02, 0.001, 0.02, 0])
    assert course_reversals(r) == 2
