"""COLREGs protocol score per encounter and rule, in the style of Woerner et al. (2018).

Woerner, Benjamin, Novitzky and Leonard, "Quantifying protocol evaluation for autonomous collision
avoidance" (Autonomous Robots 43(4), 2019, online 2018) score a run from the vessels' tracks: a
safety score from the range at the closest point of approach (CPA) times penalty factors for a delayed
action, an action too small to be readily apparent, a port turn in a head-on, a give-way vessel
crossing ahead, a stand-on vessel leaving its course or speed. We use those terms; their exact
formulas and numbers were not available to us, so every formula below is ours, written out in
docs/scoring.md, with every number a config entry (config/scoring.yaml, section ``scoring``).

Pure numpy: trajectories in, typed values out; no clock, no files (except :func:`load_scoring_config`).

Use::

    cfg = load_scoring_config()
    run = score_run(log.times_s, log.own, log.traffic, cfg, names=[v.name for v in sc.traffic])
    run.min_score, run.serious, [e.score for e in run.encounters]

Trajectories are arrays sampled at common times ``t_s`` (T,): rows of (north_m, east_m, course_rad,
speed_mps), course over ground clockwise from north (the RunLog ``own`` (T, 4) and ``traffic`` (V, T, 4)).

Terms (per target; t_0 the first sample, t_c the time of the actual CPA, the minimum range):

- S_safety(r_CPA): 1 for r >= r_safe, linear to 1 - gamma_nm at r_near_miss, linear to 0 at r_collision.
- Nominal course/speed chi_0, U_0: the mean over ``nominal_window_s`` from t_0, up to the first sample off
  the first one by an onset (an action begun at t_0 is not averaged in). Given own ship's route
  (``route_ne``), the nominal course at each sample is instead that of the route's nearest segment
  (:func:`route_course`): a route that bends is no manoeuvre. The action onset t_a is
  the first sample in [t_0, t_c] with |chi - chi_0| >= onset_course or |U - U_0| >= onset_speed * U_0.
- Action required: the CPA predicted at t_0 (Paper I eqs. 9-10, straight lines) is closer than
  ``action_required_d_cpa_m`` and ahead in time. Otherwise P_delay = P_apparent = 0.
- P_delay = min(P_t, P_r), P_t = clip((t_early - tau_a)/(t_early - t_late)), tau_a the t_CPA predicted
  at onset; P_r likewise with the range at onset. No action at all: 1.
- P_apparent = min(P_chi, P_U), P_chi = clip(1 - dchi_max / apparent_course), P_U = clip(1 - dU_max /
  (apparent_speed U_0)); dchi_max the largest course change (either side, for Rule 14 starboard only)
  in [t_0, t_c].
- P_port (Rule 14; and Rule 17(c) for a crossing give-way vessel on our port side):
  clip((port_max - port_deadband)/(port_full - port_deadband)), port_max the largest port change.
- P_ahead (Rules 15 and 13): own ship crossing the other's course line ahead of her at distance x:
  clip((ahead_ok - x)/(ahead_ok - ahead_serious)); 0 if it never crosses ahead. Overtaking, ahead_ok is
  overtaking_clear (Rule 13(d): the duty lasts until past and clear; a return to a shared route 1 km ahead
  of her is no fault).
- P_course, P_speed (Rule 17(a)(i)): the largest course / relative speed change from the course and speed
  own ship had when the stand-on duty began (the first risk of collision: the interpreter's entry
  criterion, see ``risk_of_collision``) until it ends (the predicted time to CPA, straight lines from the states at that sample, < stand_on_free_t_s,
  or range < stand_on_free_r_m, or the CPA passed), through the deadband/full
  ramp. In a run with several vessels the duty also ends when own ship must keep out of the way of
  another one (:func:`released_times`): Rule 17(a)(i) is a rule "where one of two vessels" gives way;
  with a head-on, give-way or overtaking duty towards a third vessel at risk of collision the stand-on
  vessel cannot keep her course and speed and meet it (Rule 2(b)). The 17(c) port-turn term stays.

Rule score = S_safety * prod(1 - w_k P_k) over its terms; Rule 8 (observability) has no safety factor.
A ``serious`` flag marks a clear violation: a port turn of port_full or more in a head-on or, standing
on, away from a vessel on our port side (17(c)); crossing ahead of a stand-on or overtaken vessel at
ahead_serious or closer; a pass inside r_collision.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import numpy as np

from companion.colregs.config import ColregsConfig
from companion.colregs.cpa import distance_at, time_to_cpa
from companion.colregs.geometry import Situation, relative_bearing
from companion.colregs.situation import classify_encounter
from companion.config import CONFIG_DIR, load, param
from companion.geo import wrap_pi
from companion.state import Track, VesselState


@dataclass(frozen=True)
class ScoringConfig:
    """The scorer's parameters (config/scoring.yaml explains each; all are our choices unless noted)."""

    nominal_window_s: float = param(5.0, min=0.0, doc="nominal course/speed: mean over this from the start")
    onset_course_deg: float = param(5.0, min=0.0, max=90.0, doc="course change that marks an action")
    onset_speed_frac: float = param(0.1, min=0.0, max=1.0, doc="relative speed change that marks an action")
    action_required_d_cpa_m: float = param(900.0, min=0.0, doc="Paper I Table 2 d_CPA entry criterion")
    duty_t_cpa_s: float = param(270.0, min=0.0, doc="Paper I Table 2 t_CPA entry criterion: the risk of collision "
                                "of the port-turn terms and of a duty that ends a stand-on duty (released_times)")
    r_safe_m: float = param(200.0, min=0.0, doc="S_safety = 1 from here (issue 14 median pass)")
    r_near_miss_m: float = param(100.0, min=0.0, doc="S_safety = 1 - gamma_near_miss (issue 14 minimum)")
    r_collision_m: float = param(15.0, min=0.0, doc="S_safety = 0 (sum of half-lengths)")
    gamma_near_miss: float = param(0.5, min=0.0, max=1.0, doc="safety lost between r_safe and r_near_miss")
    t_early_s: float = param(180.0, min=0.0, doc="action this long before the CPA: no delay penalty")
    t_late_s: float = param(60.0, min=0.0, doc="action this close in time: full delay penalty")
    r_early_m: float = param(2000.0, min=0.0, doc="action this far away: no delay penalty")
    r_late_m: float = param(600.0, min=0.0, doc="action this close: full delay penalty")
    apparent_course_deg: float = param(30.0, min=0.1, max=180.0, doc="readily apparent course change (Rule 8(b))")
    apparent_speed_frac: float = param(0.5, min=0.01, max=1.0, doc="readily apparent relative speed change")
    port_deadband_deg: float = param(5.0, min=0.0, max=90.0, doc="port change costing nothing")
    port_full_deg: float = param(15.0, min=0.1, max=180.0, doc="port change costing everything (serious)")
    ahead_ok_m: float = param(1500.0, min=0.0, doc="crossing ahead this far: no penalty")
    ahead_serious_m: float = param(500.0, min=0.0, doc="crossing ahead this close: full penalty, serious")
    overtaking_clear_m: float = param(600.0, min=0.0, doc="Rule 13(d) past and clear: an overtaking vessel crossing "
                                      "the overtaken one's course line this far ahead of her is not penalised "
                                      "(config/colregs.yaml ot_clear_range_m, the mid level's 600 m ellipse)")
    stand_on_course_deadband_deg: float = param(5.0, min=0.0, max=90.0)
    stand_on_course_full_deg: float = param(20.0, min=0.1, max=180.0)
    stand_on_speed_deadband_frac: float = param(0.1, min=0.0, max=1.0)
    stand_on_speed_full_frac: float = param(0.3, min=0.01, max=1.0)
    stand_on_free_t_s: float = param(60.0, min=0.0, doc="stand-on duty ends when the predicted time to "
                                                  "the CPA (straight lines from the states then) is below this")
    stand_on_free_r_m: float = param(450.0, min=0.0, doc="stand-on duty ends at this range (2 x d_crit)")
    w_delay: float = param(0.5, min=0.0, max=1.0)
    w_apparent: float = param(0.5, min=0.0, max=1.0)
    w_port: float = param(1.0, min=0.0, max=1.0)
    w_ahead: float = param(1.0, min=0.0, max=1.0)
    w_stand_on_course: float = param(1.0, min=0.0, max=1.0)
    w_stand_on_speed: float = param(1.0, min=0.0, max=1.0)
    w_stand_on_port: float = param(1.0, min=0.0, max=1.0)

    def __post_init__(self) -> None:
        pairs = [("r_collision_m", "r_near_miss_m"), ("r_near_miss_m", "r_safe_m"), ("t_late_s", "t_early_s"),
                 ("r_late_m", "r_early_m"), ("port_deadband_deg", "port_full_deg"),
                 ("ahead_serious_m", "ahead_ok_m"), ("ahead_serious_m", "overtaking_clear_m"),
                 ("stand_on_course_deadband_deg", "stand_on_course_full_deg"),
                 ("stand_on_speed_deadband_frac", "stand_on_speed_full_frac")]
        for lo, hi in pairs:
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f"need {lo} < {hi}, got {getattr(self, lo)} and {getattr(self, hi)}")


