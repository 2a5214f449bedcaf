# Sensor inputs and the simulated sensor suite.
# inputs: companion/sensors/readers.py SensorInputConfig (what the companion listens on).
inputs:
  ais_udp_port: 10110           # NMEA 0183 AIVDM/AIVDO over UDP
  ais_serial_device: null       # e.g. /dev/ttyUSB0 for a dAISy receiver
  ais_serial_baud: 38400
  radar_udp_port: 10120         # radar plots, JSON format of docs/tracking.md
  arpa_udp_port: null           # NMEA TTM
  bind_host: 0.0.0.0
# radar_sim / ais_sim: sitl/radar_emitter.py RadarEmitterConfig, sitl/ais_emitter.py AisEmitterConfig.
radar_sim:
  scan_period_s: 2.4            # T_r, Paper D Table 2
  noise_model: cartesian        # N(0, r^2 I) in north/east = Paper D eq. 2
  position_std_m: 6.86          # r, Paper D Table 2
  range_std_m: 6.86             # used with noise_model: polar
  bearing_std_deg: 0.8          # used with noise_model: polar
  detection_probability: 0.9
  clutter_density_per_m2: 3.0e-6   # ~21 false plots per scan within 1500 m
  min_range_m: 20.0
  max_range_m: 1500.0
  shadowing: false
  shadow_margin_deg: 1.0
ais_sim:
  drop_probability: 0.05
  latency_min_s: 0.1
  latency_max_s: 0.8
  turning_rate_dps: 1.0
