# The companion process (companion run). Units in the key names; angles in degrees only at edges.
link:
  connect: tcp:127.0.0.1:5762        # pymavlink URL: udpin:0.0.0.0:14551, udpout:host:port, tcp:host:port, /dev/ttyACM0
  baud: 921600                       # serial only
  vehicle_sysid: 1                   # the autopilot's sysid; the companion uses it too (compid 191)
  autopilot_compid: 1
  companion_compid: 191              # MAV_COMP_ID_ONBOARD_COMPUTER
  gcs_sysid: null                    # null = read SYSID_MYGCS / MAV_GCS_SYSID (RC overrides are sent from it)
  engage_mode: MANUAL                # MANUAL for output direct, GUIDED for output guided
  output: direct                     # direct = RC_CHANNELS_OVERRIDE in MANUAL; guided = SET_POSITION_TARGET_LOCAL_NED
  direct_message: rc_override        # or manual_control
  idle_output: release               # direct path when not engaged: release (RC receiver on board) or neutral
  engage_confirm_s: 2.0               # selection (and the other mode / disarm before it) held this long to engage
  flap_window_s: 30.0                # more than flap_max_changes selection changes in this window latch off
  flap_max_changes: 6                #   ... until the operator disarms (held engage_confirm_s)
  engage_requires_gcs_command: false # also need the GCS's mode/arm command (only if the link carries it)
  controller_rate_hz: 10.0
  heartbeat_rate_hz: 1.0
  link_timeout_s: 3.0                # no autopilot HEARTBEAT this long = link lost
  reconnect_delay_s: 1.0
  stale_position_s: 1.0              # DESIGN.md: no position for > 1 s = stale
  stale_attitude_s: 0.5
  stale_heartbeat_s: 3.0
  max_sog_mps: null                  # null = from the vessel model: 1.5 x u_max + 3 m/s (sitl_boat: 29.3 m/s)
  max_yaw_rate_rps: null             # null = from the vessel model: 3 x r_max + 0.3 rad/s (sitl_boat: 1.01 rad/s)
  vessel_file: vessels/sitl_boat.yaml
  sog_margin_factor: 1.5
  sog_margin_mps: 3.0
  yaw_rate_margin_factor: 3.0
  yaw_rate_margin_rps: 0.3
  position_jump_margin_m: 20.0       # jump = further than max SOG x dt + this from the last position
  max_heading_course_deg: 60.0       # compass check: heading vs course over ground at speed (sideslip, crab stay below)
  heading_check_min_sog_mps: 4.0     # only above this speed
  heading_course_persist_s: 0.5      # for this long: the state is unusable (a compass fault)
  implausible_window_s: 5.0          # one implausible sample is dropped; more than max_implausible_samples
  max_implausible_samples: 2         #   of a kind in the window make the state unusable (disengage)
  max_distance_from_mission_m: 60000.0  # further from home and every waypoint: no command
  max_mission_radius_m: 50000.0
  max_mission_speed_mps: 25.0
  default_acceptance_radius_m: 10.0
  mission_poll_period_s: 15.0        # periodic re-download + hash
  mission_verify_period_s: 2.0       # the same while armed in the engage mode (same-size replacements)
  mission_request_window: 16         # item requests outstanding at once (pipelined download)
  mission_request_timeout_s: 1.5     # mission protocol: 1.5 s, 5 retries (reference sec. 3.1)
  mission_retries: 5
  param_timeout_s: 0.5
  param_retries: 3
  log_repeat_period_s: 60.0          # the same autopilot STATUSTEXT within this: logged once, then with a count
  signing_key_file: null             # MAVLink 2 signing key file (64 hex digits, chmod 600); null = signing off
  signing_link_id: 1                 # link id in the companion's signatures
  params_whitelist_file: params.yaml # live tunings a GCS may read/set on component 191 (docs/link.md)
  params_overlay_file: tuned-params.yaml  # set values persist here ($STATE_DIRECTORY or the working dir)
  stream_rates_hz:                   # SET_MESSAGE_INTERVAL on every (re)connect (reference sec. 2.2)
    ATTITUDE: 20.0
    GLOBAL_POSITION_INT: 10.0
    LOCAL_POSITION_NED: 10.0
    GPS_RAW_INT: 5.0
    VFR_HUD: 5.0
    SERVO_OUTPUT_RAW: 10.0
    RC_CHANNELS: 5.0
    NAV_CONTROLLER_OUTPUT: 2.0
    SYS_STATUS: 2.0
    MISSION_CURRENT: 1.0
    EKF_STATUS_REPORT: 1.0
    BATTERY_STATUS: 1.0
    HOME_POSITION: 1.0
    SYSTEM_TIME: 1.0

# Placeholder LOS waypoint follower (replaced by the control and planning layers).
follower:
  cruise_speed_mps: 5.0
  lookahead_m: 40.0
  speed_gain_per_mps: 0.08
  throttle_per_mps: 0.055
  course_gain_per_rad: 1.2

# The command source of `companion run` (companion/autonomy.py, docs/demo.md).
autonomy:
  pipeline: bcmpc                    # bcmpc | dw (tracker + COLREGs + short-term layer + FF-FB-C) | follower (placeholder)
  clock: monotonic                   # monotonic wall time, or autopilot (time_boot_ms: follows a SITL at a speed-up)
  tracks_period_s: 1.0               # tracker output + COLREGs labels
  plan_max_age_periods: 3.0          # an older short-term plan is not followed (the mission leg is, reported)
  min_plan_speed_mps: 1.0            # below it the short-term layer is not run (erratic plans from rest); leg followed
  default_speed_mps: 5.0             # legs without DO_CHANGE_SPEED
  sensor_inputs: false               # also NMEA AIS / radar plots over UDP (ports: config/sensors.yaml inputs)
  sensors_file: sensors.yaml
  publish_tracks: true               # confirmed tracks -> GCS as AIS_VESSEL + ADSB_VEHICLE (sysid 1, compid 191)
  publish:                           # companion/tracking/publish.py PublishConfig; docs/tracking.md
    period_s: 2.0                    # per track and message kind
    max_per_call: 20                 # tracks per 1 Hz tracks tick (the longest-unsent first)
    ais_vessel: true                 # Mission Planner / MAVProxy (never an echo of the autopilot's own AIS)
    adsb_vehicle: true               # QGroundControl
  log_path: null                     # JSON-lines log of plans, references, labels, task stats ('{time}' allowed)
  log_reference_every: 1

# What companion run records, rotated for a boat's SD card (companion/logs.py LogsConfig; docs/operations.md).
logs:
  tlog_max_bytes: 67108864           # --tlog: a new file at 64 MiB ...
  tlog_max_age_s: 3600.0             #   ... or after an hour (0 = no limit of that kind); x.tlog -> x.tlog.1 -> ...
  tlog_backup_count: 48              # rotated tlogs kept (0 = no count limit)
  tlog_max_total_bytes: 2147483648   # and at most 2 GiB of them (oldest deleted first; 0 = no limit)
  decision_log_max_bytes: 33554432   # autonomy.log_path: a new file at 32 MiB (0 = never rotate)
  decision_log_backup_count: 20      # rotated decision logs kept
