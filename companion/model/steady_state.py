"""Steady states of the 2DOF model and the feasible steady-state velocity set V_s.

- At steady state x_dot = 0 and eq. (4) of Paper B reduces to sigma(x) = tau
  (eq. 5): :func:`steady_state_input` is the forward map, and
  :func:`solve_steady_state` inverts it where it is invertible (a Newton-type
  root finder from scipy, started from the best point of a grid over the valid
  domain; it reports non-convergence and leaving the domain, never guesses).
- V_s of Paper C eq. (3): U_min(r) <= U <= U_max(r), r_min <= r <= r_max.
  :class:`SteadyStateEnvelope` holds U_min, U_max as even polynomials in r
  (C-infinity, so the constraint h_u of Paper C eq. (13) is C^2 as IPOPT
  needs), with numpy and CasADi evaluations. :func:`envelope_from_points`
  fits it to steady-state velocities (measured or from the model);
  :func:`envelope_from_model` samples the model's steady states over the
  input box.
- :func:`r_envelope_of_u` is the Paper B Fig. 11 boundary |r| <= r_env(U), a
  fourth-order least-squares polynomial, used for the model's valid domain.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy import optimize

from companion.model.vessel_model import VesselModel


class NotInvertibleError(ValueError):
    """sigma(x) = tau has no solution in the valid domain (or the solver did not converge)."""


def steady_state_input(model: VesselModel, x) -> np.ndarray:
    """Eq. (5): the input tau = sigma(x) that holds the velocity x steady; vectorised."""
    return model.damping(x)


@dataclass(frozen=True)
class SteadyStateSolution:
    """Solutions x of sigma(x) = tau, per input: ``converged`` and ``in_domain`` flags and the residual."""

    x: np.ndarray  # (..., 2)
    converged: np.ndarray  # (...,) bool
    in_domain: np.ndarray  # (...,) bool
    residual: np.ndarray  # (...,) |sigma(x) - tau|

    @property
    def ok(self) -> np.ndarray:
        return self.converged & self.in_domain


def _seed_grid(model: VesselModel, n_u: int = 61, n_r: int = 41) -> tuple[np.ndarray, np.ndarray]:
    d = model.params.domain
    u, r = np.meshgrid(np.linspace(d.u_min_mps, d.u_max_mps, n_u), np.linspace(-d.r_max_rps, d.r_max_rps, n_r))
    x = np.stack([u.ravel(), r.ravel()], axis=-1)
    return x, model.damping(x)


def solve_steady_state(model: VesselModel, tau, x_guess=None, tol: float = 1e-9) -> SteadyStateSolution:
    """Invert eq. (5): x with sigma(x) = tau for each input in ``tau`` (..., 2).

    Each solve starts from ``x_guess`` if given, else from the grid point of
    the valid domain whose sigma is closest to tau; scipy's hybrid Powell
    root finder (with the analytic Jacobian from CasADi) refines it.
    """
    tau = np.asarray(tau, dtype=float)
    flat = tau.reshape(-1, 2)
    jac = model.casadi_functions()["damping"].jacobian()
    f_sigma = model.casadi_functions()["damping"]
    grid_x, grid_sigma = _seed_grid(model)
    guesses = None if x_guess is None else np.broadcast_to(np.asarray(x_guess, dtype=float), tau.shape).reshape(-1, 2)
    xs = np.empty_like(flat)
    conv = np.zeros(len(flat), dtype=bool)
    res = np.empty(len(flat))
    for i, t in enumerate(flat):
        x0 = guesses[i] if guesses is not None else grid_x[np.argmin(np.sum((grid_sigma - t) ** 2, axis=1))]
        sol = optimize.root(lambda x, t=t: np.array(f_sigma(x)).ravel() - t, x0,
                            jac=lambda x: np.array(jac(x, 0)), method="hybr", tol=tol)
        xs[i] = sol.x
        res[i] = float(np.linalg.norm(np.array(f_sigma(sol.x)).ravel() - t))
        conv[i] = bool(sol.success) and res[i] < 1e-6
    shape = tau.shape[:-1]
    x = xs.reshape(tau.shape)
    return SteadyStateSolution(x, conv.reshape(shape), np.asarray(model.in_domain(x)).reshape(shape),
                               res.reshape(shape))


def steady_state_velocity(model: VesselModel, tau, x_guess=None) -> np.ndarray:
    """Like :func:`solve_steady_state` but raises :class:`NotInvertibleError` unless every solve succeeded
    inside the valid domain."""
    sol = solve_steady_state(model, tau, x_guess)
    if not np.all(sol.ok):
        bad = np.asarray(tau, dtype=float).reshape(-1, 2)[~sol.ok.ravel()]
        raise NotInvertibleError(f"sigma(x) = tau not solvable in the valid domain for tau = {bad[:3].tolist()}"
                                 f"{' ...' if len(bad) > 3 else ''}")
    return sol.x


@dataclass(frozen=True)
class SteadyStateEnvelope:
    """V_s of Paper C eq. (3): U_min(r) <= U <= U_max(r), r_min <= r <= r_max.

    U_min and U_max are polynomials in r (highest power first, numpy.polyval
    order), hence C^2 as Paper C requires for IPOPT.
    """

    r_min_rps: float
    r_max_rps: float
    u_min_poly: tuple[float, ...]
    u_max_poly: tuple[float, ...]

    def __post_init__(self):
        if not self.r_min_rps < 0 < self.r_max_rps:
            raise ValueError("need r_min < 0 < r_max (Paper C eq. 3)")
        if not self.u_min_poly or not self.u_max_poly:
            raise ValueError("U_min and U_max polynomials must not be empty")

    def u_min(self, r) -> np.ndarray:
        return np.polyval(self.u_min_poly, np.asarray(r, dtype=float))

    def u_max(self, r) -> np.ndarray:
        return np.polyval(self.u_max_poly, np.asarray(r, dtype=float))

    def constraint(self, x) -> np.ndarray:
        """h_u(x) of Paper C eq. (13), (..., 4); x is in V_s iff every entry is <= 0."""
        x = np.asarray(x, dtype=float)
        u, r = x[..., 0], x[..., 1]
        return np.stack([self.u_min(r) - u, u - self.u_max(r), self.r_min_rps - r, r - self.r_max_rps], axis=-1)

    def contains(self, x, tol: float = 0.0) -> np.ndarray:
        return np.all(self.constraint(x) <= tol, axis=-1)

    def casadi_constraint(self) -> ca.Function:
        """Symbolic twin of :meth:`constraint`: h(x[2]) -> [4], C^2 (polynomial) in x."""
        x = ca.SX.sym("x", 2)
        u, r = x[0], x[1]
        h = ca.vertcat(_polyval_sym(self.u_min_poly, r) - u, u - _polyval_sym(self.u_max_poly, r),
                       self.r_min_rps - r, r - self.r_max_rps)
        return ca.Function("steady_state_envelope", [x], [h], ["x"], ["h"])


def _polyval_sym(coeffs, r):
    out = 0
    for c in coeffs:  # Horner
        out = out * r + float(c)
    return out


def _even_polyfit(r_abs: np.ndarray, u: np.ndarray, degree: int) -> tuple[float, ...]:
    """Least-squares fit u ~ sum_k c_k r^(2k), 2k <= degree; returned as full polyval coefficients."""
    powers = np.arange(0, degree + 1, 2)
    a = r_abs[:, None] ** powers[None, :]
    c, *_ = np.linalg.lstsq(a, u, rcond=None)
    full = np.zeros(degree + 1)
    for p, ck in zip(powers, c, strict=True):
        full[degree - p] = ck
    return tuple(float(v) for v in full)


def envelope_from_points(x, degree: int = 4, n_bins: int = 12, r_margin: float = 1.0) -> SteadyStateEnvelope:
    """Fit V_s to steady-state velocities ``x`` (N, 2), assumed symmetric in r (they are mirrored).

    |r| is split in ``n_bins`` bins up to its maximum; in each bin the least and
    greatest U are taken, and U_min(r), U_max(r) are fitted as even polynomials
    of ``degree``. r_max = ``r_margin`` * max |r|.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or len(x) < 4:
        raise ValueError("need at least 4 steady-state velocities to fit V_s")
    r_abs = np.abs(x[:, 1])
    r_top = float(r_abs.max())
    if r_top <= 0:
        raise ValueError("steady states have no yaw rate; V_s is degenerate")
    edges = np.linspace(0.0, r_top, n_bins + 1)
    idx = np.clip(np.digitize(r_abs, edges) - 1, 0, n_bins - 1)
    rb, lo, hi = [], [], []
    for k in range(n_bins):
        sel = idx == k
        if not np.any(sel):
            continue
        rb.append(float(np.mean(r_abs[sel])))
        lo.append(float(x[sel, 0].min()))
        hi.append(float(x[sel, 0].max()))
    rb_a, lo_a, hi_a = np.array(rb), np.array(lo), np.array(hi)
    deg = min(degree - degree % 2, 2 * (len(rb_a) - 1)) if len(rb_a) > 1 else 0
    r_max = r_margin * r_top
    return SteadyStateEnvelope(-r_max, r_max, _even_polyfit(rb_a, lo_a, deg), _even_polyfit(rb_a, hi_a, deg))


