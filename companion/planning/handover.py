"""Handing a late plan to the layer below: where and when a new nominal trajectory is joined.

A high-level plan is made from the own ship's state at its release (Paper I Sec. 3) and is
time-stamped from then. On a loaded machine it arrives tens of seconds later, when the boat has
sailed on along the previous trajectory; the plan's p_d(now) is then where the plan's boat would be,
not near the real one, and chasing it is a manoeuvre nobody asked for. :func:`join_at_nearest`
re-times the plan so that p_d(now) is the point of its path nearest the boat (the plan as a path,
sailed from there at its own speeds), and :func:`hold_reason` says when a new nominal must wait:
while the own ship stands on (Rule 17(a)(i): keep course and speed), a switch to a new route is a
course change towards whatever side the route lies, which Rule 17(c) forbids to port for a crossing
vessel on the port side. The short-term layer still acts under Rule 17(a)(ii)/(b) (its own avoidance).
"""

from __future__ import annotations

import numpy as np
import shapely

from companion.planning.guidance import DesiredTrajectory


def nearest_time_s(traj: DesiredTrajectory, north_m: float, east_m: float, t_max_s: float | None = None) -> float:
    """The trajectory time of the point of its polyline nearest (north_m, east_m), among the segments that
    start before ``t_max_s`` (a route passing the boat again later is not joined there)."""
    t = np.asarray(traj.times_s)
    p = np.column_stack([traj.north_m, traj.east_m])
    n_seg = len(t) - 1 if t_max_s is None else max(1, int(np.searchsorted(t, t_max_s, side="right")))
    n_seg = min(n_seg, len(t) - 1)
    t, p = t[:n_seg + 1], p[:n_seg + 1]
    a, b = p[:-1], p[1:]
    d = b - a
    seg2 = np.einsum("ij,ij->i", d, d)
    q = np.array([north_m, east_m])
    u = np.clip(np.einsum("ij,ij->i", q - a, d) / np.where(seg2 > 0, seg2, 1.0), 0.0, 1.0)
    foot = a + u[:, None] * d
    k = int(np.argmin(np.hypot(*(foot - q).T)))
    return float(t[k] + u[k] * (t[k + 1] - t[k]))


def join_at_nearest(traj: DesiredTrajectory, north_m: float, east_m: float, now_s: float,
                    t_max_s: float | None = None) -> DesiredTrajectory:
    """``traj`` shifted in time so that p_d(now_s) is its path point nearest the boat (see
    :func:`nearest_time_s` for ``t_max_s``)."""
    shift = now_s - nearest_time_s(traj, north_m, east_m, t_max_s)
    return DesiredTrajectory(tuple(x + shift for x in traj.times_s), traj.north_m, traj.east_m)


def hold_reason(stand_on_ids) -> str | None:
    """Why a new nominal trajectory must wait (None: adopt it now). ``stand_on_ids``: the tracks the
    own ship stands on for (SO, and a vessel overtaking her), Rule 17(a)(i)."""
    ids = sorted(stand_on_ids)
    if not ids:
        return None
    return "standing on for " + ", ".join(str(i) for i in ids) + " (Rule 17)"


def rejoin_blocked(traj: DesiredTrajectory, north_m: float, east_m: float, land) -> bool:
    """Does the straight line from the boat to the nearest point of ``traj``'s path cross ``land`` (a shapely
    geometry, e.g. Chart.blocked())? Then she cannot rejoin it on her side (an island between her and her
    plan, after an avoidance took her round its other side): the relative tracking of the layer below would
    follow a reference across the island."""
    if land is None or land.is_empty:
        return False
    n, e, _, _ = traj.sample(np.array([nearest_time_s(traj, north_m, east_m)]))
    return bool(shapely.LineString([(north_m, east_m), (float(n[0]), float(e[0]))]).intersects(land))
