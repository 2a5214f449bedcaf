# Paper F Sec. 4.5, experiment 4: OSD1 crosses from port and does not give way; rule 17
# revokes the stand-on obligation and the own ship must avoid, preferably not to port.
name: paper-f-exp4-crossing-port
description: Crossing from port with a non-manoeuvring give-way vessel; radar tracking.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: crossing-port, north_m: 1500, east_m: -750, course_deg: 90, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper F Table 3, exp. 4.1 (starboard manoeuvre)
  min_distance_m: {OSD1: 231.7}
  compliance: N/A
