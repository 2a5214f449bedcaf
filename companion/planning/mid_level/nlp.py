"""The mid-level NLP of Paper I eq. 18, built once over parameters (casadi nlpsol + IPOPT, or fatrop).

Decision vector (Paper I eq. 18): w = [eta_0, x_r,0, ..., eta_Np-1, x_r,Np-1, eta_Np] with
eta = [N, E, psi] and x_r = [u_r, r] (the relative-velocity kinematics of Paper G eqs. 3-5, Paper I
eq. 17b), plus the Huber slacks omega, mu (2 N_p each, eqs. 20-21) and the homotopy slacks xi
(one per moving-obstacle slot and step, eq. 32).

- Shooting and initial-pose constraints g (Paper C eq. 9), RK4 steps (Paper C eq. 8).
- Cost: lifted Huber position error (eq. 20), Rule-8 penalties on U-dot, chi-dot by finite
  differences (eq. 22), multiplied by 1 + K_SO |O_SO| + K_EM |O_EM| (eqs. 23, 27-28), the head-on
  and give-way potentials per obstacle (eqs. 23-26) and the slack cost K_xi 1^T xi (eq. 29);
  forward-Euler sums over the steps (Paper C).
- Inequalities: the Huber lift (eq. 21), static ellipses (eqs. 4, 30), moving ellipses with slack
  h_m - xi <= 0 (eqs. 31-32: the slack relaxes the constraint; the printed "+ xi" with xi >= 0
  would tighten it), steady-state feasibility x_r in V_s (eq. 33), and one course change per step
  whose bounds the planner uses for Rule 8 (free by default).

Obstacles go into a fixed number of slots; an empty slot has its activity parameter 0, which
turns its constraint into 0 <= xi and its potentials off. Only parameters and bounds change
between calls, so the expression graph and IPOPT's structures are built once.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from companion.model.steady_state import SteadyStateEnvelope
from companion.planning.mid_level import terms
from companion.planning.mid_level.codegen import cache_dir, compiled_solver
from companion.planning.mid_level.config import MidLevelConfig

log = logging.getLogger(__name__)

#: Parameters per moving slot: n0, e0, v_n, v_e, cos(chi), sin(chi), constrained, head-on, give-way.
MOVING_PARAMS = 9
#: Parameters per static slot: n_c, e_c, 1/a, 1/b, cos(alpha), sin(alpha), active.
STATIC_PARAMS = 7


class _IterationCap(ca.Callback):
    """IPOPT's intermediate callback: stop after ``limit`` iterations (the iterate is returned as
    'User_Requested_Stop'). IPOPT's own max_iter is fixed when the solver is built; this one can
    change per solve, so one solver serves capped and uncapped homotopy steps."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self._sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": np_, "f": 1}
        self.limit = math.inf
        self.count = 0
        self.construct("iteration_cap", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._sizes.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg):
        self.count += 1
        return [1 if self.count > self.limit else 0]


@dataclass(frozen=True)
class NlpInput:
    """Numbers of one solve. Arrays are full-size (slots); see :class:`MidLevelNlp`."""

    eta0: np.ndarray  # (3,) N, E, psi (unwrapped near the warm start)
    sog0: float  # measured U for the first change penalty
    course0: float  # measured chi (same unwrapping as psi)
    current: np.ndarray  # (2,) V_c, NED
    p_ref: np.ndarray  # (N_p, 2) relative desired positions at steps 1..N_p
    moving: np.ndarray  # (M_max, MOVING_PARAMS)
    static: np.ndarray  # (D_max, STATIC_PARAMS)
    control_gain: float  # 1 + K_SO |O_SO| + K_EM |O_EM|


@dataclass(frozen=True)
class NlpSolution:
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    success: bool
    status: str
    iterations: int
    solve_s: float
    cost: float