def load_scoring_config(path: str | Path | None = None) -> ScoringConfig:
    """Section ``scoring`` of ``path`` (default config/scoring.yaml)."""
    return load(path or CONFIG_DIR / "scoring.yaml", ScoringConfig, section="scoring")


class Encounter(Enum):
    """Own ship's role towards one target, from the geometry at the start of the run."""

    NONE = "none"                  # no rule applies (moving apart, or no relative motion)
    HEAD_ON = "head-on"            # Rule 14
    GIVE_WAY = "crossing-give-way"  # Rules 15, 16: she is on our starboard side
    STAND_ON = "crossing-stand-on"  # Rule 17: she is on our port side and gives way
    OVERTAKING = "overtaking"      # Rule 13: we overtake her and keep out of the way
    OVERTAKEN = "overtaken"        # Rules 13, 17: she overtakes us, we stand on

    @property
    def rule(self) -> str:
        return _RULE[self]


_RULE = {Encounter.NONE: "none", Encounter.HEAD_ON: "14", Encounter.GIVE_WAY: "15/16",
         Encounter.STAND_ON: "17", Encounter.OVERTAKING: "13", Encounter.OVERTAKEN: "13/17"}
#: the encounters in which own ship must act (and Rule 8 is scored)
ACTING = (Encounter.HEAD_ON, Encounter.GIVE_WAY, Encounter.OVERTAKING)


