"""Geometric COLREGs situation (Paper I Sec. 4.2.3, Fig. 5; after Tam & Bucknall 2010).

The obstacle's relative bearing beta (bearing to it minus own course) picks a
bearing sector, its relative course alpha (its course minus own course) picks
a course sector, and a table gives the geometric situation. Paper I's
modification of Tam & Bucknall: where the table gives a situation X, the
geometric situation is SF if t_CPA < 0 (moving away) and X if t_CPA >= 0.

The symmetric angles theta = (theta_1, theta_2, theta_3) = (22.5, 90, 112.5) deg
bound the sectors. Bearing sectors (half-open, mirror-symmetric)::

    AHEAD  |beta| < th1            STBD_BOW th1 <= beta < th2    STBD_QTR th2 <= beta < th3
    ASTERN |beta| >= th3           PORT_QTR -th3 < beta <= -th2  PORT_BOW -th2 < beta <= -th1

Course sectors (alpha > 0: the obstacle heads to own ship's starboard)::

    SAME   |alpha| < 180-th3       STBD_1 180-th3 <= alpha < th2  STBD_2 th2 <= alpha < 180-th1
    RECIP  |alpha| >= 180-th1      PORT_2 -(180-th1) < alpha <= -th2   PORT_1 -th2 < alpha <= -(180-th3)

The figure itself is missing from the thesis text; the table below is our
reconstruction (see docs/colregs.md): Tam & Bucknall's encounter table, which
is mirror-symmetric (starboard <-> port swaps GW <-> SO) and, on collision
courses, consistent between the two vessels (GW <-> SO, HO <-> HO, OT <-> OT).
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


BEARING_SECTORS = ("AHEAD", "STBD_BOW", "STBD_QTR", "ASTERN", "PORT_QTR", "PORT_BOW")
COURSE_SECTORS = ("SAME", "STBD_1", "STBD_2", "RECIP", "PORT_2", "PORT_1")

_S = Situation
#: rows: bearing sector, columns: course sector (situation when approaching, t_CPA >= 0).
SITUATION_TABLE = np.array([
    #  SAME   STBD_1 STBD_2 RECIP  PORT_2 PORT_1
    [_S.OT, _S.SO, _S.SO, _S.HO, _S.GW, _S.GW],  # AHEAD
    [_S.OT, _S.SF, _S.SF, _S.HO, _S.GW, _S.GW],  # STBD_BOW
    [_S.OT, _S.SF, _S.SF, _S.SF, _S.GW, _S.GW],  # STBD_QTR
    [_S.OT, _S.SO, _S.SF, _S.SF, _S.SF, _S.GW],  # ASTERN
    [_S.OT, _S.SO, _S.SO, _S.SF, _S.SF, _S.SF],  # PORT_QTR
    [_S.OT, _S.SO, _S.SO, _S.HO, _S.SF, _S.SF],  # PORT_BOW
], dtype=np.int8)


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


def classify(beta_rad, alpha_rad, t_cpa_s, theta_rad: tuple[float, float, float]):
    """(G_i, bearing sector index, course sector index): the table entry when approaching
    (t_CPA >= 0), SF when moving away (Paper I Fig. 5)."""
    b_sec = bearing_sector(beta_rad, theta_rad)
    c_sec = course_sector(alpha_rad, theta_rad)
    g = np.where(np.asarray(t_cpa_s) >= 0.0, SITUATION_TABLE[b_sec, c_sec], Situation.SF).astype(np.int8)
    return g, b_sec, c_sec


def geometric_situation(beta_rad, alpha_rad, t_cpa_s, theta_rad: tuple[float, float, float]) -> np.ndarray:
    """G_i of Paper I Fig. 5 (as :func:`classify`, without the sector indices)."""
    return classify(beta_rad, alpha_rad, t_cpa_s, theta_rad)[0]


def relative_bearing(own_course_rad, dp_n, dp_e) -> np.ndarray:
    """Bearing of the target (at dp = p_o - p) relative to own course, in [-pi, pi)."""
    return wrap(np.arctan2(dp_e, dp_n) - own_course_rad)


def relative_course(own_course_rad, target_course_rad) -> np.ndarray:
    """Target course relative to own course, in [-pi, pi)."""
    return wrap(np.asarray(target_course_rad) - own_course_rad)
