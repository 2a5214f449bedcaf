"""A campaign's runs with one mission, chart and start share one high-level plan (issue 15)."""

import dataclasses

import pytest

from companion.chart import Chart
from companion.config import CONFIG_DIR
from companion.model.vessel_model import load_vessel_model
from companion.planning.high_level.cache import PlanCache
from companion.planning.high_level.config import load_high_level_config
from companion.state import Mission, VesselState, Waypoint


def test_same_inputs_get_the_kept_plan_and_a_changed_start_a_new_one():
    model = load_vessel_model(CONFIG_DIR / "vessels" / "sitl_boat.yaml")
    cfg = dataclasses.replace(load_high_level_config(), steps=15)
    chart = Chart.from_polygons_ne([[(600.0, -80.0), (600.0, 80.0), (760.0, 80.0), (760.0, -80.0)]])
    mission = Mission((Waypoint(1500.0, 0.0, 5.0),))
    start = VesselState(0.0, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)
    cache = PlanCache()
    first = cache.plan(mission, chart, model, cfg, start=start)
    assert first.status == "optimal", first.reason
    again = cache.plan(mission, Chart.from_polygons_ne([[(600.0, -80.0), (600.0, 80.0), (760.0, 80.0),
                                                          (760.0, -80.0)]]), model, cfg, start=start)
    assert again is first and (cache.hits, cache.misses) == (1, 1)
    moved = cache.plan(mission, chart, model, cfg, start=dataclasses.replace(start, east_m=1e-9))
    assert moved is not first and cache.misses == 2 and len(cache) == 2
    refused = cache.plan(Mission(()), chart, model, cfg, start=start)
    assert refused.status == "refused" and cache.misses == 3


def test_bad_size_is_refused():
    with pytest.raises(ValueError, match="max_plans"):
        PlanCache(0)
