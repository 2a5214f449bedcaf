# Robustness study (Paper F Sec. 4.2 vs Paper D Experiment 1): the head-on of Paper F
# experiment 1 (own ship 5 m/s, the 12 m OSD1 at 2.5 m/s on a reciprocal course) with
# raw PDAF tracks (no retrodiction). At 2.5 m/s the raw track course fluctuates by
# 20-40 degrees (Paper F Figs. 20 and 23).
name: robustness-head-on-radar-raw
description: Head-on, OSD1 at 2.5 m/s, radar through the PDAF without retrodiction.
duration_s: 420
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: head-on, north_m: 1800, east_m: 0, course_deg: 180, speed_mps: 2.5, length_m: 12, width_m: 3.5}
sensors:
  mode: radar-raw
  radar: {max_range_m: 3000}
paper:
  source: Paper D Experiment 1 (DW with raw PDAF entered its 225 m collision region); Paper F exp. 1.2-1.3
