"""Rule 8 on a planned course profile: a course change is none or readily apparent (Paper C eqs. 16-17,
Paper I eq. 22 give the soft version; this is the hard check behind it).

COLREGs Rule 8(b): an alteration "shall be large enough to be readily apparent ... a succession of small
alterations of course and/or speed should be avoided". A *manoeuvre* is a maximal run of same-sign
per-step course changes above ``MANOEUVRE_STEP_RAD``. Its *apparent* part is the sum of its steps at or
above ``apparent_rate_dps`` (a turn another vessel sees); the rest of the run is *creep* (a succession of
small alterations). A manoeuvre passes when its net change is under ``none_deg``, or when its apparent part
is at least ``min_deg`` and its creep is under ``none_deg``. Counting the creep towards the 30 deg (what
the planner did before) let a 27 deg turn followed by 0.7 deg per step for 30 steps pass as a 48 deg
manoeuvre, and the boat sailed the 27 deg.

Pure: course values in, per-step bounds out; the planner re-solves the NLP with the bounds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Per-step course changes above this (rad) belong to a manoeuvre (0.2 deg).
MANOEUVRE_STEP_RAD = math.radians(0.2)
#: A step held to "no change" by the re-solve may still change this much (rad).
HOLD_STEP_RAD = math.radians(0.05)
#: Course rate at or above which a step is part of the apparent turn (deg/s; our choice: 1 deg per 10 s step).
APPARENT_RATE_DPS = 0.1


@dataclass(frozen=True)
class Manoeuvre:
    """Steps ``first``..``last`` (inclusive) of one same-sign run; net, apparent and creep change (rad)."""

    first: int
    last: int
    net_rad: float
    apparent_rad: float

    @property
    def creep_rad(self) -> float:
        return self.net_rad - self.apparent_rad


def manoeuvre_runs(dchi: np.ndarray, step_s: float, apparent_rate_dps: float = APPARENT_RATE_DPS) -> list[Manoeuvre]:
    """Group per-step course changes ``dchi`` (rad) into manoeuvres."""
    d = np.asarray(dchi, dtype=float)
    big = math.radians(apparent_rate_dps) * step_s
    out, start, sign = [], None, 0
    for k in range(len(d) + 1):
        s = 0 if k == len(d) or abs(d[k]) <= MANOEUVRE_STEP_RAD else int(np.sign(d[k]))
        if s != 0 and s == sign:
            continue
        if sign != 0:
            run = d[start:k]
            out.append(Manoeuvre(start, k - 1, float(run.sum()), float(run[np.abs(run) >= big - 1e-12].sum())))
        start, sign = (k, s) if s != 0 else (None, 0)
    return out


def passes(m: Manoeuvre, min_deg: float, none_deg: float) -> bool:
    """None (net under ``none_deg``), or an apparent turn of at least ``min_deg`` with creep under ``none_deg``."""
    if abs(math.degrees(m.net_rad)) < none_deg:
        return True
    return abs(math.degrees(m.apparent_rad)) >= min_deg - 1e-6 and abs(math.degrees(m.creep_rad)) < none_deg


def rule8_bounds(course_rad: np.ndarray, step_s: float, min_deg: float, none_deg: float, round_up: bool = False,
                 apparent_rate_dps: float = APPARENT_RATE_DPS, margin_deg: float = 0.0):
    """Per-step course-change bounds (lb, ub) that make every failing manoeuvre pass, or None when all pass.

    A failing manoeuvre whose net change is at least half ``min_deg`` is rounded up: its whole change in its
    largest step and the larger of that step's neighbours, at least half ``min_deg + margin_deg`` each (both
    apparent), every other step of it held. A smaller one is held to none; with
    ``round_up`` (holding failed: the change was needed to keep clear) it is left free rather than rounded
    up, which could turn the wrong way.
    """
    dchi = np.diff(np.asarray(course_rad, dtype=float))
    n = len(dchi)
    lb, ub = np.full(n, -math.inf), np.full(n, math.inf)
    bad = False
    lo = math.radians(min_deg + margin_deg)
    for m in manoeuvre_runs(dchi, step_s, apparent_rate_dps):
        if passes(m, min_deg, none_deg):
            continue
        bad = True
        a, b = m.first, m.last
        if abs(math.degrees(m.net_rad)) < 0.5 * min_deg:
            if not round_up:
                lb[a:b + 1], ub[a:b + 1] = -HOLD_STEP_RAD, HOLD_STEP_RAD
            continue
        lb[a:b + 1], ub[a:b + 1] = -HOLD_STEP_RAD, HOLD_STEP_RAD
        k = a + int(np.argmax(np.abs(dchi[a:b + 1])))
        # the turn in two consecutive steps of at least half each (with its larger neighbour): one 10 s step
        # of 32 deg can be more than the yaw-rate limit allows from the measured state (r_max h), and the
        # re-solve then fails (m04 at 60 s: 300 iterations twice)
        k2 = k + 1 if k + 1 < n and (k == 0 or abs(dchi[k + 1]) >= abs(dchi[k - 1])) else k - 1
        for j in (k, k2):
            lb[j], ub[j] = (0.5 * lo, math.inf) if m.net_rad > 0 else (-math.inf, -0.5 * lo)
    return (lb, ub) if bad else None


def commanded_anchor(anchor_rad: float | None, commanded_rad: float | None, none_deg: float) -> float | None:
    """The course held since the last apparent change, carried across plans (Rule 8(b) across plans).

    ``commanded_rad`` is the previous plan's course now. The anchor moves to it only when it differs from
    the anchor by at least ``none_deg`` (a change the previous plan made); drifts under that are measured
    against the old anchor, so small changes of consecutive plans cannot add up (the ratchet of a plan
    started on the previous plan's course)."""
    if commanded_rad is None or not math.isfinite(commanded_rad):
        return None
    if anchor_rad is None or abs(math.degrees(commanded_rad - anchor_rad)) >= none_deg:
        return float(commanded_rad)
    return anchor_rad


#: Steps after the handover within which a planned turn may already be under way (the BC-MPC follows the
#: whole plan, and its LOS lookahead of 500 m at 10 m/s starts a turn up to ~50 s before the corner).
LOOKAHEAD_STEPS = 5


def course_before_manoeuvre(prev_course_rad: np.ndarray, executed: int, step_s: float, none_deg: float,
                            apparent_rate_dps: float = APPARENT_RATE_DPS,
                            lookahead_steps: int = LOOKAHEAD_STEPS) -> float | None:
    """The course before the previous plan's manoeuvre that may be under way at its handover, or None.

    ``executed``: the previous plan's steps executed before the new plan (six of 10 s). A manoeuvre (a run
    of same-sign steps, net at least ``none_deg``) may be under way when it ends at or after the last
    executed step and starts no later than ``lookahead_steps`` after it: the short-term layer lags a turn
    at the end of the executed part and starts one planned just after it early (it follows the whole plan).
    The new plan's first manoeuvre is then checked as its continuation, from the course before it
    (m01: the previous plan's 32 deg turn planned 10 s after the handover, 17 deg of it sailed by then and
    held by the new plan: a 17 deg manoeuvre, not none). If the boat has not started it, the course before
    it is where the new plan starts and the check is the plan's own."""
    c = np.asarray(prev_course_rad, dtype=float)
    if not 1 <= executed <= len(c) - 1:
        return None
    for m in manoeuvre_runs(np.diff(c), step_s, apparent_rate_dps):
        if m.last >= executed - 1 and m.first <= executed - 1 + lookahead_steps \
                and abs(math.degrees(m.net_rad)) >= none_deg:
            return float(c[m.first])
    return None


def restore_bound(course_rad: np.ndarray, anchor_rad: float | None, restore_deg: float):
    """Bounds (lb, ub) on the first per-step course change that bring the plan back to ``anchor_rad``,
    or None when it needs none.

    A new plan starts from the measured course, which carries the short-term layer's tracking error (the
    BC-MPC sailing 27.4 deg for a planned 30 deg). Holding that error makes the sailed alteration the error's
    size short of the planned one, a change the per-plan check cannot see (its own steps are "none"). So
    when the plan's course after its first step is off the anchor by more than 2 ``HOLD_STEP_RAD`` and less
    than ``restore_deg`` (a tracking error, not a new manoeuvre), the first step is bounded to end on the
    anchor (within ``HOLD_STEP_RAD``)."""
    c = np.asarray(course_rad, dtype=float)
    if anchor_rad is None or len(c) < 2:
        return None
    off = c[1] - anchor_rad
    if not (2 * HOLD_STEP_RAD < abs(off) < math.radians(restore_deg)):  # 2x: a bounded step ends on its bound
        return None
    n = len(c) - 1
    lb, ub = np.full(n, -math.inf), np.full(n, math.inf)
    d0 = anchor_rad - c[0]
    lb[0], ub[0] = d0 - HOLD_STEP_RAD, d0 + HOLD_STEP_RAD
    return lb, ub


def apparent_changes_deg(course_rad: np.ndarray, step_s: float, apparent_rate_dps: float = APPARENT_RATE_DPS
                         ) -> list[float]:
    """The apparent part of each manoeuvre of a course profile, degrees (for reports)."""
    runs = manoeuvre_runs(np.diff(np.asarray(course_rad, dtype=float)), step_s, apparent_rate_dps)
    return [math.degrees(m.apparent_rad) for m in runs if abs(m.apparent_rad) > 0.0]
