# Paper H Sec. 3.2, scenario 1: static obstacles only; two obstacles block the desired
# trajectory (padding 150 m). Own ship at 5 m/s. Shapes are ours (virtual obstacles).
# Note: a first version with a 400 m wide obstacle only 700 m ahead trapped the BC-MPC:
# it slowed to the minimum speed in front of it and crept into it (docs/short-term.md).
name: paper-h-scn1-static
description: Two static obstacles across the desired trajectory, no traffic.
duration_s: 800
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [4000, 0]], speed_mps: 5}
chart:
  padding_m: 150
  polygons:
    - [[1100, -250], [1300, -300], [1400, 0], [1200, 80]]
    - [[2300, -50], [2500, -80], [2550, 250], [2350, 300]]
paper:
  source: Paper H Table 3, scenario 1
  min_distance_m: {static: 130.4}
  compliance: N/A
