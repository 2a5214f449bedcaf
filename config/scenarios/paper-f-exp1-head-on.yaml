# Paper F Sec. 4.2, experiments 1.1-1.3: head-on with the non-manoeuvring OSD1
# (12 m, 2.5 m/s) on a reciprocal course; BC-MPC alone on a straight desired trajectory.
# The OSD1 has AIS (exp. 1.1: --sensors ais); radar is the default (exp. 1.2-1.3).
name: paper-f-exp1-head-on
description: Head-on, OSD1 keeps speed and course (violates rule 14); radar tracking with retrodiction.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: head-on, north_m: 2000, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12, width_m: 3.5, ais_class: A, mmsi: 257999001}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper F Table 3, exp. 1.2 (radar); 1.1 (AIS) 197.8 m No; 1.3 (radar) 132.5 m Yes
  min_distance_m: {OSD1: 100.8}
  compliance: "Yes"
