"""The branching-course MPC (Paper F, with Paper H's static obstacles and split
transitional costs and Paper I's zero-acceleration fix).

Usage::

    planner = BranchingCourseMpc(BcmpcConfig(), model, grid=None)
    result = planner.step(own_state, tracks, desired_trajectory, time_s)
    ref = result.plan.reference(t)          # MotionReference for the controller, any t
    result.all_in_collision                 # every candidate enters a collision region

The trajectory tree is built level by level (B levels); within a level all
nodes and samples are numpy arrays, and the objective (Paper H eq. 4) is
evaluated on arrays of shape (obstacles, trajectories, time samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from companion.config import param
from companion.geo import wrap_pi
from companion.model.vessel_model import VesselModel
from companion.planning.guidance import (
    DesiredTrajectory,
    LosGains,
    desired_accelerations,
    los_course,
    los_guidance,
)
from companion.planning.motion_primitives import (
    SteadyStateEnvelope,
    acceleration_limits,
    acceleration_samples,
    course_primitive,
    pwl_integrals_scalar,
    restrict_to_steady_state,
    speed_primitive,
    steady_state_feasible,
    steady_state_input,
)
from companion.planning.occupancy import OccupancyGrid
from companion.planning.prediction import initial_errors, integrate_positions, predicted_velocity
from companion.planning.ship_domain import ShipDomain, body_frame, colregs_penalty, margin_radius
from companion.state import MotionReference, Track, VesselState


def checked_tracks(tracks) -> list[Track]:
    """The tracks as a list; a track with a non-finite position or velocity is an error."""
    out = list(tracks)
    for tr in out:
        if not all(np.isfinite([tr.time_s, tr.north_m, tr.east_m, tr.v_north_mps, tr.v_east_mps])):
            raise ValueError(f"track {tr.track_id} has non-finite values; no plan from bad data")
    return out


@dataclass(frozen=True)
class BcmpcConfig:
    """BC-MPC tuning; defaults are Paper H Table 2, the rest from Paper F Table 2."""

    step_times_s: tuple[float, ...] = param((20.0, 30.0, 30.0), min=1.0, doc="T: step time per level (Paper H)")
    n_speed: tuple[int, ...] = param((5, 1, 1), min=1, doc="N_U per level")
    n_course: tuple[int, ...] = param((5, 3, 3), min=1, doc="N_chi per level")
    ramp_time_s: float = param(1.0, min=0.05, doc="T_ramp")
    speed_maneuver_s: float = param(5.0, min=0.1, doc="T_U")
    course_maneuver_s: float = param(5.0, min=0.2, doc="T_chi")
    speed_error_tc_s: float = param(5.0, min=0.01, doc="T_U~ error-model time constant (Paper F)")
    course_error_tc_s: float = param(5.0, min=0.01, doc="T_chi~ error-model time constant (Paper F)")
    lookahead_m: float = param(500.0, min=1.0, doc="LOS lookahead Delta (Paper F)")
    along_track_gain: float = param(0.005, min=0.0, doc="gamma_s, 1/s (Paper F)")
    los_max_speed_mps: float = param(17.5, min=0.1, doc="U_max,LOS in eq. 23")
    los_epsilon: float = param(0.05, min=1e-6, max=1.0, doc="epsilon in eq. 23")
    los_speed_course: str = param("los", choices=("los", "vessel"),
                                  doc="course in eq. 23's cos: los = chi_d,LOS (bounded), vessel = Paper F")
    guidance_sample: str = param("separate", choices=("separate", "replace"),
                                 doc="separate: Paper I zero fix + extra sample; replace: Papers F/H")
    restrict_window: bool = param(True, doc="shrink the acceleration window to feasible steady states first")
    w_align: float = param(1.5, min=0.0, doc="w_al (Paper H)")
    w_position: float = param(1.0, min=0.0, doc="w_p, fixed to 1 (Paper F)")
    w_course: float = param(100.0, min=0.0, doc="w_chi, per rad (Paper F)")
    align_course: str = param("path", choices=("path", "los", "los_when_clear"),
                              doc="course reference of eq. 28's course term: path = chi_d(t) of the desired "
                                  "trajectory (Paper F), los = eq. 21's LOS course at the predicted position, "
                                  "los_when_clear = los while no candidate has an obstacle cost and no Rule 14/17 "
                                  "restriction is set, else path (docs/short-term.md)")
    w_avoid_moving: float = param(6000.0, min=0.0, doc="w_av,m")
    w_avoid_static: float = param(30.0, min=0.0, doc="w_av,s")
    w_tran_speed: float = param(2100.0, min=0.0, doc="w_t,U")
    w_tran_course: float = param(1050.0, min=0.0, doc="w_t,chi")
    a_m: tuple[float, float, float] = param((50.0, 150.0, 250.0), min=0.0, doc="collision/safety/margin major axes")
    b_m: tuple[float, float, float] = param((25.0, 75.0, 125.0), min=0.0, doc="minor axes")
    d_colregs_m: float = param(100.0, min=0.0, doc="COLREGs starboard expansion")
    gamma_1: float = param(0.1, min=0.0, max=1.0, doc="obstacle cost gradient parameter")
    sample_time_s: float = param(1.0, min=0.05, max=10.0, doc="time step of the discretised objective")
    period_s: float = param(5.0, min=0.1, doc="iteration period (0.2 Hz in the papers)")
    max_speed_factor: float = param(1.25, min=1.0,
                                    doc="speed reference at most this x the desired trajectory's speed, "
                                        "unless only faster candidates stay out of collision")
    rule17_port_tolerance_rad: float = param(0.0873, min=0.0, max=1.0,
                                             doc="Rule 17(c): port course change allowed while standing on")
    rule14_port_tolerance_rad: float = param(0.03, min=0.0, max=1.0,
                                             doc="Rule 14(a): port course change allowed before a head-on vessel "
                                                 "is passed")

    def __post_init__(self):
        n = len(self.step_times_s)
        if n < 1 or len(self.n_speed) != n or len(self.n_course) != n:
            raise ValueError("step_times_s, n_speed and n_course need one entry per level")
        tr = self.ramp_time_s
        if not (tr <= self.speed_maneuver_s / 2 and tr <= self.course_maneuver_s / 4):
            raise ValueError("T_ramp must be <= min(T_U / 2, T_chi / 4) (Paper H Sec. 2.1)")
        if max(self.speed_maneuver_s, self.course_maneuver_s) > min(self.step_times_s):
            raise ValueError("manoeuvre lengths must fit in every step time")
        for t in self.step_times_s:
            if abs(t / self.sample_time_s - round(t / self.sample_time_s)) > 1e-9:
                raise ValueError("step times must be integer multiples of sample_time_s")
        if self.period_s < max(self.speed_maneuver_s, self.course_maneuver_s):
            raise ValueError("period_s must be >= the manoeuvre lengths so each plan starts at zero yaw rate")
        if self.period_s > self.step_times_s[0]:
            raise ValueError("period_s must not exceed the first step time")
        ShipDomain(self.a_m, self.b_m, self.d_colregs_m, self.gamma_1)

    @property
    def domain(self) -> ShipDomain:
        return ShipDomain(self.a_m, self.b_m, self.d_colregs_m, self.gamma_1)

    @property
    def horizon_s(self) -> float:
        return float(sum(self.step_times_s))


@dataclass(frozen=True)
class MotionPlan:
    """A chosen desired velocity trajectory: per level l the start time, start speed and
    course and the sampled speed/yaw accelerations. Evaluates U_d, U_d', chi_d, r_d, r_d'
    analytically at any time (held constant after the horizon)."""

    level_start_s: tuple[float, ...]
    speed0_mps: tuple[float, ...]
    udot: tuple[float, ...]
    course0_rad: tuple[float, ...]
    rdot: tuple[float, ...]
    speed_maneuver_s: float
    course_maneuver_s: float
    ramp_time_s: float

    def arrays(self, t_s):
        """(U_d, U_d', chi_d, r_d, r_d') at times ``t_s`` (1-D array)."""
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        starts = np.asarray(self.level_start_s)
        lvl = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        trel = np.maximum(t - starts[lvl], 0.0)
        out = [np.empty_like(t) for _ in range(5)]
        for lv in range(len(starts)):
            m = lvl == lv
            if not m.any():
                continue
            acc, du = speed_primitive(trel[m], self.udot[lv], self.speed_maneuver_s, self.ramp_time_s)
            ra, r, dchi = course_primitive(trel[m], self.rdot[lv], self.course_maneuver_s, self.ramp_time_s)
            out[0][m] = self.speed0_mps[lv] + du
            out[1][m] = acc
            out[2][m] = wrap_pi(self.course0_rad[lv] + dchi)
            out[3][m] = r
            out[4][m] = ra
        return tuple(out)

    def reference(self, t_s: float) -> MotionReference:
        """The controller's reference at time ``t_s`` (Paper F eq. 6: r_d = chi_d', r_d' = chi_d'')."""
        starts = self.level_start_s
        lv = 0
        while lv + 1 < len(starts) and t_s >= starts[lv + 1]:
            lv += 1
        trel = max(t_s - starts[lv], 0.0)
        tr, tu, tc = self.ramp_time_s, self.speed_maneuver_s, self.course_maneuver_s
        ud, rd = self.udot[lv], self.rdot[lv]
        a, du, _ = pwl_integrals_scalar(trel, (0.0, tr, tu - tr, tu), (0.0, ud, ud, 0.0))
        ra, r, dchi = pwl_integrals_scalar(trel, (0.0, tr, 2 * tr, tc - 2 * tr, tc - tr, tc),
                                           (0.0, rd, 0.0, 0.0, -rd, 0.0))
        return MotionReference(speed_mps=float(self.speed0_mps[lv] + du), accel_mps2=float(a),
                               course_rad=float(wrap_pi(float(self.course0_rad[lv] + dchi))),
                               course_rate_rps=float(r), course_accel_rps2=float(ra))


