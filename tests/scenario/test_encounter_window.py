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
