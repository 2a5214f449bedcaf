# Test fixture: the agile SITL hull (config/sitl_boats/agile.yaml) as `companion identify --mavlink` fitted it
# (quick grid, docs/identification.md "The agile boat's square"), with the hull's actuator rates written in
# (rudder 0.6667 /s, throttle 1.6667 /s: the file `identify --rudder-rate --throttle-rate` gives).
vessel:
  name: sitl-boat
  sigma_u:
    beta:
    - 0.4112125033610569
    - 0.1588318769330616
    - 0.0
    - -0.019530214974282447
    - 0.0
    - 0.08482039232270372
    - 0.014226448989011497
    - -0.0
    - 0.0065982775174961185
    - -0.0
    - -0.0
    - 0.0
    - 0.008626390274628226
    - 0.0
    - 0.006742410168330786
    norm:
      mean:
      - 7.654765729452809
      - 0.0
      scale:
      - 3.55799767143459
      - 1.7232382229225447
    tanh_a: 0.0
    tanh_b: 0.0
  sigma_r:
    beta:
    - 0.0
    - 0.0
    - 0.4874356741691726
    - 0.0
    - -0.1284774787420101
    - -0.0
    - -0.0
    - 0.147902566482916
    - 0.0
    - 0.02401119186941598
    - 0.0
    - -0.0511935377086875
    - -0.0
    - -1.90708024148605e-05
    - 0.0
    norm:
      mean:
      - 7.654765729452809
      - 0.0
      scale:
      - 3.55799767143459
      - 1.7232382229225447
    tanh_a: 0.0
    tanh_b: 0.0
  m_u:
    beta:
    - 0.600902932031057
    - -0.2306939944414125
    - 0.0
    - -0.16680699751792763
    - 0.0
    - 0.0023647888853323682
    - -0.03506770721146139
    - 0.0
    - 0.01793480178920461
    - 0.0
    - 0.04663620945777807
    - -0.0
    - 0.012185410919378633
    - 0.0
    - 0.011422877186831888
    - 0.5351491709804547
    norm:
      mean:
      - 9.034075664640886
      - 0.0
      scale:
      - 4.225345403936907
      - 1.704952776078097
    tanh_a: 1.0
    tanh_b: 1.0
  m_r:
    beta:
    - 1.850076738154957
    - -0.5834786643946192
    - 0.0
    - 0.0
    - 0.0
    - -0.18423182587530243
    - -0.21406421059012254
    - -0.0
    - -0.0
    - -0.0
    - 0.13444967696083948
    - -0.0
    - 0.16080680618103696
    - -0.0
    - -0.0
    - -0.0
    norm:
      mean:
      - 7.100484569469907
      - 0.0
      scale:
      - 2.7672157284934844
      - 1.54696528400318
    tanh_a: 0.5
    tanh_b: 1.0
  domain:
    u_min_mps: 1.9467274221124486
    u_max_mps: 17.50458426288485
    r_max_rps: 3.2753927531065763
    r_envelope_poly:
    - -0.0003866465742961032
    - 0.016856322582186178
    - -0.2883790174021419
    - 2.1043484301164512
    - -2.65918804337649
    u_min_of_r_poly:
    - 0.008278735610086295
    - 0.0
    - 0.3774372819788737
    - 0.0
    - 3.180304968616883
    u_max_of_r_poly:
    - -0.015572882015550063
    - 0.0
    - -0.24724707987234068
    - 0.0
    - 11.98853363662036
  actuators:
    throttle_rate_per_s: 1.6667
    rudder_rate_per_s: 0.6667
  min_inertia: 0.001
  source:
    method: companion identify (Paper B Sec. 3, Appendix A)
    plant: MAVLink vessel at tcp:127.0.0.1:33261 (companion.link direct output, RC override)
    config: /work/wt/agile/config/identification.yaml
