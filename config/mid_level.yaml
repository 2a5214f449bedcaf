# Mid-level COLREGs-aware MPC (Papers C, G, I). Loaded into
# companion.planning.mid_level.MidLevelConfig; metres, seconds, radians unless the key says _deg.
# The state-machine rows of Paper I Table 2 (d_CPA / t_CPA / t_crit criteria) are in config/colregs.yaml.
mid_level:
  step_s: 10.0            # h (Table 2)
  n_steps: 36             # N_p (Table 2)
  period_s: 60.0          # re-plan every 60 s, six steps executed (Sec. 6.1)
  k_p: 0.02               # K_p (Table 2)
  sigma: 1.0              # Huber threshold (Table 2)
  k_u_dot: 0.3            # K_U-dot (Table 2)
  k_chi_dot: 2.5          # K_chi-dot (Table 2)
  a_u_dot: 8.0            # q(.; a, b) shape, Paper G Table II (not in Paper I)
  b_u_dot: 2.5e-4
  a_chi_dot: 112.0
  b_chi_dot: 1.875e-4
  u_dot_max_mps2: 1.0     # scaling of q_U (eq. 26a): not printed, our choice
  chi_dot_max_rps: 0.25   # scaling of q_chi (eq. 26b): Paper C's r_max
  penalise_initial_change: true
  k_ho: 40.0              # K_HO (Table 2)
  alpha_x_ho: 0.002       # 1/500 (Table 2)
  alpha_y_ho: 0.0025      # 1/400
  x0_ho_m: 1000.0
  k_gw: 40.0              # K_GW (Table 2)
  alpha_x_gw: 0.0025      # 1/400
  alpha_y_gw: 0.002       # 1/500
  y0_gw_m: -500.0
  k_so: 3.0               # K_SO (Table 2)
  k_em: 3.0               # K_EM (Table 2)
  k_xi: [0.1, 1.0, 10.0, 100.0]   # homotopy (Table 2) ...
  k_xi_final_infinite: true       # ... then K_xi = inf (no slack)
  homotopy_exit_xi: 1.0e-6        # a step that needed no slack goes straight to the last step (exact; 0 = off)
  warm_homotopy: true             # only the last step when the shifted previous plan is clear and no role changed
  homotopy_clear_h: 1.0e-6        # "clear" for warm_homotopy: h of eq. 4 at most this (a touching plan is ~1e-8 in)
  guess_tail_from_step: 0         # >0: a shifted plan first inside an ellipse at/after this node gets its tail turned clear (measured at 14: other pass sides; off)
  moving_semi_major_m: 600.0   # x_a (Table 2)
  moving_semi_minor_m: 225.0   # y_a (Table 2)
  static_margin_m: 150.0       # Sec. 6.1
  ellipse_epsilon: 1.0e-6
  # Not in Paper I (our choice): own ship starting inside the ellipse of an obstacle with a constraint only (SF,
  # OT, a constrained SO: no potential) makes the NLP infeasible, and Paper I keeps the previous plan; an
  # overtaking that begins within x_a = 600 m astern of the slower vessel then never gets a mid-level plan
  # (rule-13-overtaking: 500 m). Instead that obstacle's ellipse is shrunk uniformly so that own ship lies
  # 5 % outside it (normalised radius / 1.05); the scale never shrinks again unless own ship is inside it,
  # grows back (up to 1) as she moves out, so the plan cannot come closer than she already is.
  # 0 = Paper I (infeasible start, previous plan).
  inside_shrink: 1.05
  max_moving: 10
  slot_buckets: [2, 5, 10]
  max_static: 8
  static_buckets: [2]          # NLP sizes with fewer static slots (an empty slot still costs work)
  min_course_change_deg: 30.0  # Rule 8: planned course changes none or >= this
  no_change_deg: 3.0
  rule8_margin_deg: 2.0  # a change pushed up to the minimum goes to minimum + this
  rule8_restore_deg: 5.0  # a start this close to the held course returns to it (tracking error, not a turn)
  rule8_window_steps: 11  # Rule 8 decided and checked on the first 11 steps (60 s executed + the BC-MPC lookahead)
  reference: trajectory        # trajectory (Paper G eqs. 12-13) | path (eqs. 14-15)
  solver:
    name: ipopt  # ipopt | fatrop (docs/mid-level.md, Solve time)
    linear_solver: mumps
    expand: true
    warm_start: false       # measured: warm-start multipliers cost iterations in the last homotopy step
    mu_init: 0.01
    nlp_scaling: none
    hessian: exact
    max_iter: 300           # the last homotopy step and the Rule-8 re-solves
    max_iter_step: 300      # each earlier homotopy step (measured: a cap of 40 makes the last step fail more)
    tol: 1.0e-6
    acceptable_tol: 1.0e-3
    timeout_s: 2.0
    accept_acceptable: true
    codegen: false          # compiled NLP (generated C + cc, cached): measured no faster, 30-70 s CPU to build a bucket
    codegen_flags: "-O1"
    codegen_dir: ""         # empty: $XDG_CACHE_HOME/companion/mid_level (default ~/.cache/...)
    codegen_timeout_s: 900.0
