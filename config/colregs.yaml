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
  # Below this relative speed there is no approach (t_CPA = inf). 0.01 (before) let own ship's
  # course/speed-control noise make one: a vessel keeping station 340 m on the starboard bow at equal course
  # and speed (rule-emergency-sudden-turn) has a relative speed of 0.07 m/s median, 0.14 m/s max (about 1.6 deg
  # of course at 5 m/s), and eq. 9 gave t_CPA 69 s, an OT label at 5 s. 0.25 m/s = min_target_speed_mps:
  # within the 270 s entry window it closes less than 68 m (issue 14).
  min_relative_speed_mps: 0.25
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
  # Not in the paper (our choice, issue 14): Rule 13(d), the overtaking vessel keeps out of the way "until she
  # is finally past and clear", and no later alteration of the bearing relieves her of it. The paper's exit
  # criterion left OT 60 m ahead of the overtaken vessel (t_CPA < -20 s), or while trailing her at equal speed
  # (t_CPA -> inf). OT with own ship overtaking is kept while the range is below ot_clear_range_m: 600 m =
  # x_a, the semi-major axis of the mid level's moving-obstacle ellipse (Paper I Table 2), the region ahead
  # of her the mid level keeps clear of. 0 = the paper's exit criterion alone.
  ot_clear_range_m: 600.0
  # Per-state thresholds (Paper I allows them; it uses the same for all): e.g.
  #   per_state:
  #     OT: {d_cpa_enter_m: 500.0}
  per_state: {}

# Rule 17 for the short-term layer (companion/planning/stand_on.py; not in the papers: Paper I gives the
# BC-MPC "the second part of Rule 17" with no stand-on logic, so with its 80 s horizon it manoeuvres ~100 s
# before the CPA). While own ship stands on for a vessel (SO, or OT when she overtakes us) the short-term layer
# plans without her, as the mid level does (Rule 17(a)(i): keep course and speed), until the first of:
stand_on:
  enabled: true
  # Rule 17(a)(ii), "apparent that she is not taking appropriate action": Rule 16 asks her for early and
  # substantial action; the protocol score (config/scoring.yaml) rates a give-way action at 60 s / 600 m
  # before the CPA fully late (t_late_s, r_late_m), so by 60 s one that has not acted is not acting. The
  # range bound is 2 x d_crit (225 m, the mid level's critical distance, Paper I eq. 11): closer than that
  # the mid level cannot plan around her, and slow-closing (overtaking) vessels reach it long before t_CPA 60 s.
  apparent_t_cpa_s: 60.0
  apparent_range_m: 450.0
  # Rule 17(b), "collision cannot be avoided by the action of the give-way vessel alone": own ship, keeping
  # her course and speed, is predicted inside the give-way vessel's BC-MPC safety region D1 (Paper F eq. 33:
  # 150 m ahead of her, 75 m astern/port, 175 m starboard) within the BC-MPC's first step T_1 = 20 s (Paper H
  # Table 2). Paper I scenario 2: "the BC-MPC algorithm maneuvers ... when the obstacle gets so close that
  # the safety margins of the BC-MPC algorithm is violated". A backstop for geometries (a noisy or turning
  # track) where t_CPA and range do not tell.
  must_act_s: 20.0
  sample_s: 1.0
