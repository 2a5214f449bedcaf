# Paper F Sec. 5.3, simulation 2 (a): head-on and crossing from port, non-manoeuvring.
name: paper-f-sim2-ho-cp
description: Simultaneous head-on and crossing from port, non-manoeuvring obstacles, ground truth.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: HO, colregs: head-on, north_m: 2250, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12}
  - {name: CP, colregs: crossing-port, north_m: 1600, east_m: -800, course_deg: 90, speed_mps: 2.5, length_m: 12}
sensors: {mode: truth}
paper:
  source: Paper F Table 4, sim. 2
  min_distance_m: {HO: 130.6, CP: 169.6}
  compliance: "Yes"
