# Paper F Sec. 4.4, experiment 3: the own ship overtakes the slower OSD1 (preferred on its port side).
name: paper-f-exp3-overtaking
description: Overtaking the OSD1 at 2.5 m/s from astern; radar tracking.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: overtaking, north_m: 600, east_m: 0, course_deg: 0, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper F Table 3, exp. 3.1 (passed on the OSD1's port side)
  min_distance_m: {OSD1: 127.3}
  compliance: "Yes"
