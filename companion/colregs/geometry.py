"""Geometric COLREGs situation (Paper I Sec. 4.2.3, Fig. 5) decided the way Rules 13-15 decide it.

Three angles describe a two-ship geometry (radians, wrapped to [-pi, pi), + to starboard):

- beta, the *relative bearing*: bearing of the target from own ship, relative to own course;
- the *aspect*: bearing of own ship from the target, relative to the target's course (its view);
- alpha, the *relative course*: target course minus own course; aspect = wrap(beta + pi - alpha).

Paper I's modification of Tam & Bucknall is kept: nothing applies while the target moves away
(t_CPA < 0, "G_SF/X"). When approaching, in this order (theta = (theta_1, theta_2, theta_3),
Paper I's (22.5, 90, 112.5) deg by default):

1. Rule 13 (overtaking), judged from the overtaken vessel's heading: own ship overtakes when it
   bears more than 22.5 deg abaft the target's beam (|aspect| >= theta_3); the target overtakes own
   ship when |beta| >= theta_3. Both cannot hold while approaching (both abaft the other's beam
   means the range opens). Overtaking vessel: give way (Rules 13(a), 16); overtaken: stand on
   (Rule 17(a)(i)).
2. Rule 14 (head-on): courses reciprocal within theta_1 (|alpha| >= 180 - theta_1) and each vessel
   forward of the other's beam (|beta| < theta_2 and |aspect| < theta_2). Both alter to starboard.
3. Rule 15 (crossing): the vessel with the other on her own starboard side gives way. Own ship's
   view (sign of beta) and the target's (sign of the aspect) agree on every collision course; when
   they conflict (each sees the other on the same side: not a collision course, e.g. a vessel
   that has already crossed ahead), the vessel that sees the other further off her fore-and-aft
   line (larger |sin|) decides. Then the two vessels' labels are always consistent (GW <-> SO).

The Fig. 5 sector names (BEARING_SECTORS, COURSE_SECTORS) are kept to describe where a target is;
they no longer decide the situation (the reconstructed Fig. 5 table made every converging vessel
with |alpha| < 67.5 deg an overtaking one, whatever its bearing: docs/colregs.md).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from companion.geo import wrap_pi


class Situation(IntEnum):
    """Situations (states of the machine, and geometric situations G_i)."""

    SF = 0  # safe
    OT = 1  # overtaking / being overtaken (Rule 13)
    HO = 2  # head-on (Rule 14)
    GW = 3  # give-way (Rules 15, 16)
    SO = 4  # stand-on (Rule 17, first part)
    EM = 5  # emergency


class Duty(IntEnum):
    """Own ship's obligation towards one vessel, so consumers need not decode OT plus a role."""

    NONE = 0       # no rule applies (SF)
    GIVE_WAY = 1   # keep out of the way: crossing with her on our starboard side (Rule 15), or we overtake her
    #                (Rule 13(a)); early and substantial action (Rule 16)
    STAND_ON = 2   # keep course and speed (Rule 17(a)(i)): crossing from port, or she overtakes us
    HEAD_ON = 3    # both vessels alter course to starboard, passing port to port (Rule 14(a))
    EMERGENCY = 4  # so close that action by the give-way vessel alone may not do (Rule 17(b)); short-term layer


#: own-ship duties that oblige her to manoeuvre: a stand-on duty beside one of them does not hold her (Rule 2(b))
MANOEUVRE_DUTIES = (Duty.GIVE_WAY, Duty.HEAD_ON, Duty.EMERGENCY)


BEARING_SECTORS = ("AHEAD", "STBD_BOW", "STBD_QTR", "ASTERN", "PORT_QTR", "PORT_BOW")
COURSE_SECTORS = ("SAME", "STBD_1", "STBD_2", "RECIP", "PORT_2", "PORT_1")


def wrap(angle) -> np.ndarray:
    """Wrap (rad) to [-pi, pi), elementwise, always as an array (companion.geo.wrap_pi)."""
    return wrap_pi(np.asarray(angle, dtype=float))


#: sector index on the port side for the index on the starboard side (mirror image)
_PORT_OF = np.array([0, 5, 4, 3], dtype=np.int8)


def _sector(angle_rad, bounds: tuple[float, float, float]) -> np.ndarray:
    """0..3 by |angle| against ``bounds`` (lower bounds inclusive), mirrored to 5, 4 on the port side."""
    ang = wrap(angle_rad)
    idx = np.searchsorted(np.asarray(bounds), np.abs(ang), side="right").astype(np.int8)
    return np.where(ang > 0.0, idx, _PORT_OF[idx])


def bearing_sector(beta_rad, theta_rad: tuple[float, float, float]) -> np.ndarray:
    """Index into BEARING_SECTORS of relative bearings ``beta_rad`` (wrapped to [-pi, pi))."""
    th1, th2, th3 = theta_rad
    return _sector(beta_rad, (th1, th2, th3))


