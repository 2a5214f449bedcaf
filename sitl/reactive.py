"""A simulated vessel's own COLREGs decision: when to give way and to which course (pure).

The traffic vessel reads the encounter from *its* point of view with
:func:`companion.colregs.classify_encounter` (Rules 13-15; the own ship is its target), and when the
rules make it the give-way vessel (crossing with the own ship on its starboard side, Rule 15;
overtaking, Rule 13; head-on, Rule 14) it takes early and substantial action (Rules 8(b), 16): a
starboard course change of at least ``min_turn_deg``, the smallest on a 5 deg grid that opens the
predicted CPA to ``pass_distance_m`` (and, crossing, passes astern of the own ship, Rule 15's "avoid
crossing ahead"). The stand-on vessel keeps course and speed (Rule 17(a)(i)). After the pass it
resumes its route once returning to it no longer closes on the own ship. Angles in radians here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from companion.colregs import ColregsConfig, Duty, Encounter, Situation, classify_encounter
from companion.config import param
from companion.geo import wrap_pi
from companion.state import Track, VesselState

_RULES = ColregsConfig()


class OwnShip(NamedTuple):
    """The own ship's truth as the traffic sees it: NED position (m), course over ground (rad), speed (m/s)."""

    north_m: float
    east_m: float
    course_rad: float
    speed_mps: float


@dataclass(frozen=True)
class ReactiveSpec:
    """When and how far a reactive vessel gives way (Rules 8, 16); ``behaviour: reactive``."""

    risk_d_cpa_m: float = param(900.0, min=0.0, doc="risk of collision: predicted d_CPA below this "
                                                     "(Paper I's entry distance, eq. 12)")
    trigger_range_m: float = param(1500.0, min=0.0, doc="act when the range falls below this ...")
    trigger_t_cpa_s: float = param(240.0, min=0.0, doc="... or t_CPA falls below this, whichever first")
    min_turn_deg: float = param(40.0, min=10.0, max=120.0, doc="smallest course change: substantial, Rule 8(b)")
    max_turn_deg: float = param(100.0, min=10.0, max=150.0)
    pass_distance_m: float = param(500.0, min=0.0, doc="the new course opens the predicted d_CPA to this")
    decision_period_s: float = param(1.0, min=0.1, max=30.0, doc="how often the vessel looks (on a fixed "
                                                                   "grid of simulated time: deterministic)")

    def __post_init__(self):
        if self.max_turn_deg < self.min_turn_deg:
            raise ValueError(f"max_turn_deg {self.max_turn_deg} is below min_turn_deg {self.min_turn_deg}")


def encounter_from_vessel(time_s: float, north_m: float, east_m: float, course_rad: float, speed_mps: float,
                          own: OwnShip) -> Encounter:
    """The encounter with the own ship read from the traffic vessel's side (it is "own ship" here)."""
    me = VesselState(time_s=time_s, north_m=north_m, east_m=east_m, sog_mps=speed_mps, cog_rad=course_rad,
                     heading_rad=course_rad, yaw_rate_rps=0.0)
    them = Track(track_id=0, time_s=time_s, north_m=own.north_m, east_m=own.east_m,
                 v_north_mps=own.speed_mps * math.cos(own.course_rad),
                 v_east_mps=own.speed_mps * math.sin(own.course_rad))
    return classify_encounter(me, them, _RULES)


def gives_way(enc: Encounter) -> bool:
    """Her duty by the rules is to keep out of the way: crossing give-way, overtaking, or head-on."""
    return enc.duty in (Duty.GIVE_WAY, Duty.HEAD_ON)


def _pass(north_m: float, east_m: float, course_rad: float, speed_mps: float, own: OwnShip):
    """(d_CPA, t_CPA, along) of Paper I eqs. 9-10 in scalar form (this runs every decision of every vessel):
    along < 0 when the vessel is astern of the own ship at the CPA; t_CPA = inf without relative motion."""
    vn, ve = speed_mps * math.cos(course_rad), speed_mps * math.sin(course_rad)
    on, oe = own.speed_mps * math.cos(own.course_rad), own.speed_mps * math.sin(own.course_rad)
    dn, de, dvn, dve = north_m - own.north_m, east_m - own.east_m, vn - on, ve - oe
    dv2 = dvn * dvn + dve * dve
    if dv2 < _RULES.min_relative_speed_mps ** 2:
        t = math.inf
        rn, re = dn, de
    else:
        t = -(dn * dvn + de * dve) / (dv2 + _RULES.cpa_epsilon_m2ps2)
        rn, re = dn + dvn * t, de + dve * t
    along = rn * math.cos(own.course_rad) + re * math.sin(own.course_rad)
    return math.hypot(rn, re), t, along


def at_risk(north_m: float, east_m: float, course_rad: float, speed_mps: float, own: OwnShip,
            spec: ReactiveSpec) -> bool:
    """Closing to within ``risk_d_cpa_m`` and inside the trigger range or t_CPA (the cheap gate before the
    rules are read)."""
    d, t, _ = _pass(north_m, east_m, course_rad, speed_mps, own)
    if not (0.0 <= t < math.inf and d < spec.risk_d_cpa_m):
        return False
    return math.hypot(north_m - own.north_m, east_m - own.east_m) <= spec.trigger_range_m or t <= spec.trigger_t_cpa_s


def give_way_course(north_m: float, east_m: float, course_rad: float, speed_mps: float, own: OwnShip,
                    situation: Situation, spec: ReactiveSpec) -> float:
    """The smallest starboard alteration (>= min_turn_deg, 5 deg steps, <= max_turn_deg) that opens the
    predicted d_CPA to ``pass_distance_m`` (crossing: passing astern of the own ship); else the largest."""
    step = 5.0
    n_steps = int(math.floor((spec.max_turn_deg - spec.min_turn_deg) / step + 1e-9))
    turns = [spec.min_turn_deg + step * i for i in range(n_steps + 1)]
    for turn in turns:
        chi = wrap_pi(course_rad + math.radians(turn))
        d, t, along = _pass(north_m, east_m, chi, speed_mps, own)
        clear = d >= spec.pass_distance_m or not (t >= 0.0)
        if clear and (situation is not Situation.GW or along < 0.0 or not (t >= 0.0)):
            return chi
    return wrap_pi(course_rad + math.radians(spec.max_turn_deg))


def may_resume(north_m: float, east_m: float, course_rad: float, resume_course_rad: float, speed_mps: float,
               own: OwnShip, spec: ReactiveSpec) -> bool:
    """After the pass: the range opens on the avoidance course and steering back does not close in
    to within ``pass_distance_m`` again."""
    _, t_now, _ = _pass(north_m, east_m, course_rad, speed_mps, own)
    if t_now >= 0.0:
        return False
    d, t, _ = _pass(north_m, east_m, resume_course_rad, speed_mps, own)
    return not (t >= 0.0) or d >= spec.pass_distance_m
