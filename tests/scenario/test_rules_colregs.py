"""One lock-step scenario per COLREGs rule through the autonomy core with the mid level above the BC-MPC
(Paper I's hybrid stack), asserting the outcome the rule's text asks for, and the protocol score and the
interpreter's labels of the run.

The scenarios are the shipped ``config/scenarios/rule-*.yaml`` files (truth tracks, 300-540 s simulated);
each is run once per module (the fixtures) and shared by the tests that read it.
"""

from __future__ import annotations

import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.scenario.format import load_scenario
from companion.scenario.report import metrics
from companion.scenario.runner import RunLog, run
from companion.scenario.scoring import load_scoring_config

pytestmark = pytest.mark.slow

SCORING = load_scoring_config()


def _run(name: str) -> tuple[RunLog, dict]:
    log = run(load_scenario(CONFIG_DIR / "scenarios" / f"{name}.yaml"), progress=False)
    return log, metrics(log)


def _target_frame(log: RunLog, i: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Own ship in target i's frame at every sample: x ahead of her bow, y to her starboard (m)."""
    tr = log.traffic[i]
    dn, de = log.own[:, 0] - tr[:, 0], log.own[:, 1] - tr[:, 1]
    c, s = np.cos(tr[:, 2]), np.sin(tr[:, 2])
    return dn * c + de * s, -dn * s + de * c


def _course_change_deg(log: RunLog) -> np.ndarray:
    """Own course relative to the course at the start (deg, + starboard)."""
    return np.degrees(np.angle(np.exp(1j * (log.own[:, 2] - log.own[0, 2]))))


def _labels(m: dict) -> list[str]:
    return [x["label"] for x in m["colregs_labels"]]


def _encounter(m: dict) -> dict:
    (enc,) = m["colregs_score"]["encounters"]
    return enc


def _rule(enc: dict, rule: str) -> dict:
    return next(r for r in enc["rules"] if r["rule"] == rule)


def _hull_clear(log: RunLog, m: dict) -> None:
    (v,) = m["vessels"]
    assert not m["collision"] and not v["collision"]
    assert not v["entered_bcmpc_collision_region"], "inside the target's collision region D0 (Paper F eq. 33)"
    assert v["min_distance_m"] > SCORING.r_collision_m


# ---- Rule 13: overtaking ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def overtaking():
    return _run("rule-13-overtaking")


def test_rule_13_overtaking_keeps_clear_and_gets_past(overtaking):
    log, m = overtaking
    _hull_clear(log, m)
    x, _y = _target_frame(log)
    assert x[0] < 0.0 and x[-1] > 300.0  # from astern of her to well past her
    assert _labels(m)[0] == "OT" and set(_labels(m)) <= {"OT", "SF"}


def test_rule_13_overtaking_does_not_cut_ahead(overtaking):
    """Rule 13(a): keep out of the way until finally past and clear. In front of her bow, inside a lane as wide
    as her safety region (Paper F: 75 m to each side), own ship is never closer than the score's safe pass
    distance (200 m). Before the fixes the mid level never planned (own ship starts 500 m astern, inside her
    600 m ellipse: infeasible start) and the BC-MPC alone trailed her at 2.4 m/s, then passed 122 m to port."""
    log, _m = overtaking
    x, y = _target_frame(log)
    in_lane_ahead = (x > 0.0) & (np.abs(y) < 75.0)
    if in_lane_ahead.any():
        assert x[in_lane_ahead].min() >= SCORING.r_safe_m, x[in_lane_ahead].min()
    enc = _encounter(overtaking[1])
    assert enc["encounter"] == "overtaking" and not enc["serious"], _rule(enc, "13")


def test_rule_13_overtaking_returns_to_the_route_once_past_and_clear(overtaking):
    """With nobody in the way the boat follows its mission: once past and clear (600 m ahead of her bow) it
    is back on the route (inside her 75 m lane) before the run ends. The return is no collision-avoidance
    manoeuvre (she drops astern), so Rule 8 does not hold it into an offset (it did: 105 m off, parallel)."""
    log, _m = overtaking
    x, y = _target_frame(log)
    assert ((x > 600.0) & (np.abs(y) < 75.0)).any(), float(np.abs(y[x > 600.0]).min())


# ---- Rule 14: head-on ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def head_on():
    return _run("rule-14-head-on")


def test_rule_14_head_on_alters_to_starboard_and_passes_port_to_port(head_on):
    log, m = head_on
    _hull_clear(log, m)
    (v,) = m["vessels"]
    assert v["pass_side"] == "port-to-port" and v["rule_13_15_compliant"] is True
    d = _course_change_deg(log)
    k_cpa = int(np.argmin(np.hypot(*(log.own[:, :2] - log.traffic[0][:, :2]).T)))
    first = d[np.nonzero(np.abs(d[:k_cpa]) >= 5.0)[0][0]]
    assert first > 0.0, "the first alteration is to starboard (Rule 14(a))"
    assert d[:k_cpa].min() > -SCORING.port_deadband_deg, "no port turn before the pass"
    assert _labels(m)[0] == "HO" and set(_labels(m)) <= {"HO", "SF"}


def test_rule_14_head_on_protocol_score(head_on):
    _log, m = head_on
    enc = _encounter(m)
    assert enc["encounter"] == "head-on" and not enc["serious"]
    r14 = _rule(enc, "14")
    assert r14["penalties"]["port_turn"] == 0.0
    assert enc["measures"]["onset_s"] <= 10.0  # acts at once (Rule 8(a), 16): the run starts 180 s from the CPA
    assert r14["score"] >= 0.8


# ---- Rule 15: crossing from starboard --------------------------------------------------------------

@pytest.fixture(scope="module")
def crossing():
    return _run("rule-15-crossing-starboard")


def test_rule_15_give_way_passes_astern_never_ahead(crossing):
    log, m = crossing
    _hull_clear(log, m)
    (v,) = m["vessels"]
    assert v["passed_astern"] and v["rule_13_15_compliant"] is True
    x, y = _target_frame(log)
    crossings = np.nonzero(y[:-1] * y[1:] < 0.0)[0]  # own ship crossing her course line ...
    assert crossings.size and (x[crossings] < 0.0).all()  # ... only astern of her
    assert _labels(m)[0] == "GW" and set(_labels(m)) <= {"GW", "SF"}


def test_rule_15_16_protocol_score(crossing):
    _log, m = crossing
    enc = _encounter(m)
    assert enc["encounter"] == "crossing-give-way" and not enc["serious"]
    r15 = _rule(enc, "15/16")
    assert r15["penalties"]["ahead"] == 0.0
    assert enc["measures"]["onset_s"] <= 10.0  # early (Rule 16): the run starts 180 s from the CPA
    assert r15["score"] >= 0.8


# ---- Rule 17: stand-on, the give-way vessel does nothing -------------------------------------------

@pytest.fixture(scope="module")
def stand_on():
    return _run("rule-17-stand-on")


def _free_index(log: RunLog) -> int:
    """The first sample at which Rule 17(a)(ii)/(b) may apply: the time to the closest approach below the
    score's stand_on_free_t_s or the range below stand_on_free_r_m (the score's reading of the rule)."""
    rng = np.hypot(*(log.own[:, :2] - log.traffic[0][:, :2]).T)
    k_cpa = int(np.argmin(rng))
    t = log.times_s
    free = (t[k_cpa] - t <= SCORING.stand_on_free_t_s) | (rng <= SCORING.stand_on_free_r_m)
    return int(np.argmax(free))


def test_rule_17_keeps_course_and_speed_until_the_rule_lets_it_act(stand_on):
    """Rule 17(a)(i): course and speed kept until (a)(ii)/(b) applies (the short-term layer plans without her
    until then, companion/planning/stand_on.py); before the change the BC-MPC acted at 584 m / ~104 s."""
    log, m = stand_on
    kf = _free_index(log)
    d = _course_change_deg(log)[:kf]
    du = np.abs(log.own[:kf, 3] - log.own[0, 3]) / log.own[0, 3]
    assert np.abs(d).max() < SCORING.stand_on_course_deadband_deg, np.abs(d).max()
    assert du.max() < SCORING.stand_on_speed_deadband_frac, du.max()
    assert "SO" in _labels(m)[:1]


def test_rule_17_then_acts_not_to_port_and_avoids_her(stand_on):
    log, m = stand_on
    _hull_clear(log, m)
    kf = _free_index(log)
    rng = np.hypot(*(log.own[:, :2] - log.traffic[0][:, :2]).T)
    k_cpa = int(np.argmin(rng))
    d = _course_change_deg(log)[kf:k_cpa + 1]
    du = np.abs(log.own[kf:k_cpa + 1, 3] - log.own[0, 3]) / log.own[0, 3]
    assert np.abs(d).max() >= SCORING.onset_course_deg or du.max() >= SCORING.onset_speed_frac  # it acts
    assert d.min() > -SCORING.port_deadband_deg, "no course alteration to port for a vessel on the port side"


def test_rule_17_protocol_score(stand_on):
    """The score's Rule 17 terms: course and speed kept (17(a)(i)), no port turn (17(c)) cost nothing; its
    safety term is the closest pass (~121 m, acting at ~400 m: beyond the near-miss range)."""
    _log, m = stand_on
    enc = _encounter(m)
    assert enc["encounter"] == "crossing-stand-on" and not enc["serious"]
    r17 = _rule(enc, "17")
    assert r17["penalties"] == {"course_kept": 0.0, "speed_kept": 0.0, "port_turn": 0.0}, r17
    assert enc["measures"]["onset_t_cpa_s"] <= SCORING.stand_on_free_t_s + 5.0  # acted at the 17(a)(ii) point
    assert enc["measures"]["r_cpa_m"] > SCORING.r_near_miss_m and r17["score"] >= 0.5, r17


# ---- Rules 13 + 17: being overtaken by a vessel that does not keep out of the way ---------------------

@pytest.fixture(scope="module")
def overtaken():
    return _run("rule-17-overtaken")  # radar-raw tracks, the short-term layer alone (the campaign's setup)


def test_rule_17_overtaken_stands_on_then_gets_out_of_her_way(overtaken):
    """Rule 13: she shall keep out of the way; she does not. Rule 17(a)(i): own ship keeps course and speed
    until (a)(ii)/(b) applies (the score's reading), then acts (17(b)) and is not hit. Before the stand-on
    phases the BC-MPC acted at once (2 s, 688 m: -11 % speed from a backwards start leg, then 15 deg and
    -35 %) and passed 99 m; the one collision of encounters-1000 was a case of this type."""
    log, m = overtaken
    _hull_clear(log, m)
    (v,) = m["vessels"]
    assert v["min_distance_m"] > SCORING.r_near_miss_m
    kf = _free_index(log)
    rng = np.hypot(*(log.own[:, :2] - log.traffic[0][:, :2]).T)
    k_cpa = int(np.argmin(rng))
    d = _course_change_deg(log)
    du = np.abs(log.own[:, 3] - log.own[0, 3]) / log.own[0, 3]
    assert np.abs(d[:kf]).max() < SCORING.stand_on_course_deadband_deg and du[:kf].max() < SCORING.stand_on_speed_deadband_frac
    assert np.abs(d[kf:k_cpa]).max() >= 30.0  # then a readily apparent alteration (Rule 8(b))
    assert _labels(m)[0] == "OT"
    enc = _encounter(m)
    assert enc["encounter"] == "overtaken" and not enc["serious"]
    assert _rule(enc, "13/17")["penalties"] == {"course_kept": 0.0, "speed_kept": 0.0}


# ---- emergency: a vessel alongside turns suddenly towards own ship ---------------------------------

@pytest.fixture(scope="module")
def emergency():
    return _run("rule-emergency-sudden-turn")


def test_emergency_the_short_term_layer_avoids_the_collision(emergency):
    log, m = emergency
    _hull_clear(log, m)
    rng = np.hypot(*(log.own[:, :2] - log.traffic[0][:, :2]).T)
    t = log.times_s
    assert rng[t <= 60.0].min() > 240.0  # alongside, no risk until the turn
    # had own ship sailed on along her route (north at 5 m/s), the turned vessel would have hit her: the
    # avoidance is the planner's doing
    straight = np.stack([5.0 * t, np.zeros_like(t)], axis=1)
    assert np.hypot(*(straight - log.traffic[0][:, :2]).T).min() < 30.0
    # after the turn the interpreter gives own ship a keep-out-of-the-way role: GW (she is now crossing from
    # starboard), EM, or OT (taken mid-turn, from more than 112.5 deg abaft her bow; in doubt Rule 13(c) says
    # assume overtaking), never stand-on
    after = [x["label"] for x in m["colregs_labels"] if x["t"] > 60.0]
    assert after and after[0] in ("GW", "EM", "OT", "HO") and "SO" not in after, m["colregs_labels"]
    assert not any(x["t"] < 60.0 and x["label"] != "SF" for x in m["colregs_labels"])  # no role before the turn
    assert not m["colregs_score"]["serious"] and m["colregs_score"]["min_score"] > 0.0  # safety: no near-collision
