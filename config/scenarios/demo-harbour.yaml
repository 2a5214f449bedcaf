# `make demo`: a harbour approach in the spirit of Paper I scenario 2 (Sec. 6.3; thesis lines 4700-4790):
# islands from a GeoJSON chart (config/charts/harbour.geojson, synthetic), an ocean current, and five vessels
# met one after the other on the way in: a vessel crossing from port that ignores its give-way duty (the own
# ship stands on until the BC-MPC must act, Rule 17), a slow vessel the own ship overtakes, a head-on vessel
# leaving the harbour, a vessel crossing from starboard (own ship gives way) and a vessel crossing from port
# that does give way. The reactive vessels decide their duty from the rules themselves (sitl/reactive.py).
# The geometry is ours: each vessel is placed so that it would meet the high-level plan (no traffic) at the
# time given in its comment. Sailed by `companion run` over MAVLink (layers full) against the bundled SITL.
name: demo-harbour
description: 'Harbour approach: islands from a chart, 0.7 m/s current, five vessels (one ignores its give-way duty, one overtaken).'
duration_s: 1080
seed: 1
origin_deg: [63.4389, 10.3944]
layers: full
current: {speed_mps: 0.7, direction_deg: 135}
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 50
  speed_mps: 6
  trajectory: {waypoints: [[0, 0], [3900, 4350]], speed_mps: 6}
chart:
  geojson: ../charts/harbour.geojson
  padding_m: 100
  cell_m: 10
traffic:
  # meets the plan at t = 230 s, crossing from port; ignores its duty to give way
  - {name: O1-ignores, colregs: crossing-port, behaviour: ignore, ais_class: A, north_m: 1733, east_m: 605,
     course_deg: 150, speed_mps: 5, length_m: 15, width_m: 5}
  # slow, 200 m to starboard of the first leg: overtaken by the own ship around t = 380 s
  - {name: O2-overtaken, colregs: overtaking, behaviour: reactive, ais_class: B, north_m: 651, east_m: 1405,
     course_deg: 58, speed_mps: 2, length_m: 12, width_m: 4}
  # leaves the harbour, meets the plan head-on at t = 600 s, then turns south clear of the islands
  - {name: O3-head-on, colregs: head-on, behaviour: reactive, ais_class: A, north_m: 3985, east_m: 4426,
     course_deg: 217, speed_mps: 4, length_m: 30, width_m: 8, route: [[2300, 3150], [1300, 3200]]}
  # crossing from starboard at t = 700 s: the own ship gives way, she stands on
  - {name: O4-starboard, colregs: crossing-starboard, behaviour: reactive, ais_class: A, north_m: 211,
     east_m: 4632, course_deg: 330, speed_mps: 4, length_m: 20, width_m: 6}
  # crossing from port at t = 800 s: she gives way (starboard turn), the own ship stands on
  - {name: O5-port, colregs: crossing-port, behaviour: reactive, ais_class: A, north_m: 5141, east_m: 1177,
     course_deg: 130, speed_mps: 4, length_m: 20, width_m: 6}
sensors: {mode: ais}
