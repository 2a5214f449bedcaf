# Paper F Sec. 5.2, simulation 1 (a): head-on and crossing from starboard, obstacles do not
# manoeuvre, noise-free obstacle estimates. Geometry: the paper gives none; both would hit
# the own ship near 1500 m north if nobody manoeuvred.
name: paper-f-sim1-ho-cs
description: Simultaneous head-on and crossing from starboard, non-manoeuvring obstacles, ground truth.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: HO, colregs: head-on, north_m: 2250, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12}
  - {name: CS, colregs: crossing-starboard, north_m: 1600, east_m: 800, course_deg: 270, speed_mps: 2.5, length_m: 12}
sensors: {mode: truth}
paper:
  source: Paper F Table 4, sim. 1 (non-manoeuvring / manoeuvring obstacles)
  min_distance_m: {HO: 121.3, CS: 116.6}
  compliance: "Yes"
