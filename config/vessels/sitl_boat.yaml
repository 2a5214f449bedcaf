# PRODUCED by `companion identify` (companion/identification) from the bundled SITL boat; do not edit.
# Regenerate: make vessel. Section 'vessel' is read by companion.model.load_vessel_model;
# 'identification' records the experiment, the fit and its checks (docs/identification.md).
vessel:
  name: sitl-boat
  sigma_u:
    beta:
    - 0.5211778458657658
    - 0.2037382182234398
    - 0.0
    - 0.026430284530759966
    - -0.0
    - 0.020309338902095905
    - 0.03877058824679639
    - 0.0
    - 0.022939315565901484
    - 0.0
    - -0.005972480075830625
    - -0.0
    - 0.012373192832384689
    - -0.0
    - 0.0009634478267600233
    norm:
      mean:
      - 10.194821447221686
      - 0.0
      scale:
      - 4.816864925187649
      - 0.11506564860472321
    tanh_a: 0.0
    tanh_b: 0.0
  sigma_r:
    beta:
    - 0.0
    - -0.0
    - 0.5337459069112515
    - -0.0
    - 0.14676759913619042
    - -0.0
    - 0.0
    - 0.06582621842385704
    - -0.0
    - -0.0
    - -0.0
    - -0.07321417078367326
    - 0.0
    - 0.0
    - -0.0
    norm:
      mean:
      - 10.194821447221686
      - 0.0
      scale:
      - 4.816864925187649
      - 0.11506564860472321
    tanh_a: 0.0
    tanh_b: 0.0
  m_u:
    beta:
    - 0.19784701741717042
    - 0.031161565220867535
    - -0.0
    - 0.008665985695172816
    - 0.0
    - 0.013480875293070347
    - -0.016594767314811243
    - -0.0
    - 0.010310350647690304
    - 0.0
    - 0.02041372248164139
    - 0.0
    - 0.009366777322908174
    - 0.0
    - 0.0
    - 0.0
    norm:
      mean:
      - 10.152983175284831
      - 0.0
      scale:
      - 4.466053238302697
      - 0.11532627964391821
    tanh_a: 1.0
    tanh_b: 0.5
  m_r:
    beta:
    - 2.8513714425184222
    - 0.28834101814273516
    - 0.0
    - 0.0
    - 0.0
    - 0.9867729581748385
    - -1.0074370449780008
    - -0.0
    - 0.08300096849385447
    - 0.0
    - 0.5541544282420074
    - 0.0
    - 0.01065126088158474
    - 0.0
    - -0.11222993905851035
    - 0.0
    norm:
      mean:
      - 10.79106391754211
      - 0.0
      scale:
      - 4.862582848264168
      - 0.10827002521126136
    tanh_a: 0.5
    tanh_b: 0.0
  domain:
    u_min_mps: 2.469259021944045
    u_max_mps: 17.563177995557428
    r_max_rps: 0.23528402233433646
    r_envelope_poly:
    - -6.290823042861308e-05
    - 0.0025931114913836373
    - -0.03858646597811661
    - 0.24098293939782145
    - -0.322816752698484
    u_min_of_r_poly:
    - -320.13258885850485
    - 0.0
    - 80.49288541030919
    - 0.0
    - 2.7370926781218983
    u_max_of_r_poly:
    - -3996.1593832552458
    - 0.0
    - 37.831050670141146
    - 0.0
    - 17.30753875328823
  actuators:
    throttle_rate_per_s: 1.6667
    rudder_rate_per_s: 0.6667
  min_inertia: 0.001
  source:
    method: companion identify (Paper B Sec. 3, Appendix A)
    plant: bundled SITL boat (config/sitl_boat.yaml), lock-step, seed 1
    config: /work/wt/model-id/config/identification.yaml
