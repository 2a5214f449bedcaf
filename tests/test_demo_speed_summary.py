"""The demo's speed-reference summary from the companion's decision log (metrics.json ``speed_reference``)."""

from companion.demo import speed_reference_summary


def test_the_summary_finds_the_top_speed_reference_and_the_plans_above_the_cap():
    records = [
        {"kind": "ref", "t": 1000.0, "mode": "plan", "U_d": 6.2},
        {"kind": "plan", "t": 1000.0, "U_max": 6.2, "cap": 6.0, "U_nom": 4.8, "rule": "normal"},
        {"kind": "ref", "t": 1036.0, "mode": "plan", "U_d": 13.73},
        {"kind": "plan", "t": 1035.0, "U_max": 13.73, "cap": 6.0, "U_nom": 4.8, "rule": "no_candidate_within_cap"},
        {"kind": "plan", "t": 1040.0, "U_max": 5.9, "cap": 6.0, "U_nom": 4.8, "rule": "normal"},
        {"kind": "stand_on", "t": 94.4, "track": 3, "phase": "free", "reason": "a duty to manoeuvre for track 5"},
        {"kind": "plan", "t": 5.0, "U_max": 6.0, "all_in_collision": False},  # a record from before the cap fields
    ]
    s = speed_reference_summary(records)
    assert (s["max_U_d_mps"], s["max_U_d_at_s"]) == (13.73, 1036.0)
    assert s["plan_rules"] == {"normal": 2, "no_candidate_within_cap": 1}
    assert s["plans_above_cap"] == [[1000.0, 6.2, 6.0, "normal"], [1035.0, 13.73, 6.0, "no_candidate_within_cap"]]
    assert s["stand_on_phases"] == [[94.4, 3, "free", "a duty to manoeuvre for track 5"]]
    assert speed_reference_summary([])["max_U_d_mps"] is None
