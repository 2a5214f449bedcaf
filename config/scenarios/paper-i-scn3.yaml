# Paper I Sec. 6.4, scenario 3 (thesis lines 4346-4363, Table 3 line 4371): start [500, 500], goal [3328, 5399]
# (a straight line at 60 deg), current [-1, 1] m/s, 725 s (Table 1). Two vessels on parallel courses on our
# starboard side, "quite close", but with t_CPA above the entry window so both are SF: O1 faster and ahead
# (diverging), O2 slower and far ahead (we overtake it, t_CPA > 270 s until it turns). Both turn suddenly to
# port, onto crossing courses from starboard: O1 early enough to be give-way for the mid level (plan passes
# astern of it), O2 so close that it enters EM straight from SF (left to the BC-MPC, passed astern).
# The paper prints no obstacle data: offsets, speeds, turn times and turns are ours, chosen with the
# interpreter at the mid level's 60 s instants so the labels are the paper's (O1 SF-GW-SF, O2 SF-EM-SF).
# Getting O2 from SF to EM within one 60 s interval needs a sharp turn (150 deg to port) and a speed-up
# (4 -> 8 m/s); a 90 deg turn at 4 m/s is labelled GW (or OT before the turn) instead.
# O2 starts 60 m further ahead than first chosen ([1546.9, 3013.3]): own ship sails 7.84 m/s over ground, and
# O2's t_CPA fell below 270 s at 422 s, 3 s before her turn, so the core's 1 Hz interpreter labelled her OT
# while still parallel (the paper: both SF until they turn); now t_CPA is about 285 s at the turn.
# The paper runs the state machine only at the mid level's 60 s instants (thesis line 4267): the labels above
# are the mid level's (O1 GW at 180-300 s, O2 EM at 480-540 s, tests/scenario/test_paper_i_emergency.py). The
# core's 1 Hz interpreter (operator texts, short-term layer) sees each turn half-way, own ship still more than
# 22.5 deg abaft the turning vessel's beam, and labels both OT (docs/colregs.md, "Note on EM").
# Table 3 lists a static obstacle at 1123.8 m for this scenario although the text names none: ours is an
# ellipse 1400 m to port of the route's midpoint (about 1150 m from the route to its outline).
name: paper-i-scn3
description: 'Paper I scenario 3: two parallel vessels turn suddenly to port; O1 GW, O2 EM.'
duration_s: 725
layer: bcmpc
layers: mid
current: {speed_mps: 1.414, direction_deg: 135}
own_ship:
  north_m: 500
  east_m: 500
  course_deg: 60.0
  speed_mps: 7.8
  trajectory:
    waypoints:
    - [500, 500]
    - [3328, 5399]
    speed_mps: 7.8
chart:
  padding_m: 100
  cell_m: 10
  ellipses:
  - [3126.4, 2249.5, 500, 250, 60]
traffic:
- name: O1
  colregs: crossing-starboard
  north_m: 253.6
  east_m: 873.2
  course_deg: 60
  speed_mps: 11
  length_m: 15
  manoeuvres:
  - {time_s: 170, course_deg: -30}
- name: O2
  colregs: crossing-starboard
  north_m: 1576.9
  east_m: 3065.3
  course_deg: 60
  speed_mps: 4
  length_m: 15
  manoeuvres:
  - {time_s: 425, course_deg: -90, speed_mps: 8}
sensors: {mode: truth}
paper:
  source: Paper I Table 3, scenario 3
  min_distance_m: {static: 1123.8, O1: 326.4, O2: 106.6}
