# Paper F Sec. 5.4, simulation 3 (a): head-on, crossing from starboard and an extra vessel
# on an opposing course on a parallel path (to starboard, passed after the first manoeuvre).
name: paper-f-sim3-ho-cs-extra
description: Head-on + crossing from starboard + an opposing vessel on a parallel path, ground truth.
duration_s: 700
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: HO, colregs: head-on, north_m: 2250, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12}
  - {name: CS, colregs: crossing-starboard, north_m: 1600, east_m: 800, course_deg: 270, speed_mps: 2.5, length_m: 12}
  - {name: extra, colregs: none, north_m: 3300, east_m: 350, course_deg: 180, speed_mps: 2.5, length_m: 12}
sensors: {mode: truth}
paper:
  source: Paper F Table 4, sim. 3
  min_distance_m: {HO: 124.1, CS: 124.1, extra: 241.6}
  compliance: "Yes"
