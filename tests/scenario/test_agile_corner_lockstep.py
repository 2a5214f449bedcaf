"""Lock-step: the agile SITL hull (ten times the bundled boat's turn rates) round one corner of the issue-16 square
with its fitted model (docs/identification.md "The agile boat's square"): the companion's settings of
`python -m companion.bench.agile_boat` (mission legs one at a time, LOS lookahead 100 m, 10 m acceptance radius).

Before the fix the boat overshot the corner by ~50 m, sailed the next leg parallel to it and missed its end by
19 m (this 402 m leg; 10-41 m for other leg lengths, i.e. other phases of the corner against the 5 s planning
period, and in 6 of 8 runs over real processes)."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from companion.bench.agile_boat import closest_in_order
from companion.config import CONFIG_DIR
from companion.scenario import runner
from companion.scenario.format import load_scenario

FITTED = Path(__file__).parents[1] / "planning" / "data" / "agile_vessel.yaml"
LEG_M = 402.0
CORNERS = [(LEG_M, 0.0), (LEG_M, LEG_M)]


def _sail(tmp_path: Path, vessel: Path) -> list[float]:
    cfg = tmp_path / "config"
    shutil.copytree(CONFIG_DIR, cfg)
    shutil.copy(CONFIG_DIR / "sitl_boats" / "agile.yaml", cfg / "sitl_boat.yaml")
    ctl = cfg / "control.yaml"
    assert "vessels/sitl_boat.yaml" in ctl.read_text()
    ctl.write_text(ctl.read_text().replace("vessels/sitl_boat.yaml", str(vessel.resolve())))
    bc = cfg / "bcmpc.yaml"
    assert "lookahead_m: 500.0" in bc.read_text()
    bc.write_text(bc.read_text().replace("lookahead_m: 500.0", "lookahead_m: 100.0"))
    wps = [[0.0, 0.0], *[list(c) for c in CORNERS]]
    sc = tmp_path / "corner.yaml"
    sc.write_text(f"name: agile-corner\ndescription: one corner of the agile square\nduration_s: 200\nseed: 1\n"
                  f"own_ship:\n  north_m: 0\n  east_m: 0\n  course_deg: 0\n  speed_mps: 1\n"
                  f"  trajectory: {{waypoints: {wps}, speed_mps: 5.0}}\ntraffic: []\nsensors:\n  mode: truth\n")
    log = runner.run(load_scenario(sc), config_dir=cfg, progress=False)
    track = [(t, n, e) for t, (n, e) in zip(log.times_s, log.own[:, :2], strict=True)]
    return closest_in_order(track, CORNERS)


def test_the_fitted_model_reaches_the_corner_and_the_end_of_the_next_leg(tmp_path):
    closest = _sail(tmp_path, FITTED)
    assert np.all(np.array(closest) <= 10.0), closest


@pytest.mark.parametrize("vessel", [CONFIG_DIR / "vessels" / "sitl_boat.yaml"], ids=["default-model"])
def test_the_bundled_boats_model_cannot(tmp_path, vessel):
    closest = _sail(tmp_path, vessel)
    assert closest[1] > 10.0, closest
