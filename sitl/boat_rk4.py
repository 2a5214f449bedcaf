"""The SITL boat's RK4 loop with its four stages written out (pure; the hot loop of every lock-step run).

:meth:`sitl.boat.Boat._substep` is the readable form: the actuators' derivatives
(:meth:`sitl.actuators.ActuatorModel.derivatives`), the hull's accelerations
(:meth:`sitl.hull.HullModel.accelerations`), the kinematics and one classical RK4 step. This module does
the same floating-point operations in the same order with every function call, attribute look-up and
tuple of the reference inlined into locals, so its trajectories are bit-identical to it (two to three
times faster in CPython); ``tests/sitl/test_boat_fused_integrator.py`` holds them equal. Change the
physics in sitl/hull.py and sitl/actuators.py first, then here.
"""

from __future__ import annotations

import math
from collections.abc import Callable

_TWO_PI = 2.0 * math.pi


def constants(hull, actuators, current_ned_mps: tuple[float, float]) -> tuple:
    """The constants of :func:`rk4_substeps`, from a :class:`~sitl.hull.HullModel` and an
    :class:`~sitl.actuators.ActuatorModel` (computed as those classes' methods compute them)."""
    hm, am = hull, actuators
    return (am.kp, am.kd, am.rate_max, am.inv_tau_h, am.inv_tau_thr, -am.k, am.k > 0, am.inv_norm, am.idle,
            1.0 - am.idle, am.delta_max, hm.t_b, hm.inv_u_pitch, -hm.rev * hm.t_b, hm.c_lu, hm.c_lud, hm.c_xvv,
            hm.x_u, hm.inv_sqrt_gl, hm.p, hm.weight_n, hm.a_f, hm.a_h, hm.fn_h_p, hm.y_v0, hm.y_v1, hm.y_vv,
            hm.n_r0, hm.n_r1, hm.n_r2, hm.n_rr, hm.l_p, hm.m11, hm.m22, hm.m33, hm.m22 - hm.m11,
            current_ned_mps[0], current_ned_mps[1])