def classify_start(own_row: Sequence[float], target_row: Sequence[float],
                   colregs: ColregsConfig | None = None) -> Encounter:
    """The encounter at one instant from (north_m, east_m, course_rad, speed_mps) of both vessels.

    The ONE place the scorer asks companion.colregs for the geometric situation: Rules 13-15 from both
    ships' views (``classify_encounter``; the overtaking role from the geometry, not from speed).
    """
    n, e, chi, u = (float(x) for x in own_row)
    tn, te, tchi, tu = (float(x) for x in target_row)
    own = VesselState(0.0, n, e, u, chi, chi, 0.0)
    target = Track(1, 0.0, tn, te, tu * math.cos(tchi), tu * math.sin(tchi))
    enc = classify_encounter(own, target, colregs)
    if enc.situation is Situation.OT:
        return Encounter.OVERTAKING if enc.overtaking else Encounter.OVERTAKEN
    return {Situation.HO: Encounter.HEAD_ON, Situation.GW: Encounter.GIVE_WAY,
            Situation.SO: Encounter.STAND_ON}.get(enc.situation, Encounter.NONE)


@dataclass(frozen=True)
class Measures:
    """The numbers behind one encounter's scores (SI units, angles in degrees, + to starboard)."""

    t_cpa_s: float                  # time of the actual CPA (minimum range)
    r_cpa_m: float                  # the minimum range
    predicted_d_cpa_m: float        # CPA predicted at the start (straight lines)
    action_required: bool
    onset_s: float | None           # time the own ship's action began (None: no action)
    onset_range_m: float | None
    onset_t_cpa_s: float | None     # t_CPA predicted at onset
    max_starboard_deg: float        # largest course change to starboard in [t_0, t_c]
    max_port_deg: float             # largest course change to port in [t_0, t_c]
    max_speed_change_frac: float    # largest |U - U_0| / U_0 in [t_0, t_c]
    crossed_ahead_m: float | None   # distance ahead of the target where own ship crossed her course line
    passed_to_port: bool            # the target was on our port side at the CPA
    stand_on_course_deg: float | None  # largest course change while standing on (Rule 17 only)
    stand_on_speed_frac: float | None
    stand_on_until_s: float | None
    port_turn_deg: float = 0.0      # largest course change to port in [t_0, t_c] while a risk of collision exists
    stand_on_from_s: float | None = None  # the stand-on duty began (the first risk of collision)


@dataclass(frozen=True)
class RuleScore:
    """One rule's score in [0, 1], its penalty terms P_k in [0, 1], and why it is serious (if it is)."""

    rule: str
    score: float
    penalties: dict[str, float]
    serious: bool
    reasons: tuple[str, ...] = ()


