"""Initial guesses of the mid-level NLP: how far a guess is inside the ellipses, and a shifted plan whose
newly predicted tail runs into an ellipse turned aside (our addition to Paper I Sec. 4.5's warm start).

The shifted previous plan (Paper I: the warm start) holds its tail: the steps beyond the previous horizon are
extrapolated along its last step, so they can run into an ellipse the previous plan never saw, and a guess
inside an ellipse makes the planner run the whole homotopy (five IPOPT solves) for a part of the plan that is
five minutes ahead. :func:`turned_tail` instead turns the tail from a few steps before the first violated node
by the smallest course offset (15, 30, ... deg, either side) that clears every constrained ellipse: a
kinematic roll-out (the displacements of the tail rotated, the heading turned with it), no IPOPT.

Pure: numpy arrays in, arrays out.
"""

from __future__ import annotations

import math

import numpy as np

from companion.planning.mid_level import terms

#: Course offsets tried for a violating tail, smallest first (deg; each to starboard, then port).
TAIL_OFFSETS_DEG = (15.0, 30.0, 45.0, 60.0, 90.0)


def ellipse_h(north: np.ndarray, east: np.ndarray, moving: np.ndarray, static: np.ndarray, step_s: float,
              inv_a: float, inv_b: float, epsilon: float) -> np.ndarray:
    """h (eq. 4 log form, <= 0 outside) of nodes 1..N_p for every constrained moving slot (straight-line
    prediction, eq. 31) and every active static slot (eq. 30): shape (slots, N_p), max over the rows is the
    worst violation. ``moving``/``static`` are the NLP's slot parameter rows."""
    t = step_s * np.arange(1, len(north))
    rows = [terms.h_ellipse(north[1:], east[1:], o[0] + o[2] * t, o[1] + o[3] * t, inv_a, inv_b, o[4], o[5],
                            epsilon) for o in moving if o[6] > 0.5]
    rows += [terms.h_ellipse(north[1:], east[1:], s[0], s[1], s[2], s[3], s[4], s[5], epsilon)
             for s in static if s[6] > 0.5]
    return np.array(rows) if rows else np.zeros((0, len(north) - 1))


def turned_tail(eta: np.ndarray, xr: np.ndarray, moving: np.ndarray, static: np.ndarray, step_s: float,
                inv_a: float, inv_b: float, epsilon: float, r_max_rps: float, tol: float, from_step: int,
                back_steps: int = 3):
    """``eta`` (3, N_p + 1), ``xr`` (2, N_p) of a guess whose first node inside an ellipse (h > ``tol``) is at
    or after ``from_step``: the same guess with the steps from ``back_steps`` before that node turned by the
    smallest offset of :data:`TAIL_OFFSETS_DEG` that leaves every node clear (h <= ``tol``), the turn spread
    over the steps it needs at ``r_max_rps``; of the two sides at the same offset the one ending nearer the
    original end. None when the guess is clear, violates before ``from_step``, or no offset clears it."""
    h = ellipse_h(eta[0], eta[1], moving, static, step_s, inv_a, inv_b, epsilon)
    bad = np.any(h > tol, axis=0) if h.size else np.zeros(eta.shape[1] - 1, dtype=bool)
    if not bad.any():
        return None
    first = int(np.argmax(bad)) + 1  # node index
    if first < from_step:
        return None
    k0 = max(first - back_steps, 1)  # the turn starts on the step k0 -> k0 + 1 (node k0 kept)
    dn, de = np.diff(eta[0]), np.diff(eta[1])
    best = None
    for off_deg in TAIL_OFFSETS_DEG:
        for sign in (1.0, -1.0):
            off = sign * math.radians(off_deg)
            n_turn = max(1, math.ceil(abs(off) / (0.9 * r_max_rps * step_s)))
            ramp = np.zeros(len(dn))
            steps = np.arange(k0, len(dn))
            ramp[k0:] = off * np.minimum((steps - k0 + 1) / n_turn, 1.0)
            c, s = np.cos(ramp), np.sin(ramp)
            n2 = eta[0, 0] + np.concatenate([[0.0], np.cumsum(dn * c - de * s)])
            e2 = eta[1, 0] + np.concatenate([[0.0], np.cumsum(dn * s + de * c)])
            h2 = ellipse_h(n2, e2, moving, static, step_s, inv_a, inv_b, epsilon)
            if h2.size and np.max(h2) > tol:
                continue
            miss = math.hypot(n2[-1] - eta[0, -1], e2[-1] - eta[1, -1])
            if best is None or miss < best[0]:
                psi = eta[2] + np.concatenate([[0.0], ramp])
                r = xr[1].copy()
                r[k0:k0 + n_turn] += np.diff(np.concatenate([[0.0], ramp]))[k0:k0 + n_turn] / step_s
                best = (miss, np.vstack([n2, e2, psi]), np.vstack([xr[0], np.clip(r, -r_max_rps, r_max_rps)]))
        if best is not None:
            return best[1], best[2]
    return None