def course_sector(alpha_rad, theta_rad: tuple[float, float, float]) -> np.ndarray:
    """Index into COURSE_SECTORS of relative courses ``alpha_rad`` (wrapped to [-pi, pi))."""
    th1, th2, th3 = theta_rad
    return _sector(alpha_rad, (math.pi - th3, th2, math.pi - th1))


def aspect_angle(beta_rad, alpha_rad) -> np.ndarray:
    """Bearing of own ship seen from the target, relative to the target's course: wrap(beta + pi - alpha)."""
    return wrap(np.asarray(beta_rad) + math.pi - np.asarray(alpha_rad))


#: own ship's duty per geometric situation (OT: when own ship overtakes; STAND_ON when it is overtaken)
_DUTY_OF = np.array([Duty.NONE, Duty.GIVE_WAY, Duty.HEAD_ON, Duty.GIVE_WAY, Duty.STAND_ON, Duty.EMERGENCY],
                    dtype=np.int8)


def rule_situation(beta_rad, alpha_rad, t_cpa_s, theta_rad: tuple[float, float, float], aspect_rad=None,
                   course_doubt_rad=None):
    """(G_i, duty, own ship overtakes) by Rules 13-15 in the module docstring's order; vectorised.

    ``overtakes`` is True where own ship is the overtaking vessel (read it for OT). Approaching means
    0 <= t_CPA < inf (Paper I's G_SF/X split; inf: no relative motion). ``aspect_rad`` may be passed
    when already computed (:func:`aspect_angle` of the same beta, alpha). ``course_doubt_rad`` (>= 0,
    per target; None: 0) widens the reciprocal-course test by how uncertain the target's course is:
    Rule 14(c), "when a vessel is in any doubt as to whether such a situation exists she shall assume
    that it does exist" (|alpha| >= 180 deg - theta_1 - doubt).
    """
    th1, th2, th3 = theta_rad
    beta, alpha = wrap(beta_rad), wrap(alpha_rad)
    aspect = aspect_angle(beta, alpha) if aspect_rad is None else np.asarray(aspect_rad, dtype=float)
    t = np.asarray(t_cpa_s, dtype=float)
    abs_b, abs_a = np.abs(beta), np.abs(aspect)
    we_overtake = abs_a >= th3                     # Rule 13(b), from the target's heading
    overtaking = we_overtake | (abs_b >= th3)      # ... or she overtakes, from own heading
    doubt = 0.0 if course_doubt_rad is None else np.asarray(course_doubt_rad, dtype=float)
    head_on = (np.abs(alpha) >= math.pi - th1 - doubt) & (abs_b < th2) & (abs_a < th2)  # Rule 14, 14(c)
    # Rule 15: our view (target on our starboard side) unless the views conflict and hers is the clearer one
    give_way = np.where(np.abs(np.sin(beta)) >= np.abs(np.sin(aspect)), beta > 0.0, aspect < 0.0)
    g = np.where(overtaking, Situation.OT,
                 np.where(head_on, Situation.HO, np.where(give_way, Situation.GW, Situation.SO)))
    g = np.where((t >= 0.0) & (t < np.inf), g, Situation.SF).astype(np.int8)
    ot = g == Situation.OT
    duty = np.where(ot & ~we_overtake, Duty.STAND_ON, _DUTY_OF[g]).astype(np.int8)
    return g, duty, ot & we_overtake


def classify(beta_rad, alpha_rad, t_cpa_s, theta_rad: tuple[float, float, float]):
    """(G_i, bearing sector index, course sector index) of Paper I Sec. 4.2.3 by :func:`rule_situation`;
    the sectors only describe where the target is."""
    g = rule_situation(beta_rad, alpha_rad, t_cpa_s, theta_rad)[0]
    return g, bearing_sector(beta_rad, theta_rad), course_sector(alpha_rad, theta_rad)


def geometric_situation(beta_rad, alpha_rad, t_cpa_s, theta_rad: tuple[float, float, float]) -> np.ndarray:
    """G_i (as :func:`classify`, without the sector indices)."""
    return rule_situation(beta_rad, alpha_rad, t_cpa_s, theta_rad)[0]


def relative_bearing(own_course_rad, dp_n, dp_e) -> np.ndarray:
    """Bearing of the target (at dp = p_o - p) relative to own course, in [-pi, pi)."""
    return wrap(np.arctan2(dp_e, dp_n) - own_course_rad)


def relative_course(own_course_rad, target_course_rad) -> np.ndarray:
    """Target course relative to own course, in [-pi, pi)."""
    return wrap(np.asarray(target_course_rad) - own_course_rad)
