"""The 2DOF control model M(x) x_dot + sigma(x) = tau of Paper B (eq. 4).

x = [U, r] (SOG in m/s, yaw rate in rad/s), tau = [tau_m, tau_delta]
(throttle in [0, 1], rudder in [-1, 1]). The damping sigma(x) uses the
15-term fourth-order polynomial regressor of eq. (12); the inertias
m_U(x), m_r(x) use the 16-term regressor of eq. (13), the polynomial plus
tanh(a (U - b)). Each term has its own normalisation of x (zero mean, unit
variance, Paper B Sec. 3.3.3): the regressor is evaluated at
((U - mu_U) / s_U, (r - mu_r) / s_r), and (a, b) act on the normalised U.

The same function is available vectorised over numpy arrays
(:meth:`VesselModel.damping`, ...) and as a symbolic CasADi twin
(:meth:`VesselModel.casadi_functions`) for the NLPs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from companion.config import ConfigError, from_mapping, param, read_yaml

#: Exponents (i, j) of U^i r^j in the regressor of eq. (12), in the paper's order.
POLY_EXPONENTS: tuple[tuple[int, int], ...] = (
    (0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3),
    (4, 0), (3, 1), (2, 2), (1, 3), (0, 4),
)

_POW34 = np.array((3.0, 4.0, 3.0, 4.0, 3.0, 4.0, 3.0, 4.0))


def poly_regressor(u, r):
    """phi_sigma(x) of eq. (12) for (normalised) U and r; works for numpy and casadi.

    numpy: returns an array of shape (..., 15).
    """
    if isinstance(u, ca.SX | ca.MX | ca.DM):
        return ca.vertcat(*[u**i * r**j for i, j in POLY_EXPONENTS])
    u = np.asarray(u, dtype=float)
    r = np.asarray(r, dtype=float)
    # each power once (the same numpy operation on the same array as u**i, r**j in the product)
    up = [u**i for i in range(5)]
    rp = [r**j for j in range(5)]
    return np.stack([up[i] * rp[j] for i, j in POLY_EXPONENTS], axis=-1)


def inertia_regressor(u, r, a: float, b: float):
    """phi_M(x) of eq. (13): eq. (12) plus tanh(a (U - b)); shape (..., 16) for numpy."""
    if isinstance(u, ca.SX | ca.MX | ca.DM):
        return ca.vertcat(poly_regressor(u, r), ca.tanh(a * (u - b)))
    poly = poly_regressor(u, r)
    return np.concatenate([poly, np.tanh(a * (np.asarray(u, dtype=float) - b))[..., None]], axis=-1)


@dataclass(frozen=True)
class Normalisation:
    """Zero-mean, unit-variance normalisation of x = [U, r] (Paper B Sec. 3.3.3)."""

    mean: tuple[float, float] = (0.0, 0.0)
    scale: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self):
        if min(self.scale) <= 0:
            raise ValueError("normalisation scale must be positive")


@dataclass(frozen=True)
class TermParams:
    """Parameters of one scalar term phi(x~)^T beta (eq. 7) with its normalisation.

    ``beta`` has 15 entries for a damping term (eq. 12) and 16 for an inertia
    term (eq. 13), whose last regressor is tanh(tanh_a (U~ - tanh_b)).
    """

    beta: tuple[float, ...]
    norm: Normalisation = param(default_factory=Normalisation)
    tanh_a: float = 0.0
    tanh_b: float = 0.0

    def __post_init__(self):
        if len(self.beta) not in (15, 16):
            raise ValueError(f"beta must have 15 (damping) or 16 (inertia) entries, got {len(self.beta)}")


@dataclass(frozen=True)
class ValidDomain:
    """Where the fit is trusted: U in [u_min, u_max], |r| <= r_max_rps, and the
    steady-state envelope |r| <= r_env(U), a polynomial in U (highest power first).

    ``u_min_of_r_poly``/``u_max_of_r_poly`` (optional, highest power first) are
    U_min(r), U_max(r) of the feasible steady-state set V_s of Paper C eq. (3)
    with r limits +-r_max_rps; see companion.model.steady_state."""

    u_min_mps: float = 0.0
    u_max_mps: float = 18.0
    r_max_rps: float = 0.35
    r_envelope_poly: tuple[float, ...] = ()
    u_min_of_r_poly: tuple[float, ...] = ()
    u_max_of_r_poly: tuple[float, ...] = ()


@dataclass(frozen=True)
class ActuatorLimits:
    """Rate limits of the actuators in normalised units per second (Paper F eqs. 7-8)."""

    throttle_rate_per_s: float = param(0.5, min=0.0)
    rudder_rate_per_s: float = param(1.0, min=0.0)


@dataclass(frozen=True)
class VesselModelParams:
    """A vessel file: the four terms, the valid domain, actuator limits and provenance."""

    name: str
    sigma_u: TermParams
    sigma_r: TermParams
    m_u: TermParams
    m_r: TermParams
    domain: ValidDomain = param(default_factory=ValidDomain)
    actuators: ActuatorLimits = param(default_factory=ActuatorLimits)
    min_inertia: float = param(1e-3, min=1e-9, doc="floor on m_U, m_r so the model stays invertible")
    source: dict[str, str] = field(default_factory=dict)

    def __post_init__(self):
        for label, term, n in (("sigma_u", self.sigma_u, 15), ("sigma_r", self.sigma_r, 15),
                               ("m_u", self.m_u, 16), ("m_r", self.m_r, 16)):
            if len(term.beta) != n:
                raise ValueError(f"{label}.beta must have {n} entries, got {len(term.beta)}")


class VesselModel:
    """Evaluation of the identified model (eq. 4), vectorised over states.

    All methods take arrays broadcastable to a common shape; ``x`` arguments
    are (..., 2) arrays [U, r], ``tau`` (..., 2) arrays [tau_m, tau_delta].
    """

    def __init__(self, params: VesselModelParams):
        self.params = params
        p = params
        self._beta = {k: np.asarray(getattr(p, k).beta, dtype=float) for k in ("sigma_u", "sigma_r", "m_u", "m_r")}
        self._casadi: dict[str, ca.Function] | None = None
        self._last_damping: tuple = (None, None)

    # -- numpy -------------------------------------------------------------
    def _term(self, key: str, u, r) -> np.ndarray:
        return _regressor(getattr(self.params, key), np.asarray(u, dtype=float), np.asarray(r, dtype=float)) @ \
            self._beta[key]

    def damping(self, x) -> np.ndarray:
        """sigma(x), shape (..., 2) (eq. 12)."""
        x = np.asarray(x, dtype=float)
        return np.stack([self._term("sigma_u", x[..., 0], x[..., 1]),
                         self._term("sigma_r", x[..., 0], x[..., 1])], axis=-1)

    def inertia(self, x) -> np.ndarray:
        """diag(M(x)) = [m_U, m_r], shape (..., 2) (eq. 13), floored at ``min_inertia``."""
        x = np.asarray(x, dtype=float)
        m = np.stack([self._term("m_u", x[..., 0], x[..., 1]), self._term("m_r", x[..., 0], x[..., 1])], axis=-1)
        return np.maximum(m, self.params.min_inertia)

    def acceleration(self, x, tau) -> np.ndarray:
        """x_dot = M(x)^-1 (tau - sigma(x)) (eq. 4)."""
        return (np.asarray(tau, dtype=float) - self.damping(x)) / self.inertia(x)

    def input_for(self, x, x_dot) -> np.ndarray:
        """tau = M(x) x_dot + sigma(x): the input that gives acceleration x_dot at x (eq. 4)."""
        return self.inertia(x) * np.asarray(x_dot, dtype=float) + self.damping(x)

    # -- one state, Python floats (the controller's path) -------------------
    def damping_at(self, u: float, r: float) -> tuple[float, float]:
        """sigma(x) of eq. (12) at one state x = [u, r]; bit-identical to :meth:`damping`, without its
        per-call array stacking (the last state's result is kept: a steady reference repeats it)."""
        if self._last_damping[0] != (u, r):
            self._last_damping = ((u, r), self._terms_at("sigma_u", "sigma_r", u, r))
        return self._last_damping[1]

    def inertia_at(self, u: float, r: float) -> tuple[float, float]:
        """[m_U, m_r] of eq. (13) at one state, floored at ``min_inertia``; bit-identical to :meth:`inertia`."""
        floor = self.params.min_inertia
        m_u, m_r = self._terms_at("m_u", "m_r", u, r)
        return max(m_u, floor), max(m_r, floor)

    def _terms_at(self, key_a: str, key_b: str, u: float, r: float) -> tuple[float, float]:
        """Two terms phi(x~)^T beta at one state: the floating-point operations of :func:`poly_regressor` and
        :func:`inertia_regressor` on 0-d arrays (numpy squares for **2 and uses its own pow for **3, **4,
        which is not libm's, so not Python's ** either; numpy's tanh likewise) and the same dot product."""
        ta, tb = getattr(self.params, key_a), getattr(self.params, key_b)
        ua = (u - ta.norm.mean[0]) / ta.norm.scale[0]
        ra = (r - ta.norm.mean[1]) / ta.norm.scale[1]
        ub = (u - tb.norm.mean[0]) / tb.norm.scale[0]
        rb = (r - tb.norm.mean[1]) / tb.norm.scale[1]
        ua3, ua4, ra3, ra4, ub3, ub4, rb3, rb4 = np.power(np.array((ua, ua, ra, ra, ub, ub, rb, rb)), _POW34).tolist()
        out = []
        for term, key, un, rn, u3, u4, r3, r4 in ((ta, key_a, ua, ra, ua3, ua4, ra3, ra4),
                                                   (tb, key_b, ub, rb, ub3, ub4, rb3, rb4)):
            up, rp = (1.0, un, un * un, u3, u4), (1.0, rn, rn * rn, r3, r4)
            phi = [up[i] * rp[j] for i, j in POLY_EXPONENTS]
            if len(term.beta) == 16:
                phi.append(float(np.tanh(term.tanh_a * (un - term.tanh_b))))
            out.append(float(np.array(phi).dot(self._beta[key])))
        return out[0], out[1]

    def in_domain(self, x) -> np.ndarray:
        """True where x lies in the fit's valid domain (box; envelope if given)."""
        x = np.asarray(x, dtype=float)
        d = self.params.domain
        ok = (x[..., 0] >= d.u_min_mps) & (x[..., 0] <= d.u_max_mps) & (np.abs(x[..., 1]) <= d.r_max_rps)
        if d.r_envelope_poly:
            ok &= np.abs(x[..., 1]) <= np.polyval(d.r_envelope_poly, x[..., 0]) + 1e-9
        return ok

    def clamp_to_domain(self, x) -> np.ndarray:
        """x clipped into the box of the valid domain."""
        x = np.array(x, dtype=float)
        d = self.params.domain
        x[..., 0] = np.clip(x[..., 0], d.u_min_mps, d.u_max_mps)
        x[..., 1] = np.clip(x[..., 1], -d.r_max_rps, d.r_max_rps)
        return x

    # -- casadi ------------------------------------------------------------
    def _term_sym(self, key: str, u, r):
        return ca.dot(_regressor(getattr(self.params, key), u, r), ca.DM(self._beta[key]))

    def casadi_functions(self) -> dict[str, ca.Function]:
        """CasADi twins: 'damping'(x)->sigma, 'inertia'(x)->[m_U, m_r] (soft floor), 'acceleration'(x, tau)."""
        if self._casadi is None:
            x = ca.SX.sym("x", 2)
            tau = ca.SX.sym("tau", 2)
            sigma = ca.vertcat(self._term_sym("sigma_u", x[0], x[1]), self._term_sym("sigma_r", x[0], x[1]))
            floor = self.params.min_inertia
            m_raw = ca.vertcat(self._term_sym("m_u", x[0], x[1]), self._term_sym("m_r", x[0], x[1]))
            m = ca.fmax(m_raw, floor)
            self._casadi = {
                "damping": ca.Function("damping", [x], [sigma], ["x"], ["sigma"]),
                "inertia": ca.Function("inertia", [x], [m], ["x"], ["m"]),
                "acceleration": ca.Function("acceleration", [x, tau], [(tau - sigma) / m], ["x", "tau"],
                                            ["x_dot"]),
            }
        return self._casadi


def _regressor(term: TermParams, u, r):
    """The term's regressor at normalised x (numpy arrays or casadi symbols)."""
    un = (u - term.norm.mean[0]) / term.norm.scale[0]
    rn = (r - term.norm.mean[1]) / term.norm.scale[1]
    return inertia_regressor(un, rn, term.tanh_a, term.tanh_b) if len(term.beta) == 16 else poly_regressor(un, rn)


def load_vessel_model(path: str | Path) -> VesselModel:
    """Load a vessel YAML (see ``config/vessels/``) into a :class:`VesselModel`."""
    data = read_yaml(path)
    if "vessel" not in data:
        raise ConfigError(f"{path}: missing section 'vessel'")
    return VesselModel(from_mapping(VesselModelParams, data["vessel"], source=str(path), key="vessel"))
