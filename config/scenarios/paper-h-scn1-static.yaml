# Paper H Sec. 3.2, scenario 1: static obstacles only; two obstacles block the desired
# trajectory (padding 150 m). Own ship at 5 m/s. Shapes are ours (virtual obstacles).
name: paper-h-scn1-static
description: Two static obstacles across the desired trajectory, no traffic.
duration_s: 700
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [4000, 0]], speed_mps: 5}
chart:
  padding_m: 150
  polygons:
    - [[700, -150], [900, -200], [1000, 100], [800, 200]]
    - [[1800, -350], [2000, -300], [2050, 50], [1850, 100]]
paper:
  source: Paper H Table 3, scenario 1
  min_distance_m: {static: 130.4}
  compliance: N/A
