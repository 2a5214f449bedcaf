"""Relative-velocity model with a known ocean current (Paper G eqs. 3-5)."""

import math

import numpy as np

from companion.config import CONFIG_DIR
from companion.model import load_vessel_model
from companion.model.current import (
    casadi_relative_dynamics,
    current_in_body,
    ground_velocity,
    relative_dynamics,
    relative_surge,
    sog_cog,
)

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")


def test_current_components_eq5():
    uc, vc = current_in_body(np.array([0.0, math.pi / 2, math.pi]), np.array([1.0, 0.0]))
    np.testing.assert_allclose(uc, [1.0, 0.0, -1.0], atol=1e-12)  # a northward current
    np.testing.assert_allclose(vc, [0.0, -1.0, 0.0], atol=1e-12)


def test_ground_velocity_and_relative_surge_are_inverse_eq4():
    psi = np.linspace(-3, 3, 7)
    vc = np.array([0.5, -1.0])
    vg = ground_velocity(psi, 6.0, vc)
    np.testing.assert_allclose(relative_surge(psi, vg, vc), 6.0)
    # surge over ground u = u_r + u_c; sway over ground v = v_c (zero relative sway)
    uc, vcb = current_in_body(psi, vc)
    u = np.cos(psi) * vg[:, 0] + np.sin(psi) * vg[:, 1]
    v = -np.sin(psi) * vg[:, 0] + np.cos(psi) * vg[:, 1]
    np.testing.assert_allclose(u, 6.0 + uc, atol=1e-12)
    np.testing.assert_allclose(v, vcb, atol=1e-12)
    sog, cog = sog_cog(0.0, 3.0, np.array([0.0, 4.0]))
    assert sog == 5.0 and math.isclose(cog, math.atan2(4, 3))


def test_relative_dynamics_numpy_and_casadi_agree_eq9():
    f = casadi_relative_dynamics(MODEL)
    vc = np.array([0.8, 0.3])
    for z, tau in (([0, 0, 0.3, 8.0, 0.05], [0.5, 0.2]), ([10, -5, -2.0, 12.0, -0.1], [0.7, -0.4])):
        ref = relative_dynamics(MODEL, np.array(z, float), np.array(tau), vc)
        np.testing.assert_allclose(np.array(f(z, tau, vc)).ravel(), ref, rtol=1e-10, atol=1e-12)
        assert ref[2] == z[4]
        np.testing.assert_allclose(ref[3:], MODEL.acceleration(np.array(z[3:]), tau))