@dataclass(frozen=True)
class EncounterScore:
    """The scores of own ship towards one target."""

    target: int
    name: str
    encounter: Encounter
    safety: float
    rules: tuple[RuleScore, ...]
    measures: Measures

    @property
    def rule(self) -> str:
        return self.encounter.rule

    @property
    def score(self) -> float:
        """The lowest of the rule scores (the safety score where no rule applies)."""
        return min((r.score for r in self.rules), default=self.safety)

    @property
    def serious(self) -> bool:
        return any(r.serious for r in self.rules)

    def by_rule(self, rule: str) -> RuleScore | None:
        return next((r for r in self.rules if r.rule == rule), None)


@dataclass(frozen=True)
class RunScore:
    encounters: tuple[EncounterScore, ...] = field(default_factory=tuple)

    @property
    def min_score(self) -> float:
        return min((e.score for e in self.encounters), default=1.0)

    @property
    def serious(self) -> bool:
        return any(e.serious for e in self.encounters)

    def to_dict(self) -> dict:
        """Plain data for the metrics JSON."""
        out = []
        for e in self.encounters:
            out.append({
                "target": e.target, "name": e.name, "encounter": e.encounter.value, "rule": e.rule,
                "score": round(e.score, 4), "safety": round(e.safety, 4), "serious": e.serious,
                "rules": [{"rule": r.rule, "score": round(r.score, 4), "serious": r.serious,
                           "penalties": {k: round(v, 4) for k, v in r.penalties.items()},
                           "reasons": list(r.reasons)} for r in e.rules],
                "measures": {k: (round(v, 3) if isinstance(v, float) else v)
                             for k, v in vars(e.measures).items()},
            })
        return {"min_score": round(self.min_score, 4), "serious": self.serious, "encounters": out}


def _ramp(x: float, zero_at: float, one_at: float) -> float:
    """0 at ``zero_at``, 1 at ``one_at``, linear between, clipped (either direction)."""
    return float(np.clip((x - zero_at) / (one_at - zero_at), 0.0, 1.0))


def safety_score(r_cpa_m: float, cfg: ScoringConfig) -> float:
    """S_safety(r_CPA), piecewise linear (Woerner's form, our ranges)."""
    if r_cpa_m >= cfg.r_safe_m:
        return 1.0
    if r_cpa_m >= cfg.r_near_miss_m:
        return 1.0 - cfg.gamma_near_miss * _ramp(r_cpa_m, cfg.r_safe_m, cfg.r_near_miss_m)
    return (1.0 - cfg.gamma_near_miss) * (1.0 - _ramp(r_cpa_m, cfg.r_near_miss_m, cfg.r_collision_m))


