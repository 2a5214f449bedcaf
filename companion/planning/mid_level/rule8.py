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

Rule 8 governs "any action taken to avoid collision": :func:`applies` says whether the situation holds one
(a vessel labelled other than safe); a return to the route with nobody to keep clear of is no such action
and is left to the tracking cost (the high-level plan / mission is what the boat must settle on).
:func:`decide` makes the whole decision (none, or at least ``min_deg``; the held course) before the last
homotopy step, on the iterate that step starts from, so a call is one homotopy sequence; the planner checks
the solution and re-solves only when the decision did not hold.

Pure: course values in, per-step bounds out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from companion.colregs.geometry import Situation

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
                 apparent_rate_dps: float = APPARENT_RATE_DPS, margin_deg: float = 0.0, window: int = 0):
    """Per-step course-change bounds (lb, ub) that make every failing manoeuvre pass, or None when all pass.

    A failing manoeuvre whose net change is at least half ``min_deg`` is rounded up: its whole change in its
    largest step and the larger of that step's neighbours, at least half ``min_deg + margin_deg`` each (both
    apparent), every other step of it held. A smaller one is held to none; with
    ``round_up`` (holding failed: the change was needed to keep clear) it is left free rather than rounded
    up, which could turn the wrong way. With ``window`` > 0 only manoeuvres starting in the first ``window``
    steps are checked (the part of the plan sailed before the next plan judges the rest).
    """
    dchi = np.diff(np.asarray(course_rad, dtype=float))
    n = len(dchi)
    lb, ub = np.full(n, -math.inf), np.full(n, math.inf)
    bad = False
    lo = math.radians(min_deg + margin_deg)
    for m in manoeuvre_runs(dchi, step_s, apparent_rate_dps):
        if passes(m, min_deg, none_deg) or 0 < window <= m.first:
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


def applies(labels, ranges_m=None, tol_m: float = 1.0) -> bool:
    """Rule 8 applies to the plan when it may hold an action to avoid collision: some vessel is in a
    situation (labelled other than SF: overtaking, head-on, give-way, stand-on or emergency) and, when its
    ranges along the plan are given (``ranges_m[i]``, nodes 0..N_p), the plan closes on her (some range
    more than ``tol_m`` below the range now). A vessel already passed and opening, and every vessel safe
    (or none), leave only a return to the route, which is no COLREGs manoeuvre (issue 12: holding it or
    rounding it up left the boat parallel to its route, 105 m off, after an overtaking)."""
    labels = list(labels)
    for i, label in enumerate(labels):
        if label is Situation.SF:
            continue
        if ranges_m is None:
            return True
        r = np.asarray(ranges_m[i], dtype=float)
        if len(r) < 2 or float(np.min(r[1:])) < float(r[0]) - tol_m:
            return True
    return False


def rotated_path(north_m: np.ndarray, east_m: np.ndarray, course_rad: np.ndarray, new_course_rad: np.ndarray):
    """The nodes of a path sailed with ``new_course_rad`` instead of ``course_rad`` (both at the nodes): each
    step's ground displacement turned by the change of its mean course (speeds kept; a kinematic roll-out
    for the decision, not the NLP's model)."""
    n, e = np.asarray(north_m, dtype=float), np.asarray(east_m, dtype=float)
    c, c2 = np.asarray(course_rad, dtype=float), np.asarray(new_course_rad, dtype=float)
    d = 0.5 * (c2[1:] + c2[:-1]) - 0.5 * (c[1:] + c[:-1])
    dn, de = np.diff(n), np.diff(e)
    rn, re = dn * np.cos(d) - de * np.sin(d), dn * np.sin(d) + de * np.cos(d)
    return n[0] + np.concatenate([[0.0], np.cumsum(rn)]), e[0] + np.concatenate([[0.0], np.cumsum(re)])


def pinned_bounds(course_rad: np.ndarray, step_s: float, min_deg: float, none_deg: float, margin_deg: float = 0.0,
                  apparent_rate_dps: float = APPARENT_RATE_DPS, clear=None, window: int = 0):
    """Per-step course-change bounds (lb, ub) that keep the decided course changes of ``course_rad`` and no
    others: every step outside a manoeuvre held (within ``HOLD_STEP_RAD``); a manoeuvre that passes as none
    held; one that is a readily apparent turn keeps its direction, with its largest step and the larger
    neighbour at least half ``min_deg + margin_deg`` each and its other steps free in that direction; one
    rounded up to that (from half ``min_deg`` up) gets the same two steps and its other steps held (left free
    in its direction, the solve made a second, smaller turn of them); a smaller failing one held, if ``clear`` (a course profile ->
    whether it keeps clear of every obstacle) says the profile without it is clear, else rounded up (the
    change was needed to keep clear: holding it made the solve infeasible, 100-250 iterations lost). So the
    solve cannot move a small change to the neighbouring steps (which checking the solution afterwards and
    bounding only the failing manoeuvre invited: 3 re-solves chasing it along the horizon). With ``window``
    > 0 only the first ``window`` steps are decided (and the manoeuvres starting there); the rest is free
    (pinning turns far ahead that the last solve wants elsewhere made it fail)."""
    course = np.asarray(course_rad, dtype=float)
    dchi = np.diff(course)
    n = len(dchi)
    lb, ub = np.full(n, -HOLD_STEP_RAD), np.full(n, HOLD_STEP_RAD)
    if 0 < window < n:
        lb[window:], ub[window:] = -math.inf, math.inf
    lo = math.radians(min_deg + margin_deg)
    for m in manoeuvre_runs(dchi, step_s, apparent_rate_dps):
        a, b = m.first, m.last
        if abs(math.degrees(m.net_rad)) < none_deg or 0 < window <= a:
            continue  # none (held), or beyond the window (free)
        if not passes(m, min_deg, none_deg) and abs(math.degrees(m.net_rad)) < 0.5 * min_deg:
            held = course.copy()
            held[a + 1:] -= np.cumsum(dchi[a:b + 1])[np.minimum(np.arange(n - a), b - a)]
            if clear is None or clear(held):
                continue  # held to none
        pos = m.net_rad > 0
        if passes(m, min_deg, none_deg):  # a turn as it is: its steps free in its direction
            lb[a:b + 1], ub[a:b + 1] = (0.0, math.inf) if pos else (-math.inf, 0.0)
        k = a + int(np.argmax(np.abs(dchi[a:b + 1])))
        k2 = k + 1 if k + 1 < n and (k == 0 or abs(dchi[k + 1]) >= abs(dchi[k - 1])) else k - 1
        for j in (k, k2):
            lb[j], ub[j] = (0.5 * lo, math.inf) if pos else (-math.inf, -0.5 * lo)
    return lb, ub


