"""mid_level.yaml ``replan_on_label``: a GW / HO label from the core's 1 Hz interpreter that the mid level's last
plan did not have (default new-track: for a vessel the plan did not know) brings its next run forward;
otherwise it keeps Paper I's 60 s cadence.

Paper D's radar head-on with the full stack (the BC-MPC below the mid level), lock-step, 150 s (the CPA is near
110 s), with and without the option: about 10 s of CPU each.
"""

from __future__ import annotations

import dataclasses
import shutil

import pytest
import yaml

from companion.colregs.geometry import Situation
from companion.colregs.interpreter import ColregsInterpreter
from companion.config import CONFIG_DIR
from companion.planning.mid_level import load_mid_level_config
from companion.planning.mid_level.layer import label_news
from companion.scenario.format import load_scenario, with_overrides
from companion.scenario.report import metrics
from companion.scenario.runner import run
from companion.state import Track, VesselState


def _paper_d(config_dir):
    sc = load_scenario(CONFIG_DIR / "scenarios" / "paper-d-radar-head-on.yaml")
    sc = dataclasses.replace(with_overrides(sc, layer="bcmpc", layers="full"), duration_s=150.0)
    log = run(sc, progress=False, config_dir=config_dir)
    return log, metrics(log)


@pytest.fixture(scope="module")
def without_option(tmp_path_factory):
    cfg = tmp_path_factory.mktemp("config") / "config"
    shutil.copytree(CONFIG_DIR, cfg)
    path = cfg / "mid_level.yaml"
    data = yaml.safe_load(path.read_text())
    data["mid_level"]["replan_on_label"] = "fixed"
    path.write_text(yaml.safe_dump(data))
    return _paper_d(cfg)


@pytest.mark.slow
def test_head_on_label_replans_at_once_and_keeps_outside_225_m(without_option):
    assert load_mid_level_config(CONFIG_DIR / "mid_level.yaml").replan_on_label == "new-track"  # the default
    log, m = _paper_d(CONFIG_DIR)
    first_ho = min(e["t"] for e in m["colregs_labels"] if e["label"] == "HO")
    runs = [r.time_s for r in log.mid]
    assert runs[0] < 1.0 and any(first_ho <= t <= first_ho + 2.0 for t in runs), (first_ho, runs)
    early = next(r.result for r in log.mid if r.time_s >= first_ho)
    assert early.ok and any(role.label is Situation.HO for role in early.roles.values())
    assert any("mid level: re-plan" in text for _, _, text in log.statuses)
    (v,) = m["vessels"]
    assert not m["collision"] and v["pass_side"] == "port-to-port"
    assert v["min_distance_m"] > 225.0  # Paper D's outcome: outside the DW's 225 m collision region
    # without it the mid level's next run is at 60 s, the BC-MPC acts alone and late and passes inside 225 m
    log0, m0 = without_option
    assert [round(r.time_s) for r in log0.mid] == [0, 60, 120]
    (v0,) = m0["vessels"]
    assert v0["min_distance_m"] < 225.0 < v["min_distance_m"]


def _own(t):
    return VesselState(t, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0)


def test_label_news_gw_or_ho_the_last_plan_did_not_have():
    """Pure: which interpreter updates make a plan out of date (no NLP solved)."""
    far = Track(1, 0.0, 3000.0, 0.0, -5.0, 0.0, 15, 5)  # head-on, t_CPA 300 s: SF
    near = Track(1, 40.0, 2600.0, 0.0, -5.0, 0.0, 15, 5)  # t_CPA 260 s: HO
    core, mid = ColregsInterpreter(), ColregsInterpreter()
    planned = mid.update(_own(0.0), [far])  # the mid level's run at 0 s: SF
    assert core.update(_own(0.0), [far]).events == ()
    news = core.update(_own(40.0), [near])
    assert label_news(news, planned) == "track 1 HEAD-ON"
    assert label_news(news, None) == "track 1 HEAD-ON"  # no plan yet, or the plan did not know her
    assert label_news(news, planned, new_tracks_only=True) is None  # a label change of a vessel the plan knew
    assert label_news(news, None, new_tracks_only=True) == "track 1 HEAD-ON"  # a vessel new to the plan
    # the plan already had HO for her: nothing new
    assert label_news(news, mid.update(_own(40.0), [near])) is None
    # an overtaking does not trigger (a slow encounter; a turning vessel is OT half-way through her turn)
    slow = Track(2, 50.0, 1250.0, 20.0, 0.2, 0.0, 15, 5)  # ahead, 0.2 m/s: we overtake, t_CPA 260 s
    ot = ColregsInterpreter().update(_own(50.0), [slow])
    assert ot.situations[2].label is Situation.OT and label_news(ot, None) is None
