"""3DOF (surge, sway, yaw) hull dynamics of a single-outboard planing boat (pure).

The plant of the SITL boat, in the form of Paper B eq. (1b) (Fossen's 3DOF
model) written in the velocity relative to the water nu_r = [u, v, r]
(a constant, irrotational current does not enter the relative dynamics):

    m11 u_dot = X + m22 v r
    m22 v_dot = Y - m11 u r
    m33 r_dot = N - (m22 - m11) u v          (Munk moment)

with m11 = m + X_a, m22 = m + Y_a, m33 = I_z + N_a (rigid body plus added
mass), and the forces

    X = T(n, u) cos(delta) - R(u) - c_xvv v^2 - c_lu_drag u^2 sin^2(delta)
    Y = -(y_v0 + y_v1 U) v - y_vv v|v| - F_lat
    N = -(n_r0 + n_r1 U + n_r2 U^2) r - n_rr r|r| + l_p F_lat
    F_lat = (T(n, u) + c_lu u|u|) sin(delta)

U = sqrt(u^2 + v^2) is the speed through water, n the engine speed
(fraction of max rpm), delta the outboard angle (positive = stern pushed to
port = bow to starboard = positive, clockwise yaw rate, as on the Telemetron).

Resistance R(u) passes through the displacement, semi-displacement and
planing regions by the Froude number Fn = u / sqrt(g L_wl) (Paper B eq. 2):

    R(u) = W (a_f Fn^2 + a_h Fn^p / (Fn^p + Fn_h^p)) + x_u u

a frictional part growing with Fn^2 and a wave/trim "hump" part that rises
steeply (~Fn^p) through the semi-displacement region around Fn_h and levels
off once the hull planes (Fn > ~1). R is monotone, so every throttle has one
steady speed, while the effective drag coefficient R / u^2 peaks at the hump.

Propeller thrust T(n, u) = T_b n (n - u / u_pitch) (bollard thrust T_b at
full rpm, falling linearly with the advance speed, zero at the pitch speed).

Yaw damping and rudder effectiveness grow with speed; at rest with no
thrust there is no yaw moment at all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from companion.config import param

G_MPS2 = 9.81
RHO_KGPM3 = 1025.0


@dataclass(frozen=True)
class HullConfig:
    """Hull, propeller and outboard-as-rudder parameters (Telemetron class, Paper B Table 2)."""

    mass_kg: float = param(1675.0, min=100.0, max=1e5, doc="displacement (Paper B Table 2: 1675 kg)")
    length_m: float = param(8.45, min=1.0, max=100.0, doc="length over all (Paper B Table 2)")
    waterline_length_m: float = param(7.5, min=1.0, max=100.0, doc="submerged length L in Fn = U / sqrt(g L) (Paper B eq. 2)")
    added_mass_surge_frac: float = param(0.05, min=0.0, max=2.0, doc="X_a / m")
    added_mass_sway_frac: float = param(0.25, min=0.0, max=2.0, doc="Y_a / m")
    yaw_gyration_radius_frac: float = param(0.25, min=0.05, max=1.0, doc="radius of gyration / length; I_z = m (k L)^2")
    added_inertia_yaw_frac: float = param(0.25, min=0.0, max=2.0, doc="N_a / I_z")
    # resistance (Froude-number hump)
    friction_coeff: float = param(0.024, min=0.0, max=1.0, doc="a_f: frictional resistance R/W per Fn^2")
    hump_coeff: float = param(0.105, min=0.0, max=1.0, doc="a_h: wave/trim resistance R/W reached when planing")
    hump_froude: float = param(0.55, min=0.1, max=2.0, doc="Fn_h: Froude number at the middle of the hump rise")
    hump_exponent: float = param(6.0, min=2.0, max=20.0, doc="p: steepness of the hump rise")
    linear_drag_nspm: float = param(20.0, min=0.0, doc="x_u: linear surge damping, N per m/s (dominates near rest)")
    sway_drag_coeff: float = param(50.0, min=0.0, doc="c_xvv: surge resistance from sideslip, N/(m/s)^2")
    # propeller
    bollard_thrust_n: float = param(12000.0, min=0.0, doc="T_b: thrust at full rpm and zero speed (225 hp outboard)")
    pitch_speed_mps: float = param(25.5, min=1.0, max=100.0, doc="u_pitch: advance speed at which thrust vanishes at full rpm")
    reverse_thrust_frac: float = param(0.4, min=0.0, max=1.0, doc="reverse thrust efficiency (reverse gear only)")
    # sway
    sway_damping_lin: float = param(300.0, min=0.0, doc="y_v0: sway damping at rest, N per m/s")
    sway_damping_speed: float = param(1200.0, min=0.0, doc="y_v1: hull lift per speed, N per (m/s)^2")
    sway_crossflow: float = param(1000.0, min=0.0, doc="y_vv: cross-flow drag, N/(m/s)^2")
    # yaw
    yaw_damping_lin: float = param(2000.0, min=0.0, doc="n_r0: yaw damping at rest, N m s")
    yaw_damping_speed: float = param(300.0, min=0.0, doc="n_r1: yaw damping per speed, N m s per m/s")
    yaw_damping_speed2: float = param(400.0, min=0.0, doc="n_r2: yaw damping per speed^2, N m s per (m/s)^2")
    yaw_damping_quad: float = param(40000.0, min=0.0, doc="n_rr: quadratic yaw damping, N m s^2")
    # outboard as rudder
    lever_arm_m: float = param(3.6, min=0.1, max=50.0, doc="l_p: outboard distance aft of the centre of gravity")
    lower_unit_lift: float = param(20.0, min=0.0, doc="c_lu: lower-unit side force per u^2 per sin(delta), N/(m/s)^2")
    lower_unit_drag: float = param(6.0, min=0.0, doc="c_lu_drag: lower-unit drag per u^2 sin^2(delta), N/(m/s)^2")

    def __post_init__(self):
        if self.waterline_length_m > self.length_m:
            raise ValueError("waterline_length_m must not exceed length_m")


class HullModel:
    """Evaluates the 3DOF accelerations; constants precomputed as floats for speed."""

    __slots__ = ("config", "m11", "m22", "m33", "weight_n", "inv_sqrt_gl", "a_f", "a_h", "fn_h_p", "p",
                 "x_u", "c_xvv", "t_b", "inv_u_pitch", "rev", "y_v0", "y_v1", "y_vv", "n_r0", "n_r1",
                 "n_r2", "n_rr", "l_p", "c_lu", "c_lud")

    def __init__(self, config: HullConfig):
        c = config
        self.config = c
        m = c.mass_kg
        iz = m * (c.yaw_gyration_radius_frac * c.length_m) ** 2
        self.m11 = m * (1.0 + c.added_mass_surge_frac)
        self.m22 = m * (1.0 + c.added_mass_sway_frac)
        self.m33 = iz * (1.0 + c.added_inertia_yaw_frac)
        self.weight_n = m * G_MPS2
        self.inv_sqrt_gl = 1.0 / math.sqrt(G_MPS2 * c.waterline_length_m)
        self.a_f, self.a_h, self.p = c.friction_coeff, c.hump_coeff, c.hump_exponent
        self.fn_h_p = c.hump_froude ** c.hump_exponent
        self.x_u, self.c_xvv = c.linear_drag_nspm, c.sway_drag_coeff
        self.t_b, self.inv_u_pitch, self.rev = c.bollard_thrust_n, 1.0 / c.pitch_speed_mps, c.reverse_thrust_frac
        self.y_v0, self.y_v1, self.y_vv = c.sway_damping_lin, c.sway_damping_speed, c.sway_crossflow
        self.n_r0, self.n_r1, self.n_r2, self.n_rr = (c.yaw_damping_lin, c.yaw_damping_speed,
                                                      c.yaw_damping_speed2, c.yaw_damping_quad)
        self.l_p, self.c_lu, self.c_lud = c.lever_arm_m, c.lower_unit_lift, c.lower_unit_drag

    def froude(self, u_mps: float) -> float:
        """Fn = U / sqrt(g L) (Paper B eq. 2)."""
        return abs(u_mps) * self.inv_sqrt_gl

    def resistance_n(self, u_mps: float) -> float:
        """Calm-water surge resistance R(u) in N (odd in u)."""
        fn = abs(u_mps) * self.inv_sqrt_gl
        fp = fn ** self.p
        mag = self.weight_n * (self.a_f * fn * fn + self.a_h * fp / (fp + self.fn_h_p))
        return math.copysign(mag, u_mps) + self.x_u * u_mps

    def thrust_n(self, rpm_frac: float, u_mps: float) -> float:
        """Propeller thrust T(n, u) = T_b n (n - u / u_pitch); n < 0 is reverse gear."""
        if rpm_frac >= 0.0:
            return self.t_b * rpm_frac * (rpm_frac - u_mps * self.inv_u_pitch)
        n = -rpm_frac
        return -self.rev * self.t_b * n * (n + u_mps * self.inv_u_pitch)

    def accelerations(self, u: float, v: float, r: float, rpm_frac: float, delta_rad: float,
                      fx: float = 0.0, fy: float = 0.0, fn: float = 0.0) -> tuple[float, float, float]:
        """(u_dot, v_dot, r_dot) of the relative velocity for engine speed, outboard angle and
        external disturbance forces (fx, fy in N, fn in N m)."""
        speed = math.sqrt(u * u + v * v)
        thrust = self.thrust_n(rpm_frac, u)
        sd, cd = math.sin(delta_rad), math.cos(delta_rad)
        uu = u * abs(u)
        f_lat = (thrust + self.c_lu * uu) * sd
        x = thrust * cd - self.resistance_n(u) - self.c_xvv * v * v - self.c_lud * uu * sd * sd
        y = -(self.y_v0 + self.y_v1 * speed) * v - self.y_vv * v * abs(v) - f_lat
        n = (-(self.n_r0 + (self.n_r1 + self.n_r2 * speed) * speed) * r - self.n_rr * r * abs(r)
             + self.l_p * f_lat)
        m11, m22 = self.m11, self.m22
        return ((x + fx + m22 * v * r) / m11,
                (y + fy - m11 * u * r) / m22,
                (n + fn - (m22 - m11) * u * v) / self.m33)
