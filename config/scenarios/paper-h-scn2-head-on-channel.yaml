# Paper H Sec. 3.3, scenario 2: head-on with the OSD1 at the entry of a narrow channel
# between static obstacles (padding 50 m), radar tracking.
name: paper-h-scn2-head-on-channel
description: Head-on at a channel entry, four static obstacles, padding 50 m.
duration_s: 800
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [4000, 0]], speed_mps: 5}
chart:
  padding_m: 50
  polygons:
    - [[900, -700], [1100, -700], [1100, -250], [900, -250]]
    - [[900, 250], [1100, 250], [1100, 600], [900, 600]]
    - [[2000, -600], [2400, -600], [2400, -180], [2000, -180]]
    - [[2000, 180], [2400, 180], [2400, 600], [2000, 600]]
traffic:
  - {name: OSD1, colregs: head-on, north_m: 2100, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper H Table 3, scenario 2 (padding 50 m)
  min_distance_m: {static: 31.3, OSD1: 167.1}
  compliance: "Yes"
