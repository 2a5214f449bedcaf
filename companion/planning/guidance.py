"""Desired trajectory and LOS guidance with a path particle (Paper F Sec. 3.1.3).

The path particle is fixed at the desired position p_d(t) for the node's time;
eq. (21) gives the desired course, eq. (23) the desired speed, and eq. (24)
turns both into the desired accelerations that seed the trajectory tree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from companion.geo import wrap_pi


@dataclass(frozen=True)
class DesiredTrajectory:
    """p_d(t): a time-stamped polyline (NED), linear between samples and extrapolated
    along the last segment after the end (before the start it waits at the first point,
    pointing along the first segment). Built from a mid-level plan or with
    :meth:`from_waypoints` for a user/mission trajectory sailed at constant speed."""

    times_s: tuple[float, ...]
    north_m: tuple[float, ...]
    east_m: tuple[float, ...]

    def __post_init__(self):
        if not (len(self.times_s) == len(self.north_m) == len(self.east_m) >= 2):
            raise ValueError("a desired trajectory needs >= 2 samples of equal length")
        if np.any(np.diff(self.times_s) <= 0):
            raise ValueError("desired trajectory times must be strictly increasing")

    @classmethod
    def from_waypoints(cls, points_ne, speed_mps: float, start_time_s: float = 0.0) -> DesiredTrajectory:
        """A trajectory along ``points_ne`` [(north, east), ...] at ``speed_mps`` from ``start_time_s``."""
        pts = np.asarray(points_ne, dtype=float)
        if pts.ndim != 2 or pts.shape[0] < 2 or pts.shape[1] != 2:
            raise ValueError("waypoints must be >= 2 (north, east) pairs")
        if speed_mps <= 0:
            raise ValueError("trajectory speed must be positive")
        seg = np.hypot(*np.diff(pts, axis=0).T)
        if np.any(seg <= 0):
            raise ValueError("consecutive waypoints must differ")
        t = start_time_s + np.concatenate([[0.0], np.cumsum(seg)]) / speed_mps
        return cls(tuple(t), tuple(pts[:, 0]), tuple(pts[:, 1]))

    def sample(self, t_s):
        """(north, east, v_north, v_east) at times ``t_s`` (any shape)."""
        t = np.asarray(t_s, dtype=float)
        ts = np.asarray(self.times_s)
        n = np.asarray(self.north_m)
        e = np.asarray(self.east_m)
        seg = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
        dt = ts[seg + 1] - ts[seg]
        vn = (n[seg + 1] - n[seg]) / dt
        ve = (e[seg + 1] - e[seg]) / dt
        tau = np.maximum(t - ts[seg], 0.0)
        return n[seg] + vn * tau, e[seg] + ve * tau, np.where(t < ts[0], 0.0, vn), np.where(t < ts[0], 0.0, ve)

    def course(self, t_s):
        """chi_d(t) = atan2(E_d', N_d') (eq. 27), with the segment direction while waiting."""
        t = np.asarray(t_s, dtype=float)
        ts = np.asarray(self.times_s)
        seg = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
        return np.arctan2(np.asarray(self.east_m)[seg + 1] - np.asarray(self.east_m)[seg],
                          np.asarray(self.north_m)[seg + 1] - np.asarray(self.north_m)[seg])


@dataclass(frozen=True)
class LosGains:
    """Eqs. (21)-(23) parameters (Paper F Table 2)."""

    lookahead_m: float = 500.0
    along_track_gain: float = 0.005
    max_speed_mps: float = 17.5
    epsilon: float = 0.05
    #: the course in eq. 23's cos(chi - chi_path): "los" = chi_d,LOS of eq. 21 (the course the
    #: guidance manoeuvre ends at; bounded gain), "vessel" = the vessel's course as printed in Paper F
    speed_course: str = "los"

    def __post_init__(self):
        if self.speed_course not in ("los", "vessel"):
            raise ValueError(f"speed_course must be 'los' or 'vessel', not {self.speed_course!r}")


def los_course(chi_path, d_north, d_east, lookahead_m: float):
    """Eq. 21 before wrapping: the LOS course chi_path + atan(-e / Delta) at the offset (d_north, d_east) from
    the path particle on a path of course ``chi_path``, e the cross-track error (+ to starboard)."""
    e = -d_north * np.sin(chi_path) + d_east * np.cos(chi_path)  # cross-track, + to starboard of the path
    return chi_path + np.arctan(-e / lookahead_m)


def los_guidance(traj: DesiredTrajectory, t_s, north_m, east_m, course_rad, gains: LosGains):
    """Desired course (eq. 21) and speed (eq. 23) with the path particle fixed at p_d(t).

    Eq. 23 asks for the speed whose along-path part U cos(chi - chi_path) is U_t - gamma_s s
    (eq. 22 solved for U). Paper F takes chi as the vessel's course; during an avoidance
    manoeuvre that is far off the path course and 1/cos (up to 1/epsilon = 20) drives the
    reference to U_max,LOS (the 11-17.5 m/s spikes). With ``speed_course="los"`` (default) chi is
    chi_d,LOS of eq. 21, the course the guidance sample turns to, so speed and course of the
    sample agree at its end and the gain is bounded:
    U_d,LOS <= min(U_max,LOS, (U_t - gamma_s s) * sqrt(1 + (e / Delta)^2)), i.e. above U_t only
    by the along-track catch-up (eq. 22) and the LOS approach angle.

    All arguments broadcast; returns (chi_d_LOS, U_d_LOS).
    """
    pn, pe, vn, ve = traj.sample(t_s)
    chi_path = traj.course(t_s)
    u_t = np.hypot(vn, ve)
    dn = np.asarray(north_m) - pn
    de = np.asarray(east_m) - pe
    s = dn * np.cos(chi_path) + de * np.sin(chi_path)  # along-track, + ahead of the particle
    chi_los = wrap_pi(los_course(chi_path, dn, de, gains.lookahead_m))
    course = chi_los if gains.speed_course == "los" else np.asarray(course_rad)
    c = np.cos(course - chi_path)
    denom = np.where(np.abs(c) > gains.epsilon, c, gains.epsilon)
    u_los = np.clip((u_t - gains.along_track_gain * s) / denom, 0.0, gains.max_speed_mps)
    return chi_los, u_los


def desired_accelerations(u_los, chi_los, u_d0, chi_d0, speed_maneuver_s: float, course_maneuver_s: float,
                          ramp_s: float):
    """Eq. (24): the speed and yaw accelerations whose primitives end at (U_d_LOS, chi_d_LOS)."""
    udot = (np.asarray(u_los) - u_d0) / (speed_maneuver_s - ramp_s)
    rdot = wrap_pi(np.asarray(chi_los) - chi_d0) / (ramp_s * (course_maneuver_s - 2 * ramp_s))
    return udot, rdot
