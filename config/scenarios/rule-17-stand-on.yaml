# COLREGs Rule 17 (stand-on vessel): the target crosses from own ship's port side on a collision course (both
# meet at N 900 m, E 0 m at t = 180 s), so she is the give-way vessel (Rule 15), and she does nothing: she
# keeps course and speed. Own ship shall keep her course and speed (17(a)(i)); may act as soon as it is
# apparent the give-way vessel is not acting (17(a)(ii)); shall act when collision cannot be avoided by the
# give-way vessel alone (17(b)); and shall not alter course to port for a vessel on her own port side (17(c)).
name: rule-17-stand-on
description: Rule 17, give-way vessel from port (eastbound 5 m/s) does nothing; own ship 5 m/s stands on.
duration_s: 330
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: ignorer, colregs: crossing-port, north_m: 900, east_m: -900, course_deg: 90, speed_mps: 5, length_m: 12, width_m: 3.5}
sensors:
  mode: truth
