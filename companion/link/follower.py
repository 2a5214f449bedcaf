"""Placeholder guidance until the real layers land: LOS waypoint following with P control.

Pure: state and mission in, command out. Line-of-sight course towards the
active mission leg (Fossen's LOS with lookahead Delta: chi_d = alpha_k +
atan(-e/Delta)), P on speed and course error with a speed feed-forward for
throttle/rudder (``direct``) or speed + yaw rate (``guided``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.geo import wrap_pi
from companion.link.settings import FollowerConfig
from companion.planning.progress import advance
from companion.state import ActuatorCommand, Mission, VesselState

MAX_GUIDED_YAW_RATE_RPS = 0.3


@dataclass(frozen=True)
class FollowerOutput:
    """Desired speed and course (for reporting), the command, and the active waypoint (-1 = done)."""

    speed_d_mps: float
    course_d_rad: float
    command: ActuatorCommand
    yaw_rate_d_rps: float
    active_index: int
    done: bool


class WaypointFollower:
    """Sails the mission legs in order; stops (zero throttle) at the end. ``index`` is the mission progress
    (companion.planning.progress: acceptance radius or the bisector of the turn), also used by the autonomy
    pipeline (its trajectory ``from_index``, the ``wp`` telemetry) and reported to the ground station."""

    def __init__(self, cfg: FollowerConfig):
        self.cfg = cfg
        self.mission: Mission | None = None
        self.index = 0
        self._leg_start: tuple[float, float] | None = None

    def reset(self, mission: Mission, state: VesselState | None = None) -> None:
        """Start ``mission`` from its first waypoint, the first leg starting where the boat is."""
        self.mission = mission
        self.index = 0
        self._leg_start = (state.north_m, state.east_m) if state is not None else None

    def restart_leg(self, state: VesselState) -> None:
        """Continue the current leg from where the boat is (e.g. after a re-engagement)."""
        self._leg_start = (state.north_m, state.east_m)

    def advance_to(self, state: VesselState) -> int:
        """The mission progress at the boat's position (no command): the active waypoint index."""
        m = self.mission
        if m is None:
            raise RuntimeError("follower has no mission")
        if self._leg_start is None:
            self._leg_start = (state.north_m, state.east_m)
        # a waypoint is passed inside its acceptance radius or past the bisector of its turn (planning.progress)
        prog = advance(m.waypoints, self.index, self._leg_start, (state.north_m, state.east_m))
        self.index, self._leg_start = prog.index, prog.leg_start_ne
        return self.index

    def update(self, state: VesselState) -> FollowerOutput:
        m = self.mission
        self.advance_to(state)
        course = state.cog_rad if state.sog_mps > 1.0 else state.heading_rad
        if self.index >= len(m.waypoints):
            return FollowerOutput(0.0, course, ActuatorCommand(0.0, 0.0), 0.0, -1, True)
        wp = m.waypoints[self.index]
        n0, e0 = self._leg_start
        alpha = math.atan2(wp.east_m - e0, wp.north_m - n0)
        # cross-track error (positive to starboard of the leg)
        cross = -(state.north_m - n0) * math.sin(alpha) + (state.east_m - e0) * math.cos(alpha)
        course_d = wrap_pi(alpha + math.atan2(-cross, self.cfg.lookahead_m))
        speed_d = wp.speed_mps if wp.speed_mps is not None else self.cfg.cruise_speed_mps
        c = self.cfg
        err = wrap_pi(course_d - course)
        throttle = c.throttle_per_mps * speed_d + c.speed_gain_per_mps * (speed_d - state.sog_mps)
        rudder = c.course_gain_per_rad * err
        yaw_rate = max(-MAX_GUIDED_YAW_RATE_RPS, min(MAX_GUIDED_YAW_RATE_RPS, 0.5 * err))
        return FollowerOutput(speed_d, course_d, ActuatorCommand(throttle, rudder).clipped(), yaw_rate,
                              self.index, False)