identification:
  experiment:
    throttle_step: 0.1
    rudder_step: 0.1
    throttle_staircase_rudders:
    - 0.0
    - 0.2
    - 0.4
    - 0.6
    - 0.8
    - 1.0
    rudder_staircase_throttles:
    - 0.2
    - 0.4
    - 0.6
    - 0.8
    - 1.0
    throttle_max: 1.0
    sample_period_s: 0.1
    max_dwell_s: 420.0
    rest_dwell_s: 30.0
    area_radius_m: 2500.0
    straight_clearance_m: 1500.0
    max_speed_mps: 25.0
    reposition_throttle: 0.4
    max_retries: 2
    telemetry_timeout_s: 5.0
    criteria:
      window_s: 10.0
      tol_u_mps: 0.05
      tol_u_rel: 0.01
      tol_r_rps: 0.002
      r_turn_min_rps: 0.02
      full_turns: 1.0
      straight_average_s: 20.0
      max_gap_s: 0.5
      min_speed_mps: 0.75
    duration_s: 17119.4
    segments: 233
    repositions: 2
  extraction:
    steady_states: 216
    inertia_U: 110
    inertia_r: 98
    rejected_never_settled: 3
    throttle_cut: 1.0
  rejections:
  - 'segment 1: never_settled: drifts by dU = +0.161 m/s, dr = -0.0007 rad/s while averaging'
  - 'segment 21: never_settled: drifts by dU = -0.176 m/s, dr = +0.0004 rad/s while averaging'
  - 'segment 180: never_settled: drifts by dU = -0.104 m/s, dr = +0.0050 rad/s while averaging'
  fit:
    sigma_u:
      lambda: 9.999999999999999e-06
      cv_loss: 9.181050116792876e-06
      cv_groups: 84
      train_rms: 0.002990969044609076
      n: 405
      nonzero: 9
    sigma_r:
      lambda: 0.0017782794100389228
      cv_loss: 0.0011058252875912296
      cv_groups: 84
      train_rms: 0.03405926989221637
      n: 405
      nonzero: 4
    m_u:
      lambda: 0.0005623413251903491
      cv_loss: 0.0008515776558570532
      cv_groups: 110
      train_rms: 0.02619857197411129
      n: 220
      nonzero: 8
      tanh_a: 1.0
      tanh_b: 0.5
    m_r:
      lambda: 0.01
      cv_loss: 0.5834228760565908
      cv_groups: 98
      train_rms: 0.7056818441647436
      n: 196
      nonzero: 8
      tanh_a: 0.5
      tanh_b: 0.0
  validation:
    nrms_u: 0.013594657826139158
    nrms_r: 0.03866604551566585
    linear_nrms_u: 0.03650683167568453
    linear_nrms_r: 0.0446289290648129
    improvement_u: 2.6853806945762875
    improvement_r: 1.154214982929432
    settled_nrms_u: 0.009774343832800176
    settled_nrms_r: 0.017909047040115554
    settled_linear_nrms_u: 0.03470322247264367
    settled_linear_nrms_r: 0.03228733026370141
    truth_nrms_u: 0.013238566590264811
    truth_nrms_r: 0.038692043067109
    truth_linear_nrms_u: 0.03649613956512683
    truth_linear_nrms_r: 0.04474501040816399
    sea_state: slight
    duration_s: 1200.0
    seed: 7
  characterisation:
    points: 50
    in_domain: 48
    within_tolerance: 44
    in_domain_above_4.5_mps: 38
    within_tolerance_above_4.5_mps: 38
    tolerance: '|dU| <= 0.3 m/s + 3% U, |dr| <= 0.015 rad/s'
    max_abs_du_mps: 0.2761708216509886
    max_abs_dr_rps: 0.07268075472002405
    rms_du_mps: 0.09277527060972739
    rms_dr_rps: 0.015182081938536636
    model_without_steady_state: 0
    table:
    - 'tau=(0.1, 0): SITL U=2.72 r=0.0000 | model U=2.83 r=0.0000'
    - 'tau=(0.1, 0.25): SITL U=2.71 r=0.0272 | model U=2.81 r=0.0396'
    - 'tau=(0.1, 0.5): SITL U=2.66 r=0.0474 | model U=2.76 r=0.0784'
    - 'tau=(0.1, 0.75): SITL U=2.59 r=0.0642 | model U=2.67 r=0.1160'
    - 'tau=(0.1, 1): SITL U=2.49 r=0.0787 | model U=2.55 r=0.1514'
    - 'tau=(0.2, 0): SITL U=4.10 r=0.0000 | model U=3.95 r=0.0000'
    - 'tau=(0.2, 0.25): SITL U=4.08 r=0.0514 | model U=3.92 r=0.0467'
    - 'tau=(0.2, 0.5): SITL U=4.02 r=0.0895 | model U=3.85 r=0.0925'
    - 'tau=(0.2, 0.75): SITL U=3.93 r=0.1213 | model U=3.72 r=0.1363'
    - 'tau=(0.2, 1): SITL U=3.81 r=0.1490 | model U=3.53 r=0.1770'
    - 'tau=(0.3, 0): SITL U=5.35 r=0.0000 | model U=5.39 r=0.0000'
    - 'tau=(0.3, 0.25): SITL U=5.31 r=0.0671 | model U=5.36 r=0.0546'
    - 'tau=(0.3, 0.5): SITL U=5.19 r=0.1196 | model U=5.24 r=0.1081'
    - 'tau=(0.3, 0.75): SITL U=5.02 r=0.1650 | model U=5.03 r=0.1591'
    - 'tau=(0.3, 1): SITL U=4.81 r=0.2058 | model U=4.73 r=0.2059'
    - 'tau=(0.4, 0): SITL U=7.33 r=0.0000 | model U=7.32 r=0.0000'
    - 'tau=(0.4, 0.25): SITL U=7.24 r=0.0647 | model U=7.26 r=0.0593'
    - 'tau=(0.4, 0.5): SITL U=6.99 r=0.1229 | model U=7.05 r=0.1183'
    - 'tau=(0.4, 0.75): SITL U=6.61 r=0.1794 | model U=6.70 r=0.1762'
    - 'tau=(0.4, 1): SITL U=6.13 r=0.2353 | model U=6.20 r=0.2305'
    - 'tau=(0.5, 0): SITL U=9.77 r=0.0000 | model U=9.69 r=0.0000'
    - 'tau=(0.5, 0.25): SITL U=9.68 r=0.0546 | model U=9.59 r=0.0557'
    - 'tau=(0.5, 0.5): SITL U=9.38 r=0.1076 | model U=9.28 r=0.1131'
    - 'tau=(0.5, 0.75): SITL U=8.89 r=0.1632 | model U=8.76 r=0.1733'
    - 'tau=(0.5, 1): SITL U=8.18 r=0.2250 | model U=8.01 r=0.2360'
    - 'tau=(0.6, 0): SITL U=11.92 r=0.0000 | model U=11.94 r=0.0000'
    - 'tau=(0.6, 0.25): SITL U=11.82 r=0.0486 | model U=11.83 r=0.0489'
    - 'tau=(0.6, 0.5): SITL U=11.52 r=0.0969 | model U=11.50 r=0.0998'
    - 'tau=(0.6, 0.75): SITL U=11.02 r=0.1479 | model U=10.93 r=0.1548'
    - 'tau=(0.6, 1): SITL U=10.29 r=0.2054 | model U=10.10 r=0.2167'
    - 'tau=(0.7, 0): SITL U=13.71 r=0.0000 | model U=13.75 r=0.0000'
    - 'tau=(0.7, 0.25): SITL U=13.61 r=0.0452 | model U=13.65 r=0.0445'
    - 'tau=(0.7, 0.5): SITL U=13.31 r=0.0906 | model U=13.33 r=0.0903'
    - 'tau=(0.7, 0.75): SITL U=12.80 r=0.1386 | model U=12.80 r=0.1390'
    - 'tau=(0.7, 1): SITL U=12.07 r=0.1922 | model U=12.04 r=0.1932'
    - 'tau=(0.8, 0): SITL U=15.22 r=0.0000 | model U=15.23 r=0.0000'
    - 'tau=(0.8, 0.25): SITL U=15.11 r=0.0431 | model U=15.12 r=0.0427'
    - 'tau=(0.8, 0.5): SITL U=14.80 r=0.0866 | model U=14.81 r=0.0858'
    - 'tau=(0.8, 0.75): SITL U=14.29 r=0.1326 | model U=14.31 r=0.1305'
    - 'tau=(0.8, 1): SITL U=13.54 r=0.1837 | model U=13.61 r=0.1784'
    - 'tau=(0.9, 0): SITL U=16.49 r=0.0000 | model U=16.47 r=0.0000'
    - 'tau=(0.9, 0.25): SITL U=16.38 r=0.0418 | model U=16.36 r=0.0426'
    - 'tau=(0.9, 0.5): SITL U=16.06 r=0.0840 | model U=16.04 r=0.0849'
    - 'tau=(0.9, 0.75): SITL U=15.53 r=0.1286 | model U=15.54 r=0.1274'
    - 'tau=(0.9, 1): SITL U=14.78 r=0.1779 | model U=14.88 r=0.1714'
    - 'tau=(1, 0): SITL U=17.57 r=0.0000 | model U=17.56 r=0.0000'
    - 'tau=(1, 0.25): SITL U=17.46 r=0.0408 | model U=17.43 r=0.0439'
    - 'tau=(1, 0.5): SITL U=17.14 r=0.0821 | model U=17.09 r=0.0866'
    - 'tau=(1, 0.75): SITL U=16.59 r=0.1257 | model U=16.57 r=0.1281'
    - 'tau=(1, 1): SITL U=15.83 r=0.1737 | model U=15.92 r=0.1697'
