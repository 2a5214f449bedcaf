# Paper F Sec. 5.5, simulation 4 (a): simultaneous crossing from starboard and from port;
# the obstacles are head-on with each other (and, not manoeuvring, would collide).
name: paper-f-sim4-cs-cp
description: Simultaneous crossing from starboard and port, non-manoeuvring obstacles, ground truth.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: CS, colregs: crossing-starboard, north_m: 1500, east_m: 750, course_deg: 270, speed_mps: 2.5, length_m: 12}
  - {name: CP, colregs: crossing-port, north_m: 1560, east_m: -750, course_deg: 90, speed_mps: 2.5, length_m: 12}
sensors: {mode: truth}
paper:
  source: Paper F Table 4, sim. 4
  min_distance_m: {CS: 124.2, CP: 167.6}
  compliance: "Yes"
