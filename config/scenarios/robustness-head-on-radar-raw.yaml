# Robustness study (Paper D Experiment 1 vs Paper F Sec. 4.2): a head-on like Paper D's
# (own ship 4 m/s, a 17 ft target at 5 m/s on a reciprocal course, >= 900 m apart) with
# raw PDAF tracks (no retrodiction), whose course estimates fluctuate by 20-40 degrees.
name: robustness-head-on-radar-raw
description: Head-on, 5.2 m target at 5 m/s, radar through the PDAF without retrodiction.
duration_s: 330
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 4
  trajectory: {waypoints: [[0, 0], [5000, 0]], speed_mps: 4}
traffic:
  - {name: target, colregs: head-on, north_m: 1500, east_m: 0, course_deg: 180, speed_mps: 5, length_m: 5.2, width_m: 2}
sensors:
  mode: radar-raw
  radar: {max_range_m: 3000}
paper:
  source: Paper D Experiment 1 (DW with raw PDAF entered its 225 m collision region)
