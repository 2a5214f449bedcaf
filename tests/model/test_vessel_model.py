"""The 2DOF model (Paper B eq. 4): numpy and casadi twins agree; eq. 4 is inverted exactly."""

import numpy as np

from companion.config import CONFIG_DIR
from companion.model import load_vessel_model

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")


def _grid():
    u, r = np.meshgrid(np.linspace(0.5, 17.5, 9), np.linspace(-0.25, 0.25, 7))
    return np.stack([u.ravel(), r.ravel()], axis=-1)


def test_casadi_twin_matches_numpy():
    f = MODEL.casadi_functions()
    x = _grid()
    tau = np.array([0.4, -0.3])
    for xi in x:
        np.testing.assert_allclose(np.array(f["damping"](xi)).ravel(), MODEL.damping(xi), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np.array(f["inertia"](xi)).ravel(), MODEL.inertia(xi), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np.array(f["acceleration"](xi, tau)).ravel(), MODEL.acceleration(xi, tau),
                                   rtol=1e-10, atol=1e-12)


def test_input_for_inverts_acceleration():
    x = _grid()
    tau = np.tile([0.5, 0.2], (len(x), 1))
    np.testing.assert_allclose(MODEL.input_for(x, MODEL.acceleration(x, tau)), tau, atol=1e-12)


def test_vectorised_shapes():
    x = np.zeros((4, 3, 2)) + [5.0, 0.0]
    assert MODEL.damping(x).shape == (4, 3, 2)
    assert MODEL.inertia(x).shape == (4, 3, 2)
