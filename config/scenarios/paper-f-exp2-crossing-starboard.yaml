# Paper F Sec. 4.3, experiments 2.1-2.2: OSD1 crosses from starboard at 90 deg on a
# collision course (relative bearing -90 deg at the would-be collision); own ship gives way.
name: paper-f-exp2-crossing-starboard
description: Crossing from starboard, OSD1 stand-on keeps speed and course; radar tracking.
duration_s: 600
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: crossing-starboard, north_m: 1500, east_m: 750, course_deg: 270, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper F Table 3, exp. 2.2 (astern); exp. 2.1 passed ahead at 214.0 m (Yes*)
  min_distance_m: {OSD1: 106.2}
  compliance: "Yes"
