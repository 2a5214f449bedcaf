# Robustness study (Paper F Sec. 4.2 vs Paper D Experiment 1): the head-on of Paper F
# experiment 1 with raw PDAF tracks (no retrodiction): course noise of tens of degrees.
name: robustness-head-on-radar-raw
description: Head-on, OSD1 at 2.5 m/s, radar through the PDAF without retrodiction.
duration_s: 560
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: head-on, north_m: 2000, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar-raw
  radar: {max_range_m: 3000}
