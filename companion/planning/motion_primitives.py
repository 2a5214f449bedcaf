"""Motion primitives of the BC-MPC (Paper F Sec. 3.1.1).

Piecewise-linear acceleration profiles in speed (eq. 12) and course (eq. 13),
integrated analytically (eq. 14); acceleration limits at a vessel state from
the 2DOF model and the actuator rate limits (eqs. 7-10); uniform samples
(eq. 11) with the guidance sample (Paper F) or Paper I's zero-acceleration
fix; steady-state feasibility of the resulting velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from companion.model.vessel_model import VesselModel

#: Actuator magnitude limits [tau_m, tau_delta] (Paper B: throttle in [0, 1], rudder in [-1, 1]).
TAU_MIN = np.array([0.0, -1.0])
TAU_MAX = np.array([1.0, 1.0])


def pwl_integrals(t, knots, values):
    """Piecewise-linear acceleration a(t) through (knots, values), zero after the last knot,
    and its first and second integrals from t = 0, evaluated analytically.

    ``t`` (M,), ``knots`` (n+1,) non-decreasing starting at 0, ``values`` (..., n+1).
    Returns (a, I1, I2), each (..., M).
    """
    t = np.asarray(t, dtype=float)
    knots = np.asarray(knots, dtype=float)
    values = np.asarray(values, dtype=float)
    shape = values.shape[:-1] + t.shape
    a = np.zeros(shape)
    i1 = np.zeros(shape)
    i2 = np.zeros(shape)
    c1 = np.zeros(values.shape[:-1] + (1,) * t.ndim)
    c2 = np.zeros_like(c1)
    for j in range(len(knots) - 1):
        t0, t1 = knots[j], knots[j + 1]
        width = t1 - t0
        y0 = values[..., j][..., None]
        y1 = values[..., j + 1][..., None]
        slope = (y1 - y0) / width if width > 0 else np.zeros_like(y0)
        inside = (t >= t0) & (t < t1)
        tau = t - t0
        a = np.where(inside, y0 + slope * tau, a)
        i1 = np.where(inside, c1 + y0 * tau + slope * tau**2 / 2, i1)
        i2 = np.where(inside, c2 + c1 * tau + y0 * tau**2 / 2 + slope * tau**3 / 6, i2)
        c2 = c2 + c1 * width + y0 * width**2 / 2 + slope * width**3 / 6
        c1 = c1 + y0 * width + slope * width**2 / 2
    after = t >= knots[-1]
    i1 = np.where(after, c1, i1)
    i2 = np.where(after, c2 + c1 * (t - knots[-1]), i2)
    return a, i1, i2


def speed_primitive(t_rel, udot, maneuver_s: float, ramp_s: float):
    """Eq. (12) integrated (eq. 14): acceleration and speed change at ``t_rel`` for samples ``udot``.

    ``udot`` (...,) -> (accel, delta_U), each (..., M). Ends at delta_U = udot (T_U - T_ramp).
    """
    udot = np.asarray(udot, dtype=float)[..., None]
    knots = [0.0, ramp_s, maneuver_s - ramp_s, maneuver_s]
    values = np.concatenate([0 * udot, udot, udot, 0 * udot], axis=-1)
    a, du, _ = pwl_integrals(t_rel, knots, values)
    return a, du


def course_primitive(t_rel, rdot, maneuver_s: float, ramp_s: float):
    """Eq. (13) integrated (eq. 14): yaw acceleration, yaw rate and course change.

    ``rdot`` (...,) -> (r_dot, r, delta_chi), each (..., M). The acceleration integrates to
    zero, so a manoeuvre starting at zero yaw rate ends at zero yaw rate, with the course
    changed by rdot T_ramp (T_chi - 2 T_ramp).
    """
    rdot = np.asarray(rdot, dtype=float)[..., None]
    tr, tc = ramp_s, maneuver_s
    knots = [0.0, tr, 2 * tr, tc - 2 * tr, tc - tr, tc]
    z = 0 * rdot
    values = np.concatenate([z, rdot, z, z, -rdot, z], axis=-1)
    a, r, dchi = pwl_integrals(t_rel, knots, values)
    return a, r, dchi


def speed_change(udot, maneuver_s: float, ramp_s: float):
    """Total speed change of a speed primitive (eq. 24 solved the other way)."""
    return np.asarray(udot) * (maneuver_s - ramp_s)


def course_change(rdot, maneuver_s: float, ramp_s: float):
    """Total course change of a course primitive (eq. 24 solved the other way)."""
    return np.asarray(rdot) * ramp_s * (maneuver_s - 2 * ramp_s)


@dataclass(frozen=True)
class AccelerationLimits:
    """Reachable accelerations at a set of vessel states (eq. 10), arrays of equal shape."""

    udot_min: np.ndarray
    udot_max: np.ndarray
    rdot_min: np.ndarray
    rdot_max: np.ndarray


def steady_state_input(model: VesselModel, speed_mps, yaw_rate_rps):
    """tau = sigma(x): the input that holds x = [U, r] constant (eq. 4 with x_dot = 0)."""
    x = np.stack(np.broadcast_arrays(np.asarray(speed_mps, float), np.asarray(yaw_rate_rps, float)), axis=-1)
    return model.damping(x)


def acceleration_limits(model: VesselModel, speed_mps, yaw_rate_rps, tau0, ramp_s: float) -> AccelerationLimits:
    """Eqs. (7)-(8): accelerations reachable from x0 = [U, r] within the ramp time, given the
    current input ``tau0`` (..., 2) and the actuator rate limits of the vessel file."""
    x0 = np.stack(np.broadcast_arrays(np.asarray(speed_mps, float), np.asarray(yaw_rate_rps, float)), axis=-1)
    act = model.params.actuators
    rate = np.array([act.throttle_rate_per_s, act.rudder_rate_per_s])
    tau0 = np.clip(np.asarray(tau0, dtype=float), TAU_MIN, TAU_MAX)
    tau_hi = np.clip(tau0 + ramp_s * rate, TAU_MIN, TAU_MAX)
    tau_lo = np.clip(tau0 - ramp_s * rate, TAU_MIN, TAU_MAX)
    sigma, inertia = model.damping(x0), model.inertia(x0)  # model.acceleration's terms, evaluated once
    hi = (tau_hi - sigma) / inertia
    lo = (tau_lo - sigma) / inertia
    return AccelerationLimits(np.minimum(lo[..., 0], hi[..., 0]), np.maximum(lo[..., 0], hi[..., 0]),
                              np.minimum(lo[..., 1], hi[..., 1]), np.maximum(lo[..., 1], hi[..., 1]))


def acceleration_samples(lo, hi, n: int, desired=None, mode: str = "separate"):
    """Eq. (11) with the guidance sample.

    ``lo``, ``hi`` (...,) limits; returns (samples (..., m), valid (..., m)).
    n == 1 gives the single sample 0 (keep speed/course; the desired acceleration is then
    zero, Paper F Sec. 3.1.3). For n > 1 the samples are uniform on [lo, hi];
    mode "replace" (Papers F, H): the sample nearest ``desired`` becomes ``desired``
    when it is inside [lo, hi]; mode "separate" (Paper I Sec. 5): the sample nearest zero
    becomes zero and ``desired`` is appended as an extra sample, valid when inside [lo, hi].
    """
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    if n == 1:
        return np.zeros(lo.shape + (1,)), np.ones(lo.shape + (1,), dtype=bool)
    frac = np.linspace(0.0, 1.0, n)
    samples = lo[..., None] + (hi - lo)[..., None] * frac
    if desired is None:
        return samples, np.ones(samples.shape, dtype=bool)
    desired = np.broadcast_to(np.asarray(desired, dtype=float), lo.shape)
    feasible = (desired >= lo) & (desired <= hi)
    if mode == "replace":
        idx = np.argmin(np.abs(samples - desired[..., None]), axis=-1)
        hit = np.arange(n) == idx[..., None]
        samples = np.where(hit & feasible[..., None], desired[..., None], samples)
        return samples, np.ones(samples.shape, dtype=bool)
    if mode != "separate":
        raise ValueError(f"unknown guidance sample mode {mode!r}")
    idx = np.argmin(np.abs(samples), axis=-1)
    samples = np.where(np.arange(n) == idx[..., None], 0.0, samples)
    samples = np.concatenate([samples, np.where(feasible, desired, 0.0)[..., None]], axis=-1)
    valid = np.concatenate([np.ones(lo.shape + (n,), dtype=bool), feasible[..., None]], axis=-1)
    return samples, valid


def steady_state_feasible(model: VesselModel, speed_mps, yaw_rate_rps):
    """True where x = [U, r] can be held: inside the model's valid domain and with the
    steady-state input sigma(x) inside the actuator magnitude limits (Paper F Sec. 3.1.1)."""
    u, r = np.broadcast_arrays(np.asarray(speed_mps, float), np.asarray(yaw_rate_rps, float))
    x = np.stack([u, r], axis=-1)
    tau = model.damping(x)
    ok = model.in_domain(x)
    ok &= (tau[..., 0] >= TAU_MIN[0] - 1e-9) & (tau[..., 0] <= TAU_MAX[0] + 1e-9)
    ok &= (tau[..., 1] >= TAU_MIN[1] - 1e-9) & (tau[..., 1] <= TAU_MAX[1] + 1e-9)
    return ok



@dataclass(frozen=True)
class SteadyStateEnvelope:
    """Feasible steady states of a vessel model, tabulated once: the speed range at r = 0
    and the largest feasible +/- yaw rate as a function of speed."""

    u_lo: float
    u_hi: float
    u_grid: np.ndarray
    r_pos: np.ndarray
    r_neg: np.ndarray

    @classmethod
    def of(cls, model: VesselModel, n_speed: int = 200, n_rate: int = 61) -> SteadyStateEnvelope:
        d = model.params.domain
        u = np.linspace(d.u_min_mps, d.u_max_mps, n_speed)
        ok_u = steady_state_feasible(model, u, 0.0)
        u_lo, u_hi = (u[ok_u].min(), u[ok_u].max()) if ok_u.any() else (d.u_min_mps, d.u_max_mps)
        r = np.linspace(0.0, d.r_max_rps, n_rate)
        ok_pos = np.cumprod(steady_state_feasible(model, u[:, None], r), axis=-1).astype(bool)
        ok_neg = np.cumprod(steady_state_feasible(model, u[:, None], -r), axis=-1).astype(bool)
        return cls(float(u_lo), float(u_hi), u, np.where(ok_pos, r, 0.0).max(-1), np.where(ok_neg, r, 0.0).max(-1))

    def yaw_rate_limits(self, speed_mps):
        """(largest feasible r >= 0, largest feasible -r >= 0) at ``speed_mps`` (interpolated)."""
        return np.interp(speed_mps, self.u_grid, self.r_pos), np.interp(speed_mps, self.u_grid, self.r_neg)


def restrict_to_steady_state(envelope: SteadyStateEnvelope, lim: AccelerationLimits, speed_mps,
                             desired_speed0_mps, speed_maneuver_s: float, ramp_s: float) -> AccelerationLimits:
    """Shrink the acceleration window (eq. 10) to the part whose steady states are feasible:
    end speeds U_d0 + U' (T_U - T_ramp) inside the feasible speed range at r = 0, and peak
    yaw rates r' T_ramp inside the feasible yaw-rate range at the node speed.

    Paper F removes the infeasible trajectories after sampling; restricting the continuous
    window first keeps all N samples useful (a choice where the paper is silent: with the
    raw window the outer course samples of a fast boat are all infeasible and the tree
    stops branching). Trajectories still infeasible afterwards are removed as in the paper."""
    span = speed_maneuver_s - ramp_s
    ud_lo = np.maximum(lim.udot_min, (envelope.u_lo - desired_speed0_mps) / span)
    ud_hi = np.minimum(lim.udot_max, (envelope.u_hi - desired_speed0_mps) / span)
    ud_lo = np.minimum(ud_lo, ud_hi)
    r_pos, r_neg = envelope.yaw_rate_limits(speed_mps)
    rd_hi = np.maximum(np.minimum(lim.rdot_max, r_pos / ramp_s), 0.0)
    rd_lo = np.minimum(np.maximum(lim.rdot_min, -r_neg / ramp_s), 0.0)
    return AccelerationLimits(ud_lo, ud_hi, rd_lo, rd_hi)


def pwl_integrals_scalar(t: float, knots, values) -> tuple[float, float, float]:
    """:func:`pwl_integrals` for one time and one profile, in plain Python (the controller
    samples the reference at 10 Hz; numpy's per-call overhead dominates there)."""
    c1 = c2 = 0.0
    for j in range(len(knots) - 1):
        t0, t1 = knots[j], knots[j + 1]
        width = t1 - t0
        y0, y1 = values[j], values[j + 1]
        slope = (y1 - y0) / width if width > 0 else 0.0
        if t0 <= t < t1:
            tau = t - t0
            return (y0 + slope * tau, c1 + y0 * tau + slope * tau**2 / 2,
                    c2 + c1 * tau + y0 * tau**2 / 2 + slope * tau**3 / 6)
        c2 += c1 * width + y0 * width**2 / 2 + slope * width**3 / 6
        c1 += y0 * width + slope * width**2 / 2
    if t < knots[0]:
        return 0.0, 0.0, 0.0
    return 0.0, c1, c2 + c1 * (t - knots[-1])
