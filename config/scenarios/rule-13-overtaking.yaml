# COLREGs Rule 13 (overtaking): a vessel coming up with another from more than 22.5 deg abaft her beam is
# overtaking and shall keep out of the way of the overtaken vessel until finally past and clear; she may pass
# on either side, but must not cut across ahead of her. The slow vessel keeps course and speed (Rule 17).
name: rule-13-overtaking
description: Rule 13, own ship 5 m/s overtakes a 2 m/s vessel 500 m ahead on the same course and route.
# 540 s: she is passed at ~170 s; the route is rejoined once she is outside the mid level's 600 m ellipse
# ahead of her (~460 s), Rule 13(d) "finally past and clear".
duration_s: 540
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: slow, colregs: overtaking, north_m: 500, east_m: 0, course_deg: 0, speed_mps: 2, length_m: 12, width_m: 3.5}
sensors:
  mode: truth
