# Dynamic window short-term COLAV (Paper D Table 3). Loaded into
# companion.planning.dynamic_window.DwConfig.
dynamic_window:
  horizon_s: 30.0  # T_p planning horizon
  act_time_s: 0.7  # T_act actuator ramp time
  acc_time_s: 1.0  # T_acc acceleration time (= the period)
  alpha: 1.0  # yawrate weight
  beta: 4.0  # distance weight
  gamma: 1.0  # velocity weight
  kappa: 0.5  # eq. 20 mix (paper silent)
  collision_radius_m: 225.0  # collision region (Paper D)
  safety_radius_m: 350.0  # safety region (Paper D)
  n_speed: 7  # speed-acceleration samples of A_d (paper silent)
  n_yaw: 21  # yaw-acceleration samples of A_d (paper silent)
  sample_time_s: 0.5  # prediction time step
  period_s: 1.0  # DW iteration period (Paper D: every second)
  lookahead_m: 500.0  # LOS lookahead (as the BC-MPC)
  course_gain: 0.2  # k_chi: r'_d = k_chi (chi_LOS - chi) (Paper A k_psi)
