"""Rule 17 for the short-term layer: when the stand-on vessel keeps her course and speed, and when she may,
then must, act.

Paper I divides the labour (Sec. 4, thesis lines 4031-4033, 4219): the mid level obeys the first part of
Rule 17 (it disregards a stand-on obstacle and keeps course and speed), the BC-MPC handles the second part.
Paper I's BC-MPC has no stand-on logic ("will hence maneuver in stand-on situations if we come sufficiently
close"); with its 80 s horizon it manoeuvres as soon as the give-way vessel's margin region enters the
horizon: 584 m, about 100 s before the CPA in config/scenarios/rule-17-stand-on.yaml, while Rule 17(a)(i)
still says keep course and speed. Here each vessel own ship stands on for (label SO, or OT when she
overtakes own ship: Duty.STAND_ON) is in one of two phases:

- HOLD (Rule 17(a)(i)): the short-term layer plans without her, as the mid level does (no constraint, only
  the control-cost gain K_SO, Paper I eqs. 27-28), so it follows its trajectory: course and speed kept.
- FREE (Rule 17(a)(ii) and (b)): she is given back to the short-term layer, which then acts as Paper F/I's
  BC-MPC does (with Rule 17(c), no port turn for a vessel on the port side: ``no_port_turn_from``).

HOLD ends, and FREE is latched while the stand-on duty lasts, at the first of

- (a)(ii) "apparent": her t_CPA below ``apparent_t_cpa_s`` or her range below ``apparent_range_m``
  (Rule 16 asks the give-way vessel for early action; one that has not acted by then is late on any
  reading, see config/colregs.yaml ``stand_on``);
- (b) "must act": own ship, keeping her course and speed, is predicted inside the give-way vessel's safety
  region D1 (Paper F eq. 33) within ``must_act_s``: Paper I scenario 2's "the BC-MPC algorithm maneuvers to
  avoid collision when the obstacle gets so close that the safety margins of the BC-MPC algorithm is
  violated", read within the step the BC-MPC commits to (its first level, T_1 = 20 s);
- own ship has a duty to manoeuvre for another vessel (give-way, head-on, emergency): the stand-on duty
  does not free her from it (Paper F sim. 2, thesis line 3106), and the mid level keeps the stand-on
  vessel's constraint then (roles.py): the short-term layer keeps her in view too.

Pure: situations and tracks in, the held track ids out; the caller (the autonomy core) owns the clock.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from companion.colregs.geometry import MANOEUVRE_DUTIES, Duty
from companion.config import param
from companion.planning.ship_domain import ShipDomain, body_frame, region_size
from companion.state import Track, VesselState

HOLD, FREE = "hold", "free"


@dataclass(frozen=True)
class StandOnConfig:
    """Section ``stand_on`` of config/colregs.yaml: the Rule 17 phases of the short-term layer."""

    enabled: bool = param(True, doc="false: Paper I's BC-MPC literally (acts whenever its horizon sees a conflict)")
    apparent_t_cpa_s: float = param(60.0, min=0.0, doc="Rule 17(a)(ii): free to act once the give-way vessel's "
                                                        "t_CPA is below this")
    apparent_range_m: float = param(450.0, min=0.0, doc="Rule 17(a)(ii): free to act once her range is below this")
    must_act_s: float = param(20.0, min=0.0, doc="Rule 17(b): free to act when own ship, keeping course and "
                                                 "speed, enters her safety region D1 within this (BC-MPC T_1)")
    sample_s: float = param(1.0, min=0.1, max=10.0, doc="time step of the Rule 17(b) prediction")


@dataclass(frozen=True)
class PhaseChange:
    """A track's stand-on phase changed: ``reason`` is the operator's text."""

    track_id: int
    phase: str
    reason: str


def enters_safety_region(own: VesselState, track: Track, horizon_s: float, domain: ShipDomain,
                         sample_s: float = 1.0) -> bool:
    """Own ship on constant course and speed from ``own.time_s``, the track on constant velocity: is own ship
    inside the track's safety region D1 (Paper F eq. 33, k = 1) at some time within ``horizon_s``?"""
    t = np.arange(0.0, horizon_s + 1e-9, sample_s)
    dt_tr = own.time_s - track.time_s
    rel_n = (own.north_m - track.north_m - track.v_north_mps * dt_tr
             + (own.sog_mps * math.cos(own.cog_rad) - track.v_north_mps) * t)
    rel_e = (own.east_m - track.east_m - track.v_east_mps * dt_tr
             + (own.sog_mps * math.sin(own.cog_rad) - track.v_east_mps) * t)
    x, y = body_frame(rel_n, rel_e, math.atan2(track.v_east_mps, track.v_north_mps))
    d1 = region_size(x, y, domain.a_m[1], domain.b_m[1], domain.b_m[1] + domain.d_colregs_m)
    return bool((np.hypot(x, y) < d1).any())


@dataclass
class StandOnGate:
    """Per track own ship stands on for: HOLD or FREE (latched until the stand-on duty ends)."""

    config: StandOnConfig
    domain: ShipDomain
    phases: dict[int, str] = field(default_factory=dict)

    def update(self, situations: Mapping, own: VesselState, tracks: Iterable[Track]) -> list[PhaseChange]:
        """New phases from the interpreter's ``situations`` (track id -> TrackSituation, at own-ship time) and
        the tracks they were evaluated on; returns the changes (a new hold, a release and why)."""
        by_id = {tr.track_id: tr for tr in tracks}
        stand_on = {k: s for k, s in situations.items() if s.duty is Duty.STAND_ON}
        must_manoeuvre = [k for k, s in situations.items() if s.duty in MANOEUVRE_DUTIES]
        changes = []
        for k in list(self.phases):
            if k not in stand_on:
                del self.phases[k]
        for k, s in stand_on.items():
            if self.phases.get(k) == FREE:
                continue
            why = self._release(s, own, by_id.get(k), must_manoeuvre)
            phase = FREE if why else HOLD
            if self.phases.get(k) != phase:
                changes.append(PhaseChange(k, phase, why or "Rule 17(a)(i): keeping course and speed"))
            self.phases[k] = phase
        return changes

    def _release(self, s, own: VesselState, track: Track | None, must_manoeuvre: list) -> str | None:
        c = self.config
        if not c.enabled:
            return "stand-on hold disabled"
        if must_manoeuvre:
            return f"a duty to manoeuvre for track {must_manoeuvre[0]}"
        if 0.0 <= s.t_cpa_s <= c.apparent_t_cpa_s:
            return f"Rule 17(a)(ii): not giving way, t_CPA {s.t_cpa_s:.0f} s"
        if s.range_m <= c.apparent_range_m:
            return f"Rule 17(a)(ii): not giving way, range {s.range_m:.0f} m"
        if track is not None and enters_safety_region(own, track, c.must_act_s, self.domain, c.sample_s):
            return f"Rule 17(b): her safety region within {c.must_act_s:.0f} s"
        return None

    def held(self) -> set[int]:
        """Track ids the short-term layer plans without (HOLD)."""
        return {k for k, p in self.phases.items() if p == HOLD}

    def planned_tracks(self, tracks: Iterable[Track]) -> tuple[Track, ...]:
        """The tracks the short-term layer plans with: all but the held ones."""
        held = self.held()
        return tuple(tr for tr in tracks if tr.track_id not in held)