def anchored_bounds(course_rad: np.ndarray, anchor_rad: float | None, hold_first: bool, step_s: float,
                    min_deg: float, none_deg: float, round_up: bool = False, margin_deg: float = 0.0,
                    pin: bool = False, clear=None, window: int = 0):
    """:func:`rule8_bounds` of a plan checked from ``anchor_rad`` instead of its own start, or None.

    With the held course as anchor (``hold_first``: the plan starts a small tracking error off it) the first
    step is also bounded to end on it (:func:`restore_bound`); without ``hold_first`` the anchor is the course
    before a manoeuvre under way, which the first step continues (bounded only if that manoeuvre fails).
    With ``pin`` the bounds are :func:`pinned_bounds` (every step decided), else :func:`rule8_bounds`."""
    course = np.array(course_rad, dtype=float)
    c0 = float(course[0])

    def of(c):
        if pin:
            return pinned_bounds(c, step_s, min_deg, none_deg, margin_deg, window=window,
                                 clear=None if clear is None else (lambda k: clear(np.concatenate([[c0], k[1:]]))))
        return rule8_bounds(c, step_s, min_deg, none_deg, round_up, margin_deg=margin_deg, window=window)

    if anchor_rad is None:
        return of(course)
    shift = anchor_rad - course[0]  # the first step's change that lands on the anchor
    c1 = course[1]
    course[0] = anchor_rad
    bounds = of(course)
    if bounds is None and (not hold_first or abs(c1 - anchor_rad) <= 2 * HOLD_STEP_RAD):
        return None
    if bounds is None:  # every manoeuvre passes from the anchor: a readily apparent turn at the first step is fine
        runs = manoeuvre_runs(np.diff(course), step_s)
        if runs and runs[0].first == 0 and abs(math.degrees(runs[0].net_rad)) >= none_deg:
            return None
    n = len(course) - 1
    lb, ub = (np.full(n, -math.inf), np.full(n, math.inf)) if bounds is None else (bounds[0].copy(),
                                                                                  bounds[1].copy())
    lo, hi = lb[0] + shift, ub[0] + shift  # the check's bound on chi_1 - anchor, as a bound on chi_1 - chi_0
    r_lo, r_hi = shift - HOLD_STEP_RAD, shift + HOLD_STEP_RAD
    if hold_first and lo <= r_hi and hi >= r_lo:  # unless a turn must start at the first step: end on it
        lo, hi = max(lo, r_lo), min(hi, r_hi)
    lb[0], ub[0] = lo, hi
    return lb, ub


@dataclass(frozen=True)
class Rule8Decision:
    """The Rule-8 decision of one mid-level run, made before its last homotopy step.

    ``applies``: the situation holds an action to avoid collision (:func:`applies`). ``anchor_rad``: the
    course the plan is checked from (the held course, or the course before a manoeuvre under way), None for
    its own start. ``bounds``: the per-step course-change bounds (lb, ub) of the last step, None for free."""

    applies: bool
    anchor_rad: float | None = None
    hold_first: bool = True
    bounds: tuple[np.ndarray, np.ndarray] | None = None


def decide(course_rad: np.ndarray, labels, held_rad: float | None, before_rad: float | None, step_s: float,
           min_deg: float, none_deg: float, restore_deg: float, margin_deg: float = 0.0,
           ranges_m=None, clear=None, window: int = 0) -> Rule8Decision:
    """Decide the plan's course changes (none, or at least ``min_deg``) from ``course_rad``, the course
    profile the last homotopy step starts from (the shifted previous plan, or the homotopy's K_xi = 100
    solution): no bounds when Rule 8 does not apply; else each manoeuvre of it that is neither none nor
    readily apparent held (under half ``min_deg``) or rounded up (:func:`rule8_bounds`), checked from
    ``before_rad`` (the course before the previous plan's manoeuvre under way at the handover,
    :func:`course_before_manoeuvre`) or, when the start is a small tracking error off ``held_rad`` (the held
    course, :func:`commanded_anchor`; within ``restore_deg``), from the held course with the first step
    returning to it (:func:`restore_bound`). ``labels`` and ``ranges_m`` as in :func:`applies`; ``clear`` as
    in :func:`pinned_bounds`; ``window`` as in :func:`rule8_bounds`."""
    if min_deg <= 0 or not applies(labels, ranges_m):
        return Rule8Decision(False)
    hold_first = before_rad is None
    if not hold_first:
        anchor = before_rad
    else:
        anchor = held_rad if restore_bound(course_rad, held_rad, restore_deg) is not None else None
    bounds = anchored_bounds(course_rad, anchor, hold_first, step_s, min_deg, none_deg, margin_deg=margin_deg,
                             pin=True, clear=clear, window=window)
    return Rule8Decision(True, anchor, hold_first, bounds)
