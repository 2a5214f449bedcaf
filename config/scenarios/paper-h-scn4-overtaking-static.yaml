# Paper H Sec. 3.5, scenario 4: overtaking at 8 m/s with a static obstacle blocking the
# preferred port side, so the OSD1 is passed on its starboard side.
name: paper-h-scn4-overtaking-static
description: Overtaking at 8 m/s, static obstacle on the port side, padding 150 m.
duration_s: 500
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 8
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 8}
chart:
  padding_m: 150
  polygons:
    # east edge at -130 m: with its 150 m padding it closes the port side of the OSD1's track (Paper H line
    # 3810: the obstacle blocks the port side). At -250 m the 250 m gap let the BC-MPC pass her on her port
    # side at 77 m; at -130 m it passes on her starboard side at 137 m, 150 m from the obstacle.
    - [[1000, -430], [1800, -430], [1800, -130], [1000, -130]]
traffic:
  - {name: OSD1, colregs: overtaking, north_m: 700, east_m: 0, course_deg: 0, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar
  radar: {max_range_m: 3000}
paper:
  source: Paper H Table 3, scenario 4 (passed on the OSD1's starboard side)
  min_distance_m: {static: 115.9, OSD1: 145.3}
  compliance: "Yes"
