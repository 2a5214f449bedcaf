"""Encounters of a long run scored from where they begin (Paper I eq. 12), not from the run's first seconds."""

import math

import numpy as np

from companion.scenario.encounter_window import encounter_start, score_from_entry
from companion.scenario.scoring import Encounter, ScoringConfig, score_run


def _route_with_a_port_bend():
    """Own ship at 6 m/s: course 20 deg, at t = 60-70 s a planned 20 deg bend to port, then north; a vessel
    crossing from port passes 300 m astern at t = 500 s (she stands on and keeps her course: correct)."""
    t = np.arange(0.0, 701.0, 1.0)
    course = np.where(t < 60, math.radians(20.0), np.where(t < 70, np.radians(20.0 - 2.0 * (t - 60)), 0.0))
    vn, ve = 6.0 * np.cos(course), 6.0 * np.sin(course)
    own = np.column_stack([np.cumsum(vn) - vn[0], np.cumsum(ve) - ve[0], course, np.full(t.size, 6.0)])
    meet = own[500, :2]
    target = np.column_stack([meet[0] - 300.0 + 0.0 * t, meet[1] - 5.0 * (500.0 - t), np.full(t.size, math.pi / 2),
                              np.full(t.size, 5.0)])
    return t, own, target[None]


def test_an_encounter_starts_at_the_entry_criterion():
    t, own, traffic = _route_with_a_port_bend()
    k = encounter_start(own, traffic[0])
    assert 500 - 300 <= t[k] <= 500 - 230  # t_CPA <= 270 s and d_CPA < 900 m (after the bend)


def test_a_planned_bend_long_before_the_encounter_is_not_a_port_turn_for_it():
    t, own, traffic = _route_with_a_port_bend()
    cfg = ScoringConfig()
    whole = score_run(t, own, traffic, cfg, names=["port"], encounters=[Encounter.STAND_ON])
    windowed, starts = score_from_entry(t, own, traffic, cfg, names=["port"], encounters=[Encounter.STAND_ON])
    assert whole.serious  # the whole-run score reads the route's bend as a stand-on vessel turning to port
    assert not windowed.serious and starts[0] > 70.0
    later, _ = score_from_entry(t, own, traffic, cfg, names=["port"], encounters=[Encounter.STAND_ON],
                                earliest_s=400.0)
    assert not later.serious


def test_an_entry_that_exits_again_before_the_closest_approach_does_not_start_the_encounter():
    """Paper I eqs. 12-13: a vessel head-on 300 m to starboard of the own ship's track; the prediction enters
    (t_CPA <= 270 s) at 130 s, the own ship swings 30 deg to starboard at 150-210 s (a manoeuvre for another
    vessel) and back, then both vessels nearly stop for 200 s (t_CPA grows past 290 s: exit) and go on
    (entry again). The encounter is the episode that holds the closest approach: the swing back before it is
    not a port turn in this head-on."""
    t = np.arange(0.0, 1001.0, 1.0)
    slow = (t >= 250) & (t < 450)
    u_own, u_tg = np.where(slow, 0.5, 6.0), np.where(slow, 0.5, 4.0)
    course = np.where((t >= 150) & (t < 210), math.radians(30.0), 0.0)
    vn, ve = u_own * np.cos(course), u_own * np.sin(course)
    own = np.column_stack([np.cumsum(vn) - vn[0], np.cumsum(ve) - ve[0], course, u_own])
    target = np.column_stack([4000.0 - (np.cumsum(u_tg) - u_tg[0]), np.full(t.size, 300.0),
                              np.full(t.size, math.pi), u_tg])
    k = encounter_start(own, target)
    assert 450 <= t[k] < 600, t[k]  # the second entry, after the stop; not 130 s
    assert encounter_start(own, target, t_exit_s=(-20.0, 1e9)) < 150  # without the exit: the first entry
    cfg = ScoringConfig()
    score, starts = score_from_entry(t, own, target[None], cfg, names=["ho"], encounters=[Encounter.HEAD_ON])
    assert starts[0] == t[k] and score.encounters[0].measures.max_port_deg < 1.0


def test_with_the_route_the_bend_is_no_port_turn_whole_run_or_windowed():
    """The planned bend is the route's: measured from the route (its own positions) neither score reads it."""
    t, own, traffic = _route_with_a_port_bend()
    cfg = ScoringConfig()
    route = own[:, :2]
    whole = score_run(t, own, traffic, cfg, names=["port"], encounters=[Encounter.STAND_ON], route_ne=route)
    windowed, _ = score_from_entry(t, own, traffic, cfg, names=["port"], encounters=[Encounter.STAND_ON],
                                   route_ne=route)
    for s in (whole, windowed):
        e = s.encounters[0]
        assert not s.serious and e.measures.port_turn_deg < cfg.port_deadband_deg
        assert e.by_rule("17").penalties["course_kept"] == 0.0
