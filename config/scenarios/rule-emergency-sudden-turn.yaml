# Emergency (Paper I Sec. 4.2, the EM state; Paper F: the BC-MPC as the last line of defence): a vessel on
# own ship's starboard bow (235 m ahead, 250 m to starboard) on the same course and speed (no risk of
# collision) turns hard to port at t = 60 s, across own ship's bow: sailing on, they would collide ~53 s later,
# at N 565 m; the mid level plans only every 60 s. The short-term layer must avoid the collision.
name: rule-emergency-sudden-turn
description: Emergency, a vessel on the starboard bow turns suddenly across own ship's bow at t = 60 s.
duration_s: 300
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0
  speed_mps: 5
  trajectory: {waypoints: [[0, 0], [3000, 0]], speed_mps: 5}
traffic:
  - {name: turner, colregs: none, north_m: 235, east_m: 250, course_deg: 0, speed_mps: 5, length_m: 12, width_m: 3.5,
     max_turn_rate_dps: 10, manoeuvres: [{time_s: 60, course_deg: 270}]}
sensors:
  mode: truth
