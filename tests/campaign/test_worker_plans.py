"""A campaign worker keeps the high-level plan between its runs (the cases share the own ship's mission, start
and seed): the second run reuses the first run's plan and ends exactly as it does run alone."""

import yaml

from companion.campaign import worker
from companion.campaign.plan import plan
from companion.campaign.spec import load_campaign
from companion.planning.high_level.cache import PlanCache

SPEC = {
    "name": "plans",
    "sensors": "radar-raw",
    "encounter": {"range_m": 300, "max_time_to_cpa_s": 25, "after_cpa_s": 5},
    "configurations": [{"name": "full", "layer": "bcmpc", "layers": "full"}],
    "generators": [{"kind": "single", "bearing_deg": [0, 30], "course_deg": [180, 270], "speed_mps": [4]}],
    "variations": {"radar_noise_m": [10.0]},
    "seeds": {"first": 3, "count": 1},
}


def test_a_workers_second_run_reuses_the_plan_and_ends_as_it_does_alone(tmp_path, monkeypatch):
    f = tmp_path / "plans.yaml"
    f.write_text(yaml.safe_dump(SPEC))
    first, second = sorted(plan(load_campaign(f), tmp_path)[0], key=lambda t: t.case_id)
    assert first.scenario_text != second.scenario_text  # two encounters, one own ship

    monkeypatch.setattr(worker, "PLANS", PlanCache())
    alone = worker.execute(second)  # a fresh worker: solves its own plan
    assert alone["error"] is None and (worker.PLANS.hits, worker.PLANS.misses) == (0, 1)

    monkeypatch.setattr(worker, "PLANS", PlanCache())
    assert worker.execute(first)["error"] is None
    shared = worker.execute(second)
    assert (worker.PLANS.hits, worker.PLANS.misses) == (1, 1)  # the second run took the first run's plan
    assert shared["outcome"] == alone["outcome"]  # and ends bit for bit as it does alone
    assert shared["outcome"]["mid_runs"] >= 1 and shared["outcome"]["min_distance_m"] > 0
