"""One lock-step run with the mid level feeding the BC-MPC (real SITL boat, FF-FB-C): a head-on and a
crossing from starboard at 10 m/s at the same time (our multi-vessel set, m01)."""

from __future__ import annotations

import dataclasses

from companion.config import CONFIG_DIR
from companion.scenario.format import load_scenario, with_overrides
from companion.scenario.mid_level_report import encounter_metrics
from companion.scenario.report import metrics
from companion.scenario.runner import run


def test_head_on_and_give_way_early_substantial_and_by_the_rules():
    sc = with_overrides(load_scenario(CONFIG_DIR / "scenarios" / "multi" / "m01-ho-gw.yaml"), layers="mid")
    sc = dataclasses.replace(sc, duration_s=450.0)  # past both closest approaches (330 s, 360 s)
    log = run(sc, progress=False)
    m, enc = metrics(log), encounter_metrics(log)
    assert not m["collision"]
    ho, cs = m["vessels"]
    assert ho["pass_side"] == "port-to-port"  # Rule 14
    assert enc["passed_ahead_of_give_way"] == [] and cs["passed_astern"]  # Rule 15: astern of the give-way vessel
    assert min(enc["closest_m"]) >= 200.0
    assert enc["lead_s"] >= 120.0 and enc["first_manoeuvre_deg"] >= 30.0  # Rules 8 and 16: early and substantial
    # every run planned, or (leaving a state while inside an obstacle's ellipse, as Paper I Sec. 6.1
    # describes) reported the infeasible start and kept the previous plan
    assert enc["mid_runs"] == 8
    assert all(r.result.ok or (r.result.status == "infeasible-start" and r.result.fallback == "previous plan")
               for r in log.mid)
    assert sum(r.result.ok for r in log.mid) >= 6
    # the run's nominal trajectory (figures, path deviation) is the mission's route, not the first mid-level plan
    assert (log.trajectory.north_m[-1], log.trajectory.east_m[-1]) == (8000.0, 0.0)