@dataclass(frozen=True)
class BcmpcResult:
    """One iteration's outcome. Trajectory arrays are (K, M) over ``times_s`` (M,)."""

    plan: MotionPlan
    chosen: int
    all_in_collision: bool
    switched_speed: bool
    switched_course: bool
    times_s: np.ndarray
    north_m: np.ndarray = field(repr=False)
    east_m: np.ndarray = field(repr=False)
    valid: np.ndarray = field(repr=False)
    cost: np.ndarray = field(repr=False)
    cost_terms: dict[str, float] = field(default_factory=dict)
    #: the speed cap in force (m/s), the nominal speed it was computed from, and which rule picked the
    #: candidate set: "normal" (cap held, a free candidate), "cap_exception" (only faster candidates were
    #: free), "all_in_collision" (every candidate enters a collision region; cap held),
    #: "no_candidate_within_cap" (none is valid within the cap: not capped)
    speed_cap_mps: float = float("nan")
    nominal_speed_mps: float = float("nan")
    decided_by: str = "normal"
    #: the Rule 17(c) / 14(a) port-turn filters in force: "rule17c", "rule14a" (applied) or "..._waived" (no
    #: candidate kept would stay out of every collision region, so none was dropped)
    course_filters: tuple[str, ...] = ()

    @property
    def chosen_north_east(self) -> tuple[np.ndarray, np.ndarray]:
        return self.north_m[self.chosen], self.east_m[self.chosen]