def _check(name: str, arr: np.ndarray, shape_tail: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(arr, dtype=float)
    if a.ndim != 1 + len(shape_tail) or a.shape[1:] != shape_tail:
        raise ValueError(f"{name}: expected shape (..., {', '.join(map(str, shape_tail))}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: non-finite values")
    return a


def _crossed_ahead(own: np.ndarray, tgt: np.ndarray) -> float | None:
    """Smallest distance ahead of the target at which own ship crossed her course line (None: never)."""
    rn, re = own[:, 0] - tgt[:, 0], own[:, 1] - tgt[:, 1]
    c, s = np.cos(tgt[:, 2]), np.sin(tgt[:, 2])
    x = rn * c + re * s          # ahead of the target
    y = -rn * s + re * c         # to her starboard
    k = np.nonzero(y[:-1] * y[1:] < 0.0)[0]
    if k.size == 0:
        return None
    f = y[k] / (y[k] - y[k + 1])
    xc = x[k] + f * (x[k + 1] - x[k])
    ahead = xc[xc > 0.0]
    return float(ahead.min()) if ahead.size else None


def route_course(route_ne: np.ndarray, own_ne: np.ndarray) -> np.ndarray:
    """(T,) the course (rad) of the route's segment nearest own ship at each sample: the course its route asks
    for there, against which a course change is measured on a route that bends (the high-level plan round an
    island, a mission's legs). ``route_ne`` (P, 2) the route's points, north/east; ``own_ne`` (T, 2).
    Raises ValueError for a route without a segment of non-zero length."""
    pts = np.asarray(route_ne, dtype=float)
    own_ne = np.asarray(own_ne, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"route: expected (P, 2) points, got {pts.shape}")
    d = np.diff(pts, axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 1e-6
    if not keep.any():
        raise ValueError("route: no segment of non-zero length")
    a, d = pts[:-1][keep], d[keep]
    heading = np.arctan2(d[:, 1], d[:, 0])
    out = np.empty(len(own_ne))
    for k0 in range(0, len(own_ne), 2048):  # (chunk, S) distances: bounded memory on long runs
        p = own_ne[k0:k0 + 2048, None, :]
        u = np.clip(np.sum((p - a) * d, axis=2) / np.sum(d * d, axis=1), 0.0, 1.0)
        gap = p - (a + u[..., None] * d)
        out[k0:k0 + 2048] = heading[np.argmin(np.sum(gap * gap, axis=2), axis=1)]
    return out


def _relative(own: np.ndarray, target: np.ndarray):
    """Relative position and velocity of ``target`` seen from ``own`` (rows north, east, course, speed)."""
    dp_n, dp_e = target[:, 0] - own[:, 0], target[:, 1] - own[:, 1]
    dv_n = target[:, 3] * np.cos(target[:, 2]) - own[:, 3] * np.cos(own[:, 2])
    dv_e = target[:, 3] * np.sin(target[:, 2]) - own[:, 3] * np.sin(own[:, 2])
    return dp_n, dp_e, dv_n, dv_e


def risk_of_collision(own: np.ndarray, target: np.ndarray, cfg: ScoringConfig) -> np.ndarray:
    """(T,) bool: at each sample the CPA is ahead, within ``duty_t_cpa_s`` and predicted (straight lines,
    Paper I eqs. 9-10, true states) closer than ``action_required_d_cpa_m``: the interpreter's entry
    criterion (Paper I eq. 12)."""
    dp_n, dp_e, dv_n, dv_e = _relative(own, target)
    t_cpa = time_to_cpa(dp_n, dp_e, dv_n, dv_e)
    return ((t_cpa >= 0.0) & (t_cpa <= cfg.duty_t_cpa_s)
            & (distance_at(dp_n, dp_e, dv_n, dv_e, np.maximum(t_cpa, 0.0)) < cfg.action_required_d_cpa_m))


def released_times(t_s: np.ndarray, own: np.ndarray, traffic: np.ndarray, encounters: Sequence[Encounter],
                   cfg: ScoringConfig) -> list[float | None]:
    """For each target own ship stands on for (crossing stand-on, overtaken), the first time at which it must
    keep out of the way of **another** vessel (an ACTING encounter with a risk of collision before her closest
    approach, entered as the interpreter enters it: d_CPA and 0 <= t_CPA <= ``duty_t_cpa_s``, Paper I eq. 12): its stand-on duty ends there (module docstring, Rule 2(b)). None for the other targets and when
    no such duty arises. ``traffic`` (V, T, 4), ``encounters`` one per target."""
    t = np.asarray(t_s, dtype=float)
    first_duty: list[float | None] = []
    for j, enc in enumerate(encounters):
        if enc not in ACTING:
            first_duty.append(None)
            continue
        k_cpa = int(np.argmin(np.hypot(traffic[j, :, 0] - own[:, 0], traffic[j, :, 1] - own[:, 1])))
        risk = risk_of_collision(own, traffic[j], cfg)[:k_cpa + 1]
        first_duty.append(float(t[int(np.argmax(risk))]) if risk.any() else None)
    out: list[float | None] = []
    for i, enc in enumerate(encounters):
        others = [d for j, d in enumerate(first_duty) if j != i and d is not None]
        out.append(min(others) if enc in (Encounter.STAND_ON, Encounter.OVERTAKEN) and others else None)
    return out


def score_encounter(t_s: np.ndarray, own: np.ndarray, target: np.ndarray, cfg: ScoringConfig, *,
                    encounter: Encounter | None = None, colregs: ColregsConfig | None = None,
                    index: int = 0, name: str = "", released_s: float | None = None,
                    route_course_rad: np.ndarray | None = None) -> EncounterScore:
    """Score own ship (T, 4) against one target (T, 4) sampled at ``t_s`` (T,).

    ``encounter`` overrides the classification at the first sample (e.g. a scenario's declared situation).
    ``released_s``: a stand-on duty ends at this time at the latest (a duty towards another vessel,
    :func:`released_times`). ``route_course_rad`` (T,): the course own ship's route asks for at each sample
    (:func:`route_course`); course changes are then measured from it instead of from the course at the start.
    Raises ValueError on mismatched shapes, non-finite values, fewer than two samples or time not increasing.
    """
    t = np.asarray(t_s, dtype=float)
    own = _check("own", own, (4,))
    target = _check("target", target, (4,))
    if t.ndim != 1 or t.size < 2 or own.shape[0] != t.size or target.shape[0] != t.size:
        raise ValueError(f"need >= 2 samples and matching lengths: t {t.shape}, own {own.shape}, "
                         f"target {target.shape}")
    if not np.all(np.diff(t) > 0.0):
        raise ValueError("times must increase")
    enc = encounter if encounter is not None else classify_start(own[0], target[0], colregs)

    rng = np.hypot(target[:, 0] - own[:, 0], target[:, 1] - own[:, 1])
    kc = int(np.argmin(rng))
    r_cpa, t_c = float(rng[kc]), float(t[kc])
    safety = safety_score(r_cpa, cfg)

    dp_n, dp_e, dv_n, dv_e = _relative(own, target)
    t_cpa_pred = time_to_cpa(dp_n, dp_e, dv_n, dv_e)
    d_cpa0 = float(distance_at(dp_n[0], dp_e[0], dv_n[0], dv_e[0], max(float(t_cpa_pred[0]), 0.0)))
    required = bool(np.isfinite(t_cpa_pred[0]) and t_cpa_pred[0] > 0.0 and d_cpa0 < cfg.action_required_d_cpa_m)

    # the window stops at the first sample off the first one by an onset: a manoeuvre begun inside it
    # (a planner acting at t_0) must not shift the nominal and turn a return to the route into a "port turn"
    off0 = ((np.abs(np.degrees(wrap_pi(own[:, 2] - own[0, 2]))) >= cfg.onset_course_deg)
            | (np.abs(own[:, 3] - own[0, 3]) >= cfg.onset_speed_frac * max(float(own[0, 3]), 1e-6)))
    k_off = int(np.argmax(off0)) if off0.any() else t.size
    nominal = (t <= t[0] + cfg.nominal_window_s) & (np.arange(t.size) < max(k_off, 1))
    chi0 = math.atan2(float(np.mean(np.sin(own[nominal, 2]))), float(np.mean(np.cos(own[nominal, 2]))))
    u0 = float(np.mean(own[nominal, 3]))
    if route_course_rad is not None:
        route = np.asarray(route_course_rad, dtype=float)
        if route.shape != t.shape or not np.all(np.isfinite(route)):
            raise ValueError(f"route_course_rad: expected {t.shape} finite values, got {route.shape}")
        off_course = np.degrees(wrap_pi(own[:, 2] - route))  # + to starboard of the route
    else:
        off_course = np.degrees(wrap_pi(own[:, 2] - chi0))
    win = slice(0, kc + 1)
    dchi = off_course[win]
    du = np.abs(own[win, 3] - u0) / max(u0, 1e-6)
    # a port turn counts while there is a risk of collision (Rules 14(a), 17(c): "so as to involve risk of
    # collision"): the CPA ahead within duty_t_cpa_s and predicted closer than action_required_d_cpa_m at that
    # sample (true states), not a route's bend with the other vessel a kilometre off after she turned away
    risk = risk_of_collision(own[win], target[win], cfg)
    max_stbd, max_port = float(max(dchi.max(), 0.0)), float(max(-dchi.min(), 0.0))
    port_risk = float(max(-dchi[risk].min(), 0.0)) if risk.any() else 0.0
    max_du = float(du.max())
    acted = (np.abs(dchi) >= cfg.onset_course_deg) | (du >= cfg.onset_speed_frac)
    ka = int(np.argmax(acted)) if acted.any() else None
    onset_s = float(t[ka]) if ka is not None else None
    onset_r = float(rng[ka]) if ka is not None else None
    onset_tc = float(t_cpa_pred[ka]) if ka is not None else None

    crossed = _crossed_ahead(own, target)
    beta_c = float(relative_bearing(own[kc, 2], dp_n[kc], dp_e[kc]))
    so_course = so_speed = so_until = so_from = None
    if enc in (Encounter.STAND_ON, Encounter.OVERTAKEN):
        # the time to the CPA as she sees it at each sample (straight lines from the states then), not the
        # CPA of the run: slowing down for her moves the run's CPA later, which would lengthen the duty after
        # the fact (Paper C: released at a predicted 60 s, scored held 7 s longer); after the CPA, free
        free = ((t_cpa_pred >= 0.0) & (t_cpa_pred <= cfg.stand_on_free_t_s)) | (rng <= cfg.stand_on_free_r_m) \
            | (t >= t_c)
        if released_s is not None:
            free |= t >= released_s
        # the duty begins with the risk of collision (Rule 17(a)(i) in a crossing "so as to involve risk of
        # collision", Rule 15): a vessel met 15 minutes later imposes nothing on the course sailed now
        kb = int(np.argmax(risk)) if risk.any() else kc  # risk: over [t_0, t_c], as for the port turn above
        free[:kb] = False
        kf = int(np.argmax(free)) if free.any() else t.size - 1
        so_from, so_until = float(t[kb]), float(t[kf])
        w = slice(kb, max(kf, kb + 1))
        # her course and speed as the duty begins are the ones to keep
        so_course = float(np.max(np.abs(wrap_pi(np.radians(off_course[w] - off_course[kb])))) * 180.0 / math.pi)
        u_b = float(own[kb, 3]) if kb > 0 else u0
        so_speed = float(np.max(np.abs(own[w, 3] - u_b)) / max(u_b, 1e-6))

    m = Measures(t_cpa_s=t_c, r_cpa_m=r_cpa, predicted_d_cpa_m=d_cpa0, action_required=required,
                 onset_s=onset_s, onset_range_m=onset_r, onset_t_cpa_s=onset_tc, max_starboard_deg=max_stbd,
                 max_port_deg=max_port, max_speed_change_frac=max_du, crossed_ahead_m=crossed,
                 passed_to_port=beta_c < 0.0, stand_on_course_deg=so_course, stand_on_speed_frac=so_speed,
                 stand_on_until_s=so_until, port_turn_deg=port_risk, stand_on_from_s=so_from)
    rules = _rules(enc, m, safety, u0, cfg)
    return EncounterScore(target=index, name=name or f"target {index}", encounter=enc, safety=safety,
                          rules=rules, measures=m)


def _delay(m: Measures, cfg: ScoringConfig) -> float:
    if not m.action_required:
        return 0.0
    if m.onset_s is None:
        return 1.0
    tau = m.onset_t_cpa_s if m.onset_t_cpa_s is not None and math.isfinite(m.onset_t_cpa_s) else math.inf
    p_t = _ramp(tau, cfg.t_early_s, cfg.t_late_s) if math.isfinite(tau) else 0.0
    p_r = _ramp(m.onset_range_m, cfg.r_early_m, cfg.r_late_m)
    return min(p_t, p_r)


def _apparent(m: Measures, cfg: ScoringConfig, course_deg: float) -> float:
    if not m.action_required:
        return 0.0
    p_chi = _ramp(course_deg, cfg.apparent_course_deg, 0.0)
    p_u = _ramp(m.max_speed_change_frac, cfg.apparent_speed_frac, 0.0)
    return min(p_chi, p_u)


def _combine(rule: str, base: float, terms: dict[str, tuple[float, float]], serious: list[str]) -> RuleScore:
    score = base
    for p, w in terms.values():
        score *= 1.0 - w * p
    return RuleScore(rule=rule, score=float(np.clip(score, 0.0, 1.0)),
                     penalties={k: p for k, (p, _) in terms.items()}, serious=bool(serious), reasons=tuple(serious))


def _rules(enc: Encounter, m: Measures, safety: float, u0: float, cfg: ScoringConfig) -> tuple[RuleScore, ...]:
    collision = [f"passed within {m.r_cpa_m:.0f} m (collision range)"] if m.r_cpa_m < cfg.r_collision_m else []
    if enc is Encounter.NONE:
        return ()
    out: list[RuleScore] = []
    if enc in ACTING:
        any_side = max(m.max_starboard_deg, m.max_port_deg)
        delay = _delay(m, cfg)
        out.append(_combine("8", 1.0, {"delay": (delay, cfg.w_delay),
                                       "apparent": (_apparent(m, cfg, any_side), cfg.w_apparent)}, []))
    if enc is Encounter.HEAD_ON:
        p_port = _ramp(m.port_turn_deg, cfg.port_deadband_deg, cfg.port_full_deg)
        serious = list(collision)
        if p_port >= 1.0:
            serious.append(f"port turn of {m.port_turn_deg:.0f} deg in a head-on (Rule 14(a))")
        out.append(_combine("14", safety, {
            "delay": (_delay(m, cfg), cfg.w_delay),
            "apparent": (_apparent(m, cfg, m.max_starboard_deg), cfg.w_apparent),
            "port_turn": (p_port, cfg.w_port)}, serious))
    elif enc in (Encounter.GIVE_WAY, Encounter.OVERTAKING):
        # Rule 15 avoids crossing ahead of the stand-on vessel at all; Rule 13(d) binds until past and clear
        ok_m = cfg.ahead_ok_m if enc is Encounter.GIVE_WAY else cfg.overtaking_clear_m
        p_ahead = 0.0 if m.crossed_ahead_m is None else _ramp(m.crossed_ahead_m, ok_m, cfg.ahead_serious_m)
        serious = list(collision)
        if p_ahead >= 1.0:
            who = "stand-on" if enc is Encounter.GIVE_WAY else "overtaken"
            serious.append(f"crossed {m.crossed_ahead_m:.0f} m ahead of the {who} vessel")
        any_side = max(m.max_starboard_deg, m.max_port_deg)
        out.append(_combine(enc.rule, safety, {
            "delay": (_delay(m, cfg), cfg.w_delay),
            "apparent": (_apparent(m, cfg, any_side), cfg.w_apparent),
            "ahead": (p_ahead, cfg.w_ahead)}, serious))
    else:  # STAND_ON, OVERTAKEN
        p_c = _ramp(m.stand_on_course_deg or 0.0, cfg.stand_on_course_deadband_deg, cfg.stand_on_course_full_deg)
        p_u = _ramp(m.stand_on_speed_frac or 0.0, cfg.stand_on_speed_deadband_frac, cfg.stand_on_speed_full_frac)
        terms = {"course_kept": (p_c, cfg.w_stand_on_course), "speed_kept": (p_u, cfg.w_stand_on_speed)}
        serious = list(collision)
        if enc is Encounter.STAND_ON:  # Rule 17(c): not to port for a vessel on her own port side
            p_port = _ramp(m.port_turn_deg, cfg.port_deadband_deg, cfg.port_full_deg)
            terms["port_turn"] = (p_port, cfg.w_stand_on_port)
            if p_port >= 1.0:
                serious.append(f"stand-on turned {m.port_turn_deg:.0f} deg to port towards a vessel on her "
                               "port side (Rule 17(c))")
        out.append(_combine(enc.rule, safety, terms, serious))
    return tuple(out)


def score_run(t_s: np.ndarray, own: np.ndarray, traffic: np.ndarray, cfg: ScoringConfig | None = None, *,
              names: Sequence[str] | None = None, encounters: Sequence[Encounter | None] | None = None,
              colregs: ColregsConfig | None = None, route_ne: np.ndarray | None = None) -> RunScore:
    """Score own ship (T, 4) against every target of ``traffic`` (V, T, 4); see :func:`score_encounter`.
    ``route_ne`` (P, 2): own ship's route (its nominal trajectory's points); course changes are measured
    from the course of the route's nearest segment (:func:`route_course`)."""
    cfg = cfg or ScoringConfig()
    traffic = np.asarray(traffic, dtype=float)
    if traffic.ndim != 3 or traffic.shape[2] != 4:
        raise ValueError(f"traffic: expected shape (V, T, 4), got {traffic.shape}")
    own = _check("own", own, (4,))
    encs = [(encounters[i] if encounters is not None and i < len(encounters) else None)
            or classify_start(own[0], traffic[i, 0], colregs) for i in range(traffic.shape[0])]
    released = released_times(t_s, own, traffic, encs, cfg)
    route = route_course(route_ne, own[:, :2]) if route_ne is not None else None
    out = []
    for i in range(traffic.shape[0]):
        name = names[i] if names is not None and i < len(names) else ""
        out.append(score_encounter(t_s, own, traffic[i], cfg, encounter=encs[i], colregs=colregs, index=i,
                                   name=name, released_s=released[i], route_course_rad=route))
    return RunScore(tuple(out))


#: scenario-file ``colregs`` words (companion.scenario.format.SITUATIONS) -> Encounter
FROM_SCENARIO = {"head-on": Encounter.HEAD_ON, "crossing-starboard": Encounter.GIVE_WAY,
                 "crossing-port": Encounter.STAND_ON, "overtaking": Encounter.OVERTAKING, "none": None}

__all__ = ["ACTING", "Encounter", "EncounterScore", "FROM_SCENARIO", "Measures", "RuleScore", "RunScore",
           "ScoringConfig", "classify_start", "load_scoring_config", "released_times", "risk_of_collision",
           "route_course", "safety_score", "score_encounter", "score_run"]
