"""The report's statistics and ordering on hand-made rows (no simulation)."""

import io
import math

import pytest

from companion.campaign.progress import Progress
from companion.campaign.report import outcome_tables, rule_scores, severity_key, summarize, wilson_interval


def test_wilson_interval_matches_the_closed_form():
    k, n, z = 3, 40, 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert wilson_interval(k, n) == pytest.approx((centre - half, centre + half), rel=1e-9)
    lo, hi = wilson_interval(0, 1000)
    assert lo == 0.0 and 0.0037 < hi < 0.0039  # no collision in 1000 runs still allows ~0.4 %


def _row(case, d, collision=False, score=1.0, rules=(("14", 1.0, False),), enc="head-on", cfg="a"):
    return {"key": case, "case_id": case, "config": cfg, "seed": 1, "scenario_file": f"/x/{case}.yaml",
            "config_json": {"layer": "bcmpc", "layers": "short", "sensors": None, "bcmpc_config": None},
            "params": {"encounter": enc, "targets": 1},
            "outcome": {"collision": collision, "min_distance_m": d, "duration_s": 100.0,
                        "all_candidates_in_collision_iterations": 0,
                        "vessels": [{"entered_bcmpc_collision_region": d < 50}],
                        "colregs_score": {"min_score": score, "serious": score < 0.1,
                                          "encounters": [{"rules": [{"rule": r, "score": s, "serious": x}
                                                                    for r, s, x in rules]}]}},
            "timing": None, "error": None}


def test_summary_counts_collisions_and_the_closest_passes():
    rows = [_row("c1", 5.0, collision=True, score=0.0), _row("c2", 80.0), _row("c3", 250.0), _row("c4", 400.0)]
    s = summarize(rows)
    assert s["collisions"] == 1 and s["collision_rate"] == 0.25
    assert (s["ci_low"], s["ci_high"]) == pytest.approx(wilson_interval(1, 4))
    assert s["closest_min_m"] == 5.0 and s["under_50_m"] == 1 and s["under_100_m"] == 2
    assert s["closest_median_m"] == pytest.approx(165.0)


def test_worst_cases_put_a_collision_first_and_the_rerun_command_names_file_and_seed():
    rows = [_row("near", 20.0), _row("hit", 30.0, collision=True), _row("far", 300.0)]
    assert [r["case_id"] for r in sorted(rows, key=severity_key)] == ["hit", "near", "far"]
    md = outcome_tables(rows, worst=2)
    worst = md.split("worst runs")[1]
    assert worst.index("| 1 | hit |") < worst.index("| 2 | near |") and "| far |" not in worst
    assert "companion scenario run /x/hit.yaml --seed 1 --layer bcmpc --layers short" in md


def test_scores_per_rule_pool_every_encounter():
    rows = [_row("a", 100, rules=(("8", 0.5, False), ("14", 0.0, True))), _row("b", 100, rules=(("8", 1.0, False),))]
    r = rule_scores(rows)
    assert r["8"]["n"] == 2 and r["8"]["mean"] == pytest.approx(0.75)
    assert r["14"]["serious"] == 1 and list(r) == ["8", "14"]


def test_progress_eta_from_the_rate_so_far():
    now = [0.0]
    out = io.StringIO()
    p = Progress(10, done=2, stream=out, every=1, clock=lambda: now[0])
    now[0] = 30.0
    p.update()
    p.update()  # 2 runs in 30 s, 6 to go: 90 s
    assert p.eta_s() == pytest.approx(90.0)
    assert "4/10" in out.getvalue() and "ETA 0:01:30" in out.getvalue()