@dataclass
class _Tree:
    times: np.ndarray  # (M,) absolute
    u_d: np.ndarray  # (K, M) desired
    chi_d: np.ndarray
    u_bar: np.ndarray  # predicted
    chi_bar: np.ndarray
    north: np.ndarray
    east: np.ndarray
    valid: np.ndarray  # (K,)
    params: np.ndarray  # (K, B, 4): U0, udot, chi0, rdot per level
    level_start: np.ndarray  # (B,)
    #: (M,) for each time sample, the size of the blocks of consecutive trajectories that share it (the
    #: tree's common prefixes: the values are copies); None: every trajectory its own
    shared_rows: np.ndarray | None = None

    def per_prefix(self, fn, rows: tuple, cols: tuple = (), n_cols: int | None = None) -> np.ndarray:
        """``fn(*rows, *cols)`` for (K, M) arrays ``rows`` and (M,) arrays ``cols`` of an elementwise
        ``fn``, evaluated once per shared prefix (the first trajectory of each block of
        :attr:`shared_rows`) and copied to the rest of the block: the same values as ``fn`` on the
        whole arrays, with less work. Only the first ``n_cols`` columns if given."""
        k = self.valid.shape[0]
        m = rows[0].shape[1] if n_cols is None else n_cols
        shared = np.ones(m, dtype=np.int64) if self.shared_rows is None else self.shared_rows[:m]
        cuts = [0, *(np.flatnonzero(np.diff(shared)) + 1).tolist(), m]
        out = None
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            div = int(shared[a])
            v = fn(*(r[::div, a:b] for r in rows), *(cl[a:b] for cl in cols))
            if out is None:
                out = np.empty((k, m), dtype=v.dtype)
            out.reshape(k // div, div, m)[:, :, a:b] = v[:, None, :]
        return out


class BranchingCourseMpc:
    """The BC-MPC short-term layer; keeps the previous plan for continuity and the
    transitional costs."""

    def __init__(self, config: BcmpcConfig, model: VesselModel, grid: OccupancyGrid | None = None):
        self.config = config
        self.model = model
        self.grid = grid
        self.previous: MotionPlan | None = None
        #: Rule 17(c): set (to the course the own ship stands on with, rad) while she is the stand-on vessel in
        #: a crossing with a vessel on her port side; candidates turning to port of it are then dropped
        #: whenever a candidate that does not stays out of every collision region
        self.no_port_turn_from: float | None = None
        #: Rule 14(a): set to (the course she held as the head-on began, rad; the time the head-on vessel is
        #: passed, s) while a vessel labelled HO has not passed; candidates whose desired course goes to port
        #: of that course before that time are then dropped whenever a candidate that does not stays out of
        #: every collision region (the return to the path waits until the other vessel is passed)
        self.no_port_turn_head_on: tuple[float, float] | None = None
        #: the trajectory whose speed bounds the speed reference (the core sets its nominal one: the mission or
        #: high-level plan, so a mid-level plan catching up at speed is not a licence); None: the one followed
        self.speed_reference_of: DesiredTrajectory | None = None
        self._envelope = SteadyStateEnvelope.of(model)
        self._cache: dict = {}
        self._los = LosGains(config.lookahead_m, config.along_track_gain, config.los_max_speed_mps,
                             config.los_epsilon, config.los_speed_course)

    def reset(self) -> None:
        self.previous = None

    def _unit_profiles(self, m: int):
        """Speed and course changes of the unit-acceleration primitives on 0, dt, ..., m dt."""
        key = ("unit", m)
        if key not in self._cache:
            c = self.config
            t_rel = np.arange(m + 1) * c.sample_time_s
            _, du = speed_primitive(t_rel, 1.0, c.speed_maneuver_s, c.ramp_time_s)
            _, _, dchi = course_primitive(t_rel, 1.0, c.course_maneuver_s, c.ramp_time_s)
            self._cache[key] = (du, dchi)
        return self._cache[key]

    def _leaf_limits(self, speed_mps):
        """Eqs. (7)-(8) at leaf nodes (U, r = 0, tau0 = sigma(U, 0)), interpolated from a table
        over the model's speed domain computed once (0.05 m/s spacing)."""
        if "leaf" not in self._cache:
            d = self.model.params.domain
            u = np.linspace(d.u_min_mps, d.u_max_mps, int((d.u_max_mps - d.u_min_mps) / 0.05) + 1)
            lim = acceleration_limits(self.model, u, 0.0, steady_state_input(self.model, u, 0.0),
                                      self.config.ramp_time_s)
            self._cache["leaf"] = (u, lim)
        u, lim = self._cache["leaf"]
        return type(lim)(*(np.interp(speed_mps, u, getattr(lim, f)) for f in
                           ("udot_min", "udot_max", "rdot_min", "rdot_max")))

    # -- tree ---------------------------------------------------------------
    def build_tree(self, own: VesselState, traj: DesiredTrajectory, t0: float, u_d0: float, chi_d0: float) -> _Tree:
        """Paper F Secs. 3.1.1-3.1.2: the B-level tree with the guidance samples."""
        c = self.config
        dt = c.sample_time_s
        eu0, echi0 = initial_errors(own.sog_mps, own.cog_rad, u_d0, chi_d0)
        # root node: measured velocity and the current input (feedback if known, else steady state)
        if own.throttle_feedback is not None and own.rudder_feedback is not None:
            tau0 = np.array([[own.throttle_feedback, own.rudder_feedback]])
        else:
            tau0 = steady_state_input(self.model, np.array([own.sog_mps]), np.array([own.yaw_rate_rps]))
        node_speed = np.array([own.sog_mps])
        node_yaw = np.array([own.yaw_rate_rps])
        n_ud0 = np.array([u_d0])
        n_chid0 = np.array([chi_d0])
        n_north = np.array([own.north_m])
        n_east = np.array([own.east_m])
        n_valid = np.array([True])
        t_start = t0
        segs = []
        starts = []
        params = np.zeros((1, 0, 4))
        for lv, step in enumerate(c.step_times_s):
            starts.append(t_start)
            m = round(step / dt)
            t_rel = np.arange(m + 1) * dt
            # guidance at each node from its predicted pose (eqs. 21-24)
            _, pchi_node = predicted_velocity(np.array([t_start - t0]), n_ud0[:, None], n_chid0[:, None],
                                                    eu0, echi0, c.speed_error_tc_s, c.course_error_tc_s)
            chi_los, u_los = los_guidance(traj, t_start, n_north, n_east, pchi_node[:, 0], self._los)
            ud_des, rd_des = desired_accelerations(u_los, chi_los, n_ud0, n_chid0, c.speed_maneuver_s,
                                                   c.course_maneuver_s, c.ramp_time_s)
            if lv == 0:  # the root: measured velocity and input (eqs. 7-8)
                lim = acceleration_limits(self.model, node_speed, node_yaw, tau0, c.ramp_time_s)
            else:  # leaf nodes: zero yaw rate, steady-state input; tabulated over speed
                lim = self._leaf_limits(node_speed)
            if c.restrict_window:
                lim = restrict_to_steady_state(self._envelope, lim, node_speed, n_ud0, c.speed_maneuver_s,
                                               c.ramp_time_s)
            us, uv = acceleration_samples(lim.udot_min, lim.udot_max, c.n_speed[lv],
                                          ud_des if c.n_speed[lv] > 1 else None, c.guidance_sample)
            rs, rv = acceleration_samples(lim.rdot_min, lim.rdot_max, c.n_course[lv],
                                          rd_des if c.n_course[lv] > 1 else None, c.guidance_sample)
            n_nodes, nu, nr = us.shape[0], us.shape[1], rs.shape[1]
            # primitives are linear in the sample (eqs. 12-14): scale the unit profiles
            unit_du, unit_dchi = self._unit_profiles(m)
            du = us[..., None] * unit_du  # (n, nu, m+1)
            dchi = rs[..., None] * unit_dchi  # (n, nr, m+1)
            u_d = n_ud0[:, None, None, None] + du[:, :, None, :]
            chi_d = n_chid0[:, None, None, None] + dchi[:, None, :, :]
            u_d, chi_d = np.broadcast_arrays(u_d, chi_d)
            # steady-state feasibility at the end speed with the peak yaw rate
            u_end = u_d[..., -1]
            r_peak = np.broadcast_to((rs * c.ramp_time_s)[:, None, :], u_end.shape)
            feas = steady_state_feasible(self.model, u_end, r_peak)
            valid = n_valid[:, None, None] & uv[:, :, None] & rv[:, None, :] & feas
            # feedback-corrected prediction (eq. 17) and kinematics (eq. 19)
            u_bar, chi_bar = predicted_velocity(t_start - t0 + t_rel, u_d, chi_d, eu0, echi0,
                                                c.speed_error_tc_s, c.course_error_tc_s)
            north, east = integrate_positions(n_north[:, None, None], n_east[:, None, None],
                                              np.maximum(u_bar, 0.0), chi_bar, dt)
            k = n_nodes * nu * nr
            lvl_params = np.stack(np.broadcast_arrays(n_ud0[:, None, None], us[:, :, None],
                                                      n_chid0[:, None, None], rs[:, None, :]), -1).reshape(k, 4)
            params = np.concatenate([np.repeat(params, nu * nr, axis=0), lvl_params[:, None, :]], axis=1)
            segs.append({key: v.reshape(k, m + 1)[:, 1:] for key, v in
                         (("u_d", u_d), ("chi_d", chi_d), ("u_bar", u_bar), ("chi_bar", chi_bar),
                          ("north", north), ("east", east))})
            # leaf nodes for the next level: end of each sub-trajectory, zero yaw rate
            n_ud0 = u_end.reshape(k)
            n_chid0 = wrap_pi(chi_d[..., -1].reshape(k))
            n_north = north[..., -1].reshape(k)
            n_east = east[..., -1].reshape(k)
            n_valid = valid.reshape(k)
            node_speed = np.maximum(u_bar[..., -1].reshape(k), 0.0)
            node_yaw = np.zeros(k)
            t_start += step
        k_leaf = n_valid.shape[0]
        # assemble leaves: the segment of level l for leaf j is j // (product of later fan-outs);
        # written in place (a copy of the values, no arithmetic)
        n_cols = 1 + sum(s["u_d"].shape[1] for s in segs)
        first = {"u_d": u_d0, "chi_d": chi_d0, "u_bar": own.sog_mps, "chi_bar": own.cog_rad,
                 "north": own.north_m, "east": own.east_m}
        arrays = {}
        shared = np.empty(n_cols, dtype=np.int64)
        shared[0] = k_leaf
        for key, v0 in first.items():
            out = np.empty((k_leaf, n_cols))
            out[:, 0] = v0
            col = 1
            for s in segs:
                seg = s[key]
                div = k_leaf // seg.shape[0]  # the product of the later fan-outs
                out.reshape(seg.shape[0], div, n_cols)[:, :, col:col + seg.shape[1]] = seg[:, None, :]
                shared[col:col + seg.shape[1]] = div
                col += seg.shape[1]
            arrays[key] = out
        times = t0 + np.arange(n_cols) * dt
        return _Tree(times, arrays["u_d"], arrays["chi_d"], arrays["u_bar"], arrays["chi_bar"], arrays["north"],
                     arrays["east"], n_valid, params, np.asarray(starts), shared)

    # -- objective ----------------------------------------------------------
    def objective(self, tree: _Tree, tracks: list[Track] | tuple[Track, ...], traj: DesiredTrajectory,
                  previous: MotionPlan | None, previous_arrays: tuple | None = None):
        """Paper H eq. (4) for every leaf; returns (cost (K,), terms dict of (K,) arrays,
        enters_collision (K,), tran_u (K,), tran_chi (K,)). ``previous_arrays``: ``previous.arrays``
        at the first level's times, if already evaluated."""
        c = self.config
        dt = c.sample_time_s
        w = np.full(tree.times.shape, dt)
        w[0] = w[-1] = dt / 2  # trapezoidal weights of the integrals
        k = tree.valid.shape[0]
        avoid_m = np.zeros(k)
        collide = np.zeros(k, dtype=bool)
        if tracks:
            avoid_m, collide = self._moving_obstacle_cost(tree, tracks, w)
        avoid_s = np.zeros(k)
        if self.grid is not None:
            occ = tree.per_prefix(self.grid.lookup, (tree.north, tree.east))
            avoid_s = occ @ w  # Paper H eq. 5
            collide |= (occ >= 100.0).any(axis=1)
        los = c.align_course == "los" or (c.align_course == "los_when_clear" and self.clear_of_obstacles(avoid_m, avoid_s))
        pn, pe, _, _ = traj.sample(tree.times)
        chi_traj = traj.course(tree.times)

        def align_rate(n, e, chi, n_d, e_d, chi_t):
            ref = chi_t
            if los:  # eq. 21 at the predicted position, the path particle at p_d(t)
                ref = los_course(chi_t, n - n_d, e - e_d, c.lookahead_m)
            return c.w_position * np.hypot(n - n_d, e - e_d) + c.w_course * np.abs(wrap_pi(chi - ref))

        align = tree.per_prefix(align_rate, (tree.north, tree.east, tree.chi_bar), (pn, pe, chi_traj)) @ w  # eq. 28
        tran_u = np.zeros(k, dtype=bool)
        tran_chi = np.zeros(k, dtype=bool)
        if previous is not None:
            m1 = round(c.step_times_s[0] / dt) + 1
            w1 = np.full(m1, dt)
            w1[0] = w1[-1] = dt / 2
            pu, _, pchi, _, _ = previous_arrays or previous.arrays(tree.times[:m1])
            e_u = tree.per_prefix(lambda u, p_u: np.abs(u - p_u), (tree.u_d,), (pu,), m1) @ w1  # eqs. 6-8
            e_chi = tree.per_prefix(lambda chi, p_chi: np.abs(wrap_pi(chi - p_chi)), (tree.chi_d,), (pchi,), m1) @ w1
            if tree.valid.any():
                eu_min = e_u[tree.valid].min()
                echi_min = e_chi[tree.valid].min()
                tran_u = e_u > eu_min + 1e-6 * (1.0 + eu_min)
                tran_chi = e_chi > echi_min + 1e-6 * (1.0 + echi_min)
        terms = {"align": c.w_align * align, "avoid_moving": c.w_avoid_moving * avoid_m,
                 "avoid_static": c.w_avoid_static * avoid_s, "tran_speed": c.w_tran_speed * tran_u,
                 "tran_course": c.w_tran_course * tran_chi}
        cost = sum(terms.values())
        return cost, terms, collide, tran_u, tran_chi

    def clear_of_obstacles(self, avoid_moving: np.ndarray, avoid_static: np.ndarray) -> bool:
        """Nothing to avoid: no candidate has an obstacle cost and no COLREGs course restriction is in force."""
        return not (avoid_moving.any() or avoid_static.any() or self.no_port_turn_from is not None
                    or self.no_port_turn_head_on is not None)

    def _moving_obstacle_cost(self, tree: _Tree, tracks, w: np.ndarray):
        """Eq. (31) with w_i = 1 and the penalty of eq. (34), summed per trajectory.

        Only (obstacle, time) pairs whose predicted position is within the margin radius of
        the tree's bounding box at that time are evaluated, and within them only the
        points inside the margin radius: the penalty is zero elsewhere."""
        c = self.config
        k = tree.valid.shape[0]
        radius = margin_radius(c.domain)
        on = np.array([tr.north_m for tr in tracks])
        oe = np.array([tr.east_m for tr in tracks])
        ovn = np.array([tr.v_north_mps for tr in tracks])
        ove = np.array([tr.v_east_mps for tr in tracks])
        tt = tree.times[None, :] - np.array([tr.time_s for tr in tracks])[:, None]
        obs_n = on[:, None] + ovn[:, None] * tt  # (O, M), constant velocity (eq. 29)
        obs_e = oe[:, None] + ove[:, None] * tt
        n_lo, n_hi = tree.north.min(axis=0), tree.north.max(axis=0)
        e_lo, e_hi = tree.east.min(axis=0), tree.east.max(axis=0)
        gap_n = np.maximum(np.maximum(n_lo - obs_n, obs_n - n_hi), 0.0)
        gap_e = np.maximum(np.maximum(e_lo - obs_e, obs_e - e_hi), 0.0)
        oi, mi = np.nonzero(gap_n**2 + gap_e**2 < radius**2)
        if oi.size == 0:
            return np.zeros(k), np.zeros(k, dtype=bool)
        dn = tree.north[:, mi] - obs_n[oi, mi]  # (K, P)
        de = tree.east[:, mi] - obs_e[oi, mi]
        ki, pi = np.nonzero(dn * dn + de * de < radius**2)
        # the penalty is elementwise: evaluate it once per shared tree prefix (the first trajectory of each
        # block that shares the sample) and copy it to the others; the sums below keep their order
        block = np.ones(mi.shape, dtype=np.int64) if tree.shared_rows is None else tree.shared_rows[mi]
        blk = block[pi]
        first = ki % blk == 0
        rk, rp = ki[first], pi[first]
        chi_o = np.arctan2(ove, ovn)[oi[rp]]
        x, y = body_frame(dn[rk, rp], de[rk, rp], chi_o)
        pen, inside = colregs_penalty(x, y, c.domain)
        if rk.size != ki.size:
            slot = np.empty(dn.shape, dtype=np.int64)
            slot[rk, rp] = np.arange(rk.size)
            at = slot[ki - ki % blk, pi]
            pen, inside = pen[at], inside[at]
        avoid = np.bincount(ki, weights=pen * w[mi[pi]], minlength=k)
        collide = np.bincount(ki, weights=inside, minlength=k) > 0
        return avoid, collide

    def nominal_speed(self, traj: DesiredTrajectory, time_s: float) -> float:
        """The fastest speed of the desired trajectory (or of :attr:`speed_reference_of` when set) over the
        horizon: the speed the cap is relative to."""
        traj = self.speed_reference_of if self.speed_reference_of is not None else traj
        ts = np.asarray(traj.times_s)
        seg_u = np.hypot(np.diff(traj.north_m), np.diff(traj.east_m)) / np.diff(ts)
        on = (ts[1:] >= time_s) & (ts[:-1] <= time_s + self.config.horizon_s)
        return float(seg_u[on].max()) if on.any() else float(seg_u[-1])

    def speed_cap(self, traj: DesiredTrajectory, time_s: float) -> float:
        """The highest speed reference: ``max_speed_factor`` x :meth:`nominal_speed`, never above U_max,LOS
        (eq. 23's sat)."""
        return self._cap_of(self.nominal_speed(traj, time_s))

    def _cap_of(self, nominal_mps: float) -> float:
        return min(self.config.los_max_speed_mps, self.config.max_speed_factor * nominal_mps)

    def port_turns(self, tree: _Tree, course_rad: float) -> np.ndarray:
        """(K,) True for candidates whose desired course goes more than the tolerance to port of
        ``course_rad`` anywhere on the horizon (Rule 17(c))."""
        return (wrap_pi(tree.chi_d - course_rad) < -self.config.rule17_port_tolerance_rad).any(axis=1)

    def port_turns_before(self, tree: _Tree, course_rad: float, until_s: float) -> np.ndarray:
        """(K,) True for candidates whose desired course goes more than the Rule 14 tolerance to port of
        ``course_rad`` at a sample time before ``until_s`` (Rule 14(a): a head-on vessel not yet passed)."""
        before = tree.times < until_s
        port = wrap_pi(tree.chi_d[:, before] - course_rad) < -self.config.rule14_port_tolerance_rad
        return port.any(axis=1)

    # -- iteration ----------------------------------------------------------
    def step(self, own: VesselState, tracks, traj: DesiredTrajectory, time_s: float) -> BcmpcResult:
        """One BC-MPC iteration at ``time_s``: returns the chosen plan (eq. 26 / Paper H eq. 3)."""
        if not own.is_finite():
            raise ValueError("own-ship state has non-finite values; no plan from bad data")
        tracks = checked_tracks(tracks)
        prev = self.previous
        c = self.config
        prev_arrays = None
        if prev is not None:
            # the previous plan at the first level's sample times (the tree's times, the same expression):
            # its value at time_s starts the new plan, the rest is the transitional cost's reference
            prev_arrays = prev.arrays(time_s + np.arange(round(c.step_times_s[0] / c.sample_time_s) + 1)
                                      * c.sample_time_s)
            u_d0, chi_d0 = float(prev_arrays[0][0]), float(prev_arrays[2][0])
        else:
            u_d0, chi_d0 = own.sog_mps, own.cog_rad
        tree = self.build_tree(own, traj, time_s, u_d0, chi_d0)
        cost, terms, collide, tran_u, tran_chi = self.objective(tree, tracks, traj, prev, prev_arrays)
        valid = tree.valid
        if not valid.any():  # cannot happen with the zero sample, but never return nothing
            valid = np.ones_like(valid)
        u_nom = self.nominal_speed(traj, time_s)
        cap = self._cap_of(u_nom)
        # a plan that starts above the cap (the cap fell: the nominal's slower last segment) may hold or slow down;
        # measured against the cap alone every candidate was "fast", the cap lapsed and the speed ratcheted up
        fast = tree.u_d.max(axis=1) > max(cap, u_d0) + 1e-9
        # catching up with p_d(t) never at any speed (Paper F eq. 23 sat): faster only when that alone stays out of
        # every collision region; when every candidate enters one, speed buys nothing (it chose 13 m/s for p_d)
        slow_free, fast_free = (valid & ~fast & ~collide).any(), (valid & fast & ~collide).any()
        capped = (slow_free or not fast_free) and (valid & ~fast).any()
        if capped:
            valid = valid & ~fast
        decided = ("normal" if slow_free else "all_in_collision") if capped else \
            "cap_exception" if fast_free and (valid & ~fast).any() else "no_candidate_within_cap"
        filters = []  # the course filters in force: applied, or waived (no candidate kept would stay free)
        if self.no_port_turn_from is not None:
            port = self.port_turns(tree, self.no_port_turn_from)
            applied = bool((valid & ~port & ~collide).any())  # "if the circumstances of the case admit" (17(c))
            if applied:
                valid = valid & ~port
            filters.append("rule17c" if applied else "rule17c_waived")
        if self.no_port_turn_head_on is not None:
            port = self.port_turns_before(tree, *self.no_port_turn_head_on)
            applied = bool((valid & ~port & ~collide).any())  # Rule 14(a): each alters her course to starboard
            if applied:
                valid = valid & ~port
            filters.append("rule14a" if applied else "rule14a_waived")
        masked = np.where(valid, cost, np.inf)
        chosen = int(np.argmin(masked))
        p = tree.params[chosen]
        plan = MotionPlan(tuple(float(s) for s in tree.level_start), tuple(p[:, 0]), tuple(p[:, 1]),
                          tuple(float(wrap_pi(v)) for v in p[:, 2]), tuple(p[:, 3]), c.speed_maneuver_s,
                          c.course_maneuver_s, c.ramp_time_s)
        self.previous = plan
        return BcmpcResult(plan=plan, chosen=chosen, all_in_collision=bool(collide[valid].all()),
                           switched_speed=bool(tran_u[chosen]), switched_course=bool(tran_chi[chosen]),
                           times_s=tree.times, north_m=tree.north, east_m=tree.east, valid=tree.valid,
                           cost=masked, cost_terms={k2: float(v[chosen]) for k2, v in terms.items()},
                           speed_cap_mps=cap, nominal_speed_mps=u_nom, decided_by=decided,
                           course_filters=tuple(filters))
