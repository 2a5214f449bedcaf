# COLREGs Rule 14 (head-on): two power-driven vessels meeting on reciprocal courses so as to involve risk of
# collision shall each alter course to starboard so that each passes on the port side of the other.
# The target keeps course and speed (she does not do her part): own ship must still alter to starboard and
# pass port to port (Rule 14(a)); a port turn would be a violation. Mid-level MPC (Paper I) above the BC-MPC.
name: rule-14-head-on
description: Rule 14 head-on, target 5 m/s on the reciprocal course, 1800 m ahead; own ship 5 m/s.
duration_s: 300
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: OSD1, colregs: head-on, north_m: 1800, east_m: 0, course_deg: 180, speed_mps: 5, length_m: 12, width_m: 3.5}
sensors:
  mode: truth