def rk4_substeps(x: list[float], k: int, n_steps: int, h: float, consts: tuple,
                 delay_at: Callable[[int], tuple[float, float]], disturbance) -> list[float]:
    """``n_steps`` RK4 steps of ``h`` from state ``x`` = [n, e, psi, u, v, r, thr, delta, delta_rate] at substep
    ``k``: the command acting in substep j is ``delay_at(j)`` (throttle, steering), the sea-state forces are
    ``disturbance.force``, advanced once per step. Returns the new state; heading wrapped to [-pi, pi),
    the servo's stops and rate limit applied after each step, as in ``Boat._substep``."""
    (kp, kd, rate_max, inv_tau_h, inv_tau_thr, neg_k, k_pos, inv_norm, idle, one_idle, delta_max, t_b,
     inv_u_pitch, neg_rev_tb, c_lu, c_lud, c_xvv, x_u, inv_sqrt_gl, p_h, weight, a_f, a_h, fn_h_p, y_v0, y_v1,
     y_vv, n_r0, n_r1, n_r2, n_rr, l_p, m11, m22, m33, m22_m11, vc_n, vc_e) = consts
    sin, cos, exp, sqrt, copysign, pi = math.sin, math.cos, math.exp, math.sqrt, math.copysign, math.pi
    n, e, psi, u, v, r, thr, d, dd = x
    h2, h6 = 0.5 * h, h / 6.0
    for _ in range(n_steps):
        thr_cmd, steer_cmd = delay_at(k)
        d_cmd = steer_cmd * delta_max
        fx, fy, fn = disturbance.force
        # stage 1
        w = kp * (d_cmd - d) - kd * dd
        if w < -rate_max:
            w = -rate_max
        elif w > rate_max:
            w = rate_max
        a = abs(thr)
        nn = idle + one_idle * ((1.0 - exp(neg_k * a)) * inv_norm if k_pos else a)
        rpm = nn if thr >= 0.0 else -nn
        speed = sqrt(u * u + v * v)
        if rpm >= 0.0:
            thrust = t_b * rpm * (rpm - u * inv_u_pitch)
        else:
            thrust = neg_rev_tb * -rpm * (-rpm + u * inv_u_pitch)
        sd = sin(d)
        cd = cos(d)
        au = abs(u)
        uu = u * au
        f_lat = (thrust + c_lu * uu) * sd
        fr = au * inv_sqrt_gl
        fp = fr ** p_h
        res = copysign(weight * (a_f * fr * fr + a_h * fp / (fp + fn_h_p)), u) + x_u * u
        c = cos(psi)
        s = sin(psi)
        k1n = c * u - s * v + vc_n
        k1e = s * u + c * v + vc_e
        k1p = r
        k1u = (thrust * cd - res - c_xvv * v * v - c_lud * uu * sd * sd + fx + m22 * v * r) / m11
        k1v = (-(y_v0 + y_v1 * speed) * v - y_vv * v * abs(v) - f_lat + fy - m11 * u * r) / m22
        k1r = (-(n_r0 + (n_r1 + n_r2 * speed) * speed) * r - n_rr * r * abs(r) + l_p * f_lat + fn
                - m22_m11 * u * v) / m33
        k1t = (thr_cmd - thr) * inv_tau_thr
        k1d = dd
        k1dd = (w - dd) * inv_tau_h

        p2 = psi + h2 * k1p
        u2 = u + h2 * k1u
        v2 = v + h2 * k1v
        r2 = r + h2 * k1r
        t2 = thr + h2 * k1t
        d2 = d + h2 * k1d
        dd2 = dd + h2 * k1dd

        # stage 2
        w = kp * (d_cmd - d2) - kd * dd2
        if w < -rate_max:
            w = -rate_max
        elif w > rate_max:
            w = rate_max
        a = abs(t2)
        nn = idle + one_idle * ((1.0 - exp(neg_k * a)) * inv_norm if k_pos else a)
        rpm = nn if t2 >= 0.0 else -nn
        speed = sqrt(u2 * u2 + v2 * v2)
        if rpm >= 0.0:
            thrust = t_b * rpm * (rpm - u2 * inv_u_pitch)
        else:
            thrust = neg_rev_tb * -rpm * (-rpm + u2 * inv_u_pitch)
        sd = sin(d2)
        cd = cos(d2)
        au = abs(u2)
        uu = u2 * au
        f_lat = (thrust + c_lu * uu) * sd
        fr = au * inv_sqrt_gl
        fp = fr ** p_h
        res = copysign(weight * (a_f * fr * fr + a_h * fp / (fp + fn_h_p)), u2) + x_u * u2
        c = cos(p2)
        s = sin(p2)
        k2n = c * u2 - s * v2 + vc_n
        k2e = s * u2 + c * v2 + vc_e
        k2p = r2
        k2u = (thrust * cd - res - c_xvv * v2 * v2 - c_lud * uu * sd * sd + fx + m22 * v2 * r2) / m11
        k2v = (-(y_v0 + y_v1 * speed) * v2 - y_vv * v2 * abs(v2) - f_lat + fy - m11 * u2 * r2) / m22
        k2r = (-(n_r0 + (n_r1 + n_r2 * speed) * speed) * r2 - n_rr * r2 * abs(r2) + l_p * f_lat + fn
                - m22_m11 * u2 * v2) / m33
        k2t = (thr_cmd - t2) * inv_tau_thr
        k2d = dd2
        k2dd = (w - dd2) * inv_tau_h

        p3 = psi + h2 * k2p
        u3 = u + h2 * k2u
        v3 = v + h2 * k2v
        r3 = r + h2 * k2r
        t3 = thr + h2 * k2t
        d3 = d + h2 * k2d
        dd3 = dd + h2 * k2dd

        # stage 3
        w = kp * (d_cmd - d3) - kd * dd3
        if w < -rate_max:
            w = -rate_max
        elif w > rate_max:
            w = rate_max
        a = abs(t3)
        nn = idle + one_idle * ((1.0 - exp(neg_k * a)) * inv_norm if k_pos else a)
        rpm = nn if t3 >= 0.0 else -nn
        speed = sqrt(u3 * u3 + v3 * v3)
        if rpm >= 0.0:
            thrust = t_b * rpm * (rpm - u3 * inv_u_pitch)
        else:
            thrust = neg_rev_tb * -rpm * (-rpm + u3 * inv_u_pitch)
        sd = sin(d3)
        cd = cos(d3)
        au = abs(u3)
        uu = u3 * au
        f_lat = (thrust + c_lu * uu) * sd
        fr = au * inv_sqrt_gl
        fp = fr ** p_h
        res = copysign(weight * (a_f * fr * fr + a_h * fp / (fp + fn_h_p)), u3) + x_u * u3
        c = cos(p3)
        s = sin(p3)
        k3n = c * u3 - s * v3 + vc_n
        k3e = s * u3 + c * v3 + vc_e
        k3p = r3
        k3u = (thrust * cd - res - c_xvv * v3 * v3 - c_lud * uu * sd * sd + fx + m22 * v3 * r3) / m11
        k3v = (-(y_v0 + y_v1 * speed) * v3 - y_vv * v3 * abs(v3) - f_lat + fy - m11 * u3 * r3) / m22
        k3r = (-(n_r0 + (n_r1 + n_r2 * speed) * speed) * r3 - n_rr * r3 * abs(r3) + l_p * f_lat + fn
                - m22_m11 * u3 * v3) / m33
        k3t = (thr_cmd - t3) * inv_tau_thr
        k3d = dd3
        k3dd = (w - dd3) * inv_tau_h

        p4 = psi + h * k3p
        u4 = u + h * k3u
        v4 = v + h * k3v
        r4 = r + h * k3r
        t4 = thr + h * k3t
        d4 = d + h * k3d
        dd4 = dd + h * k3dd

        # stage 4
        w = kp * (d_cmd - d4) - kd * dd4
        if w < -rate_max:
            w = -rate_max
        elif w > rate_max:
            w = rate_max
        a = abs(t4)
        nn = idle + one_idle * ((1.0 - exp(neg_k * a)) * inv_norm if k_pos else a)
        rpm = nn if t4 >= 0.0 else -nn
        speed = sqrt(u4 * u4 + v4 * v4)
        if rpm >= 0.0:
            thrust = t_b * rpm * (rpm - u4 * inv_u_pitch)
        else:
            thrust = neg_rev_tb * -rpm * (-rpm + u4 * inv_u_pitch)
        sd = sin(d4)
        cd = cos(d4)
        au = abs(u4)
        uu = u4 * au
        f_lat = (thrust + c_lu * uu) * sd
        fr = au * inv_sqrt_gl
        fp = fr ** p_h
        res = copysign(weight * (a_f * fr * fr + a_h * fp / (fp + fn_h_p)), u4) + x_u * u4
        c = cos(p4)
        s = sin(p4)
        k4n = c * u4 - s * v4 + vc_n
        k4e = s * u4 + c * v4 + vc_e
        k4p = r4
        k4u = (thrust * cd - res - c_xvv * v4 * v4 - c_lud * uu * sd * sd + fx + m22 * v4 * r4) / m11
        k4v = (-(y_v0 + y_v1 * speed) * v4 - y_vv * v4 * abs(v4) - f_lat + fy - m11 * u4 * r4) / m22
        k4r = (-(n_r0 + (n_r1 + n_r2 * speed) * speed) * r4 - n_rr * r4 * abs(r4) + l_p * f_lat + fn
                - m22_m11 * u4 * v4) / m33
        k4t = (thr_cmd - t4) * inv_tau_thr
        k4d = dd4
        k4dd = (w - dd4) * inv_tau_h

        n += h6 * (k1n + 2.0 * (k2n + k3n) + k4n)
        e += h6 * (k1e + 2.0 * (k2e + k3e) + k4e)
        psi += h6 * (k1p + 2.0 * (k2p + k3p) + k4p)
        u += h6 * (k1u + 2.0 * (k2u + k3u) + k4u)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        r += h6 * (k1r + 2.0 * (k2r + k3r) + k4r)
        thr += h6 * (k1t + 2.0 * (k2t + k3t) + k4t)
        d += h6 * (k1d + 2.0 * (k2d + k3d) + k4d)
        dd += h6 * (k1dd + 2.0 * (k2dd + k3dd) + k4dd)
        if psi >= pi:
            psi -= _TWO_PI
        elif psi < -pi:
            psi += _TWO_PI
        if dd < -rate_max:
            dd = -rate_max
        elif dd > rate_max:
            dd = rate_max
        if d > delta_max:
            d, dd = delta_max, min(dd, 0.0)
        elif d < -delta_max:
            d, dd = -delta_max, max(dd, 0.0)
        k += 1
        disturbance.advance()
    return [n, e, psi, u, v, r, thr, d, dd]
