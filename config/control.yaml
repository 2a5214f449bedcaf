# Control layer (companion/control): reference filters, laws, gains, metrics.
# Defaults are the papers' values; see docs/control.md for the choices where the papers are silent.
control:
  vessel_file: vessels/sitl_boat.yaml     # identified from the SITL boat (companion identify); provisional.yaml is the stand-in
  period_s: 0.1
  law: FF-FB-C                            # FF-FB-C | FB-C | FB | FF | FF-FB | FBL
  sea_state: slight                       # Paper B Table 3 column for the yaw-rate laws
  reference_filter:                       # Paper B Sec. 5.1 (speed, yaw rate); course: our choice
    speed_omega_rps: 0.4
    speed_zeta: 1.0
    speed_accel_min_mps2: -0.75
    speed_accel_max_mps2: 0.75
    yaw_rate_omega_rps: 1.0
    yaw_rate_zeta: 1.0
    yaw_accel_min_rps2: -0.1
    yaw_accel_max_rps2: 0.1
    course_omega_rps: 0.5
    course_rate_max_rps: 0.15
    course_accel_max_rps2: 0.1
    substep_s: 0.02
  speed_course:                           # Paper E eq. (20), FF-FB-C and FB-C alike
    kp_u: 0.6
    kp_r: 0.35
    kp_chi: 0.15
    ki_u: 0.01
    ki_chi: 0.015
  speed_yaw_rate:                         # Paper B Table 3
    calm:
      fb:    {kp_u: 0.15, kp_r: 0.75, ki_u: 0.015, ki_r: 0.5}
      ff_fb: {kp_u: 0.15, kp_r: 0.75, ki_u: 0.015, ki_r: 0.5}
      fbl:   {kp_u: 0.15, kp_r: 0.75, ki_u: 0.015, ki_r: 0.5}
    slight:
      fb:    {kp_u: 0.15, kp_r: 1.0, ki_u: 0.01, ki_r: 0.25}
      ff_fb: {kp_u: 0.1, kp_r: 0.5, ki_u: 0.0067, ki_r: 0.125}
      fbl:   {kp_u: 0.1, kp_r: 0.5, ki_u: 0.0067, ki_r: 0.125}
  saturation:                             # Paper B Sec. 4.2: every output but the proportional term
    throttle_min: 0.0
    throttle_max: 1.0
    rudder_max: 1.0
    integral_throttle_max: 1.0
    integral_rudder_max: 1.0
  metrics:                                # Paper B eq. (25) / Paper E eq. (21) normalisation
    speed_span_mps: 18.0
    yaw_rate_span_rps: 0.6
    course_span_rad: 6.283185307179586
