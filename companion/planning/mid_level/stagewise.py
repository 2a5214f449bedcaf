"""The mid-level NLP of Paper I eq. 18 in per-stage order, for a structure-exploiting OCP solver (fatrop).

The same problem as :class:`~companion.planning.mid_level.nlp.MidLevelNlp` (same parameters, cost
and constraints), but the decision vector is ordered per stage and the only stage coupling is the
shooting constraint, as fatrop's Riccati recursion needs:

- stage k state: eta_k = [N, E, psi] and the lifted L_k = [U_k-1, chi_k-1, u_r,k-1] (SOG, course
  and u_r of the previous node; L_0 = [U, chi measured, 0]), so the finite differences of eq. 22 and
  the Rule-8 course steps are functions of stage k alone;
- stage k controls: x_r,k (k < N_p) and the Huber/homotopy slacks omega, mu, xi of node k (k >= 1);
- rows: shooting gap k as x_k+1 - F(x_k, u_k) (RK4, Paper C eqs. 8-9, and the lift of L), then the path constraints of
  stage k (initial pose at k = 0; Huber lift eq. 21, ellipses eqs. 30-32, course step at k >= 1;
  V_s eq. 33 at k < N_p).

:meth:`to_stage` / :meth:`from_stage` map decision vectors and bounds of the original layout.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from companion.model.steady_state import SteadyStateEnvelope
from companion.planning.mid_level import terms
from companion.planning.mid_level.config import MidLevelConfig

MOVING_PARAMS, STATIC_PARAMS = 9, 7  # as companion.planning.mid_level.nlp (asserted there)
#: Stand-in for an infinite inequality bound, and the width of a fixed variable (see solve).
BIG, FIXED_WIDTH = 1e5, 1e-8


class StagewiseNlp:
    """Builds the per-stage problem and the index maps to the original layout of ``MidLevelNlp``."""

    def __init__(self, cfg: MidLevelConfig, envelope: SteadyStateEnvelope, m_max: int, d_max: int,
                 solver_opts: dict | None = None):
        n, h = cfg.n_steps, cfg.step_s
        self.n, self.m_max, self.d_max = n, m_max, d_max
        p_eta0, p_prev, p_vc = ca.SX.sym("eta0", 3), ca.SX.sym("prev", 2), ca.SX.sym("vc", 2)
        p_ref = ca.SX.sym("pref", 2, n)
        p_mov = ca.SX.sym("mov", MOVING_PARAMS, m_max) if m_max else ca.SX(MOVING_PARAMS, 0)
        p_sta = ca.SX.sym("sta", STATIC_PARAMS, d_max) if d_max else ca.SX(STATIC_PARAMS, 0)
        p_gain, p_kxi = ca.SX.sym("gain"), ca.SX.sym("kxi")
        p = ca.vertcat(p_eta0, p_prev, p_vc, ca.vec(p_ref), ca.vec(p_mov), ca.vec(p_sta), p_gain, p_kxi)
        # original-layout sizes (MidLevelNlp: eta, xr, omega, mu, xi; each column-major)
        o_eta, o_xr, o_om = 0, 3 * (n + 1), 3 * (n + 1) + 2 * n
        o_mu, o_xi = o_om + 2 * n, o_om + 4 * n
        self.nx_orig = o_xi + m_max * n
        stage_vars, orig_index = [], []  # per stage symbols, and the original index of each (-1: lifted)
        eta, lift, xr, om, mu, xi = [], [], [], [], [], []
        for k in range(n + 1):
            e, L = ca.SX.sym(f"eta{k}", 3), ca.SX.sym(f"L{k}", 3)
            eta.append(e)
            lift.append(L)
            v = [e, L]
            idx = [o_eta + 3 * k + i for i in range(3)] + [-1] * 3
            if k < n:
                u = ca.SX.sym(f"xr{k}", 2)
                xr.append(u)
                v.append(u)
                idx += [o_xr + 2 * k + i for i in range(2)]
            if k >= 1:
                w, m_ = ca.SX.sym(f"om{k}", 2), ca.SX.sym(f"mu{k}", 2)
                om.append(w)
                mu.append(m_)
                v += [w, m_]
                idx += [o_om + 2 * (k - 1) + i for i in range(2)] + [o_mu + 2 * (k - 1) + i for i in range(2)]
                if m_max:
                    s = ca.SX.sym(f"xi{k}", m_max)
                    xi.append(s)
                    v.append(s)
                    idx += [o_xi + m_max * (k - 1) + j for j in range(m_max)]
            stage_vars.append(ca.vertcat(*v))
            orig_index += idx
        x = ca.vertcat(*stage_vars)
        self.nx = x.shape[0]
        self.orig_index = np.array(orig_index)
        self._kept = self.orig_index >= 0
        self.nxs = [3 + 3] * (n + 1)
        self.nus = [stage_vars[k].shape[0] - 6 for k in range(n + 1)]

        def fdyn(e, u):  # eq. 17b
            vn, ve = terms.ground_velocity(e[2], u[0], p_vc[0], p_vc[1], xp=ca)
            return ca.vertcat(vn, ve, u[1])

        def sogc(psi, ur):
            return terms.sog_course(psi, ur, p_vc[0], p_vc[1], xp=ca)

        # original rows: eta0 (3), gaps (3n), Huber (4n), V_s (2n), statics (d n), movings (m n), dchi (n)
        r_gap, r_hub = 3, 3 + 3 * n
        r_vs = r_hub + 4 * n
        r_sta = r_vs + 2 * n
        r_mov = r_sta + d_max * n
        r_dchi = r_mov + m_max * n
        self.ng_orig = r_dchi + n
        g, lbg, ubg, eq, orig_row, ngs, gap_row = [], [], [], [], [], [], []
        hu = envelope.casadi_constraint()
        eps = cfg.ellipse_epsilon
        ia, ib = 1.0 / cfg.moving_semi_major_m, 1.0 / cfg.moving_semi_minor_m

        def add(expr, lo, hi, rows, gap=False):
            g.append(expr)
            k_ = expr.shape[0]
            gap_row.extend([gap] * k_)
            lbg.extend([lo] * k_)
            ubg.extend([hi] * k_)
            eq.extend([lo == hi] * k_)
            orig_row.extend(rows if rows is not None else [-1] * k_)

        cost = 0
        for k in range(n + 1):
            e, L = eta[k], lift[k]
            u_r = xr[k][0] if k < n else L[2]  # x_r held over the last step for node N_p
            sog, chi = sogc(e[2], u_r)
            if k < n:  # gap k: RK4 and the lift (both functions of stage k only)
                u = xr[k]
                k1 = fdyn(e, u)
                k2 = fdyn(e + h / 2 * k1, u)
                k3 = fdyn(e + h / 2 * k2, u)
                k4 = fdyn(e + h * k3, u)
                # fatrop's form x_k+1 - F(x_k, u_k): the original row with its sign flipped (bounds 0, 0)
                add(eta[k + 1] - (e + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)), 0.0, 0.0,
                    [r_gap + 3 * k + i for i in range(3)], gap=True)
                add(lift[k + 1] - ca.vertcat(sog, chi, u[0]), 0.0, 0.0, None, gap=True)
            start = len(lbg)
            if k == 0:
                add(e - p_eta0, 0.0, 0.0, [0, 1, 2])
                add(L - ca.vertcat(p_prev, 0.0), 0.0, 0.0, None)
            else:
                j = k - 1  # node k = step j + 1 of the original
                rho = e[0:2] - p_ref[:, j]
                add(om[j] + mu[j] - rho, 0.0, math.inf, [r_hub + 4 * j + i for i in range(2)])
                add(om[j] + mu[j] + rho, 0.0, math.inf, [r_hub + 4 * j + 2 + i for i in range(2)])
                cost += cfg.k_p * ca.sum1(cfg.sigma * om[j] + 0.5 * mu[j] * mu[j])  # eq. 20
                for d in range(d_max):
                    s = p_sta[:, d]
                    hk = terms.h_ellipse(e[0], e[1], s[0], s[1], s[2], s[3], s[4], s[5], eps, xp=ca)
                    add(s[6] * hk, -math.inf, 0.0, [r_sta + d * n + j])
                t = k * h
                for mm in range(m_max):
                    ob = p_mov[:, mm]
                    on, oe = ob[0] + ob[2] * t, ob[1] + ob[3] * t
                    hk = terms.h_ellipse(e[0], e[1], on, oe, ia, ib, ob[4], ob[5], eps, xp=ca)
                    add(ob[6] * hk - xi[j][mm], -math.inf, 0.0, [r_mov + mm * n + j])
                    dn, de = e[0] - on, e[1] - oe
                    xo, yo = ob[4] * dn + ob[5] * de, -ob[5] * dn + ob[4] * de
                    cost += ob[7] * cfg.k_ho * terms.v_head_on(xo, yo, cfg.alpha_x_ho, cfg.alpha_y_ho,
                                                               cfg.x0_ho_m, xp=ca)
                    cost += ob[8] * cfg.k_gw * terms.v_give_way(xo, yo, cfg.alpha_x_gw, cfg.alpha_y_gw,
                                                                cfg.y0_gw_m, xp=ca)
                if m_max:
                    cost += p_kxi * ca.sum1(xi[j])  # eq. 29
                add(chi - L[1], -math.inf, math.inf, [r_dchi + j])  # Rule-8 course step j
            if k < n:
                add(hu(xr[k])[0:2], -math.inf, 0.0, [r_vs + 2 * k + i for i in range(2)])
            if k >= 1 or cfg.penalise_initial_change:  # eq. 22, the change into node k
                cost += p_gain * (cfg.k_u_dot * terms.q_scaled((sog - L[0]) / h, cfg.a_u_dot, cfg.b_u_dot,
                                                               cfg.u_dot_max_mps2, xp=ca)
                                  + cfg.k_chi_dot * terms.q_scaled((chi - L[1]) / h, cfg.a_chi_dot, cfg.b_chi_dot,
                                                                   cfg.chi_dot_max_rps, xp=ca))
            ngs.append(len(lbg) - start)
        self.ngs = ngs
        g_all = ca.vertcat(*g)
        self.ng = g_all.shape[0]
        self.lbg0, self.ubg0 = np.array(lbg), np.array(ubg)
        self.orig_row = np.array(orig_row)
        self._row_kept = self.orig_row >= 0
        self._row_sign = np.where(np.array(gap_row), -1.0, 1.0)  # the gaps are the original rows negated
        # the lifted states, computed from an original-layout vector (for the guess)
        xo_sym = ca.SX.sym("xo", self.nx_orig)
        eta_o = ca.reshape(xo_sym[o_eta:o_xr], 3, n + 1)
        xr_o = ca.reshape(xo_sym[o_xr:o_om], 2, n)
        lifted = [ca.vertcat(p_prev, 0.0)]
        for k in range(n):
            sg, ch = sogc(eta_o[2, k], xr_o[0, k])
            lifted.append(ca.vertcat(sg, ch, xr_o[0, k]))
        self._lift = ca.Function("lift", [xo_sym, p], [ca.vertcat(*lifted)])
        opts = {"expand": True, "print_time": False, "record_time": True, "error_on_fail": False,
                "structure_detection": "manual", "N": n, "nx": self.nxs, "nu": self.nus, "ng": self.ngs,
                "equality": eq, "fatrop": {"print_level": 0, "max_iter": cfg.solver.max_iter, "tol": cfg.solver.tol,
                                           "mu_init": cfg.solver.mu_init}}
        opts["fatrop"].update(solver_opts or {})
        self.solver = ca.nlpsol("mid_level_fatrop", "fatrop", {"x": x, "p": p, "f": cost, "g": g_all}, opts)

    def solve(self, x0, p, lbx, ubx, lbg, ubg) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, bool, str, int]:
        """One fatrop solve on original-layout numbers; x, lam_x, lam_g back in the original layout.

        fatrop (casadi 3.8.2's interface) keeps the bound structure of its first solve: a later
        solve in which a bound turns infinite or finite, or a variable fixed or free, converged slowly
        to a slightly different point (measured, docs/mid-level.md). So every inequality bound is kept
        finite (+-BIG) and a fixed variable gets the width FIXED_WIDTH: the pattern is the same on
        every call (only these inactive bounds and the 1e-8 fixing width differ from the IPOPT problem).
        """
        lx, ux, lg, ug = self.bounds(lbx, ubx, lbg, ubg)
        lg, ug = np.maximum(lg, -BIG), np.minimum(ug, BIG)
        ux = np.where(np.isinf(ux) & np.isfinite(lx), BIG, ux)
        ux = np.where(ux == lx, lx + FIXED_WIDTH, ux)
        xs = np.clip(self.to_stage(x0, p), lx, ux)
        res = self.solver(x0=xs, p=p, lbx=lx, ubx=ux, lbg=lg, ubg=ug)
        st = self.solver.stats()
        ok = bool(st.get("success", False))
        code = st.get("return_status", "unknown")
        status = "Solve_Succeeded" if ok else f"fatrop_return_{code}"
        x = self.from_stage(np.asarray(res["x"]).ravel())
        lam_x = self.from_stage(np.asarray(res["lam_x"]).ravel())
        lam_s = np.asarray(res["lam_g"]).ravel()
        lam_g = np.zeros(self.ng_orig)
        lam_g[self.orig_row[self._row_kept]] = (self._row_sign * lam_s)[self._row_kept]
        return x, lam_x, lam_g, float(res["f"]), ok, status, int(st.get("iter_count", 0))

    def to_stage(self, x_orig: np.ndarray, p: np.ndarray) -> np.ndarray:
        """An original-layout vector in stage order, with the lifted states computed from it."""
        out = np.zeros(self.nx)
        out[self._kept] = x_orig[self.orig_index[self._kept]]
        lifted = np.asarray(self._lift(x_orig, p)).reshape(-1, 3)
        for k in range(self.n + 1):
            s = sum(self.nxs[i] + self.nus[i] for i in range(k))
            out[s + 3:s + 6] = lifted[k]
        return out

    def from_stage(self, x_stage: np.ndarray) -> np.ndarray:
        out = np.zeros(self.nx_orig)
        out[self.orig_index[self._kept]] = x_stage[self._kept]
        return out

    def bounds(self, lbx, ubx, lbg, ubg):
        """Original-layout bounds mapped to stage order (lifted states and rows keep their own)."""
        lx, ux = np.full(self.nx, -math.inf), np.full(self.nx, math.inf)
        lx[self._kept], ux[self._kept] = lbx[self.orig_index[self._kept]], ubx[self.orig_index[self._kept]]
        lg, ug = self.lbg0.copy(), self.ubg0.copy()
        lg[self._row_kept], ug[self._row_kept] = lbg[self.orig_row[self._row_kept]], ubg[self.orig_row[self._row_kept]]
        return lx, ux, lg, ug
