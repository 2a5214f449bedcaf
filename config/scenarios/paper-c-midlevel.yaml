# Paper C Sec. V (thesis lines 1758-1812, Table I line 1764): two static obstacles and one moving obstacle, the
# nominal trajectory from waypoints at U_d = 10 m/s, eta_0 = [0, 0, 0], N_s = 55 steps of 10 s. The one
# moving obstacle is met twice: at t ~ 80 s it crosses from our port side (we are the stand-on vessel; the
# paper's MPC, without COLREGs terms, passed in front of it), and at t ~ 500 s, on our second leg, it crosses
# again, now from starboard (the paper turned to port; with the Paper I COLREGs terms we give way and pass
# astern). Paper C prints no coordinates: the route, the circles (ellipses with equal axes) and the vessel
# (7.2 m/s, course 55.8 deg, a straight line) are ours, placed so those two encounters happen at those
# times on the nominal route. The run is 620 s (not 550 s) so the second pass completes.
name: paper-c-midlevel
description: 'Paper C: two static circles on the route; one vessel met twice (stand-on at 80 s, give-way at 500 s).'
duration_s: 620
layer: bcmpc
layers: mid
own_ship:
  north_m: 0
  east_m: 0
  course_deg: 0.0
  speed_mps: 10.0
  trajectory:
    waypoints:
    - [0, 0]
    - [2500, 0]
    - [2500, 4500]
    speed_mps: 10.0
chart:
  padding_m: 100
  cell_m: 10
  ellipses:
  - [1300, 150, 250, 250, 0]
  - [2700, 1600, 300, 300, 0]
traffic:
- {name: M, colregs: crossing-port, north_m: 476.0, east_m: -476.0, course_deg: 55.8, speed_mps: 7.2, length_m: 15}
sensors: {mode: truth}
