# COLREGs interpreter (Paper I Sec. 4.2). Defaults are the paper's values (Table 2, Fig. 5).
# Degrees, metres, seconds.
colregs:
  # Entry criterion, eq. 12: d_CPA < d_cpa_enter_m and t_CPA in t_cpa_enter_s.
  d_cpa_enter_m: 900.0
  t_cpa_enter_s: [0.0, 270.0]
  # Exit criterion, eq. 13: d_CPA >= d_cpa_exit_m or t_CPA outside t_cpa_exit_s.
  d_cpa_exit_m: 2000.0
  t_cpa_exit_s: [-20.0, 290.0]
  # Emergency: enter when t_crit < 20 s and t_CPA > 0; exit when t_crit >= 25 s or t_CPA <= 0.
  t_crit_em_enter_s: 20.0
  t_crit_em_exit_s: 25.0
  # Critical distance of eq. 11. Not given in the paper; our choice: the mid-level moving-obstacle
  # ellipse semi-minor axis y_a = 225 m of Table 2 (closer than that the mid-level cannot plan around).
  d_crit_m: 225.0
  # Fig. 5 angles (after Tam & Bucknall 2010), the boundaries of Rules 13-15 (docs/colregs.md):
  # theta_1: head-on when the courses are reciprocal within it (Rule 14; 6.0 = the court reading);
  # theta_2: head-on needs each vessel forward of the other's beam;
  # theta_3: overtaking when more than this off the overtaken vessel's bow (Rule 13: 22.5 abaft her beam).
  theta_1_deg: 22.5
  theta_2_deg: 90.0
  theta_3_deg: 112.5
  # Eq. 9 epsilon, and the degenerate-case thresholds (our choices, see docs/colregs.md).
  cpa_epsilon_m2ps2: 1.0e-6
  min_relative_speed_mps: 0.01
  min_target_speed_mps: 0.25
  # Not in the paper (our choice, issue 14): Rule 14(c) doubt. A radar track's course is noisy at first; the
  # head-on course test |alpha| >= 180 - theta_1 is widened by course_doubt_sigmas standard deviations of the
  # track's course (from its velocity covariance), at most course_doubt_max_deg, so a near-reciprocal vessel
  # whose course is not yet known is assumed head-on. Tracks without covariance (truth, AIS without one) get
  # no widening. 0.0 = the paper's crisp test.
  course_doubt_sigmas: 2.0
  course_doubt_max_deg: 45.0
  # Not in the paper (our choice): the exit criterion must hold over this long before a state is left,
  # so one noisy track estimate does not end a situation. With radar-like course noise (+-20 deg) the
  # paper's machine (0.0) chatters in crossings, because the t_CPA exit margin is only 20 s (270 -> 290 s);
  # 10 s removes it (docs/colregs.md). Set 0.0 for the paper's machine exactly.
  exit_confirm_s: 10.0
  # false only to measure chattering (exit = not entry, immediately).
  hysteresis: true
  # Per-state thresholds (Paper I allows them; it uses the same for all): e.g.
  #   per_state:
  #     OT: {d_cpa_enter_m: 500.0}
  per_state: {}
