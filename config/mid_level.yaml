# Mid-level COLREGs-aware MPC (Papers C, G, I). Loaded into
# companion.planning.mid_level.MidLevelConfig; metres, seconds, radians unless the key says _deg.
# The state-machine rows of Paper I Table 2 (d_CPA / t_CPA / t_crit criteria) are in config/colregs.yaml.
mid_level:
  step_s: 10.0            # h (Table 2)
  n_steps: 36             # N_p (Table 2)
  period_s: 60.0          # re-plan every 60 s, six steps executed (Sec. 6.1)
  # Our addition (not Paper I): also re-plan at once when the 1 Hz interpreter gives a track GW or HO (a label
  # that asks own ship to manoeuvre; not OT, docs/results.md) which the last plan did not have, at least
  # replan_min_interval_s after the last run; otherwise the 60 s cadence is unchanged.
  #   new-track: only for a track the last plan did not know (detected since). Why: a vessel first seen just
  #     after a run waits up to 60 s for the mid level while the BC-MPC acts alone and late (Paper D with the
  #     full stack: 102 m, inside the paper's 225 m; with new-track 303 m).
  #   any: also a known track whose label changed. Not the default: it widens most passes but on F sim. 2 / 3
  #     the earlier, wider give-way ends in 43-47 deg port turns back to the route near the stand-on / extra
  #     vessel (scores 1.00 -> 0.00, one serious; docs/results.md).
  #   fixed: Paper I's cadence only.
  replan_on_label: new-track
  replan_min_interval_s: 10.0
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
  # Not in Paper I (our choice, issue 14): Rule 17(a)(i) as bounds. With only the gain K_SO on the control cost
  # (eqs. 27-28) the plan still traded speed and course for the route while standing on (Paper I 1: 35 % speed
  # change, Paper C: 43 %, the demo: a 16 deg port turn back to the route). While own ship stands on (SO, or OT
  # when overtaken) and has no give-way / head-on / emergency duty, the plan's surge speed and heading are fixed
  # to those she had when the duty began, up to the stand-on CPA; the route is rejoined after it. A hold that is
  # infeasible (a static obstacle ahead) is dropped for that run, and said so. false: K_SO only, as the paper.
  stand_on_hold: true
  # Not in Paper I (our choice, issue 12): when the last homotopy step (K_xi = inf) has no solution, i.e. no path
  # clear of every moving ellipse (two give-way vessels and an island in Paper I 1), the last step that solved
  # (K_xi = 100, the least slack it buys) is followed, reported as status "soft", instead of the previous plan,
  # which was made for the situation a minute before. false: keep the previous plan.
  soft_plan: true
  # Not in Paper I (our choice, issue 14): Rules 14(a) and 17(c) as bounds. Before a head-on vessel is passed
  # (her CPA + the 20 s HO exit window) and while standing on for a vessel on the port side (to her CPA), a plan
  # that turns more than no_port_tolerance_deg to port of the course own ship had as that began (the return to
  # the route, mostly) is solved once more with the course bounded; if that is infeasible the plan stands.
  # V_HO alone let the return to the route turn 15-43 deg to port in Paper I 1 (O4), I 2 (O3) and F sim. 3.
  # (solver.name fatrop: not applied.)
  no_port_turn: true
  no_port_tolerance_deg: 5.0
  # Not in Paper I (our choice, issue 14): the plan's speed through the water u_r at most max_speed_factor x the
  # fastest the nominal trajectory needs over the horizon (its ground speed less the current), as the BC-MPC caps
  # its speed reference (config/bcmpc.yaml), so the BC-MPC can follow the plan. With only V_s (eq. 33) a plan in
  # Paper I 1 dashed ahead of a give-way vessel at 17.5 m/s on a 10 m/s route; the BC-MPC held 9.7 m/s and
  # crossed 287 m ahead of her. 0 = V_s only.
  max_speed_factor: 1.25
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
