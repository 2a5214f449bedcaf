"""Configuration of the mid-level MPC (Paper I Table 2, Paper G Table II, Paper C Table I).

Every paper parameter is an entry whose default is the paper's value; where a paper is
silent the doc string says "our choice". The state-machine rows of Paper I Table 2
(d_CPA / t_CPA / t_crit entry and exit criteria) are the COLREGs interpreter's and live
in config/colregs.yaml (companion.colregs.config.ColregsConfig), not here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from companion.config import CONFIG_DIR, load, param

INF = math.inf


@dataclass(frozen=True)
class SolverOptions:
    """IPOPT/CasADi options (measured in bench/mid_level.md)."""

    name: str = param("ipopt", choices=("ipopt", "fatrop"),
                      doc="NLP solver: IPOPT (MUMPS), or fatrop on the same problem in per-stage order "
                          "(stagewise.py; no iteration cap per step, no warm-start multipliers, no codegen)")
    linear_solver: str = param("mumps", choices=("mumps", "spral"), doc="IPOPT linear solver (casadi ships both)")
    expand: bool = param(True, doc="expand the MX graph to SX once at build (measured faster)")
    warm_start: bool = param(False, doc="IPOPT warm_start_init_point with the previous multipliers (measured slower)")
    mu_init: float = param(1e-2, min=1e-9, max=10.0, doc="IPOPT mu_init (measured: 1e-2 saves ~20% iterations)")
    nlp_scaling: str = param("none", choices=("none", "gradient-based"),
                             doc="IPOPT nlp_scaling_method (measured: none is faster here)")
    hessian: str = param("exact", choices=("exact", "limited-memory"), doc="IPOPT hessian_approximation")
    max_iter: int = param(300, min=1, doc="IPOPT iteration limit of the last homotopy step and the Rule-8 re-solves")
    max_iter_step: int = param(300, min=1, doc="iteration cap of each homotopy step before the last: its iterate, "
                               "converged or not, warm-starts the next step (measured: a cap of 40 makes the last step fail more)")
    tol: float = param(1e-6, min=1e-12, max=1.0, doc="IPOPT tol")
    acceptable_tol: float = param(1e-3, min=1e-12, max=1.0, doc="IPOPT acceptable_tol")
    timeout_s: float = param(2.0, min=1e-4, max=60.0,
                             doc="budget per call (all homotopy steps); a call over it is a reported timeout "
                                 "(our choice; Paper I max was 2.1 s)")
    accept_acceptable: bool = param(True, doc="accept IPOPT 'Solved_To_Acceptable_Level' as a solution")
    codegen: bool = param(False, doc="generate the NLP's C code, compile it with the system cc and load it "
                          "(cached on disk; measured: no faster here, see docs/mid-level.md)")
    codegen_flags: str = param("-O1", doc="C compiler flags of the generated NLP")
    codegen_dir: str = param("", doc="cache folder of the compiled NLPs (empty: $XDG_CACHE_HOME/companion/mid_level)")
    codegen_timeout_s: float = param(900.0, min=1.0, doc="compile time limit; over it the interpreted NLP is used")


@dataclass(frozen=True)
class MidLevelConfig:
    # --- discretisation and scheduling (Paper I Sec. 4.4, 6.1)
    step_s: float = param(10.0, min=0.5, max=120.0, doc="h, step size (Table 2)")
    n_steps: int = param(36, min=2, max=200, doc="N_p, prediction steps (Table 2)")
    period_s: float = param(60.0, min=1.0, max=3600.0,
                            doc="run every period; six 10 s steps executed (Paper I Sec. 6.1)")
    replan_on_label: str = param(
        "new-track", choices=("fixed", "new-track", "any"),
        doc="also run at once when the interpreter gives a track GW or HO which the last run did not plan with: "
            "new-track = only a track the last run did not know (detected since), any = also a known track whose "
            "label changed; fixed = Paper I's fixed cadence (our addition, docs/results.md)")
    replan_min_interval_s: float = param(10.0, min=0.0, max=3600.0,
                                         doc="a label-triggered run comes at least this long after the last run")
    # --- objective (eqs. 19-22, 24, 26-29)
    k_p: float = param(0.02, min=0.0, doc="K_p, position error scaling (Table 2)")
    sigma: float = param(1.0, min=1e-6, doc="Huber threshold sigma (Table 2)")
    k_u_dot: float = param(0.3, min=0.0, doc="K_U-dot, SOG-derivative penalty scaling (Table 2)")
    k_chi_dot: float = param(2.5, min=0.0, doc="K_chi-dot, course-derivative penalty scaling (Table 2)")
    a_u_dot: float = param(8.0, min=0.0, doc="a_U of q (Paper G Table II; not in Paper I)")
    b_u_dot: float = param(2.5e-4, min=1e-12, doc="b_U of q (Paper G Table II)")
    a_chi_dot: float = param(112.0, min=0.0, doc="a_chi of q (Paper G Table II)")
    b_chi_dot: float = param(1.875e-4, min=1e-12, doc="b_chi of q (Paper G Table II)")
    u_dot_max_mps2: float = param(1.0, min=1e-6,
                                  doc="U-dot_max scaling q_U to [0, 100] (eq. 26a; not printed, our choice)")
    chi_dot_max_rps: float = param(0.25, min=1e-6, doc="chi-dot_max scaling q_chi (eq. 26b; Paper C r_max)")
    penalise_initial_change: bool = param(
        True, doc="also penalise the jump from the measured SOG/course to the first planned one (our choice)")
    k_ho: float = param(40.0, min=0.0, doc="K_HO (Table 2)")
    alpha_x_ho: float = param(1 / 500, min=0.0, doc="alpha_x,HO, 1/m (Table 2)")
    alpha_y_ho: float = param(1 / 400, min=0.0, doc="alpha_y,HO, 1/m (Table 2)")
    x0_ho_m: float = param(1000.0, min=0.0, doc="x_0,HO (Table 2)")
    k_gw: float = param(40.0, min=0.0, doc="K_GW (Table 2)")
    alpha_x_gw: float = param(1 / 400, min=0.0, doc="alpha_x,GW, 1/m (Table 2)")
    alpha_y_gw: float = param(1 / 500, min=0.0, doc="alpha_y,GW, 1/m (Table 2)")
    y0_gw_m: float = param(-500.0, max=0.0, doc="y_0,GW (Table 2)")
    k_so: float = param(3.0, min=0.0, doc="K_SO (Table 2)")
    k_em: float = param(3.0, min=0.0, doc="K_EM (Table 2)")
    max_speed_factor: float = param(1.25, min=0.0, doc="the plan's speed through the water at most this x the "
                                    "fastest the nominal trajectory needs over the horizon: the BC-MPC's speed cap "
                                    "(bcmpc max_speed_factor), so the plan is one it can follow (our choice; 0 = only "
                                    "V_s, eq. 33, as the paper)")
    soft_plan: bool = param(True, doc="K_xi = inf infeasible (no path clear of every moving ellipse): follow the "
                            "last homotopy step's plan with slack (status soft) instead of the previous plan (our "
                            "choice; false: Paper I's keep-the-previous-plan)")
    no_port_turn: bool = param(True, doc="Rules 14(a) / 17(c) as bounds (our choice): before a head-on vessel is "
                               "passed (her CPA + the HO exit window) and while standing on for a vessel on the port "
                               "side, a plan turning to port of the course of that start is solved again with the "
                               "course bounded; kept when that is infeasible; false: V_HO alone (the paper)")
    no_port_tolerance_deg: float = param(5.0, min=0.0, max=90.0, doc="port change allowed from that course (the "
                                         "scorer's deadband)")
    stand_on_hold: bool = param(True, doc="Rule 17(a)(i) as bounds (our choice): while own ship stands on and has no "
                                "duty to manoeuvre, the plan keeps the course and speed she had when the duty began "
                                "until the stand-on CPA; false: only the control-cost gain K_SO (Paper I eq. 27)")
    k_xi: tuple[float, ...] = param((0.1, 1.0, 10.0, 100.0),
                                    doc="finite homotopy slack costs K_xi (Table 2)")
    k_xi_final_infinite: bool = param(True, doc="last homotopy step with K_xi = inf, i.e. no slack (Table 2)")
    homotopy_exit_xi: float = param(1e-6, min=0.0,
                                    doc="a homotopy step whose slacks are all at most this goes straight to the last "
                                    "step: with xi = 0 optimal for K_xi, it stays optimal for every larger K_xi "
                                    "(eq. 29 is linear in xi >= 0), so the steps between change nothing; 0: off")
    warm_homotopy: bool = param(True, doc="only the last homotopy step when the previous plan, shifted, is clear of "
                                "every moving ellipse and no obstacle's role changed (our choice: Paper I runs all "
                                "steps every time; the slack is there for a changed situation, Sec. 4.5)")
    homotopy_clear_h: float = param(1e-6, min=0.0, max=0.1,
                                    doc="a guess counts as clear of an ellipse (warm_homotopy) when h of eq. 4 is at "
                                    "most this at every node (our choice: a plan touching an ellipse is up to ~1e-8 "
                                    "inside it, IPOPT relaxes its bounds; 0: strictly outside)")
    guess_tail_from_step: int = param(0, min=0, max=1000,
                                      doc="the shifted previous plan whose first node inside an ellipse is at or "
                                      "after this one has its tail turned clear (guess.turned_tail; our choice), so "
                                      "warm_homotopy solves one step; 0: off (measured: fewer iterations, other pass sides; 14 tried)")
    # --- obstacles (eqs. 4, 30-32)
    moving_semi_major_m: float = param(600.0, min=1.0, doc="x_a, moving-obstacle ellipse (Table 2)")
    moving_semi_minor_m: float = param(225.0, min=1.0, doc="y_a, moving-obstacle ellipse (Table 2)")
    static_margin_m: float = param(150.0, min=0.0, doc="static obstacle safety margin (Paper I Sec. 6.1)")
    ellipse_epsilon: float = param(1e-6, min=0.0, doc="epsilon of eq. 4 (not printed)")
    inside_shrink: float = param(1.05, min=0.0, max=2.0,
                                 doc="own ship inside the ellipse of a constraint-only obstacle (SF, OT): plan with "
                                     "it shrunk to her normalised radius / this (0: Paper I, no plan)")
    max_moving: int = param(10, min=0, max=50, doc="moving-obstacle slots of the largest NLP")
    slot_buckets: tuple[int, ...] = param((2, 5, 10), doc="NLP sizes (moving slots), each built once on first "
                                          "use; a call uses the smallest that holds its obstacles")
    max_static: int = param(8, min=0, max=50, doc="static-obstacle slots of the largest NLP")
    static_buckets: tuple[int, ...] = param((2,), doc="smaller NLP sizes (static slots) like slot_buckets "
                                            "(measured: 6 empty static slots cost ~17% CPU per iteration)")
    # --- Rule 8 (readily apparent course change)
    min_course_change_deg: float = param(30.0, min=0.0, max=180.0,
                                         doc="a planned course change is none or at least this (0 = off)")
    no_change_deg: float = param(3.0, min=0.0, max=30.0,
                                 doc="net course changes below this count as none (our choice)")
    rule8_margin_deg: float = param(2.0, min=0.0, max=30.0,
                                    doc="a change pushed up to the minimum is pushed to minimum + this (our choice: "
                                        "the held steps after it may creep back 0.05 deg each)")
    rule8_restore_deg: float = param(5.0, min=0.0, max=30.0,
                                     doc="a start off the previous plan's held course by less than this is the "
                                         "short-term layer's tracking error: the first step returns to that course "
                                         "(0 = off; our choice)")
    rule8_window_steps: int = param(11, min=0, max=1000,
                                    doc="Rule 8 decided and checked on the plan's first this many steps, the rest "
                                        "left to the q penalties and the next plans (0 = the whole plan)")
    # --- relative trajectory tracking (Paper G eqs. 12-15)
    reference: str = param("trajectory", choices=("trajectory", "path"),
                           doc="trajectory: t_b by line search (eqs. 12-13); path: theta map (eqs. 14-15)")
    solver: SolverOptions = param(default_factory=SolverOptions)

    def __post_init__(self):
        if any(k <= 0 for k in self.k_xi) or not (self.k_xi or self.k_xi_final_infinite):
            raise ValueError("k_xi must be positive values (and at least one homotopy step)")
        if list(self.k_xi) != sorted(self.k_xi):
            raise ValueError("k_xi must increase (homotopy towards no slack)")
        if 0.0 < self.inside_shrink < 1.0:
            raise ValueError("inside_shrink must be 0 (off) or >= 1 (own ship that much outside the shrunk ellipse)")

    @property
    def homotopy(self) -> tuple[float, ...]:
        """The K_xi sequence, inf for the step without slack."""
        return tuple(self.k_xi) + ((INF,) if self.k_xi_final_infinite else ())

    @property
    def horizon_s(self) -> float:
        return self.step_s * self.n_steps


def load_mid_level_config(path: str | Path | None = None) -> MidLevelConfig:
    """config/mid_level.yaml (section ``mid_level``)."""
    return load(path or CONFIG_DIR / "mid_level.yaml", MidLevelConfig, section="mid_level")
