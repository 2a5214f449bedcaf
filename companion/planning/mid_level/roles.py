"""What each COLREGs label asks of the mid-level NLP (Paper I eqs. 23, 27-28, 31).

This is the one place that maps the interpreter's labels to the potential sets
O_HO, O_GW, O_SO, O_EM and to "constrained by a moving ellipse" (every obstacle not in SO or EM; SO too
while another obstacle is HO or GW).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from companion.colregs.geometry import MANOEUVRE_DUTIES, Duty, Situation


@dataclass(frozen=True)
class ObstacleRole:
    """One track's part in the NLP: constrained (eq. 31), potential 'HO' / 'GW' / None (eqs. 24, 26),
    amplify 'SO' / 'EM' / None (the control-cost terms of eqs. 27-28)."""

    track_id: int
    label: Situation
    constrained: bool
    potential: str | None
    amplify: str | None


def roles_from_labels(labels: Mapping[int, Situation]) -> dict[int, ObstacleRole]:
    """Paper I: HO -> V_HO, GW -> V_GW, SO -> V_SO and no constraint, EM -> V_EM and no constraint
    (left to the short-term layer), SF / OT -> constraint only.

    Our addition (the paper is silent on it): while any obstacle is HO or GW the own ship manoeuvres
    anyway, and a stand-on obstacle keeps its ellipse constraint (eq. 31) so that the give-way manoeuvre
    and the return to the nominal trajectory do not cut close ahead of it (Rules 8(d), 17(c)). Paper I
    leaves SO out of eq. 31 because standing on means not manoeuvring; with a give-way duty at the same
    time the plan left the stand-on vessel 157 m away, 280 m ahead of it (our m02)."""
    manoeuvring = any(label in (Situation.HO, Situation.GW) for label in labels.values())
    out = {}
    for tid, label in labels.items():
        out[tid] = ObstacleRole(
            tid, label, constrained=label is not Situation.EM and (label is not Situation.SO or manoeuvring),
            potential={Situation.HO: "HO", Situation.GW: "GW"}.get(label),
            amplify={Situation.SO: "SO", Situation.EM: "EM"}.get(label))
    return out


def labels_of(update) -> dict[int, Situation]:
    """Labels from a ColregsInterpreter.update() result (the interpreter's API today)."""
    return {tid: s.label for tid, s in update.situations.items()}


def stand_on_until(situations: Mapping, time_s: float) -> float | None:
    """Rule 17(a)(i) for the mid level: while own ship stands on (SO, or OT when she is overtaken) and has no
    duty to manoeuvre for anyone else, she keeps her course and speed until the latest stand-on CPA
    (``time_s`` + the largest t_CPA; inf when one never comes). None: nothing to stand on for, or a
    give-way / head-on / emergency duty beside it (that duty comes first, as in the short-term layer's gate).
    ``situations``: track id -> TrackSituation of the interpreter at ``time_s``."""
    duties = [s.duty for s in situations.values()]
    if Duty.STAND_ON not in duties or any(d in MANOEUVRE_DUTIES for d in duties):
        return None
    return time_s + max(max(s.t_cpa_s, 0.0) for s in situations.values() if s.duty is Duty.STAND_ON)


def no_port_turn_until(situations: Mapping, time_s: float, after_cpa_s: float = 20.0) -> float | None:
    """Rules 14(a) and 17(c) for the mid level: until when a plan must not turn to port of the course own ship
    had as the restriction began. A head-on vessel (HO) not yet passed: her CPA + ``after_cpa_s`` (the HO exit
    window, Paper I Table 2: t_CPA -20 s), as the short-term layer's filter; a stand-on duty towards a vessel on
    the port side: her CPA. None: no such vessel (or all passed). The latest of them."""
    ends = [time_s + s.t_cpa_s + after_cpa_s for s in situations.values()
            if s.label is Situation.HO and math.isfinite(s.t_cpa_s) and s.t_cpa_s + after_cpa_s > 0.0]
    ends += [time_s + s.t_cpa_s for s in situations.values()
             if s.duty is Duty.STAND_ON and s.bearing_rad < 0.0 and math.isfinite(s.t_cpa_s) and s.t_cpa_s > 0.0]
    return max(ends) if ends else None
