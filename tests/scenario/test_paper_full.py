"""The full-stack results rows: sides, astern, the Rule 13-15 check, serious scores and collisions as the table says."""

from __future__ import annotations

from companion.scenario.format import PaperReference
from companion.scenario.paper_full import full_stack, labels_seen, row, scenario_files, summary


def _vessel(name, dist, side, astern, ok, d0=False):
    return {"name": name, "min_distance_m": dist, "pass_side": side, "passed_astern": astern,
            "rule_13_15_compliant": ok, "entered_bcmpc_collision_region": d0}


def _metrics(vessels, encounters, collision=False):
    return {"scenario": "paper-x", "layer": "bcmpc", "sensors": "radar", "vessels": vessels, "collision": collision,
            "static_min_distance_m": 134.4, "colregs_score": {"encounters": encounters},
            "colregs_labels": [{"label": "SF"}, {"label": "HO"}, {"label": "SF"}, {"label": "OT"}, {"label": "HO"}],
            "compute_ms": {"short_term_mean": 97.2, "short_term_max": 258.0, "highlevel_task_max": 14694.0},
            "encounter": {"mid_compute_ms": [1000.0, 3000.0]}, "wall_s": 158.3, "mission_refused": None}


def test_row_reads_sides_astern_failed_checks_and_serious_scores():
    m = _metrics([_vessel("OSD1", 963.0, "port-to-port", False, True),
                  _vessel("O2", 237.3, "starboard-to-starboard", True, False)],
                 [{"score": 1.0, "rule": "14", "serious": False}, {"score": 0.0, "rule": "17", "serious": True}])
    r = row(m, PaperReference(min_distance_m={"static": 31.3, "OSD1": 167.1}))
    cells = [c.strip() for c in r.strip("|").split("|")]
    assert cells[2] == "OSD1 963 P, O2 237 S astern (13-15 ✗)"
    assert cells[3] == "OSD1 167.1" and cells[4] == "134 / 31.3"
    assert cells[5] == "1.00 (14), 0.00 (17) **serious**"
    assert cells[6] == "HOOT" and cells[8] == "2000/3000" and cells[9] == "14694"
    assert "**collision**" in row(dict(m, collision=True), PaperReference())


def test_summary_counts_collisions_and_d0_entries():
    a = _metrics([_vessel("A", 102.4, "port-to-port", False, True, d0=True)], [], collision=True)
    b = _metrics([_vessel("B", 500.0, "port-to-port", False, True)], [])
    assert summary([a, b]) == ("2 runs, 2 vessels: 1 collisions, 1 inside a target's BC-MPC D0, closest pass 102 m; "
                               "0 missions refused.")
    assert labels_seen(dict(a, colregs_labels=[{"label": "SF"}])) == "SF"


def test_every_paper_file_runs_the_full_stack_with_seed_1():
    scs = [full_stack(p) for p in scenario_files()]
    assert len(scs) >= 18
    assert all(sc.layers == "full" and sc.seed == 1 and sc.layer == "bcmpc" for sc in scs)
