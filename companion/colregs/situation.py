"""The geometric COLREGs situation of a target on its own, before any state machine (Rules 13-15).

:func:`classify_encounter` is a pure function (own state, target state) -> :class:`Encounter`: the
encounter type and own ship's duty by the rules (companion.colregs.geometry), with the CPA figures
(Paper I eqs. 9-11) behind it. It has no memory and no entry gate, so the mid-level, a scenario
scorer or a scenario generator can read it at any range, before the state machine's t_CPA <= 270 s
entry criterion (eq. 12) opens; ``risk_of_collision`` says whether d_CPA is within the entry distance.
:func:`evaluate` is the same, vectorised over many targets; the interpreter uses it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from companion.colregs.config import ColregsConfig
from companion.colregs.cpa import cpa
from companion.colregs.geometry import (
    Duty,
    Situation,
    aspect_angle,
    bearing_sector,
    course_sector,
    relative_bearing,
    relative_course,
    rule_situation,
)


class OwnKinematics(Protocol):
    """What is read of own ship (companion.state.VesselState has it; ``heading_rad`` optional)."""

    time_s: float
    north_m: float
    east_m: float
    sog_mps: float
    cog_rad: float


class TargetKinematics(Protocol):
    """What is read of a target (companion.state.Track has it)."""

    time_s: float
    north_m: float
    east_m: float
    v_north_mps: float
    v_east_mps: float


@dataclass(frozen=True)
class Geometry:
    """Per-target arrays of one evaluation (targets predicted to own-ship time)."""

    range_m: np.ndarray
    d_cpa_m: np.ndarray
    t_cpa_s: np.ndarray
    t_crit_s: np.ndarray
    bearing_rad: np.ndarray
    aspect_rad: np.ndarray
    relative_course_rad: np.ndarray
    speed_mps: np.ndarray
    situation: np.ndarray
    duty: np.ndarray
    overtakes: np.ndarray
    bearing_sector: np.ndarray
    course_sector: np.ndarray
    course_sd_rad: np.ndarray


def course_sd_rad(targets: Sequence[TargetKinematics], min_speed_mps: float) -> np.ndarray:
    """Standard deviation of each target's course over ground (rad), linearised from the velocity block
    of its [n, e, v_n, v_e] covariance: var = (v_e^2 P_nn - 2 v_n v_e P_ne + v_n^2 P_ee) / U^4.

    0 for a target without covariance (ground truth) or below ``min_speed_mps`` (its course is own
    course then); pi (no course knowledge) for a covariance that is non-finite, negative or malformed,
    so doubt counts against the boat, never for it.
    """
    out = np.zeros(len(targets))
    for i, tr in enumerate(targets):
        cov = getattr(tr, "covariance", None)
        if cov is None:
            continue
        vn, ve = float(tr.v_north_mps), float(tr.v_east_mps)
        u2 = vn * vn + ve * ve
        if u2 < min_speed_mps * min_speed_mps:
            continue
        try:
            p = np.asarray(cov, dtype=float)[2:4, 2:4]
            var = (ve * ve * p[0, 0] - 2.0 * vn * ve * p[0, 1] + vn * vn * p[1, 1]) / (u2 * u2)
        except (ValueError, IndexError, TypeError):
            var = math.nan
        ok = p.shape == (2, 2) and np.all(np.isfinite(p)) and p[0, 0] >= 0.0 and p[1, 1] >= 0.0 and var >= 0.0 \
            if math.isfinite(var) else False
        out[i] = math.sqrt(var) if ok else math.pi
    return out


def own_course(own: OwnKinematics, config: ColregsConfig) -> float:
    """Own course over ground; a (nearly) stopped own ship has no meaningful course, so its heading."""
    if own.sog_mps < config.min_target_speed_mps and math.isfinite(getattr(own, "heading_rad", math.nan)):
        return float(own.heading_rad)
    return float(own.cog_rad)


def evaluate(own: OwnKinematics, targets: Sequence[TargetKinematics], config: ColregsConfig) -> Geometry:
    """CPA figures (eqs. 9-11) and the rule situation of every target, vectorised.

    Targets are dead-reckoned to ``own.time_s``. A (nearly) stopped target has no course: own
    course is taken, so it counts as being overtaken by own ship.
    """
    t_now = float(own.time_s)
    arr = np.array([(tr.north_m + tr.v_north_mps * (t_now - tr.time_s),
                     tr.east_m + tr.v_east_mps * (t_now - tr.time_s),
                     tr.v_north_mps, tr.v_east_mps) for tr in targets], dtype=float).reshape(-1, 4)
    chi = own_course(own, config)
    v_n, v_e = own.sog_mps * math.cos(chi), own.sog_mps * math.sin(chi)
    dp_n, dp_e = arr[:, 0] - own.north_m, arr[:, 1] - own.east_m
    speed = np.hypot(arr[:, 2], arr[:, 3])
    res = cpa(dp_n, dp_e, arr[:, 2] - v_n, arr[:, 3] - v_e, d_crit_m=config.d_crit_m,
              epsilon=config.cpa_epsilon_m2ps2, min_relative_speed_mps=config.min_relative_speed_mps)
    target_course = np.where(speed < config.min_target_speed_mps, chi, np.arctan2(arr[:, 3], arr[:, 2]))
    beta = relative_bearing(chi, dp_n, dp_e)
    alpha = relative_course(chi, target_course)
    theta = config.theta_rad()
    aspect = aspect_angle(beta, alpha)
    sd = course_sd_rad(targets, config.min_target_speed_mps)
    doubt = np.minimum(config.course_doubt_sigmas * sd, math.radians(config.course_doubt_max_deg))
    g, duty, overtakes = rule_situation(beta, alpha, res.t_cpa_s, theta, aspect, doubt)
    return Geometry(range_m=res.range_m, d_cpa_m=res.d_cpa_m, t_cpa_s=res.t_cpa_s, t_crit_s=res.t_crit_s,
                    bearing_rad=beta, aspect_rad=aspect, relative_course_rad=alpha,
                    speed_mps=speed, situation=g, duty=duty, overtakes=overtakes,
                    bearing_sector=bearing_sector(beta, theta), course_sector=course_sector(alpha, theta),
                    course_sd_rad=sd)


@dataclass(frozen=True)
class Encounter:
    """The rules' reading of one two-ship geometry, from own ship's side.

    ``situation``: SF (moving apart or no relative motion), OT, HO, GW or SO. ``duty``: own ship's
    obligation (Duty). ``overtaking`` (OT only): True if own ship is the overtaking vessel. Angles in
    radians, + to starboard: ``bearing_rad`` of the target relative to own course, ``aspect_rad`` of
    own ship relative to the target's course, ``relative_course_rad`` = target course - own course.
    ``risk_of_collision``: approaching with d_CPA below the entry distance (eq. 12 without the
    t_CPA window).
    """

    situation: Situation
    duty: Duty
    overtaking: bool | None
    range_m: float
    d_cpa_m: float
    t_cpa_s: float
    t_crit_s: float
    bearing_rad: float
    aspect_rad: float
    relative_course_rad: float
    risk_of_collision: bool


def classify_encounter(own: OwnKinematics, target: TargetKinematics,
                       config: ColregsConfig | None = None) -> Encounter:
    """Encounter type and own ship's duty for ``target`` by Rules 13-15 (see companion.colregs.geometry).

    Pure; the target is dead-reckoned to ``own.time_s``. Raises ValueError on non-finite input.
    """
    config = config or ColregsConfig()
    values = (own.time_s, own.north_m, own.east_m, own.sog_mps, own.cog_rad,
              target.time_s, target.north_m, target.east_m, target.v_north_mps, target.v_east_mps)
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError(f"non-finite kinematics: own {values[:5]}, target {values[5:]}")
    geo = evaluate(own, [target], config)
    situation = Situation(int(geo.situation[0]))
    d_cpa, t_cpa = float(geo.d_cpa_m[0]), float(geo.t_cpa_s[0])
    return Encounter(
        situation=situation, duty=Duty(int(geo.duty[0])),
        overtaking=bool(geo.overtakes[0]) if situation is Situation.OT else None,
        range_m=float(geo.range_m[0]), d_cpa_m=d_cpa, t_cpa_s=t_cpa, t_crit_s=float(geo.t_crit_s[0]),
        bearing_rad=float(geo.bearing_rad[0]), aspect_rad=float(geo.aspect_rad[0]),
        relative_course_rad=float(geo.relative_course_rad[0]),
        risk_of_collision=situation is not Situation.SF and d_cpa < config.d_cpa_enter_m,
    )
