"""Relative-velocity form of the model with a known ocean current (Paper G eqs. 3-5).

Assumptions (Paper G): the identified model holds for the relative surge
velocity u_r (Assumption 1) and the relative sway velocity is zero
(Assumption 2). With the current V_c = [V_N, V_E] constant and known in NED:

    eta_dot = R(psi) x_r + [V_c; 0]                 (3a), x_r = [u_r, r]
    M(x_r) x_r_dot + sigma(x_r) = tau                (3b)
    [u, v] = [u_r + u_c, v_c]                        (4)
    [u_c, v_c] = [[cos psi, sin psi], [-sin psi, cos psi]] V_c   (5)

State z_r = [N, E, psi, u_r, r]; :func:`relative_dynamics` is eq. (9).
numpy functions are vectorised; :func:`casadi_relative_dynamics` is the symbolic twin.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from companion.model.vessel_model import VesselModel


def current_in_body(heading_rad, current_ned_mps):
    """Eq. (5): body-frame components (u_c, v_c) of the NED current V_c; shapes (...,), (..., 2)."""
    psi = np.asarray(heading_rad, dtype=float)
    vc = np.asarray(current_ned_mps, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    return c * vc[..., 0] + s * vc[..., 1], -s * vc[..., 0] + c * vc[..., 1]


def ground_velocity(heading_rad, relative_surge_mps, current_ned_mps):
    """Eq. (3a)/(4): NED velocity over ground [v_N, v_E] for relative surge u_r and current V_c."""
    psi = np.asarray(heading_rad, dtype=float)
    u_r = np.asarray(relative_surge_mps, dtype=float)
    vc = np.asarray(current_ned_mps, dtype=float)
    return np.stack([u_r * np.cos(psi) + vc[..., 0], u_r * np.sin(psi) + vc[..., 1]], axis=-1)


def sog_cog(heading_rad, relative_surge_mps, current_ned_mps):
    """Speed and course over ground (U, chi) from (psi, u_r, V_c); chi wrapped to [-pi, pi)."""
    v = ground_velocity(heading_rad, relative_surge_mps, current_ned_mps)
    chi = np.arctan2(v[..., 1], v[..., 0])
    return np.hypot(v[..., 0], v[..., 1]), (chi + np.pi) % (2 * np.pi) - np.pi


def relative_surge(heading_rad, ground_velocity_ned_mps, current_ned_mps):
    """u_r = u - u_c (eq. 4): the relative surge from a measured NED ground velocity and heading.

    Under Assumption 2 the sway over ground equals v_c; the residual sway of the
    measurement is dropped (only the surge projection is used).
    """
    psi = np.asarray(heading_rad, dtype=float)
    vg = np.asarray(ground_velocity_ned_mps, dtype=float) - np.asarray(current_ned_mps, dtype=float)
    return np.cos(psi) * vg[..., 0] + np.sin(psi) * vg[..., 1]


def relative_dynamics(model: VesselModel, z_r, tau, current_ned_mps):
    """Eq. (9): z_r_dot for z_r = [N, E, psi, u_r, r] (..., 5), tau (..., 2), V_c (..., 2)."""
    z = np.asarray(z_r, dtype=float)
    x_r = z[..., 3:5]
    pos_dot = ground_velocity(z[..., 2], z[..., 3], current_ned_mps)
    x_dot = model.acceleration(x_r, tau)
    return np.concatenate([pos_dot, z[..., 4:5], x_dot], axis=-1)


def casadi_relative_dynamics(model: VesselModel) -> ca.Function:
    """CasADi twin of :func:`relative_dynamics`: f(z_r[5], tau[2], V_c[2]) -> z_r_dot[5]."""
    z = ca.SX.sym("z_r", 5)
    tau = ca.SX.sym("tau", 2)
    vc = ca.SX.sym("V_c", 2)
    acc = model.casadi_functions()["acceleration"]
    psi, u_r = z[2], z[3]
    rhs = ca.vertcat(u_r * ca.cos(psi) + vc[0], u_r * ca.sin(psi) + vc[1], z[4], acc(z[3:5], tau))
    return ca.Function("relative_dynamics", [z, tau, vc], [rhs], ["z_r", "tau", "V_c"], ["z_r_dot"])
