# Paper H Sec. 3.4, scenario 3: crossing from starboard with an island (static obstacle)
# on the own ship's starboard side blocking an early starboard turn; radar tracking.
name: paper-h-scn3-crossing-island
description: Crossing from starboard, island to starboard (Munkholmen-like), padding 150 m.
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
    - [[500, 300], [800, 250], [1000, 400], [900, 650], [600, 650]]
traffic:
  - {name: OSD1, colregs: crossing-starboard, north_m: 1500, east_m: 750, course_deg: 270, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper H Table 3, scenario 3
  min_distance_m: {static: 148.6, OSD1: 76.1}
  compliance: "Yes"
