# COLREGs Rule 15 (crossing): when two power-driven vessels are crossing so as to involve risk of collision,
# the vessel which has the other on her own starboard side shall keep out of the way and shall, if the
# circumstances of the case admit, avoid crossing ahead of the other vessel. Rule 16: early and substantial
# action. Here the target crosses from starboard on a collision course (both meet at N 900 m, E 0 m at
# t = 180 s) and keeps course and speed: own ship gives way and passes astern of her.
name: rule-15-crossing-starboard
description: Rule 15, target from starboard westbound at 5 m/s on a collision course; own ship 5 m/s gives way.
duration_s: 330
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: crosser, colregs: crossing-starboard, north_m: 900, east_m: 900, course_deg: 270, speed_mps: 5, length_m: 12, width_m: 3.5}
sensors:
  mode: truth
