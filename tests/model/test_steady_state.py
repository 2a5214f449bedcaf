"""Steady-state map sigma(x) = tau (Paper B eq. 5) and the feasible set V_s (Paper C eq. 3)."""

import casadi as ca
import numpy as np
import pytest

from companion.config import CONFIG_DIR
from companion.model import load_vessel_model
from companion.model.steady_state import (
    NotInvertibleError,
    SteadyStateEnvelope,
    envelope_from_model,
    envelope_from_points,
    r_envelope_of_u,
    solve_steady_state,
    steady_state_input,
    steady_state_velocity,
)

MODEL = load_vessel_model(CONFIG_DIR / "vessels" / "provisional.yaml")


def test_steady_state_inverse_round_trip():
    """x -> tau = sigma(x) -> x again, inside the valid domain."""
    u, r = np.meshgrid(np.linspace(3.0, 15.0, 5), np.linspace(-0.1, 0.1, 5))
    x = np.stack([u.ravel(), r.ravel()], axis=-1)
    x = x[MODEL.in_domain(x)]
    tau = steady_state_input(MODEL, x)
    np.testing.assert_allclose(steady_state_velocity(MODEL, tau), x, atol=1e-6)
    sol = solve_steady_state(MODEL, tau.reshape(-1, 1, 2))
    assert sol.x.shape == (len(x), 1, 2) and sol.ok.all()


def test_unreachable_input_is_an_error_not_a_guess():
    sol = solve_steady_state(MODEL, np.array([[5.0, 0.0]]))  # far beyond full throttle
    assert not sol.ok[0]
    with pytest.raises(NotInvertibleError, match="not solvable"):
        steady_state_velocity(MODEL, [[5.0, 0.0]])


def _region_points():
    """Steady states filling U in [2 + 50 r^2, 17 - 100 r^2], |r| <= 0.2 (a known V_s)."""
    rng = np.random.default_rng(3)
    r = rng.uniform(-0.2, 0.2, 4000)
    lo, hi = 2 + 50 * r**2, 17 - 100 * r**2
    u = np.concatenate([lo, hi, rng.uniform(lo, hi)])
    return np.stack([u, np.concatenate([r, r, r])], axis=-1)


def test_envelope_recovers_known_region():
    env = envelope_from_points(_region_points(), degree=4, n_bins=20)
    rr = np.linspace(-0.19, 0.19, 9)
    np.testing.assert_allclose(env.u_min(rr), 2 + 50 * rr**2, atol=0.15)
    np.testing.assert_allclose(env.u_max(rr), 17 - 100 * rr**2, atol=0.3)
    assert env.r_max_rps == pytest.approx(0.2, abs=1e-3) and env.r_min_rps == -env.r_max_rps
    assert env.contains(np.array([[10.0, 0.0], [3.0, 0.15]])).tolist() == [True, False]
    # the symbolic twin is the same function
    h = env.casadi_constraint()
    for x in ([5.0, 0.1], [16.0, -0.05], [1.0, 0.3]):
        np.testing.assert_allclose(np.array(h(x)).ravel(), env.constraint(np.array(x)), atol=1e-12)


def test_envelope_is_a_c2_constraint_ipopt_can_use():
    """Paper C eq. (13) with V_s: IPOPT pushes (U, r) towards an infeasible target and stops on the boundary."""
    env = envelope_from_points(_region_points(), degree=4, n_bins=20)
    x = ca.MX.sym("x", 2)
    h = env.casadi_constraint()(x)
    # C^2: the Hessian of every h_i exists symbolically (polynomial)
    for i in range(4):
        assert ca.hessian(h[i], x)[0].shape == (2, 2)
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": (x[0] - 20) ** 2 + 100 * (x[1] - 0.3) ** 2, "g": h},
                       {"ipopt.print_level": 0, "print_time": False})
    sol = solver(x0=[10.0, 0.0], lbg=-ca.inf, ubg=0.0)
    assert solver.stats()["success"]
    xs = np.array(sol["x"]).ravel()
    assert np.max(env.constraint(xs)) <= 1e-6  # feasible
    assert np.max(env.constraint(xs)) >= -1e-4  # and active: it would go further if allowed


def test_envelope_from_model_has_the_expected_shape():
    env = envelope_from_model(MODEL, throttle_max=1.0)
    assert 0.05 < env.r_max_rps <= MODEL.params.domain.r_max_rps + 1e-9
    assert env.u_max(0.0) > env.u_min(0.0) + 5.0
    assert env.u_max(0.0) > env.u_max(0.8 * env.r_max_rps)  # turning hard costs speed


def test_r_envelope_of_u_follows_the_boundary():
    pts = _region_points()
    coeffs = r_envelope_of_u(pts, degree=4, n_bins=20)
    uu = np.array([4.0, 8.0, 12.0])
    # inverse of the region: r_env(U) = min(sqrt((U - 2) / 50), sqrt((17 - U) / 100), 0.2)
    expect = np.minimum.reduce([np.sqrt((uu - 2) / 50), np.sqrt((17 - uu) / 100), np.full(3, 0.2)])
    np.testing.assert_allclose(np.polyval(coeffs, uu), expect, atol=0.03)


def test_envelope_rejects_degenerate_input():
    with pytest.raises(ValueError):
        SteadyStateEnvelope(0.1, 0.2, (1.0,), (2.0,))
    with pytest.raises(ValueError):
        envelope_from_points(np.array([[1.0, 0.0]] * 5))
