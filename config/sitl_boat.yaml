# SITL boat ("truth" model) parameters: an 8.45 m, 1675 kg single-outboard planing boat
# of the Telemetron class (Eriksen 2019, Paper B Table 2). Loaded by sitl.boat.load_boat_config
# into sitl.boat.BoatConfig; equations and tuning in docs/sitl-boat.md.
boat:
  hull:
    mass_kg: 1675.0  # displacement (Paper B Table 2: 1675 kg)
    length_m: 8.45  # length over all (Paper B Table 2)
    waterline_length_m: 7.5  # submerged length L in Fn = U / sqrt(g L) (Paper B eq. 2)
    added_mass_surge_frac: 0.05  # X_a / m
    added_mass_sway_frac: 0.25  # Y_a / m
    yaw_gyration_radius_frac: 0.25  # radius of gyration / length; I_z = m (k L)^2
    added_inertia_yaw_frac: 0.25  # N_a / I_z
    friction_coeff: 0.024  # a_f: frictional resistance R/W per Fn^2
    hump_coeff: 0.105  # a_h: wave/trim resistance R/W reached when planing
    hump_froude: 0.55  # Fn_h: Froude number at the middle of the hump rise
    hump_exponent: 6.0  # p: steepness of the hump rise
    linear_drag_nspm: 20.0  # x_u: linear surge damping, N per m/s (dominates near rest)
    sway_drag_coeff: 50.0  # c_xvv: surge resistance from sideslip, N/(m/s)^2
    bollard_thrust_n: 12000.0  # T_b: thrust at full rpm and zero speed (225 hp outboard)
    pitch_speed_mps: 25.5  # u_pitch: advance speed at which thrust vanishes at full rpm
    reverse_thrust_frac: 0.4  # reverse thrust efficiency (reverse gear only)
    sway_damping_lin: 300.0  # y_v0: sway damping at rest, N per m/s
    sway_damping_speed: 1200.0  # y_v1: hull lift per speed, N per (m/s)^2
    sway_crossflow: 1000.0  # y_vv: cross-flow drag, N/(m/s)^2
    yaw_damping_lin: 2000.0  # n_r0: yaw damping at rest, N m s
    yaw_damping_speed: 300.0  # n_r1: yaw damping per speed, N m s per m/s
    yaw_damping_speed2: 400.0  # n_r2: yaw damping per speed^2, N m s per (m/s)^2
    yaw_damping_quad: 40000.0  # n_rr: quadratic yaw damping, N m s^2
    lever_arm_m: 3.6  # l_p: outboard distance aft of the centre of gravity
    lower_unit_lift: 20.0  # c_lu: lower-unit side force per u^2 per sin(delta), N/(m/s)^2
    lower_unit_drag: 6.0  # c_lu_drag: lower-unit drag per u^2 sin^2(delta), N/(m/s)^2
  actuators:
    control_delay_s: 0.2  # command transport delay (issue 2: ~0.1-0.3 s)
    throttle_time_constant_s: 0.6  # throttle valve + engine first-order lag
    throttle_map_curvature: 1.5  # k of the valve-to-rpm map (0 = linear)
    idle_rpm_frac: 0.0  # engine speed fraction at throttle 0 in gear (0: no idle thrust)
    allow_reverse: false  # accept throttle in [-1, 0) as reverse gear (default: forward gear only)
    max_rudder_deg: 30.0  # outboard angle at full steering (mechanical stop)
    max_rudder_rate_dps: 20.0  # hydraulic valve flow limit = servo rate limit
    servo_kp_per_s: 6.0  # PD servo proportional gain (rate per angle error)
    servo_kd: 0.05  # PD servo derivative gain (dimensionless, on angle rate)
    hydraulic_time_constant_s: 0.05  # cylinder rate response lag
  environment:
    current_speed_mps: 0.0  # constant ocean current (papers: 1-2.5 m/s)
    current_direction_deg: 0.0  # direction it flows towards, from north
    sea_state: calm  # calm: no disturbance; slight: random forces
    slight:
      wave_surge_std_n: 150.0  # std of the wave surge force X, N
      wave_sway_std_n: 250.0  # std of the wave sway force Y, N
      wave_yaw_std_nm: 200.0  # std of the wave yaw moment N, N m
      wave_period_s: 3.0  # T_p: peak period of the wave forces (slight sea)
      wave_damping: 0.2  # zeta: relative damping = width of the wave band
      wave_smoothing_s: 0.25  # T_s: first-order low-pass on the wave force
      gust_surge_std_n: 40.0  # std of the gust surge force, N
      gust_sway_std_n: 60.0  # std of the gust sway force, N
      gust_yaw_std_nm: 60.0  # std of the gust yaw moment, N m
      gust_correlation_s: 20.0  # T_g of the wind gusts
    sensors:
      gnss_pos_bias_std_m: 0.3  # Gauss-Markov part of the position error
      gnss_pos_bias_time_s: 30.0  # its correlation time
      gnss_pos_white_std_m: 0.05  # white part of the position error (per axis)
      gnss_vel_std_mps: 0.05  # GNSS velocity noise (per axis)
      heading_std_deg: 0.2  # compass (GNSS dual-antenna) heading noise
      yaw_rate_std_dps: 0.2  # gyro yaw-rate noise
  substep_s: 0.01  # fixed RK4 integration step (100 Hz)
