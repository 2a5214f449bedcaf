"""The modified dynamic window (DW) for the SOG/ROT model (Paper D Sec. 4, after Paper A).

Each iteration samples the dynamic acceleration window A_d (eq. 18) at the current
state, builds piecewise-linear acceleration trajectories (eq. 19) that keep the
reached (U, r) for the rest of the horizon (the DW's constant-turn-rate
assumption), predicts positions kinematically, keeps the admissible pairs
(eq. 12, Paper A eq. 19 for rho') that are feasible steady states (V_s, eq. 11),
and maximises eq. (14) with the combined distance term (eq. 20).

Choices where the papers are silent (docs/short-term.md): lambda(n) of eq. (20)
is 1 when point n is OUTSIDE the safety region (so that time spent inside it
lowers the objective, as the text intends); kappa = 0.5; the desired yaw rate
is r'_d = k_chi wrap(chi_LOS - chi) with Paper A's k_psi = 0.2 1/s and the LOS of
eq. (21) of Paper F; rho = full trajectory length when a region is never entered;
when no pair is admissible (inside the collision region) the best of all pairs is
returned and flagged, so the layer always commands something.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from companion.config import param
from companion.geo import wrap_pi
from companion.model.vessel_model import VesselModel
from companion.planning.bcmpc import checked_tracks
from companion.planning.guidance import DesiredTrajectory, LosGains, los_guidance
from companion.planning.motion_primitives import (
    SteadyStateEnvelope,
    acceleration_limits,
    pwl_integrals,
    pwl_integrals_scalar,
    steady_state_feasible,
    steady_state_input,
)
from companion.planning.prediction import integrate_positions
from companion.state import MotionReference, VesselState


@dataclass(frozen=True)
class DwConfig:
    """DW tuning; defaults from Paper D Table 3 and Sec. 4 (regions 225 m / 350 m, 1 Hz)."""

    horizon_s: float = param(30.0, min=1.0, doc="T_p planning horizon")
    act_time_s: float = param(0.7, min=0.01, doc="T_act actuator ramp time")
    acc_time_s: float = param(1.0, min=0.01, doc="T_acc acceleration time (= the period)")
    alpha: float = param(1.0, min=0.0, doc="yawrate weight")
    beta: float = param(4.0, min=0.0, doc="distance weight")
    gamma: float = param(1.0, min=0.0, doc="velocity weight")
    kappa: float = param(0.5, min=0.0, max=1.0, doc="eq. 20 mix (paper silent)")
    collision_radius_m: float = param(225.0, min=0.0, doc="collision region (Paper D)")
    safety_radius_m: float = param(350.0, min=0.0, doc="safety region (Paper D)")
    n_speed: int = param(7, min=1, doc="speed-acceleration samples of A_d (paper silent)")
    n_yaw: int = param(21, min=1, doc="yaw-acceleration samples of A_d (paper silent)")
    sample_time_s: float = param(0.5, min=0.05, doc="prediction time step")
    period_s: float = param(1.0, min=0.05, doc="DW iteration period (Paper D: every second)")
    lookahead_m: float = param(500.0, min=1.0, doc="LOS lookahead (as the BC-MPC)")
    course_gain: float = param(0.2, min=0.0, doc="k_chi: r'_d = k_chi (chi_LOS - chi) (Paper A k_psi)")

    def __post_init__(self):
        if self.act_time_s > self.acc_time_s:
            raise ValueError("T_act must not exceed T_acc")
        if self.safety_radius_m < self.collision_radius_m:
            raise ValueError("the safety region must contain the collision region")


@dataclass(frozen=True)
class DwPlan:
    """The chosen DW velocity trajectory (eq. 19) from ``t0``: evaluates U_d, U_d', chi_d, r_d, r_d'."""

    t0: float
    speed0_mps: float
    accel0: float
    udot: float
    course0_rad: float
    yaw_rate0: float
    yaw_accel0: float
    rdot: float
    act_time_s: float
    acc_time_s: float

    def arrays(self, t_s):
        t = np.maximum(np.atleast_1d(np.asarray(t_s, dtype=float)) - self.t0, 0.0)
        knots = [0.0, self.act_time_s, self.acc_time_s, self.acc_time_s + self.act_time_s]
        au, iu, _ = pwl_integrals(t, knots, [self.accel0, self.udot, self.udot, 0.0])
        ar, ir, iir = pwl_integrals(t, knots, [self.yaw_accel0, self.rdot, self.rdot, 0.0])
        return (self.speed0_mps + iu, au, wrap_pi(self.course0_rad + self.yaw_rate0 * t + iir),
                self.yaw_rate0 + ir, ar)

    def reference(self, t_s: float) -> MotionReference:
        t = max(t_s - self.t0, 0.0)
        knots = (0.0, self.act_time_s, self.acc_time_s, self.acc_time_s + self.act_time_s)
        a, du, _ = pwl_integrals_scalar(t, knots, (self.accel0, self.udot, self.udot, 0.0))
        ra, dr, ddchi = pwl_integrals_scalar(t, knots, (self.yaw_accel0, self.rdot, self.rdot, 0.0))
        u, chi, r = self.speed0_mps + du, wrap_pi(self.course0_rad + self.yaw_rate0 * t + ddchi), self.yaw_rate0 + dr
        return MotionReference(speed_mps=u, accel_mps2=a, course_rad=chi, course_rate_rps=r, course_accel_rps2=ra)


@dataclass(frozen=True)
class DwResult:
    plan: DwPlan
    chosen: int
    all_in_collision: bool
    times_s: np.ndarray
    north_m: np.ndarray = field(repr=False)
    east_m: np.ndarray = field(repr=False)
    valid: np.ndarray = field(repr=False)
    objective: np.ndarray = field(repr=False)
    final_yaw_rate: float = 0.0

    @property
    def chosen_north_east(self):
        return self.north_m[self.chosen], self.east_m[self.chosen]


class DynamicWindow:
    """The DW short-term layer (same step() interface as the BC-MPC)."""

    def __init__(self, config: DwConfig, model: VesselModel):
        self.config = config
        self.model = model
        self.previous: DwPlan | None = None
        self._envelope = SteadyStateEnvelope.of(model)
        self._los = LosGains(lookahead_m=config.lookahead_m)

    def reset(self) -> None:
        self.previous = None

    def step(self, own: VesselState, tracks, traj: DesiredTrajectory, time_s: float) -> DwResult:
        c = self.config
        if not own.is_finite():
            raise ValueError("own-ship state has non-finite values; no plan from bad data")
        tracks = checked_tracks(tracks)
        if self.previous is not None:
            u0, a0, chi0, r0, ra0 = (float(v[0]) for v in self.previous.arrays([time_s]))
        else:
            u0, a0, chi0, r0, ra0 = own.sog_mps, 0.0, own.cog_rad, own.yaw_rate_rps, 0.0
        if own.throttle_feedback is not None and own.rudder_feedback is not None:
            tau0 = np.array([own.throttle_feedback, own.rudder_feedback])
        else:
            tau0 = steady_state_input(self.model, own.sog_mps, own.yaw_rate_rps)
        lim = acceleration_limits(self.model, own.sog_mps, own.yaw_rate_rps, tau0, c.act_time_s)  # eq. 18
        us = np.linspace(lim.udot_min, lim.udot_max, c.n_speed) if c.n_speed > 1 else np.zeros(1)
        rs = np.linspace(lim.rdot_min, lim.rdot_max, c.n_yaw) if c.n_yaw > 1 else np.zeros(1)
        ud, rd = (v.ravel() for v in np.meshgrid(us, rs, indexing="ij"))
        m = int(round(c.horizon_s / c.sample_time_s))
        t_rel = np.arange(m + 1) * c.sample_time_s
        knots = [0.0, c.act_time_s, c.acc_time_s, c.acc_time_s + c.act_time_s]
        z = np.zeros_like(ud)
        _, du, _ = pwl_integrals(t_rel, knots, np.stack([z + a0, ud, ud, z], -1))  # eq. 19
        _, dr, dchi = pwl_integrals(t_rel, knots, np.stack([z + ra0, rd, rd, z], -1))
        speed = np.maximum(u0 + du, 0.0)
        yaw = r0 + dr
        course = chi0 + r0 * t_rel + dchi
        north, east = integrate_positions(np.full(ud.shape, own.north_m), np.full(ud.shape, own.east_m), speed,
                                          course, c.sample_time_s)
        u_end, r_end = speed[:, -1], yaw[:, -1]
        feasible = steady_state_feasible(self.model, u_end, r_end)  # V_s (eq. 11)
        # along-trajectory distances to the regions (rho, rho_bar) and time inside the safety region
        step_len = speed[:, :-1] * c.sample_time_s
        arc = np.concatenate([np.zeros((ud.size, 1)), np.cumsum(step_len, axis=1)], axis=1)
        times = time_s + t_rel
        inside_c = np.zeros(north.shape, dtype=bool)
        inside_s = np.zeros(north.shape, dtype=bool)
        for tr in tracks:  # a handful of tracks; the trajectories are vectorised
            on, oe = tr.predict(times)
            d2 = (north - on) ** 2 + (east - oe) ** 2
            inside_c |= d2 < c.collision_radius_m**2
            inside_s |= d2 < c.safety_radius_m**2
        rho = _first_entry_arc(inside_c, arc)
        rho_bar = _first_entry_arc(inside_s, arc)
        ds = max(own.sog_mps, 0.0) * c.period_s
        rho_p = np.maximum(rho - ds, 0.0)  # Paper A eq. 19
        r_lim = np.where(r_end < 0, abs(lim.rdot_max), abs(lim.rdot_min))
        admissible = (u_end <= np.sqrt(2 * rho_p * abs(lim.udot_min))) & (np.abs(r_end) <= np.sqrt(2 * rho_p * r_lim))
        valid = feasible & admissible
        pool = valid if valid.any() else (feasible if feasible.any() else np.ones_like(valid))
        # objective (eqs. 14-17, 20)
        chi_los, _ = los_guidance(traj, time_s, own.north_m, own.east_m, own.cog_rad, self._los)
        r_des = c.course_gain * float(wrap_pi(np.asarray(chi_los) - own.cog_rad))
        _, _, vn, ve = traj.sample(time_s)
        u_des = float(np.hypot(vn, ve))
        yaw_term = _closeness(np.abs(r_des - r_end), pool)
        vel_term = _closeness(np.abs(u_des - u_end), pool)
        mean_speed = np.maximum(arc[:, -1] / c.horizon_s, 1e-3)
        n_idx = np.arange(1, m + 2)
        wsq = 1 / np.sqrt(n_idx)
        outside = (~inside_s) @ wsq / wsq.sum()
        dist = c.kappa * (rho_bar + rho) / mean_speed + (1 - c.kappa) * outside
        obj = c.alpha * yaw_term + c.beta * dist + c.gamma * vel_term
        obj = np.where(pool, obj, -np.inf)
        k = int(np.argmax(obj))
        plan = DwPlan(time_s, u0, a0, float(ud[k]), float(wrap_pi(chi0)), r0, ra0, float(rd[k]), c.act_time_s,
                      c.acc_time_s)
        self.previous = plan
        return DwResult(plan, k, not bool(valid.any()), times, north, east, valid, obj, float(r_end[k]))


def _first_entry_arc(inside: np.ndarray, arc: np.ndarray) -> np.ndarray:
    """Arc length at the first sample inside a region; the full length if never inside."""
    any_in = inside.any(axis=1)
    first = np.argmax(inside, axis=1)
    return np.where(any_in, arc[np.arange(arc.shape[0]), first], arc[:, -1])


def _closeness(err: np.ndarray, pool: np.ndarray) -> np.ndarray:
    """Eqs. (15)-(16): 1 - err / max(err over the admissible set)."""
    emax = err[pool].max() if pool.any() else 0.0
    return 1.0 - err / emax if emax > 0 else np.ones_like(err)
