"""The high-level planner's entry point: a mission and a chart in, a nominal trajectory out (Paper I Sec. 3).

:func:`plan_mission` runs the three steps of Paper I Sec. 3.2 (A*, the eq. 5 trajectory, the energy OCP)
through the mission's waypoints and returns a :class:`HighLevelPlan` that says what happened:

- ``refused``: a waypoint (or the start) is on land, in an exclusion zone or outside the fence's water;
  the reason names it and there is no trajectory: the companion must not engage on this mission;
- ``optimal``: the OCP converged; the trajectory is its solution;
- ``fallback``: no A* path or a failed OCP: the straight mission legs at mission speed (or, configured,
  the A* initial guess), with the reason.

A start or waypoint on water but within the margin (a quay, a buoy near the shore) shrinks the ellipses
that contain it until it is just outside; the plan says so in ``reason``. Every optimal plan is checked
against all ellipses and against the exact chart polygons before it is returned.

Timing uses an injected ``timer`` (default ``time.perf_counter``) only to report how long each step took.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from companion.chart import Chart, waypoint_problem
from companion.model.vessel_model import VesselModel
from companion.planning.ellipse import EllipticObstacle
from companion.planning.guidance import DesiredTrajectory
from companion.planning.high_level.config import HighLevelConfig
from companion.planning.high_level.ocp import WaypointPass, solve_energy_ocp, trajectory_figures
from companion.planning.high_level.path import (
    Grid,
    StateTrajectory,
    astar_path,
    near_path,
    outside_all,
    path_length,
    trajectory_along,
)
from companion.state import Mission, VesselState

STATUSES = ("optimal", "fallback", "refused")

#: IPOPT meets h_o <= 0 to its tolerance; a node with h_o above this (about 0.05 % inside the ellipse's
#: radius along that direction) counts as entering it.
OCP_OBSTACLE_TOL = 1e-3


@dataclass(frozen=True)
class PlanTiming:
    """Seconds spent per step (as measured by the injected timer)."""

    chart_s: float = 0.0
    astar_s: float = 0.0
    ocp_s: float = 0.0
    total_s: float = 0.0


@dataclass(frozen=True)
class HighLevelPlan:
    """The planner's result. ``trajectory`` is p_d(t) for the mid level / BC-MPC (times from 0 at the
    start); ``speed_mps`` the SOG U_d at those times; ``states`` the full state trajectory (None when
    refused). Energy figures are int F_e dt (Paper I eq. 8) of this plan, of the A* initial guess and of
    the straight mission legs at the same arrival time (None where not computed)."""

    status: str
    reason: str
    source: str  # "ocp", "astar", "straight" or "" (refused)
    trajectory: DesiredTrajectory | None = None
    speed_mps: tuple[float, ...] = ()
    states: StateTrajectory | None = None
    t_max_s: float = 0.0
    energy: float | None = None
    energy_initial_guess: float | None = None
    energy_straight: float | None = None
    ocp_status: str = ""
    ocp_iterations: int = 0
    timing: PlanTiming = field(default_factory=PlanTiming)
    ellipses: tuple[EllipticObstacle, ...] = ()
    astar_points: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    @property
    def usable(self) -> bool:
        """True if the companion may engage on this plan (it has a trajectory)."""
        return self.status != "refused" and self.trajectory is not None

    def trajectory_at(self, start_time_s: float) -> DesiredTrajectory | None:
        """p_d(t) on the caller's clock: the plan's trajectory with its times offset by ``start_time_s``."""
        if self.trajectory is None:
            return None
        tr = self.trajectory
        return DesiredTrajectory(tuple(t + start_time_s for t in tr.times_s), tr.north_m, tr.east_m)

    def saved_vs(self, reference: float | None) -> float | None:
        """Energy saved against ``reference``, in % of it."""
        if self.energy is None or reference is None or reference <= 0:
            return None
        return 100.0 * (reference - self.energy) / reference

    def summary(self) -> str:
        """One line for the operator (STATUSTEXT-sized pieces are the caller's job)."""
        if self.status == "refused":
            return f"mission refused: {self.reason}"
        e = f", energy {self.energy:.0f}" if self.energy is not None else ""
        head = "plan ready" if self.status == "optimal" else f"plan fell back to {self.source}"
        tail = "" if self.status == "optimal" else f": {self.reason}"
        return f"{head} in {self.timing.total_s:.1f} s ({self.t_max_s:.0f} s trip{e}){tail}"


def mission_points(mission: Mission, start_ne: tuple[float, float]) -> tuple[np.ndarray, list[int]]:
    """(K+1, 2): the start and the mission's waypoints, consecutive duplicates dropped, and for each point
    the index of its waypoint in the mission (-1 for the start).

    Leading waypoints within their acceptance radius of the start are reached, not legs (as
    ``core.mission_trajectory`` does): the start waypoint of a mission is where the boat engages, ~1 m
    behind it at speed, and passing it again at node 1 would make the OCP infeasible (IPOPT then ran to
    its CPU-time limit and the plan fell back)."""
    out, which = [start_ne], [-1]
    for i, w in enumerate(mission.waypoints):
        gap = math.hypot(w.north_m - out[-1][0], w.east_m - out[-1][1])
        if gap <= 1e-6 or (len(out) == 1 and gap <= w.acceptance_radius_m):
            continue
        out.append((w.north_m, w.east_m))
        which.append(i)
    return np.asarray(out, dtype=float), which


def leg_speeds(mission: Mission, cfg: HighLevelConfig) -> list[float]:
    """The speed towards each waypoint: its DO_CHANGE_SPEED speed, else the configured default."""
    return [w.speed_mps if w.speed_mps is not None and w.speed_mps > 0 else cfg.default_speed_mps
            for w in mission.waypoints]


def straight_legs(points: np.ndarray, speeds: list[float]) -> DesiredTrajectory:
    """The mission legs at their mission speeds (the fallback)."""
    seg = np.hypot(*np.diff(points, axis=0).T)
    t = np.concatenate([[0.0], np.cumsum(seg / np.asarray(speeds, dtype=float))])
    return DesiredTrajectory(tuple(t), tuple(points[:, 0]), tuple(points[:, 1]))


def _sog(states: StateTrajectory, current_ne) -> tuple[float, ...]:
    z = states.z
    vn = z[:, 3] * np.cos(z[:, 2]) + current_ne[0]
    ve = z[:, 3] * np.sin(z[:, 2]) + current_ne[1]
    return tuple(float(v) for v in np.hypot(vn, ve))


def _desired(states: StateTrajectory) -> DesiredTrajectory:
    return DesiredTrajectory(tuple(float(t) for t in states.times_s), tuple(float(v) for v in states.z[:, 0]),
                             tuple(float(v) for v in states.z[:, 1]))


def _clear_mission_points(ellipses: tuple[EllipticObstacle, ...], points: np.ndarray, which: list[int],
                          margin_m: float) -> tuple[tuple[EllipticObstacle, ...], str]:
    """Shrink (about its centre) every ellipse that contains the start or a waypoint until that point is just
    outside it: a mission may start at a quay or end at a buoy within the margin of land (the points are
    already checked to be on water). Returns the ellipses and a note naming the points, '' if none."""
    out, who = [], set()
    for e in ellipses:
        c, s = math.cos(e.orientation_rad), math.sin(e.orientation_rad)
        dn, de = points[:, 0] - e.north_m, points[:, 1] - e.east_m
        rho = np.hypot((dn * c + de * s) / e.semi_major_m, (-dn * s + de * c) / e.semi_minor_m)
        inside = rho < 1.0
        if not inside.any():
            out.append(e)
            continue
        who.update(int(k) for k in np.nonzero(inside)[0])
        f = max(0.97 * float(rho[inside].min()), 1e-3)
        out.append(EllipticObstacle(e.north_m, e.east_m, e.semi_major_m * f, e.semi_minor_m * f,
                                    e.orientation_rad))
    if not who:
        return tuple(out), ""
    names = ", ".join("the start" if k == 0 else f"waypoint {which[k] + 1}" for k in sorted(who))
    return tuple(out), f"{names} within the {margin_m:.0f} m margin: the margin is reduced around them"


def plan_mission(mission: Mission, chart: Chart, model: VesselModel, cfg: HighLevelConfig, *,
                 start: VesselState | None = None, current_ne: tuple[float, float] = (0.0, 0.0),
                 extra_obstacles: tuple[EllipticObstacle, ...] = (),
                 timer: Callable[[], float] = time.perf_counter) -> HighLevelPlan:
    """Plan the mission from ``start`` (default: the mission's home, at rest on the first leg).

    ``extra_obstacles`` are ellipses used as given (already with their margin), e.g. the Paper G/I
    scenario obstacles. ``current_ne`` is the known ocean current V_c (Paper G: constant, in NED).
    """
    t0 = timer()
    vc = (float(current_ne[0]), float(current_ne[1]))
    if not mission.waypoints:
        return HighLevelPlan("refused", "the mission has no waypoints", "")
    start_ne = (start.north_m, start.east_m) if start is not None else (mission.home_north_m, mission.home_east_m)
    problem = waypoint_problem(mission, chart, start_ne)
    if problem is not None:
        return HighLevelPlan("refused", problem, "", timing=PlanTiming(total_s=timer() - t0))
    points, which = mission_points(mission, start_ne)
    speeds = [leg_speeds(mission, cfg)[i] for i in which[1:]]  # the speed of each leg, towards its end
    straight = straight_legs(points, speeds) if len(points) >= 2 else None
    if straight is None:
        return HighLevelPlan("refused", "the mission's waypoints are all within their acceptance radius of the start", "")
    t_straight = straight.times_s[-1]

    grid = Grid.around(points, cfg.grid_pad_m, cfg.grid_cell_m)
    frame = (grid.north0_m, grid.north0_m + grid.cell_m * grid.shape[0],
             grid.east0_m, grid.east0_m + grid.cell_m * grid.shape[1])
    ellipses = extra_obstacles + (chart.ellipses(cfg.margin_m, frame, cfg.ellipse_max_excess_m)
                                  if not chart.empty else ())
    t_chart = timer()

    def fallback(reason: str, **kw) -> HighLevelPlan:
        return HighLevelPlan("fallback", reason, "straight", straight, t_max_s=t_straight, ellipses=ellipses,
                             **kw)

    ellipses, note = _clear_mission_points(ellipses, points, which, cfg.margin_m)

    legs = []
    for k in range(len(points) - 1):
        leg = astar_path(points[k], points[k + 1], ellipses, grid)
        if leg is None:
            return fallback(f"no A* path to waypoint {which[k + 1] + 1} clear of the chart's {cfg.margin_m:.0f} m "
                            "margin",
                            timing=PlanTiming(t_chart - t0, timer() - t_chart, total_s=timer() - t0))
        legs.append(leg)
    path = np.concatenate([legs[0]] + [leg[1:] for leg in legs[1:]])
    t_astar = timer()

    # t_max: configured, else the A* legs at the mission's speeds (DO_CHANGE_SPEED)
    if cfg.arrival_time_s is not None:
        t_max = float(cfg.arrival_time_s)
    else:
        t_max = float(sum(path_length(leg) / s for leg, s in zip(legs, speeds, strict=True)))
    guess = trajectory_along(path, t_max, cfg.steps, model, vc, cfg.turn_rate_fraction)
    # the OCP is local: it sees the ellipses near the A* path; its solution is checked against all of them
    local = near_path(ellipses, path, cfg.corridor_m)
    if start is not None:
        from companion.model.current import relative_surge
        v_ground = np.array([start.sog_mps * math.cos(start.cog_rad), start.sog_mps * math.sin(start.cog_rad)])
        u_r = float(relative_surge(start.heading_rad, v_ground, np.asarray(vc)))
        z = guess.z.copy()
        z[0, 2] = guess.z[0, 2] + ((start.heading_rad - guess.z[0, 2] + math.pi) % (2 * math.pi) - math.pi)
        z[0, 3:5] = model.clamp_to_domain([u_r, start.yaw_rate_rps])
        guess = StateTrajectory(guess.times_s, z, guess.tau)
    passes = []
    last = 0
    for k in range(1, len(points) - 1):  # intermediate waypoints: at the node where the guess passes them
        wp = mission.waypoints[which[k]]
        d = np.hypot(guess.z[last:, 0] - points[k, 0], guess.z[last:, 1] - points[k, 1])
        node = last + int(np.argmin(d))
        node = min(max(node, 1), cfg.steps - 1)
        passes.append(WaypointPass(node, float(points[k, 0]), float(points[k, 1]),
                                   max(wp.acceptance_radius_m, 1.0)))
        last = node
    straight_states = trajectory_along(points, t_max, cfg.steps, model, vc, cfg.turn_rate_fraction)
    _, e_straight = trajectory_figures(straight_states, model, vc, cfg)
    _, e_guess = trajectory_figures(guess, model, vc, cfg)

    t_ocp0 = timer()
    try:
        res = solve_energy_ocp(guess, points[-1], local, model, vc, cfg, passes=tuple(passes),
                               fix_heading=start is not None)
    except RuntimeError as exc:  # casadi raises on evaluation errors (NaN in the model, ...)
        res = None
        err = f"OCP error: {exc}"
    t_end = timer()
    timing = PlanTiming(t_chart - t0, t_astar - t_chart, t_end - t_ocp0, t_end - t0)
    common = dict(t_max_s=t_max, energy_initial_guess=e_guess, energy_straight=e_straight, timing=timing,
                  ellipses=ellipses, astar_points=tuple(map(tuple, path)))
    if res is not None and res.success:
        ok = outside_all(res.trajectory.z[:, 0], res.trajectory.z[:, 1], ellipses, tol=OCP_OBSTACLE_TOL)
        if not ok[1:-1].all():
            res = None
            err = "OCP solution enters an obstacle ellipse"
    if res is not None and res.success and not chart.empty:
        on_land = [k for k, (n, e) in enumerate(res.trajectory.z[:, :2]) if chart.where(n, e) is not None]
        if on_land:
            res = None
            err = f"OCP solution node {on_land[0]} is on the chart's land (the ellipse cover failed)"
    if res is not None and res.success:
        _, energy = trajectory_figures(res.trajectory, model, vc, cfg)
        return HighLevelPlan("optimal", note, "ocp", _desired(res.trajectory), _sog(res.trajectory, vc),
                             res.trajectory, energy=energy, ocp_status=res.status,
                             ocp_iterations=res.iterations, **common)
    reason = err if res is None else f"OCP failed ({res.status}, {res.iterations} iterations)"
    status = "" if res is None else res.status
    iters = 0 if res is None else res.iterations
    if cfg.on_ocp_failure == "astar":
        return HighLevelPlan("fallback", reason, "astar", _desired(guess), _sog(guess, vc), guess,
                             energy=e_guess, ocp_status=status, ocp_iterations=iters, **common)
    return HighLevelPlan("fallback", reason, "straight", straight, energy=None, ocp_status=status,
                         ocp_iterations=iters, **{**common, "t_max_s": t_straight})