class MidLevelNlp:
    """Built once from the config and V_s; :meth:`solve` takes an :class:`NlpInput`, a K_xi and a guess."""

    def __init__(self, cfg: MidLevelConfig, envelope: SteadyStateEnvelope, moving_slots: int | None = None,
                 static_slots: int | None = None):
        self.cfg = cfg
        self.envelope = envelope
        n, h = cfg.n_steps, cfg.step_s
        m_max = cfg.max_moving if moving_slots is None else moving_slots
        d_max = cfg.max_static if static_slots is None else static_slots
        self.n, self.m_max, self.d_max = n, m_max, d_max
        eta = ca.SX.sym("eta", 3, n + 1)
        xr = ca.SX.sym("xr", 2, n)
        om = ca.SX.sym("omega", 2, n)
        mu = ca.SX.sym("mu", 2, n)
        xi = ca.SX.sym("xi", max(m_max, 1), n) if m_max else ca.SX(0, n)
        self._shapes = [("eta", (3, n + 1)), ("xr", (2, n)), ("omega", (2, n)), ("mu", (2, n)),
                        ("xi", (m_max, n))]
        x = ca.vertcat(*[ca.vec(v) for v in (eta, xr, om, mu)] + ([ca.vec(xi)] if m_max else []))
        self.nx = x.shape[0]
        # parameters
        p_eta0 = ca.SX.sym("eta0", 3)
        p_prev = ca.SX.sym("prev", 2)  # U, chi measured
        p_vc = ca.SX.sym("vc", 2)
        p_ref = ca.SX.sym("pref", 2, n)
        p_mov = ca.SX.sym("mov", MOVING_PARAMS, m_max) if m_max else ca.SX(MOVING_PARAMS, 0)
        p_sta = ca.SX.sym("sta", STATIC_PARAMS, d_max) if d_max else ca.SX(STATIC_PARAMS, 0)
        p_gain = ca.SX.sym("gain")
        p_kxi = ca.SX.sym("kxi")
        p = ca.vertcat(p_eta0, p_prev, p_vc, ca.vec(p_ref), ca.vec(p_mov), ca.vec(p_sta), p_gain, p_kxi)
        self.np_ = p.shape[0]

        def f(e, u):  # eq. 17b
            vn, ve = terms.ground_velocity(e[2], u[0], p_vc[0], p_vc[1], xp=ca)
            return ca.vertcat(vn, ve, u[1])

        g, lbg, ubg = [], [], []

        def add(expr, lo, hi):
            g.append(expr)
            k = expr.shape[0]
            lbg.extend([lo] * k)
            ubg.extend([hi] * k)

        add(eta[:, 0] - p_eta0, 0.0, 0.0)
        for k in range(n):  # Paper C eq. 8-9
            e, u = eta[:, k], xr[:, k]
            k1 = f(e, u)
            k2 = f(e + h / 2 * k1, u)
            k3 = f(e + h / 2 * k2, u)
            k4 = f(e + h * k3, u)
            add(e + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4) - eta[:, k + 1], 0.0, 0.0)
        # Huber lift (eq. 21) on steps 1..N_p
        for k in range(n):
            rho = eta[0:2, k + 1] - p_ref[:, k]
            add(om[:, k] + mu[:, k] - rho, 0.0, math.inf)
            add(om[:, k] + mu[:, k] + rho, 0.0, math.inf)
        # steady-state feasibility (eq. 33): U_min(r) <= u_r <= U_max(r); r bounds as simple bounds
        hu = envelope.casadi_constraint()
        for k in range(n):
            add(hu(xr[:, k])[0:2], -math.inf, 0.0)
        # static ellipses (eqs. 4, 30)
        eps = cfg.ellipse_epsilon
        nrows = lambda: sum(gi.shape[0] for gi in g)  # noqa: E731
        self._g_static = []  # first row of each static slot's N_p constraints
        self._g_moving = []
        for j in range(d_max):
            self._g_static.append(nrows())
            s = p_sta[:, j]
            for k in range(n):
                hk = terms.h_ellipse(eta[0, k + 1], eta[1, k + 1], s[0], s[1], s[2], s[3], s[4], s[5], eps, xp=ca)
                add(s[6] * hk, -math.inf, 0.0)
        # moving ellipses with slack (eqs. 31-32)
        ia, ib = 1.0 / cfg.moving_semi_major_m, 1.0 / cfg.moving_semi_minor_m
        pot = 0
        for j in range(m_max):
            self._g_moving.append(nrows())
            o = p_mov[:, j]
            for k in range(n):
                t = (k + 1) * h
                on, oe = o[0] + o[2] * t, o[1] + o[3] * t
                hk = terms.h_ellipse(eta[0, k + 1], eta[1, k + 1], on, oe, ia, ib, o[4], o[5], eps, xp=ca)
                add(o[6] * hk - xi[j, k], -math.inf, 0.0)
                dn, de = eta[0, k + 1] - on, eta[1, k + 1] - oe  # eq. 25 with cos/sin of the course given
                xo, yo = o[4] * dn + o[5] * de, -o[5] * dn + o[4] * de
                pot += o[7] * cfg.k_ho * terms.v_head_on(xo, yo, cfg.alpha_x_ho, cfg.alpha_y_ho, cfg.x0_ho_m, xp=ca)
                pot += o[8] * cfg.k_gw * terms.v_give_way(xo, yo, cfg.alpha_x_gw, cfg.alpha_y_gw, cfg.y0_gw_m, xp=ca)
        # SOG and course at the nodes (x_r held over the last step for node N_p)
        uu, chi = [], []
        for k in range(n + 1):
            sog, c = terms.sog_course(eta[2, k], xr[0, min(k, n - 1)], p_vc[0], p_vc[1], xp=ca)
            uu.append(sog)
            chi.append(c)
        dchi = ca.vertcat(*[chi[k + 1] - chi[k] for k in range(n)])
        self._g_dchi_start = nrows()
        add(dchi, -math.inf, math.inf)  # Rule-8 bounds set per call
        self._g_chi_start = nrows()
        add(ca.vertcat(*chi[1:]), -math.inf, math.inf)  # course at nodes 1..N_p: Rules 14(a) / 17(c) bounds per call
        g_all = ca.vertcat(*g)
        self.ng = g_all.shape[0]
        self.lbg0 = np.array(lbg, dtype=float)
        self.ubg0 = np.array(ubg, dtype=float)
        # cost
        cost_p = cfg.k_p * ca.sum1(ca.sum2(cfg.sigma * om + 0.5 * mu * mu))  # eq. 20
        du = [(uu[k + 1] - uu[k]) / h for k in range(n)]
        dc = [(chi[k + 1] - chi[k]) / h for k in range(n)]
        if cfg.penalise_initial_change:
            du.insert(0, (uu[0] - p_prev[0]) / h)
            dc.insert(0, (chi[0] - p_prev[1]) / h)
        cost_c = 0
        for a, b in zip(du, dc, strict=True):  # eq. 22
            cost_c += cfg.k_u_dot * terms.q_scaled(a, cfg.a_u_dot, cfg.b_u_dot, cfg.u_dot_max_mps2, xp=ca)
            cost_c += cfg.k_chi_dot * terms.q_scaled(b, cfg.a_chi_dot, cfg.b_chi_dot, cfg.chi_dot_max_rps, xp=ca)
        cost_xi = p_kxi * ca.sum1(ca.sum2(xi)) if m_max else 0  # eq. 29
        cost = cost_p + p_gain * cost_c + pot + cost_xi
        self._terms = ca.Function("terms", [x, p], [cost_p, p_gain * cost_c, pot, ca.vertcat(*uu),
                                                   ca.vertcat(*chi)])
        so = cfg.solver
        opts = {"expand": so.expand, "print_time": False, "record_time": True, "error_on_fail": False,
                "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.max_iter": so.max_iter, "ipopt.tol": so.tol,
                "ipopt.acceptable_tol": so.acceptable_tol, "ipopt.linear_solver": so.linear_solver,
                "ipopt.max_wall_time": so.timeout_s, "ipopt.hessian_approximation": so.hessian,
                "ipopt.mu_init": so.mu_init, "ipopt.nlp_scaling_method": so.nlp_scaling}
        # the per-iteration Python callback costs ~5 % CPU (IPOPT's CheckConvergence): only when a cap is set
        self._cap = _IterationCap(self.nx, self.ng, self.np_) if so.max_iter_step < so.max_iter else None
        if self._cap is not None:
            opts["iteration_callback"] = self._cap
        if so.warm_start:
            opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
                         "ipopt.warm_start_mult_bound_push": 1e-6})
        self._stage = None
        if so.name == "fatrop":  # the same problem in per-stage order (stagewise.py)
            from companion.planning.mid_level import stagewise

            assert (stagewise.MOVING_PARAMS, stagewise.STATIC_PARAMS) == (MOVING_PARAMS, STATIC_PARAMS)
            if self._cap is not None:
                raise ValueError("solver.name fatrop has no per-step iteration cap: set solver.max_iter_step "
                                 ">= solver.max_iter")
            self._stage = stagewise.StagewiseNlp(cfg, envelope, m_max, d_max)
            self.solver = self._stage.solver
        else:
            self.solver = ca.nlpsol("mid_level", "ipopt", {"x": x, "p": p, "f": cost, "g": g_all}, opts)
        self.codegen_note = "interpreted (solver.codegen off)"
        if so.codegen and self._stage is None:  # the same problem over its compiled C code, cached on disk (codegen.py)
            built = compiled_solver(self.solver, opts, cache_dir(so.codegen_dir), so.codegen_flags,
                                    so.codegen_timeout_s)
            self.codegen_note = built.note
            if built.solver is None:
                log.warning("mid-level NLP (%d moving, %d static slots): %s", m_max, d_max, built.note)
            else:
                self.solver = built.solver
                log.info("mid-level NLP (%d moving, %d static slots): compiled, %s", m_max, d_max, built.note)
        # variable bounds
        lbx = np.full(self.nx, -math.inf)
        ubx = np.full(self.nx, math.inf)
        v = self.unpack_bounds(lbx, ubx)
        v["xr_lo"][1, :] = envelope.r_min_rps
        v["xr_hi"][1, :] = envelope.r_max_rps
        v["om_lo"][:] = 0.0
        v["xi_lo"][:] = 0.0
        self.lbx0, self.ubx0 = lbx, ubx

    # --- layout helpers
    def _offsets(self):
        off = 0
        out = {}
        for name, (r, c) in self._shapes:
            out[name] = (off, r, c)
            off += r * c
        return out

    def split(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """The decision vector as arrays: eta (3, N+1), xr (2, N), omega, mu (2, N), xi (M, N)."""
        out = {}
        for name, (off, r, c) in self._offsets().items():
            out[name] = np.asarray(x[off:off + r * c]).reshape((c, r)).T if r * c else np.zeros((r, c))
        return out

    def join(self, parts: dict[str, np.ndarray]) -> np.ndarray:
        x = np.zeros(self.nx)
        for name, (off, r, c) in self._offsets().items():
            if r * c:
                x[off:off + r * c] = np.asarray(parts[name], dtype=float).T.ravel()
        return x

    def unpack_bounds(self, lbx: np.ndarray, ubx: np.ndarray) -> dict[str, np.ndarray]:
        """Views into the bound vectors (column-major like the decision vector)."""
        o = self._offsets()
        views = {}
        for key, name in (("xr", "xr"), ("om", "omega"), ("xi", "xi")):
            off, r, c = o[name]
            views[f"{key}_lo"] = lbx[off:off + r * c].reshape((c, r)).T
            views[f"{key}_hi"] = ubx[off:off + r * c].reshape((c, r)).T
        return views

    def parameters(self, inp: NlpInput, k_xi: float) -> np.ndarray:
        return np.concatenate([inp.eta0, [inp.sog0, inp.course0], inp.current, inp.p_ref.ravel(),
                               inp.moving.ravel(), inp.static.ravel(), [inp.control_gain, k_xi]])

    def evaluate(self, x: np.ndarray, inp: NlpInput) -> dict[str, np.ndarray | float]:
        """Cost terms and the SOG/course profile of a decision vector (for results and tests)."""
        cp, cc, pot, uu, chi = self._terms(x, self.parameters(inp, 0.0))
        return {"cost_position": float(cp), "cost_control": float(cc), "cost_colregs": float(pot),
                "sog": np.asarray(uu).ravel(), "course": np.asarray(chi).ravel()}

    def solve(self, inp: NlpInput, k_xi: float, x0: np.ndarray, lam_x0=None, lam_g0=None,
              dchi_bounds: tuple[np.ndarray, np.ndarray] | None = None,
              max_iter: int | None = None, xr_fixed: np.ndarray | None = None,
              u_r_max_mps: float = math.inf, chi_min: np.ndarray | None = None) -> NlpSolution:
        """One IPOPT solve; K_xi = inf fixes xi to 0 (no slack). With ``max_iter`` IPOPT stops after
        that many iterations and the iterate is returned with status 'User_Requested_Stop' (not a
        success: for an intermediate homotopy step, whose iterate only warm-starts the next).
        ``xr_fixed`` (2, N_p): u_r and r of the steps where it is finite are fixed to it (NaN: free);
        ``u_r_max_mps``: the speed through the water u_r of every step at most this; ``chi_min`` (N_p,): the
        course (unwrapped) at nodes 1..N_p at least this (-inf: free)."""
        lbx, ubx = self.lbx0.copy(), self.ubx0.copy()
        self.unpack_bounds(lbx, ubx)["xr_hi"][0, :] = u_r_max_mps
        if xr_fixed is not None:
            view, fix = self.unpack_bounds(lbx, ubx), np.isfinite(xr_fixed)
            view["xr_lo"][fix] = view["xr_hi"][fix] = xr_fixed[fix]
        if math.isinf(k_xi):
            self.unpack_bounds(lbx, ubx)["xi_hi"][:] = 0.0
            k_xi = 0.0
        lbg, ubg = self.lbg0.copy(), self.ubg0.copy()
        # an empty slot's rows are the constant 0 <= 0 (or -xi <= 0 with xi fixed): no upper bound, so
        # IPOPT gets no degenerate always-active inequality with a zero Jacobian row; its xi is fixed to 0
        xi_hi = self.unpack_bounds(lbx, ubx)["xi_hi"]
        for j, row in enumerate(self._g_static):
            if inp.static[j, 6] == 0:
                ubg[row:row + self.n] = math.inf
        for j, row in enumerate(self._g_moving):
            if inp.moving[j, 6] == 0:
                ubg[row:row + self.n] = math.inf
                xi_hi[j, :] = 0.0
        if dchi_bounds is not None:
            s = self._g_dchi_start
            lbg[s:s + self.n], ubg[s:s + self.n] = dchi_bounds
        if chi_min is not None:
            lbg[self._g_chi_start:self._g_chi_start + self.n] = chi_min
        args = {"x0": np.clip(x0, lbx, ubx), "p": self.parameters(inp, k_xi), "lbx": lbx, "ubx": ubx,
                "lbg": lbg, "ubg": ubg}
        if lam_x0 is not None and lam_g0 is not None:
            args.update(lam_x0=lam_x0, lam_g0=lam_g0)
        if self._cap is not None:
            self._cap.count, self._cap.limit = 0, math.inf if max_iter is None else max_iter
        elif max_iter is not None:
            raise ValueError("this NLP was built without an iteration cap (solver.max_iter_step >= max_iter)")
        if self._stage is not None:  # fatrop: no multipliers in (casadi's interface starts its own)
            x, lx, lg, f, ok, status, it = self._stage.solve(args["x0"], args["p"], lbx, ubx, lbg, ubg)
            st = self.solver.stats()
            return NlpSolution(x, lx, lg, ok and bool(np.all(np.isfinite(x))), status, it,
                               float(st.get("t_wall_total", 0.0)), f)
        res = self.solver(**args)
        st = self.solver.stats()
        status = str(st.get("return_status", "unknown"))
        ok = bool(st.get("success", False)) or (self.cfg.solver.accept_acceptable
                                                and status == "Solved_To_Acceptable_Level")
        x = np.asarray(res["x"]).ravel()
        if not np.all(np.isfinite(x)):
            ok = False
        return NlpSolution(x, np.asarray(res["lam_x"]).ravel(), np.asarray(res["lam_g"]).ravel(), ok, status,
                           int(st.get("iter_count", 0)), float(st.get("t_wall_total", st.get("t_wall_solver", 0.0))),
                           float(res["f"]))
