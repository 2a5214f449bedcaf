# Identification of the 2DOF vessel model (Paper B Sec. 3, Appendix A): `companion identify`.
# Loaded into companion.identification.pipeline.IdentificationConfig. Paper values are the
# dataclass defaults; entries below that differ say why.
name: sitl-boat
experiment:
  throttle_step: 0.1            # Paper B Sec. 3.2
  rudder_step: 0.1              # Paper B Sec. 3.2 ("interchanging tau_m and tau_delta")
  throttle_staircase_rudders: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]   # positive rudder only (symmetry)
  rudder_staircase_throttles: [0.2, 0.4, 0.6, 0.8, 1.0]
  throttle_max: 1.0
  sample_period_s: 0.1          # 10 Hz telemetry
  max_dwell_s: 420.0
  rest_dwell_s: 30.0
  area_radius_m: 2500.0
  straight_clearance_m: 1500.0
  max_speed_mps: 25.0
  reposition_throttle: 0.4
  max_retries: 2
  criteria:
    window_s: 10.0
    tol_u_mps: 0.05
    tol_u_rel: 0.01
    tol_r_rps: 0.002
    r_turn_min_rps: 0.02
    full_turns: 1.0             # Paper B: "at least one full turn"
    straight_average_s: 20.0
    max_gap_s: 0.5
    min_speed_mps: 0.75         # Paper B Fig. 11: U < 0.75 m/s not in the operating space
extraction:
  # Paper B cuts tau_m > 0.6 because the Telemetron's motor response saturated there. The SITL
  # boat's valve map flattens only mildly (0.6 -> 11.9 m/s, 1.0 -> 17.6 m/s) and its steady
  # states stay distinct, so the whole throttle range is kept and the model covers 0-17.6 m/s.
  throttle_cut: 1.0
  weight_turn: 1.0
  weight_straight: 0.5
  weight_low_speed: 0.1
  low_speed_mps: 4.5          # SITL boat: below ~Fn 0.5 the rudder barely turns it; sigma_r is steep there
fitting:
  lambdas: [1.0e-7, 1.0e-1, 25]
  hyper_l1_rel: 1.0e-3
validation:
  duration_s: 1200.0
  dwell_s: [15.0, 60.0]
  throttle: [0.15, 0.9]
  rudder: [-1.0, 1.0]
  seed: 7
  holdout_every: 4                                 # --from-log / --mavlink: every 4th step of each staircase held out
sitl:
  seed: 1
  validation_seed: 2
  boat: {}                                        # calm water, no current (Paper B's December runs)
  validation_boat: {environment: {sea_state: slight}}   # held-out run in a slight sea (Paper B Sec. 5)
characterisation:
  # the stated tolerance of the steady-state check against sitl.characterize.steady_state
  tol_u_mps: 0.3
  tol_u_rel: 0.03
  tol_r_rps: 0.015
