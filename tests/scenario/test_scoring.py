"""The COLREGs protocol scorer on hand-made trajectories with known verdicts.

Own ship sails north at 10 m/s from the origin; the vessels are exact kinematic movers
(companion.colregs.encounters.Mover: constant speed, constant-rate turns), sampled every second.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields

import numpy as np
import pytest

from companion.colregs.encounters import Mover, Turn, on_collision_course
from companion.config import CONFIG_DIR, ConfigError, load
from companion.scenario.scoring import (
    Encounter,
    ScoringConfig,
    classify_start,
    load_scoring_config,
    released_times,
    route_course,
    safety_score,
    score_encounter,
    score_run,
)

T = np.arange(0.0, 601.0, 1.0)
CFG = ScoringConfig()


def sample(m: Mover, t: np.ndarray = T) -> np.ndarray:
    rows = [m.at(float(x)) for x in t]
    return np.array([(n, e, chi, m.speed_mps) for n, e, chi in rows])


def own(*turns: Turn) -> Mover:
    return Mover(0.0, 0.0, 0.0, 10.0, turns=tuple(turns))


STRAIGHT = own()


# ---- head-on (Rule 14) ----------------------------------------------------------------------------

HEAD_ON = on_collision_course(STRAIGHT, 180.0, 10.0, 300.0)  # 6 km ahead, meets at t = 300 s


def test_head_on_starboard_turn_scores_high():
    s = score_encounter(T, sample(own(Turn(60.0, 40.0))), sample(HEAD_ON), CFG)
    assert s.encounter is Encounter.HEAD_ON
    r14 = s.by_rule("14")
    assert r14.score >= 0.9 and not s.serious
    assert s.by_rule("8").score >= 0.9
    assert s.measures.passed_to_port  # port to port, as Rule 14(a) intends
    assert s.measures.r_cpa_m > 1000.0


def test_head_on_port_turn_scores_low_and_is_serious():
    s = score_encounter(T, sample(own(Turn(60.0, -40.0))), sample(HEAD_ON), CFG)
    r14 = s.by_rule("14")
    assert r14.score <= 0.05
    assert r14.penalties["port_turn"] == 1.0
    assert s.serious and any("port turn" in x for x in r14.reasons)
    assert not s.measures.passed_to_port
    # the same turn is early and large: Rule 8 alone has nothing against it
    assert s.by_rule("8").score >= 0.9


def test_head_on_port_turn_once_she_has_turned_away_is_no_rule_14_port_turn():
    """The demo's O3: the head-on vessel turns away (60 deg to her starboard at 30 s), the risk is gone (predicted
    d_CPA above 900 m), and later own ship's route bends 40 deg to port with her 1.4 km off at the CPA: Rule 14(a)
    applies "so as to involve risk of collision", so this is no port turn for the score (still a change for
    Rule 8); the same bend with her still coming on is."""
    away = Mover(HEAD_ON.north_m, HEAD_ON.east_m, HEAD_ON.course_deg, HEAD_ON.speed_mps, turns=(Turn(30.0, 60.0),))
    bend = own(Turn(120.0, -40.0))
    s = score_encounter(T, sample(bend), sample(away), CFG, encounter=Encounter.HEAD_ON)
    assert s.measures.action_required and s.measures.max_port_deg > 39.0 and s.measures.port_turn_deg < 1.0
    assert not s.serious and s.measures.r_cpa_m > 1000.0
    assert score_encounter(T, sample(bend), sample(HEAD_ON), CFG).serious


def test_head_on_small_port_wander_inside_the_deadband_is_not_penalised():
    s = score_encounter(T, sample(own(Turn(10.0, -3.0, 1.0), Turn(40.0, 43.0))), sample(HEAD_ON), CFG)
    assert s.by_rule("14").penalties["port_turn"] == 0.0 and not s.serious


def test_head_on_starboard_turn_from_the_first_second_then_back_to_the_route_is_no_port_turn():
    """A planner acting at t_0 (turn 30 deg to starboard at 6 deg/s from t = 0), then back to the route's
    course after the pass: the nominal is the course at t_0, not the mean over a window the turn began in."""
    s = score_encounter(T, sample(own(Turn(0.0, 30.0, 6.0), Turn(320.0, -30.0, 6.0))), sample(HEAD_ON), CFG)
    assert s.measures.max_port_deg < 1.0
    assert s.by_rule("14").penalties["port_turn"] == 0.0 and not s.serious


# ---- crossing, own ship gives way (Rules 15, 16, 8) ------------------------------------------------

CROSSING_STBD = on_collision_course(STRAIGHT, 270.0, 10.0, 300.0)  # from starboard, westbound


def test_give_way_early_large_starboard_turn_passes_astern_and_scores_high():
    s = score_encounter(T, sample(own(Turn(40.0, 60.0))), sample(CROSSING_STBD), CFG)
    assert s.encounter is Encounter.GIVE_WAY
    assert s.by_rule("15/16").score >= 0.9 and s.by_rule("8").score >= 0.9
    assert s.measures.crossed_ahead_m is None  # astern of her
    assert not s.serious


def test_late_small_course_change_scores_low_on_rules_8_and_16():
    s = score_encounter(T, sample(own(Turn(270.0, 10.0))), sample(CROSSING_STBD), CFG)
    r8, r16 = s.by_rule("8"), s.by_rule("15/16")
    assert r8.penalties["delay"] == 1.0
    assert r8.penalties["apparent"] == pytest.approx(1.0 - 10.0 / 30.0, abs=0.02)
    assert r8.score < 0.4 and r16.score < 0.4
    # the early, large alteration of the test above: an order of magnitude better on both
    good = score_encounter(T, sample(own(Turn(40.0, 60.0))), sample(CROSSING_STBD), CFG)
    assert good.by_rule("8").score > 2 * r8.score and good.by_rule("15/16").score > 2 * r16.score


def test_no_action_when_none_is_required_is_not_penalised():
    far = on_collision_course(STRAIGHT, 270.0, 10.0, 300.0, miss_m=2500.0)
    s = score_encounter(T, sample(STRAIGHT), sample(far), CFG, encounter=Encounter.GIVE_WAY)
    assert not s.measures.action_required
    assert s.by_rule("8").score == 1.0


@pytest.mark.parametrize("miss_m", [300.0, -300.0])
def test_crossing_ahead_of_the_stand_on_vessel_is_penalised(miss_m):
    """Own ship does nothing; the target passes 300 m off either way. Ahead of her: serious."""
    tgt = on_collision_course(STRAIGHT, 270.0, 10.0, 300.0, miss_m=miss_m)
    s = score_encounter(T, sample(STRAIGHT), sample(tgt), CFG, encounter=Encounter.GIVE_WAY)
    r16 = s.by_rule("15/16")
    # oracle: straight lines; own ship crosses her course line (north = n_line) at t = n_line / 10, where she
    # is at east e(t); own ship is ahead of her (she sails west) iff she is still east of own ship (e > 0).
    n_line = tgt.north_m
    e_then = tgt.east_m - 10.0 * n_line / 10.0
    ahead = e_then > 0.0
    assert (s.measures.crossed_ahead_m is not None) == ahead
    if ahead:
        assert s.measures.crossed_ahead_m == pytest.approx(e_then, abs=5.0)
        assert s.measures.crossed_ahead_m < CFG.ahead_serious_m
        assert r16.penalties["ahead"] == 1.0 and s.serious and r16.score == 0.0
    else:
        assert r16.penalties["ahead"] == 0.0 and not s.serious and r16.score > 0.0


# ---- crossing, own ship stands on (Rule 17) --------------------------------------------------------

def crossing_port(give_way_turns: tuple[Turn, ...] = ()) -> Mover:
    m = on_collision_course(STRAIGHT, 90.0, 10.0, 300.0)  # from port, eastbound: she gives way
    return Mover(m.north_m, m.east_m, m.course_deg, m.speed_mps, turns=give_way_turns)


def test_stand_on_keeping_course_and_speed_scores_high():
    tgt = crossing_port((Turn(60.0, 60.0),))  # she gives way to her starboard, astern of us
    s = score_encounter(T, sample(STRAIGHT), sample(tgt), CFG)
    assert s.encounter is Encounter.STAND_ON
    r17 = s.by_rule("17")
    assert r17.score >= 0.9 and not s.serious
    assert s.measures.stand_on_course_deg == pytest.approx(0.0, abs=1e-6)
    assert s.by_rule("8") is None  # no duty to act: Rule 8 not scored


def test_stand_on_manoeuvring_early_scores_low():
    tgt = crossing_port((Turn(60.0, 60.0),))
    s = score_encounter(T, sample(own(Turn(30.0, 40.0))), sample(tgt), CFG)
    r17 = s.by_rule("17")
    assert r17.penalties["course_kept"] == 1.0 and r17.score <= 0.05


def test_stand_on_acting_only_when_rule_17b_applies_is_not_penalised_for_it():
    """She does nothing; own ship turns hard to starboard 40 s before the CPA, inside the last minute window."""
    tgt = crossing_port()
    s = score_encounter(T, sample(own(Turn(260.0, 90.0, 6.0))), sample(tgt), CFG)
    r17 = s.by_rule("17")
    assert s.measures.stand_on_until_s <= 260.0
    assert r17.penalties["course_kept"] == 0.0 and r17.penalties["port_turn"] == 0.0


def test_stand_on_slowing_once_her_predicted_cpa_is_a_minute_away_is_not_penalised():
    """She does nothing; own ship keeps course and speed until the predicted time to the CPA is 59 s, then slows
    from 10 to 6 m/s. Slowing moves the run's CPA later, but the duty ended when she judged it (Rule 17(a)(ii)
    at the predicted 60 s), not a minute before the CPA it made."""
    speed = np.where(T < 241.0, 10.0, 6.0)
    north = np.concatenate([[0.0], np.cumsum(speed[:-1] * np.diff(T))])
    slowing = np.column_stack([north, np.zeros_like(T), np.zeros_like(T), speed])
    s = score_encounter(T, slowing, sample(crossing_port()), CFG)
    assert s.encounter is Encounter.STAND_ON and s.measures.t_cpa_s >= 305.0  # the run's CPA, 10 s later
    assert s.measures.stand_on_until_s == pytest.approx(240.0, abs=1.0)
    r17 = s.by_rule("17")
    assert r17.penalties["speed_kept"] == 0.0 and r17.penalties["course_kept"] == 0.0


def test_stand_on_turning_to_port_towards_the_give_way_vessel_is_serious():
    tgt = crossing_port()
    s = score_encounter(T, sample(own(Turn(270.0, -60.0, 6.0))), sample(tgt), CFG)
    assert s.serious and any("17(c)" in x for x in s.by_rule("17").reasons)


def test_the_stand_on_duty_begins_with_the_risk_of_collision_not_at_the_start():
    """Own ship alters 40 deg to starboard at 30 s (for nothing in this test) and holds the new course; a vessel
    from port on a collision course with that new course meets it at 500 s. The duty to keep course and speed
    begins at her entry (t_CPA <= 270 s, i.e. about 230 s): the turn at 30 s is no Rule 17(a)(i) fault."""
    sailed = own(Turn(30.0, 40.0))
    tgt = sample(on_collision_course(sailed, 130.0, 10.0, 500.0))
    s = score_encounter(T, sample(sailed), tgt, CFG, encounter=Encounter.STAND_ON)
    assert s.measures.stand_on_from_s == pytest.approx(500.0 - CFG.duty_t_cpa_s, abs=2.0)
    assert s.measures.stand_on_course_deg < 1.0 and s.by_rule("17").penalties["course_kept"] == 0.0
    late = sample(own(Turn(30.0, 40.0), Turn(300.0, 30.0)))  # and a turn while standing on: a fault
    s2 = score_encounter(T, late, tgt, CFG, encounter=Encounter.STAND_ON)
    assert s2.by_rule("17").penalties["course_kept"] == 1.0


# ---- conflicting obligations: a stand-on vessel and a give-way duty at once ----------------------

def test_a_give_way_duty_towards_another_vessel_ends_the_stand_on_duty_but_not_rule_17c():
    """She (from port) must give way to us and does nothing; a vessel from starboard we must give way to
    meets us at about the same time (entered at 320 - 270 = 50 s). Turning 60 deg to starboard at 60 s for the
    second is no Rule 17(a)(i) fault
    towards the first (Rule 2(b)); with the first alone it is. A port turn stays a 17(c) fault either way."""
    port = sample(crossing_port())
    stbd = sample(on_collision_course(STRAIGHT, 270.0, 10.0, 320.0))
    give_way = sample(own(Turn(60.0, 60.0)))
    alone = score_run(T, give_way, port[None], CFG).encounters[0]
    both = score_run(T, give_way, np.stack([port, stbd]), CFG).encounters
    assert [e.encounter for e in both] == [Encounter.STAND_ON, Encounter.GIVE_WAY]
    assert alone.by_rule("17").penalties["course_kept"] == 1.0
    assert both[0].by_rule("17").penalties["course_kept"] == 0.0
    assert both[0].measures.stand_on_until_s == pytest.approx(50.0, abs=1.0) and not both[0].serious
    to_port = score_run(T, sample(own(Turn(60.0, -60.0))), np.stack([port, stbd]), CFG).encounters[0]
    assert to_port.serious and to_port.by_rule("17").penalties["port_turn"] == 1.0


@pytest.mark.parametrize("meet_s", [100.0, 300.0, 400.0, 550.0])
def test_the_other_duty_begins_where_the_interpreter_would_enter_it(meet_s):
    """Oracle from Paper I eq. 12 on straight lines: a vessel on a collision course meeting us at ``meet_s``
    is entered when t_CPA <= 270 s, i.e. at max(0, meet_s - 270); a vessel passing 1.5 km off never is."""
    port = sample(crossing_port())
    stbd = sample(on_collision_course(STRAIGHT, 270.0, 10.0, meet_s))
    released = released_times(T, sample(STRAIGHT), np.stack([port, stbd]),
                              [Encounter.STAND_ON, Encounter.GIVE_WAY], CFG)
    assert released[1] is None  # only a stand-on duty is released
    assert released[0] == pytest.approx(max(0.0, meet_s - CFG.duty_t_cpa_s), abs=1.0)
    far = sample(on_collision_course(STRAIGHT, 270.0, 10.0, meet_s, miss_m=1500.0))
    assert released_times(T, sample(STRAIGHT), np.stack([port, far]),
                          [Encounter.STAND_ON, Encounter.GIVE_WAY], CFG) == [None, None]


# ---- a route that bends ---------------------------------------------------------------------------

def test_route_course_is_the_nearest_segments_heading():
    route = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])  # north, then east
    pts = np.array([[10.0, 30.0], [500.0, -200.0], [990.0, 500.0], [1300.0, 900.0], [1100.0, -50.0]])
    got = np.degrees(route_course(route, pts))
    assert got == pytest.approx([0.0, 0.0, 90.0, 90.0, 0.0])  # the last: 100 m past the corner, 50 m off
    with pytest.raises(ValueError, match="non-zero length"):
        route_course(np.array([[5.0, 5.0], [5.0, 5.0]]), pts)


def test_a_route_bend_is_no_port_turn_when_the_route_is_known():
    """The route turns 40 deg to port at 100 s; a vessel meets own ship head-on on the new leg at 400 s;
    own ship follows the bend, then alters 40 deg to starboard at 250 s. Measured from the course at the
    start the bend is a 40 deg port turn in a head-on (serious); measured from the route it is none."""
    route_mover = own(Turn(100.0, -40.0))
    tgt = sample(on_collision_course(route_mover, 140.0, 10.0, 400.0))
    sailed = sample(own(Turn(100.0, -40.0), Turn(250.0, 40.0)))
    route = sample(route_mover)[:, :2]
    ho = [Encounter.HEAD_ON]  # the scenario's declared situation (at t = 0, before the bend, she crosses)
    from_start = score_run(T, sailed, tgt[None], CFG, encounters=ho).encounters[0]
    from_route = score_run(T, sailed, tgt[None], CFG, encounters=ho, route_ne=route).encounters[0]
    assert from_start.serious and from_start.measures.port_turn_deg > 30.0
    assert not from_route.serious and from_route.measures.port_turn_deg < CFG.port_deadband_deg  # 1.5: the arc
    assert from_route.measures.max_starboard_deg == pytest.approx(40.0, abs=1.0)
    assert from_route.by_rule("14").score >= 0.9


# ---- overtaking (Rule 13) --------------------------------------------------------------------------

SLOW_AHEAD = Mover(2000.0, 0.0, 0.0, 4.0)


@pytest.mark.parametrize("side_deg", [35.0, -35.0])
def test_overtaking_vessel_keeping_clear_either_side_scores_high(side_deg):
    s = score_encounter(T, sample(own(Turn(10.0, side_deg))), sample(SLOW_AHEAD), CFG)
    assert s.encounter is Encounter.OVERTAKING
    assert s.by_rule("13").score >= 0.9 and s.by_rule("8").score >= 0.9 and not s.serious


@pytest.mark.parametrize(("back_at_s", "port_deg"), [(200.0, -55.0), (250.0, -70.0)])
def test_overtaking_vessel_returning_ahead_of_her_is_penalised_only_before_past_and_clear(back_at_s, port_deg):
    """Past her to starboard, then back across her course line: 677 m ahead of her is past and clear
    (Rule 13(d), overtaking_clear_m), 188 m ahead is cutting in (serious)."""
    s = score_encounter(T, sample(own(Turn(10.0, 35.0), Turn(back_at_s, port_deg))), sample(SLOW_AHEAD), CFG)
    x = s.measures.crossed_ahead_m
    assert x is not None
    r13 = s.by_rule("13")
    if x >= CFG.overtaking_clear_m:
        assert r13.penalties["ahead"] == 0.0 and not s.serious
    else:
        assert x <= CFG.ahead_serious_m and r13.penalties["ahead"] == 1.0 and s.serious


def test_overtaking_vessel_that_holds_on_into_her_scores_zero():
    s = score_encounter(T, sample(STRAIGHT), sample(SLOW_AHEAD), CFG)
    assert s.measures.r_cpa_m < CFG.r_collision_m
    assert s.by_rule("13").score == 0.0 and s.serious


# ---- classification, safety, config, bad input -----------------------------------------------------

@pytest.mark.parametrize("target,expected", [
    ((3000.0, 0.0, math.pi, 5.0), Encounter.HEAD_ON),
    ((2000.0, 2000.0, -math.pi / 2, 10.0), Encounter.GIVE_WAY),        # on the starboard bow, westbound
    ((2000.0, -2000.0, math.pi / 2, 10.0), Encounter.STAND_ON),        # on the port bow, eastbound
    ((1000.0, 0.0, 0.0, 4.0), Encounter.OVERTAKING),                   # slower, dead ahead
    ((-1000.0, 0.0, 0.0, 16.0), Encounter.OVERTAKEN),                  # faster, dead astern
    ((-1000.0, 0.0, math.pi, 10.0), Encounter.NONE),                   # astern, moving away
])
def test_classify_start_matches_the_rule_text_on_textbook_geometries(target, expected):
    assert classify_start((0.0, 0.0, 0.0, 10.0), target) is expected


def test_safety_score_breakpoints_and_monotone():
    assert safety_score(CFG.r_safe_m, CFG) == 1.0
    assert safety_score(CFG.r_near_miss_m, CFG) == pytest.approx(1.0 - CFG.gamma_near_miss)
    assert safety_score(CFG.r_collision_m, CFG) == 0.0 and safety_score(0.0, CFG) == 0.0
    r = np.linspace(0.0, 400.0, 401)
    s = np.array([safety_score(x, CFG) for x in r])
    assert np.all(np.diff(s) >= 0.0) and s.min() == 0.0 and s.max() == 1.0


def test_bundled_config_is_the_defaults_and_bad_values_name_the_key(tmp_path):
    loaded = load_scoring_config()
    assert loaded == ScoringConfig()
    # every field is in the bundled file (so each has its written reason there)
    text = (CONFIG_DIR / "scoring.yaml").read_text()
    assert all(f"  {f.name}:" in text for f in fields(ScoringConfig))
    bad = tmp_path / "s.yaml"
    bad.write_text("scoring:\n  r_safe_m: -1\n")
    with pytest.raises(ConfigError, match=r"s.yaml: 'scoring.r_safe_m'"):
        load(bad, ScoringConfig, section="scoring")
    bad.write_text("scoring:\n  r_near_miss_m: 300\n")
    with pytest.raises(ConfigError, match="r_near_miss_m < r_safe_m"):
        load(bad, ScoringConfig, section="scoring")


def test_bad_trajectories_are_refused():
    o, tg = sample(STRAIGHT), sample(HEAD_ON)
    o_nan = o.copy()
    o_nan[5, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        score_encounter(T, o_nan, tg, CFG)
    with pytest.raises(ValueError, match="matching lengths"):
        score_encounter(T[:-1], o, tg, CFG)
    with pytest.raises(ValueError, match="traffic"):
        score_run(T, o, tg, CFG)


def test_score_run_scores_every_target_and_serialises():
    traffic = np.stack([sample(HEAD_ON), sample(CROSSING_STBD)])
    run = score_run(T, sample(own(Turn(40.0, 60.0))), traffic, CFG, names=["ferry", "trawler"])
    assert [e.encounter for e in run.encounters] == [Encounter.HEAD_ON, Encounter.GIVE_WAY]
    d = json.loads(json.dumps(run.to_dict()))  # plain data, as the metrics JSON carries it
    assert [e["name"] for e in d["encounters"]] == ["ferry", "trawler"]
    assert d["min_score"] == pytest.approx(run.min_score, abs=1e-4) and d["serious"] is run.serious