identification:
  experiment:
    throttle_step: 0.1
    rudder_step: 0.1
    throttle_staircase_rudders:
    - 0.0
    - 0.5
    - 1.0
    rudder_staircase_throttles:
    - 0.3
    - 0.6
    throttle_max: 1.0
    sample_period_s: 0.1
    max_dwell_s: 420.0
    rest_dwell_s: 30.0
    area_radius_m: 2500.0
    straight_clearance_m: 1500.0
    max_speed_mps: 25.0
    reposition_throttle: 0.4
    reposition_gain: 0.5
    reposition_rate_gain: 1.0
    max_retries: 2
    telemetry_timeout_s: 5.0
    criteria:
      window_s: 10.0
      tol_u_mps: 0.05
      tol_u_rel: 0.01
      tol_r_rps: 0.002
      tol_r_rel: 0.01
      r_turn_min_rps: 0.02
      full_turns: 1.0
      straight_average_s: 20.0
      min_turn_average_s: 20.0
      max_gap_s: 0.5
      min_speed_mps: 0.75
    duration_s: 3280.7199992250016
    segments: 108
    repositions: 3
  extraction:
    steady_states: 89
    inertia_U: 45
    inertia_r: 34
    rejected_never_settled: 10
    rejected_telemetry_gap: 2
    throttle_cut: 1.0
  rejections:
  - 'segment 1: never_settled: drifts by dU = +0.224 m/s, dr = +0.0000 rad/s while averaging'
  - 'segment 25: never_settled: drifts by dU = +0.001 m/s, dr = +0.0141 rad/s while averaging'
  - 'segment 40: never_settled: drifts by dU = -0.346 m/s, dr = -0.0286 rad/s while averaging'
  - 'segment 43: never_settled: drifts by dU = -0.003 m/s, dr = -0.0153 rad/s while averaging'
  - 'segment 46: never_settled: drifts by dU = +0.087 m/s, dr = +0.0185 rad/s while averaging'
  - 'segment 55: never_settled: drifts by dU = +0.323 m/s, dr = -0.0328 rad/s while averaging'
  - 'segment 66: never_settled: drifts by dU = -0.004 m/s, dr = -0.0095 rad/s while averaging'
  - 'segment 86: never_settled: drifts by dU = -0.005 m/s, dr = -0.0173 rad/s while averaging'
  - 'segment 95: never_settled: drifts by dU = -0.265 m/s, dr = +0.0274 rad/s while averaging'
  - 'segment 107: never_settled: drifts by dU = +0.039 m/s, dr = -0.0058 rad/s while averaging'
  - 'segment 28: telemetry_gap: dropped window in the step transient'
  - 'segment 84: telemetry_gap: dropped window in the step transient'
  fit:
    sigma_u:
      lambda: 0.0001
      cv_loss: 2.5464577903371457e-05
      cv_groups: 44
      train_rms: 0.003736342363711154
      n: 159
      nonzero: 8
    sigma_r:
      lambda: 0.0031622776601683794
      cv_loss: 0.0023200016308801545
      cv_groups: 44
      train_rms: 0.04652847100482376
      n: 159
      nonzero: 6
    m_u:
      lambda: 1.0e-07
      cv_loss: 0.0009228539674871856
      cv_groups: 45
      train_rms: 0.021402363859171297
      n: 90
      nonzero: 10
      tanh_a: 1.0
      tanh_b: 1.0
    m_r:
      lambda: 0.0031622776601683794
      cv_loss: 0.02059895411843346
      cv_groups: 34
      train_rms: 0.10818384538663448
      n: 68
      nonzero: 6
      tanh_a: 0.5
      tanh_b: 1.0
  holdout_validation:
    method: every 4th step of each staircase held out of the fit
    held_out_segments: 25
    held_out_samples: 5281
    fit_segments: 83
    nrms_u: 0.023254982497865055
    nrms_r: 0.0845219468695773
    linear_nrms_u: 0.11079162570953532
    linear_nrms_r: 0.20028913675104337
    held_out:
    - 3
    - 8
    - 13
    - 18
    - 22
    - 27
    - 31
    - 35
    - 39
    - 43
    - 48
    - 52
    - 56
    - 60
    - 64
    - 68
    - 72
    - 76
    - 80
    - 84
    - 89
    - 93
    - 97
    - 101
    - 105
