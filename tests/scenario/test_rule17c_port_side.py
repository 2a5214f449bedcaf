"""Rule 17(c) in the core: the vessel "on her own port side" is the one the crossing began with on the port
side; the short-term layer's no-port-turn reference stays while the own ship stands on for her, also after
she has crossed ahead to the starboard bow (the rule-17 scenario's -25 deg port turn came when it lapsed)."""

from __future__ import annotations

import math
from types import SimpleNamespace

from companion.colregs.geometry import Situation
from companion.core import AutonomyCore


def _update(label: Situation, bearing_deg: float):
    return SimpleNamespace(situations={1: SimpleNamespace(label=label, bearing_rad=math.radians(bearing_deg))})


def _core():
    return SimpleNamespace(_port_so_ids=set(), _port_stand_on_course=None,
                           short_term=SimpleNamespace(no_port_turn_from=None))


def _step(core, label, bearing_deg, cog_deg=0.0):
    AutonomyCore._rule17_port(core, _update(label, bearing_deg), SimpleNamespace(cog_rad=math.radians(cog_deg)))
    return core.short_term.no_port_turn_from


def test_reference_holds_after_the_give_way_vessel_crosses_the_bow():
    core = _core()
    assert _step(core, Situation.SO, -45.0, cog_deg=1.0) == math.radians(1.0)  # from port: set, own course
    assert _step(core, Situation.SO, -5.0, cog_deg=3.0) == math.radians(1.0)  # the course it stood on with
    assert _step(core, Situation.SO, 10.0) == math.radians(1.0)  # she is ahead to starboard now: still held
    assert _step(core, Situation.SF, 60.0) is None  # the stand-on is over: free


def test_a_stand_on_for_a_vessel_from_starboard_sets_nothing():
    core = _core()
    assert _step(core, Situation.SO, 30.0) is None  # e.g. being overtaken on the starboard side: 17(c) silent
    assert _step(core, Situation.SO, -10.0) == 0.0  # she is on the port side now: the rule's case
