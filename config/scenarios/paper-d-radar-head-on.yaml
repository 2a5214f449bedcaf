# Paper D Sec. 6 (thesis lines 2072-2108), experiment 2: radar-based head-on in Trondheimsfjorden.
# The Telemetron ASV (8.45 m) sails a straight line at a constant desired SOG of 4 m/s towards the target's
# initial position; the 17 ft (5.2 m) motorboat comes at ~5 m/s, keeping a constant course towards the ASV's
# initial position; they start at least 900 m apart (here 1000 m). The COLAV is the dynamic window, run every
# second with 225 m / 350 m collision / safety regions (Table 3, line 2047); the target is tracked by the radar
# (T_r = 2.4 s, r = 6.86 m, Table 2) through the PDAF (q = 0.5 m/s^2) and least-squares retrodiction over
# N_s = 5 scans (experiment 2; experiment 1 used the raw PDAF state: --sensors radar-raw).
# Paper D does not consider the COLREGs (line 1867): the outcome is "the ASV avoided the collision region".
name: paper-d-radar-head-on
description: Head-on, DW with radar PDAF + retrodiction; target 5.2 m at 5 m/s, own ship 4 m/s, 1000 m apart.
duration_s: 400
layer: dw
layers: short
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 4
  trajectory: {waypoints: [[0, 0], [1000, 0], [2500, 0]], speed_mps: 4}
traffic:
  - {name: motorboat, colregs: head-on, north_m: 1000, east_m: 0, course_deg: 180, speed_mps: 5, length_m: 5.2, width_m: 2.0}
sensors:
  mode: radar
  radar: {scan_period_s: 2.4, position_std_m: 6.86, max_range_m: 1500}
paper:
  source: Paper D Sec. 6, experiment 2 (retrodicted radar tracks; Figs. 8, 10, 11); experiment 1 (raw PDAF) entered the 225 m collision region
  compliance: "n/a (COLREGs not considered)"
  note: "outcome: the ASV stays outside the 225 m collision region (Fig. 11 gives no number in the text)"