def steady_states_over_inputs(model: VesselModel, throttle_max: float = 1.0, n_throttle: int = 21,
                              n_rudder: int = 21) -> np.ndarray:
    """Steady velocities of the model over a grid of tau_m in (0, throttle_max], tau_delta in [0, 1];
    only solves that converged inside the valid domain, mirrored in r. Shape (N, 2)."""
    tm, td = np.meshgrid(np.linspace(throttle_max / n_throttle, throttle_max, n_throttle), np.linspace(0, 1, n_rudder))
    tau = np.stack([tm.ravel(), td.ravel()], axis=-1)
    sol = solve_steady_state(model, tau)
    x = sol.x[sol.ok]
    return np.concatenate([x, x * [1.0, -1.0]])


def envelope_from_model(model: VesselModel, throttle_max: float = 1.0, degree: int = 4) -> SteadyStateEnvelope:
    """V_s of the model: :func:`envelope_from_points` over :func:`steady_states_over_inputs`."""
    x = steady_states_over_inputs(model, throttle_max)
    if len(x) < 4:
        raise NotInvertibleError("too few steady states of the model inside its valid domain")
    return envelope_from_points(x, degree=degree)


def r_envelope_of_u(x, degree: int = 4, n_bins: int = 15) -> tuple[float, ...]:
    """Paper B Fig. 11: the boundary |r| <= r_env(U), a least-squares polynomial of ``degree``
    through the greatest |r| in each of ``n_bins`` bins of U (numpy.polyval order)."""
    x = np.asarray(x, dtype=float)
    u, r_abs = x[:, 0], np.abs(x[:, 1])
    edges = np.linspace(u.min(), u.max(), n_bins + 1)
    idx = np.clip(np.digitize(u, edges) - 1, 0, n_bins - 1)
    ub, rb = [], []
    for k in range(n_bins):
        sel = idx == k
        if np.any(sel):
            j = np.argmax(r_abs[sel])
            ub.append(u[sel][j])
            rb.append(r_abs[sel][j])
    deg = min(degree, len(ub) - 1)
    return tuple(float(c) for c in np.polyfit(ub, rb, deg))


def envelope_of(model: VesselModel) -> SteadyStateEnvelope:
    """V_s stored in the vessel file (domain.u_min_of_r_poly, u_max_of_r_poly, r limits +-r_max_rps)."""
    d = model.params.domain
    if not d.u_min_of_r_poly or not d.u_max_of_r_poly:
        raise ValueError(f"vessel '{model.params.name}' has no V_s in its domain (u_min_of_r_poly/u_max_of_r_poly); "
                         "use envelope_from_model")
    return SteadyStateEnvelope(-d.r_max_rps, d.r_max_rps, d.u_min_of_r_poly, d.u_max_of_r_poly)
