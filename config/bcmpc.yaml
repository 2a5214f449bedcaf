# BC-MPC short-term COLAV (Paper F, H Table 2, Paper I Sec. 5). Loaded into
# companion.planning.bcmpc.BcmpcConfig; angles in radians, times in s, distances in m.
bcmpc:
  step_times_s: [20.0, 30.0, 30.0]  # T: step time per level (Paper H)
  n_speed: [5, 1, 1]  # N_U per level
  n_course: [5, 3, 3]  # N_chi per level
  ramp_time_s: 1.0  # T_ramp
  speed_maneuver_s: 5.0  # T_U
  course_maneuver_s: 5.0  # T_chi
  speed_error_tc_s: 5.0  # T_U~ error-model time constant (Paper F)
  course_error_tc_s: 5.0  # T_chi~ error-model time constant (Paper F)
  lookahead_m: 500.0  # LOS lookahead Delta (Paper F)
  along_track_gain: 0.005  # gamma_s, 1/s (Paper F)
  los_max_speed_mps: 17.5  # U_max,LOS in eq. 23
  los_epsilon: 0.05  # epsilon in eq. 23
  los_speed_course: "vessel"  # course in eq. 23's cos: vessel = Paper F (the speed cap max_speed_factor bounds the catch-up), los = chi_d,LOS
  guidance_sample: "separate"  # separate: Paper I zero fix + extra sample; replace: Papers F/H
  restrict_window: true  # shrink the acceleration window to feasible steady states first
  w_align: 1.5  # w_al (Paper H)
  w_position: 1.0  # w_p, fixed to 1 (Paper F)
  w_course: 100.0  # w_chi, per rad (Paper F)
  align_course: "los_when_clear"  # course reference of the course term (eq. 28): path = chi_d(t) (Paper F), los = eq. 21 at the predicted position, los_when_clear = los while nothing is to be avoided
  w_avoid_moving: 6000.0  # w_av,m
  w_avoid_static: 30.0  # w_av,s
  w_tran_speed: 2100.0  # w_t,U
  w_tran_course: 1050.0  # w_t,chi
  a_m: [50.0, 150.0, 250.0]  # collision/safety/margin major axes
  b_m: [25.0, 75.0, 125.0]  # minor axes
  d_colregs_m: 100.0  # COLREGs starboard expansion
  gamma_1: 0.1  # obstacle cost gradient parameter
  sample_time_s: 1.0  # time step of the discretised objective
  period_s: 5.0  # iteration period (0.2 Hz in the papers)
  max_speed_factor: 1.25  # speed reference at most this x the desired trajectory's speed, unless only faster candidates stay out of collision
  rule17_port_tolerance_rad: 0.03  # Rule 17(c): port change of the desired course allowed while standing on (the course overshoots a step by ~5 deg, the score's deadband)
  rule14_port_tolerance_rad: 0.03  # Rule 14(a): port change of the desired course allowed from the course held as a head-on began, until that vessel is passed (her CPA + the 20 s HO exit window)

# Which short-term layer the companion and the scenario runner use (bcmpc | dw).
short_term:
  layer: "bcmpc"
